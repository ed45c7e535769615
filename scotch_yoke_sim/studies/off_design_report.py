"""The off-design study's plots (PNG) and its report.md section, from its comparisons."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

from .spring_design import Comparison
from .off_design import FIGURES, LABELS, OffDesignStudy, band_worst, failures
import numpy as np
from ..model import analytic
from .spring_design import mechanism
from ..reports.plots import pyplot, save_png  # Agg backend; PNG written atomically

NAME = "off_design"


def _series(comparisons: Sequence[Comparison], mech: str, figure: str) -> tuple[list[float], list[float], list[float]]:
    """(speeds [rad/s], simulated, closed form) of one spring set and figure, by speed."""
    cs = sorted((c for c in comparisons if c.mechanism == mech and c.figure == figure), key=lambda c: c.speed)
    return [c.speed for c in cs], [c.simulated for c in cs], [c.closed_form for c in cs]


def closed_curve(study: OffDesignStudy, mech: str, figure: str, n: int = 401) -> tuple[list[float], list[float]]:
    """(w / w0, closed form) of one spring set's figure on n speeds across the study's range
    (analytic.constant_speed_loads), to draw the closed form between the simulated speeds."""


    p = mechanism(study.params, study.mechanisms()[mech])
    ratios = np.linspace(study.ratios[0], study.ratios[-1], n)
    return list(ratios), [analytic.constant_speed_loads(p, r * study.w0)[figure] for r in ratios]


def write_plots(study: OffDesignStudy, comparisons: Sequence[Comparison], folder: Path) -> list[Path]:
    """folder/off_design-<figure>.png per figure: simulated (markers) and closed form (line)
    against w / w0 for both spring sets, the band shaded; below, simulated minus closed form."""

    plt = pyplot()
    paths = []
    for figure, (label, unit) in FIGURES.items():
        fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.0, 5.6), sharex=True, height_ratios=(3, 1))
        top.axvspan(*study.band, color="0.9", label=f"band of k* [{study.band[0]:g}, {study.band[1]:g}] w0")
        for i, mech in enumerate(study.mechanisms()):
            w, sim, closed = _series(comparisons, mech, figure)
            x = [v / study.w0 for v in w]
            top.plot(*closed_curve(study, mech, figure), "-", color=f"C{i}", lw=1.2, label=f"{LABELS[mech]}: closed form")
            top.plot(x, sim, "o", color=f"C{i}", ms=3.5, mfc="none", label=f"{LABELS[mech]}: simulated")
            bottom.plot(x, [s - c for s, c in zip(sim, closed)], "o-", color=f"C{i}", ms=2.5, lw=0.8)
        top.set(ylabel=f"{label} [{unit}]", title=f"{label} against crank speed (w0 = {study.w0:.5g} rad/s)")
        bottom.set(xlabel="crank speed w / w0", ylabel=f"sim - closed [{unit}]")
        top.legend(fontsize=7)
        for ax in (top, bottom):
            ax.grid(alpha=0.3)
        paths.append(save_png(fig, folder / f"{NAME}-{figure}.png", plt))
    return paths


def _n(v: float) -> str:
    return "-" if math.isnan(v) else f"{v:.5g}"


def _cell(text: str) -> str:
    """Text for a Markdown table cell (| escaped)."""
    return text.replace("|", "\\|")


def section(study: OffDesignStudy, comparisons: Sequence[Comparison], plots: Sequence[Path], wall_seconds: float,
            command: str, rel_tol: float = 1e-3, abs_tol: float = 1e-3) -> str:
    """The study's report.md section (Markdown): settings, the band's worst residuals, the
    largest deviation from the closed forms per figure, the check, the plots."""
    p, bad = study.params, failures(comparisons, rel_tol, abs_tol)
    worst = band_worst(study, comparisons)
    n_band = sum(study.band[0] - 1e-12 <= r <= study.band[1] + 1e-12 for r in study.ratios)
    lines = ["# Off-design speed study", "", f"`{command}`: {len(comparisons)} figures from "
             f"{2 * len(study.speeds) * len(study.mechanisms())} batched constant-speed runs "
             f"({study.cycles} revolutions each, the last analysed) in {wall_seconds:.1f} s.", "",
             f"Mechanism: l = {p.crank_length:g} m, m1 = {p.crank_mass:g} kg, m2 = {p.block_mass:g} kg, "
             f"m3 = {p.yoke_mass:g} kg, design speed w0 = {study.w0:.6g} rad/s. Crank speeds: {len(study.speeds)} from "
             f"{study.ratios[0]:g} to {study.ratios[-1]:g} w0. Springs: eq. 14's k = {study.k_eq14:.5g} N/m (tuned for "
             f"w0) and k* = {study.k_band:.5g} N/m for the band [{study.band[0]:g}, {study.band[1]:g}] w0 (tuned for "
             f"{math.sqrt(study.k_band / p.yoke_mass):.5g} rad/s).", "",
             f"| springs | worst residual in the band, simulated at the study's {n_band} speeds in it [N m] | "
             "closed form, over the whole band [N m] |", "|---|---:|---:|"]
    lines += [f"| {LABELS[m]} | {_n(v['simulated'])} | {_n(v['closed_form'])} |" for m, v in worst.items()]
    lines += ["", "| springs | figure | largest \\|sim - closed form\\| | at w / w0 | relative |", "|---|---|---:|---:|---:|"]
    for mech in study.mechanisms():
        for figure, (label, unit) in FIGURES.items():
            cs = [c for c in comparisons if c.mechanism == mech and c.figure == figure]
            c = max(cs, key=lambda c: c.abs_error)
            rel = "-" if math.isnan(c.rel_error) else f"{c.rel_error:.2e}"
            lines.append(f"| {LABELS[mech]} | {_cell(label)} | {c.abs_error:.2e} {unit} | {c.speed / study.w0:.4g} | {rel} |")
    verdict = (f"**check: {len(comparisons) - len(bad)} of {len(comparisons)} figures within max({rel_tol:g} relative, "
               f"{abs_tol:g} absolute) of their closed forms**")
    lines += ["", verdict + ("." if not bad else "; outside: " + ", ".join(
        f"{LABELS[c.mechanism]} {c.figure} at w = {c.speed:.5g} rad/s" for c in bad[:10])), ""]
    lines += [f"![{Path(x).stem}]({Path(x).name})" for x in plots]
    return "\n".join(lines) + "\n"
