"""The controller study's PNG plots: the figures against T, and the stability chart.

`figures_vs_T`: speed dip (with the rule of thumb (docs/controller.md) c T D / Delta_min and its bracket on
Delta_max), time back within 1 % and 0.1 %, RMS speed ripple over the last second, peak torque;
one line per (mode, rate, encoder). `stability_chart`: one panel per mode, the simulation's verdict
as the marker (o settled, x diverged, ^ oscillating, s not settled), the linearised loop's verdict
as its colour (green stable, red unstable), and the poles' boundary (spectral radius = 1) as a line.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np

from ..reports.sweep_table import Row
from . import linear_loop
from .controller import COMPUTED_TORQUE, NAME, StudyResult
from ..reports.plots import pyplot, save_png

MARKERS = {"settled": "o", "diverged": "x", "oscillating": "^", "not settled": "s"}
COLOURS = {"stable": "tab:green", "unstable": "tab:red"}


def _lines(rows: Sequence[Row]) -> dict[tuple, list[Row]]:
    """Performance rows grouped by (mode, rate, encoder), each sorted by T."""
    out: dict[tuple, list[Row]] = {}
    for r in rows:
        if r.extra.get("part") == "performance":
            v = r.varied
            out.setdefault((v["controller.mode"], v["controller.rate_hz"], v["controller.encoder_counts"]), []).append(r)
    return {k: sorted(g, key=lambda r: r.varied["controller.T_P"]) for k, g in out.items()}


def _label(key: tuple) -> str:
    mode, rate, enc = key
    return f"{mode}, {rate:g} Hz" + ("" if enc is None else f", {enc} counts")


def figures_vs_T(result: StudyResult, folder: Path) -> Path:
    """folder/controller_study-vs-T.png: the performance part's figures against T [s]."""

    plt = pyplot()
    panels = (("speed_dip", "speed dip [rad/s]"), ("speed_settle_1pct", "back within 1 % [s]"),
              ("speed_settle_0.1pct", "back within 0.1 % [s]"), ("speed_ripple_rms", "RMS speed ripple, last s [rad/s]"),
              ("torque_peak_abs", "peak |torque| [N m]"))
    fig, axes = plt.subplots(2, 3, figsize=(13.5, 7.5))
    axes = list(axes.flat)
    groups = _lines(result.rows)
    for k, (key, rows) in enumerate(groups.items()):
        T = [r.varied["controller.T_P"] for r in rows]
        for ax, (name, _) in zip(axes, panels):
            y = [r.figures.get(name, math.nan) for r in rows]
            y = [v if math.isfinite(v) and v > 0 else math.nan for v in y]
            ax.plot(T, y, "o-", ms=3, lw=1.2, color=f"C{k}", label=_label(key))
    fp = result.principles
    t_fine = np.geomspace(min(result.settings.T), max(result.settings.T), 50)
    axes[0].plot(t_fine, [fp.dip_rule(t) for t in t_fine], "k--", lw=1, label="rule: c T D / Delta_min")
    axes[0].plot(t_fine, [fp.dip_bracket(t) for t in t_fine], "k:", lw=1, label="c T D / Delta_max")
    for ax, (name, ylabel) in zip(axes, panels):
        ax.set(xscale="log", yscale="log", xlabel="T = T_P = T_R [s]", ylabel=ylabel)
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=6)
    axes[-1].set_visible(False)
    fig.suptitle(f"{NAME}: figures against T (friction step at t = {result.settings.friction_start:g} s; "
                 f"c = {fp.c:.4f}, D = {fp.D:.4f} N m)")
    return save_png(fig, folder / f"{NAME}-vs-T.png", plt)


def boundary(mode: str, xs: Sequence[float], y_lo: float, y_hi: float, fp, physics_dt: float,
             rate_of_x: bool) -> list[float]:
    """The poles' boundary y(x): for each x the y in [y_lo, y_hi] where the worst spectral radius
    crosses 1 (unstable below, stable above), by bisection in log y; NaN where it does not cross.
    rate_of_x: x is the controller rate [Hz] and y = T_P = T_R [s]; else x = T_P, y = T_R [s] at 1 kHz."""
    inertias = fp.inertias if mode == "paper" else (fp.delta_min,)

    def unstable(x: float, y: float) -> bool:
        T_P, T_R, rate = (y, y, x) if rate_of_x else (x, y, 1000.0)
        return linear_loop.worst_radius(T_P, T_R, rate, mode, inertias, physics_dt) >= 1.0

    out = []
    for x in xs:
        lo, hi = math.log(y_lo), math.log(y_hi)
        if not unstable(x, y_lo) or unstable(x, y_hi):
            out.append(math.nan)
            continue
        for _ in range(18):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if unstable(x, math.exp(mid)) else (lo, mid)
        out.append(math.exp(0.5 * (lo + hi)))
    return out


def _allowed_rates(lo: float, hi: float, physics_dt: float, n: int = 14) -> list[float]:
    """About n controller rates in [lo, hi] [Hz] that divide the physics rate 1 / physics_dt."""
    steps = sorted({round(s) for s in np.geomspace(1 / (hi * physics_dt), 1 / (lo * physics_dt), n)})
    return [1.0 / (s * physics_dt) for s in steps if s >= 1]


def stability_chart(result: StudyResult, folder: Path, physics_dt: float = 1e-4) -> Path:
    """folder/controller_study-stability.png: where each mode is stable, by simulation and by poles."""

    plt = pyplot()
    s, fp = result.settings, result.principles
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8))
    for ax, mode in zip(axes, (*COMPUTED_TORQUE, "paper")):
        part = "paper" if mode == "paper" else "rate"
        rows = [r for r in result.rows if r.extra.get("part") == part and r.varied["controller.mode"] == mode]
        xkey, ykey = ("controller.rate_hz", "controller.T_P") if part == "rate" else ("controller.T_P", "controller.T_R")
        for r in rows:
            ax.plot(r.varied[xkey], r.varied[ykey], MARKERS.get(r.verdict or "", "d"), ms=8, mfc="none" if MARKERS.get(r.verdict or "") != "x" else None,
                    color=COLOURS[r.extra["pole_stability"]], mew=1.6)
        xs_all = [r.varied[xkey] for r in rows] or [1.0]
        ys_all = [r.varied[ykey] for r in rows] or [1.0]
        y_lo, y_hi = min(ys_all) / 4, max(ys_all) * 2
        if part == "rate":
            xs = _allowed_rates(min(xs_all), max(xs_all), physics_dt)
        else:
            xs = list(np.geomspace(min(xs_all), max(xs_all), 8))
        ys = boundary(mode, xs, y_lo, y_hi, fp, physics_dt, part == "rate")
        ax.plot(xs, ys, "k-", lw=1.2, label="poles: spectral radius = 1")
        if part == "rate":
            ax.set(xlabel="controller rate [Hz]", ylabel="T = T_P = T_R [s]")
            ax.text(0.03, 0.04, "unstable below the line", transform=ax.transAxes, fontsize=7)
        else:
            ax.set(xlabel="T_P [s]", ylabel="T_R [s]")
            ax.text(0.03, 0.94, "stable above the line", transform=ax.transAxes, fontsize=7)
        ax.set(xscale="log", yscale="log", title=f"{mode}" + (f" ({s.paper_rate_hz:g} Hz)" if part == "paper" else ""))
        ax.grid(alpha=0.3, which="both")
    handles = [plt.Line2D([], [], ls="none", marker=m, color="k", mfc="none", label=f"sim: {v}") for v, m in MARKERS.items()]
    handles += [plt.Line2D([], [], ls="none", marker="s", color=c, label=f"poles: {v}") for v, c in COLOURS.items()]
    handles += [plt.Line2D([], [], color="k", label="poles: boundary")]
    axes[0].legend(handles=handles, fontsize=7, loc="upper right")
    fig.suptitle(f"{NAME}: stability by simulation (marker) and by the linearised sampled loop's poles (colour, line)")
    return save_png(fig, folder / f"{NAME}-stability.png", plt)


__all__ = ["figures_vs_T", "stability_chart", "boundary", "MARKERS", "COLOURS"]
