"""The paper's closed loop on its ideal plant, without MuJoCo (Figures 8-9).

Plant: inertia phi'' = tau + d(t) with a constant inertia [kg m^2] (1 in the paper, so
phi'' = u + d) and the disturbance step d(t) = d for t >= t_disturbance (0 before) [N m, equal to
rad/s^2 for unit inertia].  tau is held (ZOH) over each controller period and the double
integrator is advanced in closed form, split at t_disturbance, so the plant is exact.
The controller is controllers.velocity.VelocityController (mode "paper" by default).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .design import Design, check_positive
from .reference import ConstantSpeed
from .velocity import VelocityController

__all__ = ["IdealRun", "simulate_paper", "report"]


@dataclass(frozen=True, eq=False)
class IdealRun:
    """Samples at the controller instants t [s]: plant phi [rad], dphi [rad/s]; command u
    [rad/s^2] and tau [N m]; disturbance d [N m]; estimates phi_hat, dphi_hat, d_hat [rad/s^2],
    D_hat [N m]; reference phi_ref, dphi_ref."""

    t: np.ndarray
    phi: np.ndarray
    dphi: np.ndarray
    u: np.ndarray
    tau: np.ndarray
    d: np.ndarray
    phi_hat: np.ndarray
    dphi_hat: np.ndarray
    d_hat: np.ndarray
    D_hat: np.ndarray
    phi_ref: np.ndarray
    dphi_ref: np.ndarray


def _advance(phi: float, dphi: float, acc: float, dt: float) -> tuple[float, float]:
    """Exact double-integrator step under constant acceleration acc [rad/s^2] for dt [s]."""
    return phi + dphi * dt + 0.5 * acc * dt * dt, dphi + acc * dt


def simulate_paper(design: Design, t_end: float = 20.0, d: float = -0.48,
                   t_disturbance: float = 4.0, omega: float = 10 * math.pi,
                   rate_hz: float = 1000.0, *, mode: str = "paper", inertia: float = 1.0,
                   encoder_counts: Optional[int] = None, noise_std: float = 0.0,
                   torque_limit: Optional[float] = None, seed: int = 0,
                   measurement_hold: str = "foh") -> IdealRun:
    """Run the closed loop from phi = 0, phi' = omega [rad/s] (observer at the true state)
    to t_end [s] with reference phi_R = omega t; returns an IdealRun."""
    t_end = check_positive("t_end", t_end)
    J = check_positive("inertia", inertia)
    ctrl = VelocityController(design, ConstantSpeed(omega), mode=mode, rate_hz=rate_hz,
                              inertia=lambda phi: J, encoder_counts=encoder_counts,
                              noise_std=noise_std, torque_limit=torque_limit, seed=seed,
                              phi0=0.0, dphi0=omega, measurement_hold=measurement_hold)
    h = ctrl.period
    n = int(round(t_end / h)) + 1
    keys = ("phi", "dphi", "u", "tau", "d", "phi_hat", "dphi_hat", "d_hat", "D_hat",
            "phi_ref", "dphi_ref")
    out = {k: np.empty(n) for k in keys}
    t = np.arange(n) * h
    phi, dphi = 0.0, float(omega)
    for i in range(n):
        tau = ctrl.update(t[i], phi)
        est = ctrl.estimates
        out["phi"][i], out["dphi"][i] = phi, dphi
        out["d"][i] = d if t[i] >= t_disturbance else 0.0
        for k in ("u", "tau", "phi_hat", "dphi_hat", "d_hat", "D_hat", "phi_ref", "dphi_ref"):
            out[k][i] = est[k]
        # plant over [t_i, t_i + h], split where the disturbance starts
        t0, t1 = t[i], t[i] + h
        if t0 < t_disturbance < t1:
            phi, dphi = _advance(phi, dphi, tau / J, t_disturbance - t0)
            phi, dphi = _advance(phi, dphi, (tau + d) / J, t1 - t_disturbance)
        else:
            dist = d if t0 >= t_disturbance else 0.0
            phi, dphi = _advance(phi, dphi, (tau + dist) / J, h)
    return IdealRun(t=t, **out)


def report() -> None:
    """Print the Figure 8-9 figures for T_P = T_R = 1 s and 0.1 s (d = -0.48 from t = 4 s)."""
    from .design import make_design
    from .metrics import settling_time, speed_loop_metrics

    for T in (1.0, 0.1):
        run = simulate_paper(make_design(T, T))
        m = speed_loop_metrics(run.t, run.dphi, run.dphi_ref, 4.0)
        s4 = settling_time(run.t, run.dphi, run.dphi_ref, 4.0, 1e-4)
        print(f"T_P = T_R = {T} s: peak dip {m.dip:.4g} rad/s ({100 * m.dip_rel:.3g} %) "
              f"{m.t_dip:.3g} s after the disturbance; settling 1 % {m.settle_1pct:.4g} s, "
              f"0.1 % {m.settle_01pct:.4g} s, 0.01 % {s4:.4g} s (after t = 4 s); "
              f"u(20) = {run.u[-1]:.6f}, d_hat(20) = {run.d_hat[-1]:.6f}, "
              f"steady-state error {m.steady_state_error:.3g} rad/s")
