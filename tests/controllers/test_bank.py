"""VelocityControllerBank: N variants at once, each row equal to its single controller."""

import math

import numpy as np
import pytest

import scotch_yoke_sim.controllers as c
import scotch_yoke_sim.controllers.velocity as velocity
from scotch_yoke_sim.model import analytic
from scotch_yoke_sim.model.params import Params

W = 10 * math.pi
T_DIST, D = 0.05, -0.484  # friction torque step [s], [N m]

# one row per variant: (mode, (T_P, T_R), hold, encoder, noise_std, seed, limit, compensate,
#                       ramp_time (0: constant speed), dphi0, params)
VARIANTS = [
    ("torque-observer", (0.1, 0.1), "foh", None, 0.0, 0, None, False, 0.0, W, {}),
    ("torque-observer", (0.2, 0.05), "zoh", 4096, 1e-4, 11, 2.0, True, 0.3, None,
     {"crank_length": 0.12}),
    ("acceleration-observer", (0.5, 0.2), "foh", 1000, 0.0, 0, None, False, 0.0, W,
     {"yoke_mass": 4.0}),
    ("paper", (1.0, 1.0), "foh", None, 5e-5, 3, None, False, 0.0, W, {"springs": False}),
    ("torque-observer", (0.1, 0.1), "zoh", None, 1e-4, 11, None, False, 0.2, None, {}),
    ("acceleration-observer", (0.3, 0.3), "zoh", 2048, 2e-4, 5, 0.5, True, 0.0, 0.9 * W,
     {"block_mass": 0.8, "design_speed": 25.0}),
    ("paper", (0.1, 0.1), "zoh", None, 0.0, 0, 1.0, False, 0.0, W, {"crank_mass": 2.0}),
    ("torque-observer", (0.05, 0.02), "foh", None, 1e-3, 99, None, True, 0.0, W,
     {"crank_length": 0.08, "springs": False}),
]
N = len(VARIANTS)
PARAMS = [Params(**v[10]) for v in VARIANTS]


def ref_of(ramp, omega=W):
    return c.ConstantSpeed(omega) if ramp == 0.0 else c.SmoothStart(omega, ramp)


def scalar_controller(k):
    mode, (tp, tr), hold, enc, std, seed, lim, comp, ramp, dphi0, _ = VARIANTS[k]
    p = PARAMS[k]
    return c.VelocityController(
        c.make_design(tp, tr), ref_of(ramp), mode=mode, encoder_counts=enc, noise_std=std,
        seed=seed, torque_limit=lim, compensate_residual=comp, dphi0=dphi0,
        measurement_hold=hold, inertia=lambda phi: float(analytic.inertia(p, phi)),
        residual=lambda phi, dphi: float(analytic.residual_torque(p, phi, dphi)))


def bank(rows=range(N), floats=False):
    v = [VARIANTS[k] for k in rows]
    model = c.YokeModel.from_params([PARAMS[k] for k in rows])
    inertia, residual = model.inertia, model.residual
    reference = c.SpeedReferences(W, [r[8] for r in v])
    if floats:  # functions of floats
        reference = ref_of(v[0][8])
        inertia = lambda phi: model.inertia(np.array([phi])).item()  # noqa: E731
        residual = lambda phi, dphi: model.residual(np.array([phi]), np.array([dphi])).item()  # noqa: E731
    return c.VelocityControllerBank(
        c.make_designs([r[1][0] for r in v], [r[1][1] for r in v]),
        reference, mode=[r[0] for r in v],
        measurement_hold=[r[2] for r in v], encoder_counts=[r[3] for r in v],
        noise_std=[r[4] for r in v], seed=[r[5] for r in v], torque_limit=[r[6] for r in v],
        compensate_residual=[r[7] for r in v], dphi0=[r[9] for r in v],
        inertia=inertia, residual=residual, floats=floats)


class Plant:
    """Delta(phi) phi'' + r(phi, phi') = tau + D (D from T_DIST), semi-implicit Euler in numpy;
    the same arithmetic per row whether it holds one variant or N."""

    def __init__(self, rows):
        self.model = c.YokeModel.from_params([PARAMS[k] for k in rows])
        self.phi = np.zeros(len(rows))
        self.dphi = np.array([W if VARIANTS[k][8] == 0.0 else 0.0 for k in rows])

    def step(self, t, tau, h, sub=5):
        dt = h / sub
        dist = D if t >= T_DIST else 0.0
        for _ in range(sub):
            acc = (tau + dist - self.model.residual(self.phi, self.dphi)) / self.model.inertia(self.phi)
            self.dphi = self.dphi + acc * dt
            self.phi = self.phi + self.dphi * dt


def run_bank(ctrl, rows, n_updates):
    plant = Plant(rows)
    est = []
    with np.errstate(all="ignore"):  # the paper's tau = u diverges on the real inertia
        for i in range(n_updates):
            t = i * ctrl.period
            floats = isinstance(ctrl, c.VelocityController) or ctrl.floats
            tau = ctrl.update(t, plant.phi.item() if floats else plant.phi)
            e = ctrl.estimates
            est.append(np.array([np.broadcast_to(e[k], (len(rows),)) for k in c.ESTIMATES]))
            plant.step(t, tau, ctrl.period)
    return np.array(est)  # (n_updates, len(ESTIMATES), rows)


N_UPDATES = 600  # crosses the noise streams' block refills (256 draws)


def test_bank_rows_equal_independent_scalar_controllers():
    """Mixed designs, modes, holds, encoders, noise seeds, limits, compensation, references:
    every estimate of every update of row k equals scalar controller k's exactly."""
    got = run_bank(bank(), range(N), N_UPDATES)
    for k in range(N):
        single = run_bank(scalar_controller(k), [k], N_UPDATES)
        assert np.array_equal(got[:, :, k], single[:, :, 0], equal_nan=True), VARIANTS[k]
    assert np.isfinite(got).all()  # no row trivially equal by NaN
    assert abs(got[-1, c.ESTIMATES.index("D_hat"), 0] - D) < 0.2 * abs(D)  # the loop works
    # the noisy variants saw noise, the quantised ones a grid
    y = got[:, c.ESTIMATES.index("y")]
    q = 2 * math.pi / 1000
    assert np.allclose(np.round(y[:, 2] / q) * q, y[:, 2], rtol=0, atol=1e-12)


def test_bank_of_one_equals_the_scalar_controller():
    """The (1,)-array form and the float form of N = 1 agree; rows do not depend on N."""
    for k in (1, 5):
        arrays = run_bank(bank([k]), [k], 300)
        floats = run_bank(bank([k], floats=True), [k], 300)
        single = run_bank(scalar_controller(k), [k], 300)
        assert np.array_equal(arrays, single, equal_nan=True)
        assert np.array_equal(floats, single, equal_nan=True)
    pair = run_bank(bank([5, 1]), [5, 1], 300)
    assert np.array_equal(pair[:, :, 1], run_bank(bank([1]), [1], 300)[:, :, 0])


def test_shapes_and_types():
    ctrl = bank()
    tau = ctrl.update(0.0, np.zeros(N))
    assert tau.shape == (N,) and tau.dtype == float
    e = ctrl.estimates
    assert set(e) == set(c.ESTIMATES) and isinstance(e["t"], float)
    assert all(e[k].shape == (N,) for k in c.ESTIMATES[1:])
    one = c.VelocityController(c.make_design(1.0, 1.0), c.ConstantSpeed(1.0))
    assert isinstance(one.update(0.0, 0.0), float)
    with pytest.raises(ValueError, match="shape"):
        ctrl.update(ctrl.period, np.zeros(N + 1))


def test_observer_matrices_once_per_distinct_design(monkeypatch):
    calls = []
    real = velocity.discretise_observer
    monkeypatch.setattr(velocity, "discretise_observer",
                        lambda d, h: calls.append((d.T_P, d.T_R)) or real(d, h))
    designs = c.make_designs([0.1, 0.2, 0.1, 0.1, 0.2, 0.3], [0.1, 0.05, 0.1, 0.1, 0.05, 0.1])
    assert designs[0] is designs[2] is designs[3] and designs[1] is designs[4]
    designs[3] = c.make_design(0.1, 0.1)  # an equal design, another object
    Phi, Ga, Gy, Gdy = velocity.discretise_observers(designs, 1e-3)
    # the observer depends on T_R only (K): (0.3, 0.1) shares (0.1, 0.1)'s matrices
    assert sorted(calls) == [(0.1, 0.1), (0.2, 0.05)]
    assert Phi.shape == (6, 3, 3) and Ga.shape == Gy.shape == Gdy.shape == (6, 3)
    for k, d in enumerate(designs):
        for got, want in zip((Phi, Ga, Gy, Gdy), real(d, 1e-3)):
            assert np.array_equal(got[k], want)


def test_simulate_paper_variants_equal_single_runs():
    kw = dict(design=c.make_designs([1.0, 0.1, 0.3], [1.0, 0.1, 0.2]), d=[-0.48, -0.484, -0.2],
              omega=[W, W, 20.0], inertia=[1.0, 0.04, 0.3],
              mode=["paper", "torque-observer", "acceleration-observer"],
              encoder_counts=[None, 4096, None], noise_std=[0.0, 1e-4, 2e-4], seed=[0, 1, 2],
              torque_limit=[None, None, 0.5], measurement_hold=["foh", "foh", "zoh"])
    many = c.simulate_paper(t_end=1.0, t_disturbance=0.3004, **kw)
    assert many.t.shape == (1001,) and many.phi.shape == (3, 1001)
    for k in range(3):
        one = c.simulate_paper(t_end=1.0, t_disturbance=0.3004,
                               **{name: v[k] for name, v in kw.items()})
        assert one.phi.shape == (1001,)
        for f in ("phi", "dphi", "u", "tau", "d", "phi_hat", "dphi_hat", "d_hat", "D_hat",
                  "phi_ref", "dphi_ref"):
            assert np.array_equal(getattr(many, f)[k], getattr(one, f)), (k, f)


def test_speed_references_rows_equal_scalar_references():
    refs = [c.ConstantSpeed(W, 0.3), c.SmoothStart(7.0, 0.8, 0.1), c.SmoothStart(W, 2.0),
            c.ConstantSpeed(-3.0)]
    bank_ref = c.SpeedReferences.of(refs)
    for t in np.concatenate([[-1.0, 0.0], np.linspace(0.0, 3.0, 3001)]):
        got = bank_ref(float(t))
        for j in range(3):
            assert np.array_equal(got[j], [r(float(t))[j] for r in refs])
    assert c.SpeedReferences(W, n=3)(1.0)[0].shape == (3,)
    with pytest.raises(c.ControllerConfigError, match=r"ramp_time\[1\]"):
        c.SpeedReferences(W, [0.0, -1.0])


def test_yoke_model_equals_the_scalar_closed_forms():
    rng = np.random.default_rng(0)
    ps = [Params(crank_length=float(rng.uniform(0.05, 0.2)), crank_mass=float(rng.uniform(1, 5)),
                 block_mass=float(rng.uniform(0.1, 1)), yoke_mass=float(rng.uniform(1, 8)),
                 design_speed=float(rng.uniform(10, 50)), springs=bool(k % 3))
          for k in range(32)]
    m = c.YokeModel.from_params(ps)
    for _ in range(50):
        phi, dphi = rng.uniform(-20, 20, 32), rng.uniform(-60, 60, 32)
        assert np.array_equal(m.inertia(phi),
                              [analytic.inertia(p, float(f)) for p, f in zip(ps, phi)])
        assert np.array_equal(m.residual(phi, dphi), [analytic.residual_torque(
            p, float(f), float(v)) for p, f, v in zip(ps, phi, dphi)])


def test_per_variant_settings_are_checked():
    d = c.make_design(1.0, 1.0)
    ref = c.ConstantSpeed(1.0)
    with pytest.raises(c.ControllerConfigError, match=r"encoder_counts\[1\]=2.5"):
        c.VelocityControllerBank(d, ref, encoder_counts=[None, 2.5])
    with pytest.raises(c.ControllerConfigError, match=r"mode\[2\]='pid'"):
        c.VelocityControllerBank(d, ref, mode=["paper", "paper", "pid"])
    with pytest.raises(c.ControllerConfigError, match="noise_std: 2 values"):
        c.VelocityControllerBank(d, ref, noise_std=[0.0, 1.0], seed=[1, 2, 3])
    with pytest.raises(c.ControllerConfigError, match="floats"):
        c.VelocityControllerBank(d, ref, n=2, floats=True)
    bad = c.VelocityControllerBank(d, ref, inertia=lambda phi: np.where(phi > 0.5, -1.0, 1.0),
                                   phi0=[0.0, 1.0, 0.2])
    with pytest.raises(ValueError, match="variant 1"):
        bad.update(0.0, np.zeros(3))
    assert c.VelocityControllerBank(d, ref, n=4).update(0.0, np.zeros(4)).shape == (4,)


def test_shared_reference_constant_inertia_and_scalar_messages():
    """A float reference and a constant inertia serve every variant; the scalar controller's
    inertia error reads as before."""
    d = c.make_design(0.5, 0.5)
    ctrl = c.VelocityControllerBank(d, c.ConstantSpeed(2.0), inertia=[0.1, 0.2], dphi0=2.0,
                                    mode="acceleration-observer", phi0=0.1)
    tau = ctrl.update(0.0, np.zeros(2))
    u = -d.g1 * 0.1  # eq. 29 at the start: phi_hat - phi_R = 0.1, speeds equal, d_hat = 0
    np.testing.assert_allclose(tau, [0.1 * u, 0.2 * u], rtol=1e-14)
    assert ctrl.estimates["dphi_ref"].shape == (2,)
    one = c.VelocityController(d, c.ConstantSpeed(2.0), inertia=lambda phi: -1.0)
    with pytest.raises(ValueError, match=r"^inertia\(0\.0\) = -1\.0: must be finite and > 0"):
        one.update(0.0, 0.0)
