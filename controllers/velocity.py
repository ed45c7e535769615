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
"""

from __future__ import annotations

import math
import numbers
from typing import Callable, Optional

import numpy as np
import scipy.linalg as sla

from .design import B_E, ControllerConfigError, Design, check_positive
from .reference import Reference

__all__ = ["MODES", "HOLDS", "VelocityController", "discretise_observer", "check_rate"]

MODES = ("paper", "torque-observer", "acceleration-observer")
HOLDS = ("zoh", "foh")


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


class VelocityController:
    """Sampled speed controller; ``update(t, phi_measured)`` returns the torque [N m] to hold.

    design: gains; reference: ref(t) -> (phi_R, phi_R', phi_R''); mode: one of MODES;
    rate_hz: sampling rate [Hz]; inertia: Delta(phi) [kg m^2]; residual: r(phi, phi') [N m];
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
        if not isinstance(design, Design):
            raise ControllerConfigError(f"design={design!r}: must be a controllers.Design")
        check_positive("T_P", design.T_P)
        check_positive("T_R", design.T_R)
        if mode not in MODES:
            raise ControllerConfigError(f"mode={mode!r}: must be one of {', '.join(MODES)}")
        if measurement_hold not in HOLDS:
            raise ControllerConfigError(
                f"measurement_hold={measurement_hold!r}: must be one of {', '.join(HOLDS)}")
        if not callable(reference):
            raise ControllerConfigError(f"reference={reference!r}: must be callable ref(t)")
        if not callable(inertia):
            raise ControllerConfigError(f"inertia={inertia!r}: must be callable Delta(phi)")
        if residual is not None and not callable(residual):
            raise ControllerConfigError(
                f"residual={residual!r}: must be callable r(phi, dphi) [N m] or None")
        if compensate_residual and residual is None:
            raise ControllerConfigError(
                "compensate_residual=True: residual must be given (r(phi, dphi) [N m]), got None")
        if encoder_counts is not None:
            ok = isinstance(encoder_counts, numbers.Integral) or (
                isinstance(encoder_counts, float) and encoder_counts.is_integer())
            if isinstance(encoder_counts, bool) or not ok or encoder_counts < 1:
                raise ControllerConfigError(
                    f"encoder_counts={encoder_counts!r}: must be an integer >= 1 or None")
        if not (isinstance(noise_std, numbers.Real) and math.isfinite(noise_std)
                and noise_std >= 0):
            raise ControllerConfigError(
                f"noise_std={noise_std!r}: must be a finite number >= 0 [rad]")
        if torque_limit is not None:
            try:
                check_positive("torque_limit", torque_limit)
            except ControllerConfigError:
                raise ControllerConfigError(f"torque_limit={torque_limit!r}: must be a finite "
                                            "number > 0 [N m] or None") from None
        self.design = design
        self.reference = reference
        self.mode = mode
        self.rate_hz = check_positive("rate_hz", rate_hz)
        self.period = 1.0 / self.rate_hz
        self.inertia = inertia
        self.residual = residual
        self.compensate_residual = bool(compensate_residual)
        self.encoder_counts = None if encoder_counts is None else int(encoder_counts)
        self.noise_std = float(noise_std)
        self.torque_limit = None if torque_limit is None else float(torque_limit)
        self._rng = np.random.default_rng(seed)
        self.measurement_hold = measurement_hold
        self._Phi, self._Ga, self._Gy, self._Gdy = discretise_observer(design, self.period)
        self._g1, self._g2 = design.g1, design.g2
        # state: phi_hat, phi_hat', bias (d_hat [rad/s^2], or D_hat [N m] in torque-observer)
        self._phi0 = float(phi0)
        self._dphi0 = None if dphi0 is None else float(dphi0)
        self._x = np.array([self._phi0, 0.0, 0.0])
        self._last: Optional[tuple[float, float, float, float]] = None  # t, y, a, scale
        self.estimates: dict[str, float] = {}

    def measure(self, phi: float) -> float:
        """Measured angle [rad]: phi + noise, floored to the encoder grid if configured."""
        y = float(phi)
        if self.noise_std > 0.0:
            y += self.noise_std * float(self._rng.standard_normal())
        if self.encoder_counts is not None:
            q = 2.0 * math.pi / self.encoder_counts
            y = math.floor(y / q) * q
        return y

    def _propagate(self, t: float, y: float) -> None:
        t_prev, y_prev, a_prev, s_prev = self._last
        if not abs(t - t_prev - self.period) <= 1e-6 * self.period:
            raise ValueError(f"update(t={t!r}): expected t = {t_prev + self.period!r} "
                             f"(one period {self.period!r} s after the last update)")
        w = self._x.copy()
        w[2] /= s_prev  # D_hat -> D_hat / Delta in torque-observer mode
        w = self._Phi @ w + self._Ga * a_prev + self._Gy * y_prev  # exact step, a held
        if self.measurement_hold == "foh":
            w += self._Gdy * (y - y_prev)
        w[2] *= s_prev
        self._x = w

    def update(self, t: float, phi_measured: float) -> float:
        """Sample at t [s] with the angle phi_measured [rad]; return the torque [N m] to hold."""
        t = float(t)
        y = self.measure(phi_measured)
        if self._last is None:
            if self._dphi0 is None:
                self._x[1] = float(self.reference(t)[1])
            else:
                self._x[1] = self._dphi0
        else:
            self._propagate(t, y)
        phi_h, dphi_h, bias = (float(v) for v in self._x)
        delta = float(self.inertia(phi_h))
        if not (math.isfinite(delta) and delta > 0.0):
            raise ValueError(f"inertia({phi_h!r}) = {delta!r}: must be finite and > 0 [kg m^2]")
        torque_mode = self.mode == "torque-observer"
        d_hat = bias / delta if torque_mode else bias  # rad/s^2
        D_hat = bias if torque_mode else delta * bias  # N m
        phi_r, dphi_r, ddphi_r = (float(v) for v in self.reference(t))
        u_fb = ddphi_r - self._g1 * (phi_h - phi_r) - self._g2 * (dphi_h - dphi_r)  # eq. 29
        u = u_fb - d_hat
        j_cmd = 1.0 if self.mode == "paper" else delta  # inertia used for the computed torque
        r_hat = float(self.residual(phi_h, dphi_h)) if self.compensate_residual else 0.0
        tau = j_cmd * u + r_hat  # torque-observer: = Delta u_fb - D_hat + r_hat
        if self.torque_limit is not None:
            tau = min(max(tau, -self.torque_limit), self.torque_limit)
        a = (tau - r_hat) / j_cmd  # acceleration the observer's model expects (= u unsaturated)
        self._last = (t, y, a, delta if torque_mode else 1.0)
        self.estimates = {
            "t": t, "y": y, "phi_ref": phi_r, "dphi_ref": dphi_r, "ddphi_ref": ddphi_r,
            "phi_hat": phi_h, "dphi_hat": dphi_h, "d_hat": d_hat, "D_hat": D_hat,
            "inertia_hat": delta, "r_hat": r_hat, "u_fb": u_fb, "u": u, "tau": tau, "a": a,
        }
        return tau
