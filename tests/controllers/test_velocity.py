"""Discrete observer, control law, modes and settings of the VelocityController."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm
from scipy.signal import cont2discrete

import scotch_yoke_sim.controllers as c

OMEGA = 10 * math.pi


def test_discretisation_equals_cont2discrete():
    d = c.make_design(1.0, 0.2)
    h = 2e-3
    Phi, Ga, Gy, _ = c.discretise_observer(d, h)
    Bo = np.column_stack([c.B_E.ravel(), d.K])
    Ad, Bd, *_ = cont2discrete((d.F, Bo, np.eye(3), np.zeros((3, 2))), h, method="zoh")
    np.testing.assert_allclose(Phi, Ad, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(np.column_stack([Ga, Gy]), Bd, rtol=1e-12, atol=1e-14)


def _signal(t):
    return 3.0 * t + 0.4 * math.sin(2.0 * t) + 0.05 * t * t  # [rad], a test measurement


def _run_on_signal(design, rate, t_end, hold):
    ctrl = c.VelocityController(design, c.ConstantSpeed(3.0), mode="paper", rate_hz=rate,
                                measurement_hold=hold)
    n = int(round(t_end * rate)) + 1
    rows = []
    for k in range(n):
        ctrl.update(k * ctrl.period, _signal(k * ctrl.period))
        e = ctrl.estimates
        rows.append((e["t"], e["y"], e["a"], e["phi_hat"], e["dphi_hat"], e["d_hat"]))
    return ctrl, np.array(rows)


def _continuous(design, rows, hold, h, smooth_y=False):
    """Continuous observer (eq. 34) with a held and y held / interpolated / exact."""
    F, K, B = design.F, design.K, c.B_E.ravel()
    w = rows[0, 3:6].copy()
    out = [w.copy()]
    for k in range(len(rows) - 1):
        tk, yk, ak = rows[k, :3]
        dy = rows[k + 1, 1] - yk

        def y(t):
            if smooth_y:
                return _signal(t)
            return yk + (dy * (t - tk) / h if hold == "foh" else 0.0)
        sol = solve_ivp(lambda t, w: F @ w + B * ak + K * y(t), (tk, tk + h), w,
                        method="DOP853", rtol=1e-12, atol=1e-12)
        w = sol.y[:, -1]
        out.append(w.copy())
    return np.array(out)


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_discrete_observer_matches_continuous_ode_and_not_euler(hold):
    d = c.make_design(1.0, 1.0)
    rate = 50.0  # coarse: k1 h = 0.14
    ctrl, rows = _run_on_signal(d, rate, 2.0, hold)
    h = ctrl.period
    ode = _continuous(d, rows, hold, h)
    err_exact = np.abs(rows[:, 3:6] - ode).max()
    # forward Euler of the same observer with the same inputs
    w = rows[0, 3:6].copy()
    eul = [w.copy()]
    for k in range(len(rows) - 1):
        yk, ak = rows[k, 1:3]
        dy = rows[k + 1, 1] - yk if hold == "foh" else 0.0
        w = w + h * (d.F @ w + c.B_E.ravel() * ak + d.K * (yk + 0.5 * dy))
        eul.append(w.copy())
    err_euler = np.abs(np.array(eul) - ode).max()
    assert err_exact < 1e-9
    assert err_euler > 1e-2 and err_euler > 1e6 * err_exact


def test_foh_follows_the_continuous_observer_on_a_smooth_signal():
    """Against the observer fed the true (unsampled) y(t): FOH error O(h^2), ZOH O(h)."""
    d = c.make_design(1.0, 0.5)
    errs = {}
    for hold in ("zoh", "foh"):
        ctrl, rows = _run_on_signal(d, 1000.0, 1.0, hold)
        ode = _continuous(d, rows, hold, ctrl.period, smooth_y=True)
        errs[hold] = np.abs(rows[:, 3:6] - ode).max(axis=0)
    assert np.all(errs["foh"] < 1e-5)
    assert errs["zoh"][0] > 1e-3  # ZOH: phi_hat lags by about y' h / 2 = 1.5e-3 rad
    assert np.all(errs["foh"] < 1e-2 * errs["zoh"])


@pytest.mark.parametrize("hold", ["foh", "zoh"])
def test_torque_observer_error_dynamics_are_the_papers(hold):
    """Constant Delta: (e_phi, e_phi', e_D / Delta) evolves as e^{(A_E - K C_E) t} e0 for any
    Delta and mode; the three modes give the same normalised errors."""
    d = c.make_design(0.5, 0.5)
    d0 = -2.0  # initial normalised disturbance error [rad/s^2]
    errs = {}
    for mode, J in (("paper", 1.0), ("torque-observer", 0.04), ("acceleration-observer", 0.04)):
        r = c.simulate_paper(d, t_end=3.0, d=J * d0, t_disturbance=0.0, mode=mode, inertia=J,
                             measurement_hold=hold)
        errs[mode] = np.stack([r.phi - r.phi_hat, r.dphi - r.dphi_hat, (r.d - r.D_hat) / J], 1)
    scale = np.abs(errs["paper"]).max(axis=0)
    for mode in ("torque-observer", "acceleration-observer"):
        assert np.all(np.abs(errs[mode] - errs["paper"]).max(axis=0) < 1e-9 * scale)
    if hold == "foh":
        expected = np.array([expm(d.F * t) @ [0.0, 0.0, d0] for t in r.t])
        assert np.all(np.abs(errs["paper"] - expected).max(axis=0) < 1e-5 * scale)


def test_torque_observer_constant_inertia_estimates_torque():
    d = c.make_design(0.1, 0.1)
    J, D = 0.04, -0.484
    r = c.simulate_paper(d, t_end=3.0, d=D, t_disturbance=0.5, mode="torque-observer", inertia=J)
    last = r.t > 2.5
    np.testing.assert_allclose(r.D_hat[last], D, rtol=1e-6)
    np.testing.assert_allclose(r.d_hat[last], D / J, rtol=1e-6)
    np.testing.assert_allclose(r.tau[last], -D, rtol=1e-5)
    assert np.abs(r.dphi[last] - OMEGA).max() < 1e-6 * OMEGA


# -- the real-plant form Delta(phi) phi'' + r(phi, phi') = tau + D, integrated finely --------
L_OA, M3, J0 = 0.1, 5.0, 0.015
K_SPRING = M3 * OMEGA ** 2  # balances the inertia term at OMEGA


def delta(phi):
    return J0 + M3 * L_OA ** 2 * math.cos(phi) ** 2  # 0.015 + 0.05 cos^2 phi [kg m^2]


def residual(phi, dphi):
    return 0.5 * L_OA ** 2 * math.sin(2 * phi) * (K_SPRING - M3 * dphi * dphi)  # [N m]


def run_plant(mode, with_residual, compensate, t_end=3.0, D=-0.484, t_dist=0.5, sub=10):
    ctrl = c.VelocityController(c.make_design(0.1, 0.1), c.ConstantSpeed(OMEGA), mode=mode,
                                inertia=delta, residual=residual if compensate else None,
                                compensate_residual=compensate)
    res = residual if with_residual else (lambda p, v: 0.0)
    h = ctrl.period
    dt = h / sub
    phi, dphi = 0.0, OMEGA
    t_out, v_out, D_out = [], [], []

    def acc(p, v, tau, dist):
        return (tau + dist - res(p, v)) / delta(p)
    for k in range(int(round(t_end / h)) + 1):
        t = k * h
        tau = ctrl.update(t, phi)
        dist = D if t >= t_dist else 0.0
        t_out.append(t), v_out.append(dphi), D_out.append(ctrl.estimates["D_hat"])
        for _ in range(sub):  # RK4, torque held
            a1 = acc(phi, dphi, tau, dist)
            a2 = acc(phi + 0.5 * dt * dphi, dphi + 0.5 * dt * a1, tau, dist)
            a3 = acc(phi + 0.5 * dt * (dphi + 0.5 * dt * a1), dphi + 0.5 * dt * a2, tau, dist)
            a4 = acc(phi + dt * (dphi + 0.5 * dt * a2), dphi + dt * a3, tau, dist)
            phi += dt * dphi + dt * dt / 6.0 * (a1 + a2 + a3)
            dphi += dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
    return np.array(t_out), np.array(v_out), np.array(D_out)


def test_varying_inertia_torque_observer_settles_and_beats_acceleration_observer():
    t, v, Dh = run_plant("torque-observer", with_residual=False, compensate=False)
    last = t > 2.0
    assert np.abs(v[last] - OMEGA).max() < 1e-6 * OMEGA
    np.testing.assert_allclose(Dh[last], -0.484, rtol=1e-5)
    ta, va, _ = run_plant("acceleration-observer", with_residual=False, compensate=False)
    # d = D / Delta(phi) is not constant: the literal observer leaves a speed ripple
    assert np.abs(va[last] - OMEGA).max() > 1e3 * np.abs(v[last] - OMEGA).max()


def test_residual_compensation():
    t, v, Dh = run_plant("torque-observer", with_residual=True, compensate=True)
    last = t > 2.0
    assert np.abs(v[last] - OMEGA).max() < 1e-6 * OMEGA
    np.testing.assert_allclose(Dh[last], -0.484, rtol=1e-5)
    _, vn, _ = run_plant("torque-observer", with_residual=True, compensate=False)
    assert np.abs(vn[last] - OMEGA).max() > 100 * np.abs(v[last] - OMEGA).max()


def test_control_law_and_modes():
    d = c.make_design(0.5, 0.5)
    ref = c.ConstantSpeed(2.0, phi0=0.05)
    u = -d.g1 * (0.1 - 0.05) - d.g2 * (1.5 - 2.0)  # eq. 29 with d_hat = 0 at the start
    J = 0.3
    res = lambda p, v: 0.7 * p + 0.1 * v  # noqa: E731
    cases = [("paper", False, u), ("acceleration-observer", False, J * u),
             ("torque-observer", False, J * u), ("torque-observer", True, J * u + res(0.1, 1.5))]
    for mode, comp, tau_expected in cases:
        ctrl = c.VelocityController(d, ref, mode=mode, inertia=lambda p: J, phi0=0.1, dphi0=1.5,
                                    residual=res, compensate_residual=comp)
        tau = ctrl.update(0.0, 0.1)
        assert tau == pytest.approx(tau_expected, rel=1e-12)
        e = ctrl.estimates
        assert e["u"] == pytest.approx(u, rel=1e-12) and e["tau"] == tau
        assert set(e) >= {"phi_ref", "dphi_ref", "phi_hat", "dphi_hat", "d_hat", "D_hat", "u",
                          "tau"}
        assert all(isinstance(x, float) for x in e.values())
    # one step later the bias has moved; D_hat = Delta d_hat in every mode
    ctrl.update(ctrl.period, 0.1 + 1.5 * ctrl.period)
    e = ctrl.estimates
    assert e["d_hat"] != 0.0 and e["D_hat"] == pytest.approx(J * e["d_hat"], rel=1e-12)


def test_saturation_feeds_the_observer():
    d = c.make_design(0.1, 0.1)
    r = c.simulate_paper(d, t_end=1.0, d=-0.48, t_disturbance=0.2, torque_limit=0.3)
    assert np.abs(r.tau).max() <= 0.3 + 1e-15
    assert np.abs(r.tau).max() == pytest.approx(0.3)  # the limit is reached
    ctrl = c.VelocityController(d, c.ConstantSpeed(0.0), mode="torque-observer",
                                inertia=lambda p: 2.0, torque_limit=0.5, phi0=1.0)
    assert ctrl.update(0.0, 1.0) == -0.5  # far from the reference: saturated
    assert ctrl.estimates["a"] == pytest.approx(-0.25)  # observer gets tau_sat / Delta


def test_encoder_and_noise():
    d = c.make_design(1.0, 1.0)
    ref = c.ConstantSpeed(1.0)
    ctrl = c.VelocityController(d, ref, encoder_counts=1000)
    q = 2 * math.pi / 1000
    for phi in (0.0, 0.5 * q, 0.999 * q, 123.4567, -0.3):
        assert ctrl.measure(phi) == pytest.approx(math.floor(phi / q) * q, abs=1e-12)
    noisy = [c.VelocityController(d, ref, noise_std=1e-3, seed=s) for s in (1, 1, 2)]
    samples = [np.array([n.measure(5.0) for _ in range(4000)]) for n in noisy]
    np.testing.assert_array_equal(samples[0], samples[1])  # reproducible with the seed
    assert not np.array_equal(samples[0], samples[2])
    assert np.std(samples[0] - 5.0) == pytest.approx(1e-3, rel=0.05)
    assert c.VelocityController(d, ref).measure(5.0) == 5.0  # both off by default


@pytest.mark.parametrize("kwargs,field", [
    ({"rate_hz": 0.0}, "rate_hz"), ({"rate_hz": -5.0}, "rate_hz"),
    ({"rate_hz": math.nan}, "rate_hz"), ({"mode": "pid"}, "mode"),
    ({"encoder_counts": 0}, "encoder_counts"), ({"encoder_counts": 2.5}, "encoder_counts"),
    ({"noise_std": -1e-3}, "noise_std"), ({"noise_std": math.inf}, "noise_std"),
    ({"torque_limit": 0.0}, "torque_limit"), ({"torque_limit": -1.0}, "torque_limit"),
    ({"compensate_residual": True}, "compensate_residual"),
    ({"measurement_hold": "cubic"}, "measurement_hold")])
def test_bad_settings(kwargs, field):
    with pytest.raises(c.ControllerConfigError, match=field) as info:
        c.VelocityController(c.make_design(1.0, 1.0), c.ConstantSpeed(1.0), **kwargs)
    assert repr(list(kwargs.values())[0]) in str(info.value) or "nan" in str(info.value)
    assert "must" in str(info.value)


@pytest.mark.parametrize("field,value", [("T_P", -1.0), ("T_R", math.nan), ("T_R", 0.0)])
def test_bad_design_fields(field, value):
    bad = dataclasses.replace(c.make_design(1.0, 1.0), **{field: value})
    with pytest.raises(c.ControllerConfigError, match=field):
        c.VelocityController(bad, c.ConstantSpeed(1.0))


def test_check_rate():
    assert c.check_rate(1000.0, 1e-4) == 10
    assert c.check_rate(500.0, 2e-4) == 10
    assert c.check_rate(1e4, 1e-4) == 1
    for rate in (3000.0, 0.0, -1000.0, 2e4, math.inf):
        with pytest.raises(c.ControllerConfigError, match="rate_hz"):
            c.check_rate(rate, 1e-4)
    with pytest.raises(c.ControllerConfigError, match="physics_dt"):
        c.check_rate(1000.0, 0.0)


def test_update_must_follow_the_period():
    ctrl = c.VelocityController(c.make_design(1.0, 1.0), c.ConstantSpeed(1.0))
    assert ctrl.period == pytest.approx(1e-3)
    ctrl.update(0.0, 0.0)
    ctrl.update(1e-3, 1e-3)
    with pytest.raises(ValueError, match="period"):
        ctrl.update(3e-3, 3e-3)
