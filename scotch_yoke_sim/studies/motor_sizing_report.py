"""size-motor's tables, plots (PNG), summary.json and report.md section, from its results."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Sequence

from ..metrics.drive import BEARING_EXPONENTS
from ..model import drive_loads
from ..reports.plots import pyplot, save_png  # Agg backend; PNG written atomically
from ..reports.sweep_table import Row
from .motor_sizing import CHECKED, JOINTS, LABELS, SizingStudy, SpringSetResult

NAME = "size_motor"
SHOWN = ("input_torque_rms", "input_torque_peak", "power_mean", "power_peak", "power_min", "energy_per_cycle",
         "regenerated_energy_per_cycle", "shaking_force_max", "bearing_O_load_ball", "bearing_A_load_ball",
         "slot_sliding_work_per_rev", "rail_sliding_work_per_rev", "crank_speed_peak")


def spring_rows(study: SizingStudy, results: Sequence[SpringSetResult]) -> list[Row]:
    """One row per spring set: its stiffness, every duty figure simulated and CHECKED's closed forms."""
    out = []
    for r in results:
        figures = dict(r.simulated) | {f"{k}_closed_form": r.closed_form[k] for k in CHECKED}
        verdict = "ok" if not r.off() else "off"
        out.append(Row(r.name, {"springs": r.name, "params.spring_stiffness": r.stiffness}, verdict, True, None,
                       figures))
    return out


def motor_rows(results: Sequence[SpringSetResult]) -> list[Row]:
    """One row per (spring set, motor): the motor's verdict and its shaft figures."""
    return [Row(f"{r.name} {v.motor}", {"springs": r.name, "motor": v.motor}, v.text, True, None,
                {"motor_torque_rms": v.torque_rms, "motor_torque_peak": v.torque_peak,
                 "motor_speed_peak": v.speed_peak, "motor_continuous_limit": v.continuous_limit,
                 "copper_loss_mean": v.copper_loss})
            for r in results for v in r.verdicts]


def bearing_rows(study: SizingStudy, results: Sequence[SpringSetResult]) -> list[Row]:
    """One row per (spring set, joint, bearing): its equivalent load and L10 in revolutions and hours."""
    types = {b.name: b.type for b in study.catalogue.bearings}
    return [Row(f"{r.name} {j} {name}", {"springs": r.name, "joint": j, "bearing": name}, None, True, None,
                {"bearing_load": r.simulated[f"bearing_{j}_load_{types[name]}"], "bearing_life_revolutions": rev,
                 "bearing_life_hours": hours})
            for r in results for (j, name), (rev, hours) in r.lives.items()]


def summary(study: SizingStudy, results: Sequence[SpringSetResult], command: str) -> dict[str, Any]:
    """summary.json: the duty, each spring set's figures (simulated, closed form), verdicts, lives."""
    p = study.params
    return {
        "command": command,
        "duty": {"points": [list(pt) for pt in zip(study.duty.times, study.duty.speeds)],
                 "duration_s": study.duty.duration, "mean_square_speed_rad2_s2": study.duty.mean_square_speed(),
                 "revolutions_per_hour": study.revolutions_per_hour, "acceleration_peak_rad_s2": study.acceleration_peak,
                 "speed_peak_rad_s": study.speed_peak,
                 "operating_points": {name: [[op.speed, op.seconds] for op in pts] for name, pts in study.points.items()}},
        "shaking_force_closed_form_N": dict(zip(("min", "max"), drive_loads.shaking_force_range(p, study.speed_peak))),
        "spring_sets": {
            r.name: {"stiffness_N_m": r.stiffness, "simulated": r.simulated,
                     "closed_form": {k: r.closed_form[k] for k in CHECKED},
                     "motors": {v.motor: {"verdict": v.text, "fits": v.fits, "torque_rms_N_m": v.torque_rms,
                                          "torque_peak_N_m": v.torque_peak, "speed_peak_rad_s": v.speed_peak,
                                          "copper_loss_W": v.copper_loss} for v in r.verdicts},
                     "bearings": {f"{j} {name}": {"L10_revolutions": rev, "L10_hours": h}
                                  for (j, name), (rev, h) in r.lives.items()}}
            for r in results},
    }


def write_plots(study: SizingStudy, results: Sequence[SpringSetResult], folder: Path) -> list[Path]:
    """size_motor-torque.png: each spring set's RMS and peak crank torque against each motor's
    continuous and peak torque at the crank; size_motor-bearings.png: L10 [h] per spring set and
    bearing; size_motor-duty.png: the duty's speed over its cycle with k_rms's operating points."""
    plt = pyplot()
    paths = []
    names = [r.name for r in results]
    x = range(len(results))
    fig, ax = plt.subplots(figsize=(10.0, 4.4), layout="constrained")
    ax.bar([i - 0.18 for i in x], [r.simulated["input_torque_rms"] for r in results], 0.36, label="RMS torque")
    ax.bar([i + 0.18 for i in x], [r.simulated["input_torque_peak"] for r in results], 0.36, label="peak torque")
    for k, m in enumerate(study.catalogue.motors):
        crank = m.gear_ratio * m.gear_efficiency
        top = study.speed_peak * m.gear_ratio
        ax.axhline(m.continuous_torque(top) * crank, color=f"C{k + 2}", ls="--", lw=1, label=f"{m.name}: continuous")
        ax.axhline(m.peak_torque * crank, color=f"C{k + 2}", ls=":", lw=1, label=f"{m.name}: peak")
    ax.set_xticks(list(x), names)
    ax.set(ylabel="crank torque [N m]", yscale="log", title="input torque over the duty against the motors' limits "
                                                            "(at the crank, the continuous one at the top speed)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(alpha=0.3, axis="y")
    paths.append(save_png(fig, folder / f"{NAME}-torque.png", plt))
    if study.catalogue.bearings:
        fig, ax = plt.subplots(figsize=(10.0, 4.4), layout="constrained")
        pairs = [(j, b.name) for j in JOINTS for b in study.catalogue.bearings]
        width = 0.8 / len(pairs)
        for k, (j, name) in enumerate(pairs):
            ax.bar([i - 0.4 + width * (k + 0.5) for i in x], [r.lives[(j, name)][1] for r in results], width,
                   label=f"{j}: {name}")
        ax.set_xticks(list(x), names)
        ax.set(ylabel="L10 [h]", yscale="log", title="ISO 281 basic rating life at the duty's speed")
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        ax.grid(alpha=0.3, axis="y")
        paths.append(save_png(fig, folder / f"{NAME}-bearings.png", plt))
    fig, ax = plt.subplots(figsize=(7.5, 3.2))
    ax.plot(study.duty.times, study.duty.speeds, "-", label="duty speed")
    t0 = 0.0
    for op in study.points["k_rms"]:
        ax.plot([t0, t0 + op.seconds], [op.speed, op.speed], "-", color="C1", lw=3, alpha=0.5)
        if op.seconds == 0.0:
            ax.plot([t0], [op.speed], "o", color="C3", ms=4)
        t0 += op.seconds
    ax.set(xlabel="t [s] (operating points: their times laid end to end; dots: zero-time extremes)",
           ylabel="crank speed [rad/s]", title="the duty and k_rms's quasi-static operating points")
    ax.grid(alpha=0.3)
    paths.append(save_png(fig, folder / f"{NAME}-duty.png", plt))
    return paths


def _n(v: float) -> str:
    return "-" if math.isnan(v) else ("inf" if math.isinf(v) else f"{v:.5g}")


def _duty_paragraph(study: SizingStudy) -> str:
    """The report's paragraph on the duty, its operating points and the mechanism."""
    p, d = study.params, study.duty
    lo, hi = d.speed_range
    return (f"Duty: {len(d.times)} points over {d.duration:g} s, speeds {lo:.5g} to {hi:.5g} rad/s, E_t[w^2] = "
            f"{d.mean_square_speed():.6g} rad^2/s^2, {d.revolutions():.5g} revolutions a cycle "
            f"({study.revolutions_per_hour:.6g} an hour), top speed {study.speed_peak:.6g} rad/s (the motors' speed "
            f"check), largest ramp acceleration {study.acceleration_peak:.4g} rad/s^2 (a duty with a step of the speed "
            "is refused: give it a ramp); operating points per spring set "
            + ", ".join(f"{n} {len(pts)}" for n, pts in study.points.items()) + " (a hold one; a ramp cut where a "
            "figure is not smooth in w, at sqrt(k/m3), where a reaction passes through 0 and at the regenerated "
            "energy's onsets, each piece halved until converged and run at its 3 Gauss-Legendre speeds; the duty's "
            "extremes that no hold runs at zero time: they count for the peaks only). Mechanism: l = "
            f"{p.crank_length:g} m, m3 = {p.yoke_mass:g} kg, design speed w0 = {p.design_speed:.6g} rad/s.")


def section(study: SizingStudy, results: Sequence[SpringSetResult], plots: Sequence[Path], wall_seconds: float,
            command: str, duty_source: str) -> str:
    """The report.md section: the duty, per spring set its figures against the closed forms, the
    motors' verdicts, the bearings' lives, the shaking force, the plots."""
    p, d = study.params, study.duty
    lo, hi = d.speed_range
    f_min, f_max = drive_loads.shaking_force_range(p, hi)
    lines = ["# Motor and bearing sizing", "",
             f"`{command}`: {study.runs} batched constant-speed runs with bearing friction "
             f"({study.cycles} revolutions each, the last analysed) in {wall_seconds:.1f} s, for {duty_source}.", "",
             _duty_paragraph(study), "",
             "| springs | k [N/m] | " + " | ".join(SHOWN) + " |", "|---|---:|" + "---:|" * len(SHOWN)]
    for r in results:
        lines.append(f"| {LABELS[r.name]} | {r.stiffness:.5g} | " + " | ".join(_n(r.simulated[k]) for k in SHOWN) + " |")
    lines += ["", "Units: N m, W, J, N; energies per duty cycle, sliding works per revolution.", "",
              "Simulated against the closed forms: relative difference from the exact duty integrals (peaks: the "
              "extremes) of model.drive_loads (adaptive quad_vec over each ramp, independent of the operating points):",
              "", "| springs | " + " | ".join(CHECKED) + " |", "|---|" + "---:|" * len(CHECKED)]
    for r in results:
        rel = [abs(r.simulated[k] - r.closed_form[k]) / abs(r.closed_form[k]) if r.closed_form[k] else math.nan
               for k in CHECKED]
        lines.append(f"| {r.name} | " + " | ".join("-" if math.isnan(e) else f"{e:.1e}" for e in rel) + " |")
    if study.catalogue.motors:
        lines += ["", f"Motors ({study.catalogue.source}); torques at the motor shaft, the peak with the ramps' "
                      "acceleration torque max |phi''| (Delta_max + J_d):", "",
                  "| springs | motor | verdict | RMS [N m] | peak [N m] | speed [rad/s] | copper loss [W] |",
                  "|---|---|---|---:|---:|---:|---:|"]
        lines += [f"| {r.name} | {v.motor} | {v.text.replace('|', '/')} | {v.torque_rms:.4g} | {v.torque_peak:.4g} | "
                  f"{v.speed_peak:.4g} | {v.copper_loss:.4g} |" for r in results for v in r.verdicts]
    if study.catalogue.bearings:
        lines += ["", "Bearings: ISO 281 L10 [h] at the duty's revolutions per hour:", "",
                  "| springs | " + " | ".join(f"{j}: {b.name}" for j in JOINTS for b in study.catalogue.bearings) + " |",
                  "|---|" + "---:|" * (len(JOINTS) * len(study.catalogue.bearings))]
        lines += [f"| {r.name} | " + " | ".join(_n(r.lives[(j, b.name)][1]) for j in JOINTS for b in study.catalogue.bearings)
                  + " |" for r in results]
    unbalanced = next((r for r in results if r.name == "unbalanced"), None)
    if unbalanced is not None:
        kinds = [(j, kind, exponent) for j in JOINTS for kind, exponent in BEARING_EXPONENTS.items()]
        lines += ["", "Life ratio to the unbalanced drive, (P_unbalanced / P)^p, any bearing of the type (simulated; "
                      "closed form in brackets):", "",
                  "| springs | " + " | ".join(f"{j} {kind}" for j, kind, _ in kinds) + " |", "|---|" + "---:|" * len(kinds)]
        for r in results:
            cells = []
            for j, kind, exponent in kinds:
                key = f"bearing_{j}_load_{kind}"
                sim = (unbalanced.simulated[key] / r.simulated[key]) ** exponent
                closed = (unbalanced.closed_form[key] / r.closed_form[key]) ** exponent
                cells.append(f"{sim:.4g} ({closed:.4g})")
            lines.append(f"| {r.name} | " + " | ".join(cells) + " |")
    lines += ["", f"**Shaking force**: the moving parts put {f_min:.5g} to {f_max:.5g} N on the frame at {hi:.5g} rad/s "
                  "(closed form: (m1 r_S1 + m2 l) w^2 centripetal plus m3 l w^2 sin(phi) along the rail), whichever "
                  "springs: springs anchored to the frame move the yoke's inertial force from bearing O to the seats, "
                  "so the paper's balancing does not reduce it. Simulated, largest: "
                  + ", ".join(f"{r.name} {r.simulated['shaking_force_max']:.5g} N" for r in results) + ".", ""]
    lines += [f"![{Path(x).stem}]({Path(x).name})" for x in plots]
    return "\n".join(lines) + "\n"


__all__ = ["NAME", "bearing_rows", "motor_rows", "section", "spring_rows", "summary", "write_plots"]
