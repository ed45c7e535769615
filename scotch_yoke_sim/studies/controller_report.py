"""The controller study's section of report.md: settings, first principles, tables, stability, checks."""

from __future__ import annotations

import math
from typing import Sequence

from ..reports.sweep_table import Row
from .controller import COMPUTED_TORQUE, StudyResult
from .controller_checks import agreement
from .controller_plots import _label, _lines


def _g(v: float | None, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, float) and math.isinf(v):
        return "not settled"
    return f"{v:.{digits}g}"


def performance_table(rows: Sequence[Row]) -> str:
    """One markdown table per line: T, verdict, dip, rule, dip / rule - 1, settle times, ripple, peak torque."""
    out = []
    for key, line in _lines(rows).items():
        out += [f"**{_label(key)}**", "",
                "| T [s] | verdict | speed dip [rad/s] | rule c T D / Delta_min [rad/s] | dip vs rule | back within 1 % [s] "
                "| within 0.1 % [s] | RMS ripple, last s [rad/s] | peak torque [N m] |",
                "|---:|---|---:|---:|---:|---:|---:|---:|---:|"]
        for r in line:
            f = r.figures
            e = f.get("speed_dip_vs_rule_rel_error")
            out.append(f"| {r.varied['controller.T_P']:g} | {r.verdict} | {_g(f.get('speed_dip'))} | {_g(f.get('speed_dip_rule'))} "
                       f"| {'-' if e is None else f'{e:+.1%}'} | {_g(f.get('speed_settle_1pct'))} | {_g(f.get('speed_settle_0.1pct'))} "
                       f"| {_g(f.get('speed_ripple_rms'), 3)} | {_g(f.get('torque_peak_abs'))} |")
        out.append("")
    return "\n".join(out)


def stability_table(rows: Sequence[Row]) -> str:
    """Per mode: how many grid points each verdict pair has, and the agreement of decisive points."""
    out = ["| mode | grid | points | sim stable / unstable / undecided | poles stable / unstable | decisive points agreeing |",
           "|---|---|---:|---|---|---|"]
    for mode, part in ((m, "rate") for m in COMPUTED_TORQUE):
        out.append(_stability_line(rows, mode, part, "T x controller rate"))
    out.append(_stability_line(rows, "paper", "paper", "T_P x T_R"))
    return "\n".join(out)


def _stability_line(rows: Sequence[Row], mode: str, part: str, grid: str) -> str:
    g = [r for r in rows if r.extra.get("part") == part and r.varied["controller.mode"] == mode]
    count = lambda k, v: sum(r.extra[k] == v for r in g)  # noqa: E731
    agree, decisive, _ = agreement(rows, part, mode)
    return (f"| {mode} | {grid} | {len(g)} | {count('sim_stability', 'stable')} / {count('sim_stability', 'unstable')} / "
            f"{count('sim_stability', 'undecided')} | {count('pole_stability', 'stable')} / {count('pole_stability', 'unstable')} "
            f"| {agree} of {decisive} |")


def disagreements(rows: Sequence[Row]) -> str:
    """The grid points where a decisive simulation and the poles disagree, one line each."""
    lines = []
    for mode, part in [(m, "rate") for m in COMPUTED_TORQUE] + [("paper", "paper")]:
        for r in agreement(rows, part, mode)[2]:
            v = r.varied
            lines.append(f"- {mode}: T_P = {v['controller.T_P']:g} s, T_R = {v['controller.T_R']:g} s, "
                         f"{v['controller.rate_hz']:g} Hz: simulation {r.verdict}, pole radius {r.figures['pole_radius']:.4f}")
    return "\n".join(lines) or "- none"


def section(result: StudyResult, images: Sequence[str] = ()) -> str:
    """The report.md section of a finished study; `images`: the plots' file names beside report.md."""
    s, fp = result.settings, result.principles
    n_rows = len(result.rows)
    lines = ["## Controller study", "",
             f"{n_rows} closed-loop runs on the MuJoCo plant (balanced mechanism at the design speed, its bearing "
             f"friction switched on at t = {s.friction_start:g} s), {result.simulated_seconds:.1f} s simulated through the "
             f"batched sweep path in {result.wall_seconds:.0f} s of wall time.", "",
             "### First principles", "",
             f"- dip coefficient c = {fp.c:.4f}: the peak speed deficit of the paper's continuous loop at T_P = T_R = 1 s "
             "after a unit step of d [rad/s^2] (time scales with T: dip = c T d)",
             f"- friction torque D = {fp.D:.4f} N m (eq. 20-21 at the closed-form reactions), inertia Delta(phi) from "
             f"{fp.delta_min:.4f} to {fp.delta_max:.4f} kg m^2: rule of thumb dip = c T D / Delta_min "
             f"= {fp.c * fp.D / fp.delta_min:.3f} T rad/s (T in s)",
             f"- computed-torque modes, linearised sampled loop with the exact zero-order hold: unstable for h / T > "
             f"{fp.critical_h_over_T:.4f} (h the controller period); the chart's boundary uses MuJoCo's own integrator "
             "(semi-implicit Euler at the physics timestep) instead", "",
             "### Figures against T", "", performance_table(result.rows),
             "### Where each mode is stable", "",
             "Simulation: settled = stable, diverged or oscillating = unstable, not settled = undecided. Poles: the "
             "linearised sampled loop (plant with the inertia frozen, observer, regulator, as controllers/ defines them; "
             "for `paper` the worst over the frozen inertias) is stable when every pole is inside the unit circle.", "",
             stability_table(result.rows), "", "Disagreements (decisive simulations only):", "", disagreements(result.rows), "",
             "### Checks", ""]
    lines += [f"- {'pass' if ok else 'FAIL'}: {name} ({detail})" for name, ok, detail in result.checks]
    lines += [""] + [f"![{name}]({name})" for name in images] + [""]
    return "\n".join(lines)


__all__ = ["section", "performance_table", "stability_table", "disagreements"]
