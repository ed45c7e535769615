"""The figures computed from a whole trace kept in memory, as the project did before it streamed
them: the reference the streaming figures must equal (to round-off). Windows are by sample
index: the last round(window / dt) + 1 samples, the last revolution's samples. Peaks are
refined (metrics.peaks) from the five samples around the whole window's extreme sample, taken
modulo the revolution at constant speed; closed forms' extremes from a dense grid of the
revolution with the springs' engagement angles in it."""

from __future__ import annotations

import math

import numpy as np

from scotch_yoke_sim.metrics.peaks import refine_max, refine_min
from scotch_yoke_sim.model import analytic, drive_loads
from scotch_yoke_sim.controllers.metrics import settling_time, speed_dip
from scotch_yoke_sim.model.trace import in_plane


def true_peak(x, which: str, periodic: bool = False, phi=None, kink_angles=(), step: float = 1.0) -> float:
    """The refined "max" or "min" of samples x; periodic: x is one period; kinks at crank angles
    kink_angles [rad] (phi the samples' angles, step the angle per sample)."""
    x = np.asarray(x, dtype=float)
    i = int(np.argmax(x) if which == "max" else np.argmin(x))
    idx = i + np.arange(-2, 3)
    window = x[idx % len(x)] if periodic else np.where((idx >= 0) & (idx < len(x)), x[np.clip(idx, 0, len(x) - 1)], np.nan)
    kinks = None
    if len(kink_angles):
        kinks = (np.mod(np.asarray(kink_angles) - phi[i] + math.pi, 2 * math.pi) - math.pi) / step
    return float((refine_max if which == "max" else refine_min)(window, kinks))


def dense_extremes(f, kink_angles=(), points: int = 2_000_001) -> tuple[float, float]:
    """(min, max) of f(phi) over a revolution on a dense grid plus the kink angles."""
    phi = np.concatenate([np.linspace(0.0, 2 * math.pi, points), np.asarray(kink_angles, dtype=float)])
    v = f(phi)
    return float(v.min()), float(v.max())


def closed_loop_figures(trace, t_event: float, dt: float, friction_on: bool, window: float = 1.0,
                        params=None, arms=None, hold: float = 1.0) -> dict:
    t, dphi, ref = trace["t"], trace["dphi"], trace["dphi_ref"]

    def settled(band: float) -> float:  # a band entered less than `hold` before the end is not settled
        s = settling_time(t, dphi, ref, t_event, band)
        return s if not np.isfinite(s) or t[-1] - (t_event + s) >= hold - 1e-9 else math.inf

    e = dphi - ref
    n = len(t)
    last = np.arange(n) >= n - 1 - int(round(window / dt))
    dip, dip_rel, t_dip = speed_dip(t, dphi, ref, t_event)
    before = (t < t_event) & (t >= max(0.0, t_event - window)) if t_event > 0 else last
    tau, friction = trace["tau"], trace["fric_total"][last]
    out = {
        "speed_dip": dip, "speed_dip_rel": dip_rel, "speed_t_dip": t_dip,
        "speed_settle_1pct": settled(0.01),
        "speed_settle_0.1pct": settled(0.001),
        "speed_settle_0.01pct": settled(1e-4),
        "speed_steady_state_error": float(e[last].mean()),
        "speed_ripple_rms": float(np.sqrt(np.mean((e[last] - e[last].mean()) ** 2))),
        "speed_mean_last_s": float(dphi[last].mean()),
        "speed_error_mean_last_s": float(e[last].mean()),
        "speed_ripple_peak_last_s": float(np.abs(e[last]).max()),
        "speed_ripple_rms_before_event": float(np.sqrt(np.mean(e[before] ** 2))),
        "torque_mean_last_s": float(tau[last].mean()),
        "torque_rms_last_s": float(np.sqrt(np.mean(tau[last] ** 2))),
        "torque_peak_abs": true_peak(np.abs(tau), "max"),
        "torque_peak_abs_last_s": true_peak(np.abs(tau[last]), "max"),
        "friction_mean_last_s": float(friction.mean()),
        "D_hat_mean_last_s": float(trace["D_hat"][last].mean()),
        "d_hat_mean_last_s": float(trace["d_hat"][last].mean()),
        "u_mean_last_s": float(trace["u"][last].mean()),
        "F01_min_last_s": true_peak(in_plane(trace["F01"][last]), "min"),
        "F01_max_last_s": true_peak(in_plane(trace["F01"][last]), "max"),
        "F21_min_last_s": true_peak(in_plane(trace["F21"][last]), "min"),
        "F21_max_last_s": true_peak(in_plane(trace["F21"][last]), "max"),
    }
    if arms is not None:
        out |= drive_figures(params, trace, slice(0, n), dt, arms)
    if friction_on and out["friction_mean_last_s"] != 0:
        out["D_hat_vs_friction"] = out["D_hat_mean_last_s"] / out["friction_mean_last_s"] - 1
        out["torque_vs_friction"] = -out["torque_mean_last_s"] / out["friction_mean_last_s"] - 1
    return out


def drive_figures(params, trace, sl: slice, dt: float, arms) -> dict:
    """metrics.drive's figures over rows `sl` of a whole trace, one numpy expression each."""
    phi, dphi, tau, s, ds = (trace[k][sl] for k in ("phi", "dphi", "tau", "s", "ds"))
    F01, F21, F23, F03, M03 = (trace[k][sl] for k in ("F01", "F21", "F23", "F03", "M03"))
    f = trace["spring_force"][sl]
    upper_push = f[:, 0] + f[:, 1]  # the upper springs push the yoke towards -y, the lower towards +y
    lower_push = f[:, 2] + f[:, 3]
    frame_on_parts = F01[:, :2] + F03[:, :2] + np.stack([0 * s, lower_push - upper_push], axis=1)
    spring_moment = sum(x * (-fi if i < 2 else fi) for i, (x, fi) in enumerate(zip(arms, f.T)))
    moment = -(-s * F03[:, 0] + M03 + spring_moment + trace["fric_total"][sl])
    P = tau * dphi
    revs = np.sum(np.abs(dphi)) * dt / (2 * math.pi)
    shake = in_plane(np.pad(frame_on_parts, ((0, 0), (0, 1))))
    out = {
        "input_torque_rms": float(np.sqrt(np.mean(tau**2))), "input_torque_peak": true_peak(np.abs(tau), "max"),
        "crank_speed_peak": true_peak(np.abs(dphi), "max"), "power_mean": float(P.mean()),
        "power_peak": true_peak(P, "max"), "power_min": true_peak(P, "min"), "revolutions": float(revs),
        "energy_per_rev": float(P.sum() * dt / revs), "regenerated_energy_per_rev": float(P[P < 0].sum() * dt / revs),
        "slot_sliding_work_per_rev": float(np.sum(np.abs(F23[:, 1] * params.crank_length * np.sin(phi) * dphi)) * dt / revs),
        "rail_sliding_work_per_rev": float(np.sum((np.abs(F03[:, 0]) + 2 * np.abs(M03) / params.rail_guide_spacing)
                                                  * np.abs(ds)) * dt / revs),
        "shaking_force_max": true_peak(shake, "max"), "shaking_force_min": true_peak(shake, "min"),
        "shaking_moment_max": true_peak(np.abs(moment), "max"),
    }
    for j, F in (("O", in_plane(F01)), ("A", in_plane(F21))):
        for kind, p in (("ball", 3.0), ("roller", 10 / 3)):
            out[f"bearing_{j}_load_{kind}"] = float((np.sum(F**p * np.abs(dphi)) / np.sum(np.abs(dphi))) ** (1 / p))
    return out


def last_cycle(trace, dt: float, speed: float) -> slice:
    n = int(round(2 * math.pi / abs(speed) / dt))
    return slice(trace.n - n, trace.n)


def cycle_figures(params, trace, friction: bool, dt: float, arms) -> dict:
    sl = last_cycle(trace, dt, params.design_speed)
    phi, dphi, ddphi = trace["phi"][sl], trace["dphi"][sl], trace["ddphi"][sl]
    tau = trace["tau"][sl]
    F01, F21 = in_plane(trace["F01"][sl]), in_plane(trace["F21"][sl])
    F23, F03 = in_plane(trace["F23"][sl]), in_plane(trace["F03"][sl])
    M03 = trace["M03"][sl]
    s, forces = trace["s"][sl], trace["spring_force"][sl]
    ideal = analytic.constant_speed_reaction_magnitudes(params, phi)
    fr_O, fr_A = analytic.bearing_friction(params, ideal["F01"], ideal["F21"])
    tau_ideal = analytic.residual_torque(params, phi, params.design_speed)  # eq. 6 plus the springs
    if friction:
        tau_ideal = tau_ideal + np.sign(params.design_speed) * (fr_O + fr_A)
    # friction measured: input torque minus the frictionless inverse dynamics of the same motion
    fr_sim = tau - analytic.drive_torque(params, phi, dphi, ddphi)
    fr_formula_sim = sum(analytic.bearing_friction(params, F01, F21))  # eq. 20 with simulated |F|
    upper = forces[:, :2].sum(axis=1)
    lower = forces[:, 2:].sum(axis=1)
    w, n = params.design_speed, len(phi)
    periodic = abs(n * abs(w) * dt - 2 * math.pi) <= 1e-9 * 2 * math.pi
    kinks = analytic.spring_engagement_angles(params) if params.springs and not params.perfect_springs else []
    peak = lambda x, which: true_peak(x, which, periodic, phi, kinks, w * dt)  # noqa: E731

    def tau_form(a):
        r = analytic.constant_speed_reaction_magnitudes(params, a)
        friction_torque = sum(analytic.bearing_friction(params, r["F01"], r["F21"])) if friction else 0.0
        return analytic.residual_torque(params, a, w) + np.sign(w) * friction_torque

    reaction = lambda name: lambda a: analytic.constant_speed_reaction_magnitudes(params, a)[name]  # noqa: E731
    cf = {name: dense_extremes(f, kinks) for name, f in (("tau", tau_form), ("F01", reaction("F01")),
                                                          ("F21", reaction("F21")), ("F23", reaction("F23")))}
    cf["M03"] = dense_extremes(lambda a: np.abs(analytic.rail_moment(params, a, w)), kinks)
    out = {
        "torque_amplitude_sim": (peak(tau, "max") - peak(tau, "min")) / 2,
        "torque_amplitude_analytic": (cf["tau"][1] - cf["tau"][0]) / 2,
        "torque_mean_sim": float(tau.mean()),
        "torque_mean_analytic": float(tau_ideal.mean()),
        "torque_peak_sim": max(abs(peak(tau, "max")), abs(peak(tau, "min"))),
        "torque_peak_analytic": max(abs(cf["tau"][1]), abs(cf["tau"][0])),
        "F01_min_sim": peak(F01, "min"), "F01_max_sim": peak(F01, "max"),
        "F01_min_analytic": cf["F01"][0], "F01_max_analytic": cf["F01"][1],
        "F21_min_sim": peak(F21, "min"), "F21_max_sim": peak(F21, "max"),
        "F21_min_analytic": cf["F21"][0], "F21_max_analytic": cf["F21"][1],
        "F01_max_rel_error": float(np.max(np.abs(F01 - ideal["F01"])) / ideal["F01"].max()),
        "F21_max_rel_error": float(np.max(np.abs(F21 - ideal["F21"])) / ideal["F21"].max()),
        "F23_max_sim": peak(F23, "max"), "F23_max_analytic": cf["F23"][1],
        "F03_max_sim": peak(F03, "max"),
        "M03_max_sim": peak(np.abs(M03), "max"),
        "M03_max_analytic": cf["M03"][1],
        "spring_x_max_error": float(np.max(np.abs(s - analytic.spring_displacement(params, phi)))),
        "spring_upper_force_when_s_negative": float(upper[s < 0].max(initial=0.0)),
        "spring_lower_force_when_s_positive": float(lower[s > 0].max(initial=0.0)),
        "spring_pair_force_max": max(peak(upper, "max"), peak(lower, "max")),
        "spring_pair_force_max_analytic": max(analytic.pair_peak_forces(params)),  # k x_max for a perfect set
        "speed_max_deviation": float(np.max(np.abs(dphi - params.design_speed))),
    }
    out |= drive_figures(params, trace, sl, dt, arms)
    out |= {f"{k}_analytic": v for k, v in drive_loads.revolution(params, params.design_speed, friction, arms).items()}
    if friction:
        out |= {
            "friction_mean_sim": float(np.mean(np.abs(fr_sim))),
            "friction_mean_analytic": float(np.mean(fr_O + fr_A)),
            "friction_min_sim": peak(np.abs(fr_sim), "min"),
            "friction_max_sim": peak(np.abs(fr_sim), "max"),
            "friction_vs_eq20_max_rel_error": float(np.max(np.abs(np.abs(fr_sim) - fr_formula_sim) / fr_formula_sim))
            if np.all(fr_formula_sim > 0) else math.nan,  # NaN: no bearing friction to compare with
            "friction_O_mean_sim": float(np.mean(np.abs(trace["fric_O"][sl]))),
            "friction_A_mean_sim": float(np.mean(np.abs(trace["fric_A"][sl]))),
        }
    return out
