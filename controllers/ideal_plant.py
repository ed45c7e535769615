"""The paper's closed loop on its ideal plant, without MuJoCo (Figures 8-9).

Plant: inertia phi'' = tau + d(t) with a constant inertia [kg m^2] (1 in the paper, so
phi'' = u + d) and the disturbance step d(t) = d for t >= t_disturbance (0 before) [N m, equal to
rad/s^2 for unit inertia].  tau is held (ZOH) over each controller period and the double
integrator is advanced in closed form, split at t_disturbance, so the plant is exact.
The controller is controllers.velocity.VelocityControllerBank (mode "paper" by default):
with per-variant settings N closed loops run at once, each row equal to its single run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .design import Design, check_positive
from .reference import ConstantSpeed, SpeedReferences
from .variants import count_variants, is_sequence, per_variant
from .velocity import VelocityControllerBank
from .design import make_design
from .metrics import settling_time, speed_loop_metrics

__all__ = ["IdealRun", "simulate_paper", "report"]


@dataclass(frozen=True, eq=False)
class IdealRun:
    """Samples at the controller instants t [s]: plant phi [rad], dphi [rad/s]; command u
    [rad/s^2] and tau [N m]; disturbance d [N m]; estimates phi_hat, dphi_hat, d_hat [rad/s^2],
    D_hat [N m]; reference phi_ref, dphi_ref.  Shapes: t (n_t,); the others (n_t,) for one
    run, (N, n_t) (variant first) when simulate_paper was given per-variant settings."""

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


def _advance(phi: Any, dphi: Any, acc: Any, dt: float) -> tuple[Any, Any]:
    """Exact double-integrator step under constant acceleration acc [rad/s^2] for dt [s]."""
    return phi + dphi * dt + 0.5 * acc * dt * dt, dphi + acc * dt


def simulate_paper(design: Design | Sequence[Design], t_end: float = 20.0, d: Any = -0.48,
                   t_disturbance: float = 4.0, omega: Any = 10 * math.pi,
                   rate_hz: float = 1000.0, *, mode: Any = "paper", inertia: Any = 1.0,
                   encoder_counts: Any = None, noise_std: Any = 0.0, torque_limit: Any = None,
                   seed: Any = 0, measurement_hold: Any = "foh") -> IdealRun:
    """Run the closed loop from phi = 0, phi' = omega [rad/s] (observer at the true state)
    to t_end [s] with reference phi_R = omega t; returns an IdealRun.

    design, d [N m], omega [rad/s], inertia [kg m^2] and the controller settings may be one
    value or N (one per variant): then N loops run at once (rows of the IdealRun);
    t_end, t_disturbance [s] and rate_hz [Hz] are shared."""
    t_end = check_positive("t_end", t_end)
    settings = dict(design=design, d=d, omega=omega, inertia=inertia, mode=mode,
                    encoder_counts=encoder_counts, noise_std=noise_std,
                    torque_limit=torque_limit, seed=seed, measurement_hold=measurement_hold)
    one = not any(is_sequence(v) for v in settings.values())
    N = count_variants(None, settings)
    J: Any = np.array(per_variant("inertia", inertia, N, check_positive))  # (N,), or a float for one run
    dist_on: Any = np.array(per_variant("d", d, N, lambda label, v: float(v)))
    w: Any = np.array(per_variant("omega", omega, N, lambda label, v: float(v)))
    if one:  # a single run: floats throughout (the N = 1 case of the same loop)
        J, dist_on, w = J.item(), dist_on.item(), w.item()
    ref = ConstantSpeed(w) if one else SpeedReferences(w)
    ctrl = VelocityControllerBank(design, ref, mode=mode, rate_hz=rate_hz, inertia=J,
                                  encoder_counts=encoder_counts, noise_std=noise_std,
                                  torque_limit=torque_limit, seed=[seed] if one else seed,
                                  phi0=0.0, dphi0=w, measurement_hold=measurement_hold, n=N,
                                  floats=one)
    h = ctrl.period
    n = int(round(t_end / h)) + 1
    keys = ("phi", "dphi", "u", "tau", "d", "phi_hat", "dphi_hat", "d_hat", "D_hat",
            "phi_ref", "dphi_ref")
    out = {k: np.empty((n,) if one else (n, N)) for k in keys}
    t = np.arange(n) * h
    phi, dphi = (0.0, w) if one else (np.zeros(N), w.copy())  # plant state, floats or (N,)
    zero = 0.0 if one else np.zeros(N)
    for i in range(n):
        tau = ctrl.update(t[i], phi)
        est = ctrl.estimates
        out["phi"][i], out["dphi"][i] = phi, dphi
        out["d"][i] = dist_on if t[i] >= t_disturbance else zero
        for k in ("u", "tau", "phi_hat", "dphi_hat", "d_hat", "D_hat", "phi_ref", "dphi_ref"):
            out[k][i] = est[k]
        # plant over [t_i, t_i + h], split where the disturbance starts
        t0, t1 = t[i], t[i] + h
        if t0 < t_disturbance < t1:
            phi, dphi = _advance(phi, dphi, tau / J, t_disturbance - t0)
            phi, dphi = _advance(phi, dphi, (tau + dist_on) / J, t1 - t_disturbance)
        else:
            dist = dist_on if t0 >= t_disturbance else zero
            phi, dphi = _advance(phi, dphi, (tau + dist) / J, h)
    return IdealRun(t=t, **{k: v if one else v.T.copy() for k, v in out.items()})


def report() -> None:
    """Print the Figure 8-9 figures for T_P = T_R = 1 s and 0.1 s (d = -0.48 from t = 4 s)."""

    for T in (1.0, 0.1):
        run = simulate_paper(make_design(T, T))
        m = speed_loop_metrics(run.t, run.dphi, run.dphi_ref, 4.0)
        s4 = settling_time(run.t, run.dphi, run.dphi_ref, 4.0, 1e-4)
        print(f"T_P = T_R = {T} s: peak dip {m.dip:.4g} rad/s ({100 * m.dip_rel:.3g} %) "
              f"{m.t_dip:.3g} s after the disturbance; settling 1 % {m.settle_1pct:.4g} s, "
              f"0.1 % {m.settle_01pct:.4g} s, 0.01 % {s4:.4g} s (after t = 4 s); "
              f"u(20) = {run.u[-1]:.6f}, d_hat(20) = {run.d_hat[-1]:.6f}, "
              f"steady-state error {m.steady_state_error:.3g} rad/s")
