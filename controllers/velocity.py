"""Discrete-time crank speed controller: disturbance observer (eq. 33-34) + control law (eq. 29).

Observer discretisation (exact, not forward Euler).  In the scaled coordinates
w = [phi_hat (rad), phi_hat' (rad/s), d_hat (rad/s^2)] every mode runs the paper's observer

    w' = (A_E - K C_E) w + B_E a + K y                                    (eq. 34)

with the acceleration input a [rad/s^2] held (ZOH) over a controller period h; this is exact
because the torque is held too.  The discretisation is expm of the augmented matrix
[[A_E - K C_E, B_E, K, 0], [0, 0, 0, 0], [0, 0, 0, 1/h], [0, 0, 0, 0]] h.  Measurement hold:

* ``measurement_hold="foh"`` (default, current-estimator form): y linear between y[k] and
  y[k+1] (causal first-order hold), evaluated when y[k+1] arrives,
      w[k+1] = Phi w[k] + Gamma_a a[k] + Gamma_y y[k] + Gamma_dy (y[k+1] - y[k]),
  so the estimate used at t_k+1 already contains y[k+1].  A ramp y is reproduced exactly, so
  at constant speed phi_hat = phi and d_hat is unbiased; the deviation from the continuous
  observer is O(h^2 phi'').
* ``measurement_hold="zoh"`` (prediction form, the literal ZOH discretisation): y held at y[k]
  over [t_k, t_k+1),  w[k+1] = Phi w[k] + Gamma_a a[k] + Gamma_y y[k];  the estimate used at
  t_k contains measurements up to y[k-1].  At speed omega, phi_hat lags phi by about
  omega h / 2, and the staircase biases d_hat (7e-5 rad/s^2 with T_R = 1 s, about 0.6 % of D in
  torque-observer mode with T_R = 0.1 s, both at 10 pi rad/s and 1 kHz).

Control law (eq. 29, written after eq. 35):  u_fb = phi_R'' - g1 (phi_hat - phi_R)
- g2 (phi_hat' - phi_R'), u = u_fb - d_hat [rad/s^2].  Modes:

* ``paper``: the paper's observer on the unit-inertia double integrator phi'' = u + d; the
  bias state is d_hat [rad/s^2] and tau = u (+ r_hat); a = tau - r_hat.
* ``acceleration-observer``: the paper's observer used literally on the real plant
  Delta(phi) phi'' + r = tau + D: bias state d_hat [rad/s^2] held across samples,
  tau = Delta(phi_hat) u (+ r_hat), a = (tau - r_hat) / Delta(phi_hat) (= u unsaturated).
* ``torque-observer``: model Delta(phi) phi'' = tau + D with D [N m] constant.  Observer
  phi_hat' = phi_hat' + k1 e, phi_hat'' = (tau - r_hat + D_hat) / Delta + k2 e,
  D_hat' = Delta k3 e (e = y - phi_hat, Delta = Delta(phi_hat[k]) held over the period), i.e.
  K = [k1, k2, Delta k3].  With w3 = D_hat / Delta the error (e_phi, e_phi', e_D / Delta)
  obeys exactly the paper's error dynamics (A_E - K C_E) when Delta is constant.  The bias
  state carried across samples is D_hat [N m] (w3 is recomputed with the new Delta each
  period).  Computed torque: tau = Delta(phi_hat) u_fb - D_hat (+ r_hat).

r_hat = residual(phi_hat, phi_hat') [N m] is added to tau (and removed from a) only when
``compensate_residual`` is set.  In every mode D_hat = Delta(phi_hat) d_hat is reported.

Variants (issue 9).  ``VelocityControllerBank`` runs N controllers at once, every quantity an
(N,) array with the variant first: per-variant designs (Phi, Gamma_* stacked (N, 3, 3) and
(N, 3), computed once per distinct gain K, i.e. per distinct T_R at the shared rate, and
gathered), modes, holds (ZOH is FOH with Gamma_dy = 0), inertia and residual functions,
encoders, noise streams, torque limits, initial estimates.  ``VelocityController`` is its
N = 1 case with floats in and out: the same code (one implementation of eq. 29/34) runs on
Python floats there (controllers.variants.FLOATS), because numpy on (1,) arrays would double
the cost of a single run.  Every operation is the same IEEE double operation either way and
the observer step is written out entry by entry (elementwise products and sums, no BLAS, whose
kernels may fuse or reorder them), so a bank row equals the single run bit for bit, given inertia/residual functions that agree row by row
(YokeModel does with analytic's closed forms); see tests/controllers/test_bank.py.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Optional, Sequence

import numpy as np
import scipy.linalg as sla

from . import checks
from .design import B_E, ControllerConfigError, Design, check_positive
from .reference import Reference
from .variants import ARRAYS, FLOATS, Choice, NoiseStreams, count_variants, per_variant

__all__ = ["MODES", "HOLDS", "ESTIMATES", "VelocityController", "VelocityControllerBank",
           "discretise_observer", "discretise_observers", "check_rate"]

MODES = ("paper", "torque-observer", "acceleration-observer")
HOLDS = ("zoh", "foh")
ESTIMATES = ("t", "y", "phi_ref", "dphi_ref", "ddphi_ref", "phi_hat", "dphi_hat", "d_hat",
             "D_hat", "inertia_hat", "r_hat", "u_fb", "u", "tau", "a")
"""Names of ``estimates``, in order (units in VelocityControllerBank.estimates)."""


def discretise_observer(design: Design, period: float
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exact discretisation (Phi, Gamma_a, Gamma_y, Gamma_dy) of eq. 34 for period [s]:
    a and y held (ZOH) plus a ramp of y rising by dy over the period (Gamma_dy, FOH)."""
    period = check_positive("period", period)
    m = np.zeros((6, 6))
    m[:3, :3] = design.F
    m[:3, 3:4] = B_E
    m[:3, 4] = design.K
    m[4, 5] = 1.0 / period  # y' = dy / h
    e = sla.expm(m * period)
    return e[:3, :3].copy(), e[:3, 3].copy(), e[:3, 4].copy(), e[:3, 5].copy()


def discretise_observers(designs: Sequence[Design], period: float
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """discretise_observer for N designs, stacked: Phi (N, 3, 3), Gamma_a, Gamma_y, Gamma_dy
    (N, 3) each; computed once per distinct gain K (i.e. per distinct (T_P, T_R)) and gathered."""
    index: dict[bytes, int] = {}
    mats: list[tuple[np.ndarray, ...]] = []
    rows: list[int] = []
    for d in designs:
        key = d.K.tobytes()
        if key not in index:
            index[key] = len(mats)
            mats.append(discretise_observer(d, period))
        rows.append(index[key])
    Phi, Ga, Gy, Gdy = (np.stack([m[j] for m in mats])[rows] for j in range(4))
    return Phi, Ga, Gy, Gdy


def check_rate(rate_hz: float, physics_dt: float) -> int:
    """Physics steps per controller period; 1/(rate_hz physics_dt) must be an integer >= 1."""
    rate = check_positive("rate_hz", rate_hz)
    dt = check_positive("physics_dt", physics_dt)
    ratio = 1.0 / (rate * dt)
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * ratio:
        raise ControllerConfigError(
            f"rate_hz={rate_hz!r}: with physics_dt={physics_dt!r} s the controller period must "
            f"be an integer number >= 1 of physics steps (got {ratio:.6g})")
    return int(n)


class VelocityControllerBank:
    """N sampled speed controllers run together; ``update(t, phi)`` takes the N measured angles
    phi (N,) [rad] at time t [s] and returns the N torques tau (N,) [N m] to hold.

    Every setting is one value for all variants or a sequence of N values (one per variant):
    design: Design(s) (T_P, T_R may differ); reference: ref(t) -> (phi_R [rad], phi_R' [rad/s],
    phi_R'' [rad/s^2]), each a float (all variants) or an (N,) array (e.g. SpeedReferences);
    mode: MODES; rate_hz [Hz]: one sampling rate for all (the batch ticks together);
    inertia: Delta(phi (N,)) -> (N,) [kg m^2], a numpy function over the N variants (e.g.
    YokeModel.inertia), or a constant inertia [kg m^2]; residual: r(phi (N,), phi' (N,)) -> (N,)
    [N m] (e.g. YokeModel.residual) or None; compensate_residual: bool(s); encoder_counts:
    counts per revolution or None; noise_std [rad]; torque_limit [N m] or None; seed: variant
    k's noise is numpy.random.default_rng(seed[k]), drawn as a single controller draws it;
    phi0 [rad], dphi0 [rad/s] (None: phi_R' at the first update): initial estimate, bias 0;
    measurement_hold: HOLDS (see the module docstring); n: N (None: from the sequences, 1 if
    there are none).  floats=True (n = 1 only): Python floats in and out instead of (1,)
    arrays, the functions called with floats (VelocityController).
    """

    def __init__(self, design: Design | Sequence[Design], reference: Callable,
                 mode: str | Sequence[str] = "torque-observer", rate_hz: float = 1000.0,
                 inertia: Callable[[Any], Any] | float | Sequence[float] = 1.0,
                 residual: Optional[Callable[[Any, Any], Any]] = None,
                 compensate_residual: bool | Sequence[bool] = False,
                 encoder_counts: Optional[int] | Sequence[Optional[int]] = None,
                 noise_std: float | Sequence[float] = 0.0,
                 torque_limit: Optional[float] | Sequence[Optional[float]] = None,
                 seed: Any = 0, phi0: float | Sequence[float] = 0.0,
                 dphi0: Optional[float] | Sequence[Optional[float]] = None,
                 measurement_hold: str | Sequence[str] = "foh", n: Optional[int] = None,
                 floats: bool = False) -> None:
        settings = dict(design=design, mode=mode, compensate_residual=compensate_residual,
                        encoder_counts=encoder_counts, noise_std=noise_std,
                        torque_limit=torque_limit, seed=seed, phi0=phi0, dphi0=dphi0,
                        measurement_hold=measurement_hold)
        if not callable(inertia):
            settings["inertia"] = inertia
        self.n = n = count_variants(n, settings)
        if floats and n != 1:
            raise ControllerConfigError(f"floats=True: for one variant only (n = {n})")
        self.floats = bool(floats)
        self._rep: Any = FLOATS if floats else ARRAYS  # the one representation of every quantity
        rep = self._rep
        self.designs = per_variant("design", design, n, checks.check_design)
        self.modes = per_variant("mode", mode, n, checks.one_of(MODES))
        self.holds = per_variant("measurement_hold", measurement_hold, n, checks.one_of(HOLDS))
        if not callable(reference):
            raise ControllerConfigError(f"reference={reference!r}: must be callable ref(t)")
        if callable(inertia):
            self.inertia = inertia
        else:
            J = rep.take(np.array(per_variant("inertia", inertia, n, check_positive)))
            self.inertia = lambda phi: J  # noqa: E731  (constant inertia [kg m^2])
        if residual is not None and not callable(residual):
            raise ControllerConfigError(
                f"residual={residual!r}: must be callable r(phi, dphi) [N m] or None")
        comp = np.array(per_variant("compensate_residual", compensate_residual, n,
                                    lambda label, v: bool(v)))
        if comp.any() and residual is None:
            raise ControllerConfigError(f"compensate_residual={compensate_residual!r}: residual "
                                        "must be given (r(phi, dphi) [N m]), got None")
        self.encoder_counts = per_variant("encoder_counts", encoder_counts, n, checks.encoder)
        self.noise_std = np.array(per_variant("noise_std", noise_std, n, checks.noise))
        self.torque_limit = np.array(per_variant("torque_limit", torque_limit, n, checks.limit))
        seeds = per_variant("seed", seed, n, checks.as_is)
        self.rate_hz = check_positive("rate_hz", rate_hz)
        self.period = 1.0 / self.rate_hz
        self.reference = reference
        self.residual = residual
        self.compensate_residual = comp
        self._constants(seeds, phi0, dphi0)
        self._reset_state()

    def _constants(self, seeds: list, phi0: Any, dphi0: Any) -> None:
        """Observer matrices (eq. 34), gains (eq. 31) and the per-variant choices, in the
        representation of `self._rep` (floats for one variant, (N,) arrays for a bank)."""
        n, rep, comp = self.n, self._rep, self.compensate_residual
        Phi, Ga, Gy, Gdy = discretise_observers(self.designs, self.period)
        foh = np.array([h == "foh" for h in self.holds])
        Gdy[~foh] = 0.0  # ZOH: y held, no ramp term
        # by entry: Phi[i][j] and Gamma[i] are floats (one variant) or (N,) columns, so that the
        # observer step is the same elementwise IEEE operations in both representations
        col = lambda v: rep.take(np.ascontiguousarray(v))  # noqa: E731
        self._Phi = [[col(Phi[:, i, j]) for j in range(3)] for i in range(3)]
        self._Ga, self._Gy, self._Gdy = ([col(G[:, i]) for i in range(3)] for G in (Ga, Gy, Gdy))
        self._foh = Choice(foh)
        self._g1 = rep.take(np.array([d.g1 for d in self.designs]))
        self._g2 = rep.take(np.array([d.g2 for d in self.designs]))
        self._torque = Choice([m == "torque-observer" for m in self.modes])
        self._paper = Choice([m == "paper" for m in self.modes])
        self._comp = Choice(comp)
        self._one, self._zero = rep.take(np.ones(n)), rep.take(np.zeros(n))
        self._enc = Choice([c is not None for c in self.encoder_counts])
        self._q = rep.take(np.array([1.0 if c is None else 2.0 * math.pi / c
                                     for c in self.encoder_counts]))  # grid [rad]
        self._noisy = Choice(self.noise_std > 0.0)
        self._noise = NoiseStreams(seeds, self._noisy.mask)
        self._std = rep.take(self.noise_std)
        self._limited = bool(np.isfinite(self.torque_limit).any())
        self._lo, self._hi = rep.take(-self.torque_limit), rep.take(self.torque_limit)
        self._phi0 = rep.take(np.array(per_variant("phi0", phi0, n, checks.real)))
        dphi0_ = np.array(per_variant("dphi0", dphi0, n, checks.optional_real))
        self._dphi0, self._dphi0_from_ref = rep.take(dphi0_), Choice(np.isnan(dphi0_))

    def _reset_state(self) -> None:
        # state: x = [phi_hat, phi_hat', bias] as three columns, bias d_hat [rad/s^2] or D_hat
        # [N m] (torque-observer); w3 = bias / scale; last t, y, a
        self._x = [self._zero, self._zero, self._zero]
        self._scale = self._one
        self._t: Optional[float] = None
        self._y = self._a = self._zero
        self._raw: Optional[tuple] = None

    def measure(self, phi: Any) -> Any:
        """Measured angles (N,) [rad]: phi + noise, floored to the encoder grid if configured."""
        rep = self._rep
        y = rep.angles(phi, self.n)
        if self._noisy.any:
            y = y + self._std * rep.take(self._noise.next())
        if self._enc.any:
            y = self._enc(rep.floor(y / self._q) * self._q, y)
        return y

    def _propagate(self, t: float, y: Any) -> None:
        """One exact observer step (eq. 34) over the period ending at t: a and y[k] held,
        plus the ramp to y[k+1] (FOH)."""
        t_prev = self._t
        assert t_prev is not None  # update() propagates from the second sample on
        if not abs(t - t_prev - self.period) <= 1e-6 * self.period:
            raise ValueError(f"update(t={t!r}): expected t = {t_prev + self.period!r} "
                             f"(one period {self.period!r} s after the last update)")
        x0, x1, x2 = self._x
        w2 = x2 / self._scale  # D_hat -> w3 = D_hat / Delta in torque-observer mode
        a, y0 = self._a, self._y
        dy = y - y0
        new = []
        for P, Ga, Gy, Gdy in zip(self._Phi, self._Ga, self._Gy, self._Gdy):
            v = P[0] * x0 + P[1] * x1 + P[2] * w2 + Ga * a + Gy * y0
            new.append(v + Gdy * dy if self._foh.any else v)
        self._x = [new[0], new[1], new[2] * self._scale]

    def update(self, t: float, phi_measured: Any) -> Any:
        """Sample at t [s] with the angles phi_measured (N,) [rad]; return the torques (N,)
        [N m] to hold until the next update (one period later)."""
        t = float(t)
        y = self.measure(phi_measured)
        phi_r, dphi_r, ddphi_r = self.reference(t)
        if self._t is None:
            zero = self._zero  # (+ 0: an (N,) column in the arrays representation)
            self._x = [zero + self._phi0, zero + self._dphi0_from_ref(dphi_r, self._dphi0), self._x[2]]
        else:
            self._propagate(t, y)
        phi_h, dphi_h, bias = self._x
        delta = self.inertia(phi_h)  # Delta(phi_hat) [kg m^2]
        if not self._rep.positive_finite(delta):
            self._bad_inertia(phi_h, delta)
        s = self._torque(delta, self._one)  # bias = s d_hat
        d_hat = bias / s  # rad/s^2
        D_hat = bias * (delta / s)  # N m (= bias in torque-observer mode: delta / delta = 1)
        u_fb = ddphi_r - self._g1 * (phi_h - phi_r) - self._g2 * (dphi_h - dphi_r)  # eq. 29
        u = u_fb - d_hat
        j_cmd = self._paper(self._one, delta)  # inertia used for the computed torque
        r_hat = self._zero
        if self._comp.any:
            assert self.residual is not None  # __init__ refuses compensate_residual without one
            r_hat = self._comp(self.residual(phi_h, dphi_h), self._zero)
        tau = j_cmd * u + r_hat  # torque-observer: = Delta u_fb - D_hat + r_hat
        if self._limited:
            tau = self._rep.clip(tau, self._lo, self._hi)
        a = (tau - r_hat) / j_cmd  # acceleration the observer's model expects (= u unsaturated)
        self._scale = s
        self._t, self._y, self._a = t, y, a
        self._raw = (t, y, phi_r, dphi_r, ddphi_r, phi_h, dphi_h, d_hat, D_hat, delta, r_hat,
                     u_fb, u, tau, a)
        return tau

    def _bad_inertia(self, phi_h: Any, delta: Any) -> None:
        phi_k, delta_k = np.broadcast_arrays(phi_h, delta)
        ok = (delta_k > 0.0) & (delta_k < math.inf)
        k = int(np.argmin(ok.ravel()))
        at = f"{phi_k.ravel()[k].item()!r}" + ("" if self._rep.scalar else f", variant {k}")
        raise ValueError(f"inertia({at}) = {delta_k.ravel()[k].item()!r}: must be finite and "
                         "> 0 [kg m^2]")

    @property
    def estimates(self) -> dict[str, Any]:
        """The last update's signals: "t" [s] and (N,) arrays (floats with floats=True; not to
        be modified): y, phi_ref, phi_hat [rad]; dphi_ref, dphi_hat [rad/s]; ddphi_ref, d_hat,
        u_fb, u, a [rad/s^2]; D_hat, r_hat, tau [N m]; inertia_hat [kg m^2].  {} before."""
        return {} if self._raw is None else self._rep.estimates(ESTIMATES, self._raw, self.n)


class VelocityController:
    """Sampled speed controller; ``update(t, phi_measured)`` returns the torque [N m] to hold.

    The N = 1 case of VelocityControllerBank, with floats: design: gains; reference: ref(t) ->
    (phi_R, phi_R', phi_R''); mode: one of MODES; rate_hz: sampling rate [Hz]; inertia:
    Delta(phi) [kg m^2]; residual: r(phi, phi') [N m] (both called with floats);
    encoder_counts: counts per revolution (measurement floored to the grid) or None;
    noise_std: Gaussian measurement noise [rad] (added before quantisation); torque_limit:
    saturation [N m] or None; seed: noise RNG seed; phi0 [rad], dphi0 [rad/s]: initial
    estimate (dphi0=None takes phi_R' at the first update); the bias estimate starts at 0;
    measurement_hold: "zoh" or "foh" (see the module docstring).
    """

    def __init__(self, design: Design, reference: Reference, mode: str = "torque-observer",
                 rate_hz: float = 1000.0,
                 inertia: Callable[[float], float] = lambda phi: 1.0,
                 residual: Optional[Callable[[float, float], float]] = None,
                 compensate_residual: bool = False, encoder_counts: Optional[int] = None,
                 noise_std: float = 0.0, torque_limit: Optional[float] = None, seed: int = 0,
                 phi0: float = 0.0, dphi0: Optional[float] = None,
                 measurement_hold: str = "foh") -> None:
        if not callable(inertia):
            raise ControllerConfigError(f"inertia={inertia!r}: must be callable Delta(phi)")
        if residual is not None and not callable(residual):
            raise ControllerConfigError(
                f"residual={residual!r}: must be callable r(phi, dphi) [N m] or None")
        self._bank = VelocityControllerBank(
            design, reference, mode=mode, rate_hz=rate_hz,
            inertia=lambda phi: float(inertia(phi)),
            residual=None if residual is None else (
                lambda phi, dphi: float(residual(phi, dphi))),
            compensate_residual=compensate_residual, encoder_counts=encoder_counts,
            noise_std=noise_std, torque_limit=torque_limit, seed=[seed], phi0=phi0,
            dphi0=dphi0, measurement_hold=measurement_hold, n=1, floats=True)
        self.design, self.reference, self.mode = design, reference, mode
        self.rate_hz, self.period = self._bank.rate_hz, self._bank.period
        self.inertia, self.residual = inertia, residual
        self.compensate_residual = bool(compensate_residual)
        self.encoder_counts = self._bank.encoder_counts[0]
        self.noise_std = float(noise_std)
        self.torque_limit = None if torque_limit is None else float(torque_limit)
        self.measurement_hold = measurement_hold

    def measure(self, phi: float) -> float:
        """Measured angle [rad]: phi + noise, floored to the encoder grid if configured."""
        return self._bank.measure(phi)

    def update(self, t: float, phi_measured: float) -> float:
        """Sample at t [s] with the angle phi_measured [rad]; return the torque [N m] to hold."""
        return self._bank.update(t, phi_measured)

    @property
    def estimates(self) -> dict[str, float]:
        """The last update's signals as floats (names and units: ESTIMATES and
        VelocityControllerBank.estimates); {} before the first update."""
        return self._bank.estimates
