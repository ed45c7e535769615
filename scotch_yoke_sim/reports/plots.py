"""The figures that redraw the paper's, as PNG files drawn with matplotlib's non-interactive
backend (Agg) and written atomically. Simulated curves are solid, closed forms dashed."""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..metrics.constant_speed import last_cycle
from ..model import analytic
from ..model.params import Params
from ..model.trace import History, Trace, Window, in_plane
from ..rundir.run_folder import atomic_write_bytes


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _cycle(trace: Trace | Window, speed: float) -> tuple[slice, np.ndarray]:
    sl = last_cycle(trace, speed)
    return sl, np.degrees(np.mod(trace["phi"][sl], 2 * math.pi))


def constant_speed_figures(out_dir: Path, params: Params, traces: Mapping[str, Trace | Window], title: str = "") -> list[Path]:
    """Redraw Figures 2/7 (input torque), 3 (spring displacement), 6 (reactions) and the
    prismatic reactions from whichever cases ran (`traces` by case name, each holding at least
    its last revolution); return the files. `title` (scenario and variant) heads every figure.
    Closed forms are dashed black with their own legend entries; a curve far smaller than
    another (balanced against unbalanced torque, slot force) gets its own panel."""
    f = _CycleFigures(pyplot(), out_dir, params, traces, f"{title}: " if title else "")
    return [path for path in (_torque_figure(f), _spring_figure(f), _reaction_figure(f), _prismatic_figure(f)) if path]


@dataclass
class _CycleFigures:
    """What the constant-speed figures share: pyplot, folder, mechanism, traces, title, angle grid."""

    plt: Any
    out_dir: Path
    params: Params
    traces: Mapping[str, Trace | Window]
    head: str
    deg: np.ndarray = field(default_factory=lambda: np.linspace(0, 360, 721))
    rad: np.ndarray = field(default_factory=lambda: np.radians(np.linspace(0, 360, 721)))

    def cycle(self, name: str) -> tuple[slice, np.ndarray]:
        return _cycle(self.traces[name], self.params.design_speed)

    @staticmethod
    def sorted_xy(d, y):
        order = np.argsort(d)
        return d[order], y[order]

    def panels(self, n: int, width: float = 5.5):
        fig, axes = self.plt.subplots(1, n, figsize=(width * n, 4), squeeze=False)
        return fig, list(axes[0])

    @staticmethod
    def finish(ax, ylabel: str, sub: str) -> None:
        ax.set(xlabel="crank angle phi [deg]", ylabel=ylabel, title=sub)
        ax.grid(alpha=0.3)
        against_mean(ax, ylabel)
        ax.legend(fontsize=8)


RIPPLE = 0.01  # a curve whose range is below 1 % of its size is drawn against zero, its range written


def against_mean(ax, unit_label: str) -> None:
    """A nearly constant curve (range below RIPPLE of its magnitude: the balanced torque's 4e-5
    N m on 0.48 N m) drawn with zero in view, as the paper draws it, and its range written in the
    panel, instead of a ripple stretched over the whole panel."""
    ys = [np.asarray(line.get_ydata(), dtype=float) for line in ax.get_lines() if "MuJoCo" in str(line.get_label())]
    ys = [y[np.isfinite(y)] for y in ys if np.isfinite(y).any()]
    if not ys:
        return
    y = np.concatenate(ys)
    low, high, size = float(y.min()), float(y.max()), float(np.abs(y).max())
    if size == 0 or high - low >= RIPPLE * size or low * high <= 0:
        return
    ax.set_ylim(min(0.0, 1.25 * low), max(0.0, 1.25 * high))
    unit = unit_label[unit_label.rfind("[") + 1:unit_label.rfind("]")] if "[" in unit_label else ""
    ax.text(0.02, 0.04, f"simulated: mean {float(y.mean()):.6g} {unit}, max - min {high - low:.2g} {unit}",
            transform=ax.transAxes, fontsize=8)


def _torque_figure(f: _CycleFigures) -> Path | None:
    """Figures 2 and 7: the input torque of each case against eq. 6 (+ eq. 20-21 with friction)."""
    cases = [c for c in ("unbalanced", "unbalanced_friction", "balanced_friction") if c in f.traces]
    if not cases:
        return None
    w, deg, rad = f.params.design_speed, f.deg, f.rad
    fig, axes = f.panels(len(cases))
    for ax, name in zip(axes, cases):
        sl, d = f.cycle(name)
        ax.plot(*f.sorted_xy(d, f.traces[name]["tau"][sl]), "C0" if name.startswith("un") else "C3",
                label=f"{name.replace('_', ' + ')} (MuJoCo)")
        p = f.params.replace(springs=name.startswith("balanced"))
        ideal = analytic.residual_torque(p, rad, w)
        if name.endswith("friction"):
            mags = analytic.constant_speed_reaction_magnitudes(p, rad)
            ideal = ideal + sum(analytic.bearing_friction(p, mags["F01"], mags["F21"]))
            label = "closed form, eq. 6 + eq. 20-21" if name.startswith("un") else "closed form, eq. 20-21"
        else:
            label = "closed form, eq. 6"
        ax.plot(deg, ideal * np.ones_like(deg), "k--", lw=1, label=label)
        f.finish(ax, "input torque [N m]", name.replace("_", " + "))
    fig.suptitle(f"{f.head}input torque (Figs. 2 and 7)")
    return save_png(fig, f.out_dir / "fig2_7_input_torque.png", f.plt)


def _spring_figure(f: _CycleFigures) -> Path | None:
    """Figure 3: the yoke's (the springs') displacement against eq. 15, and the pairs' forces."""
    case = next((c for c in ("balanced", "balanced_friction") if c in f.traces), None)
    if not case:
        return None
    params, deg, rad = f.params, f.deg, f.rad
    fig, axes = f.panels(2)
    sl, d = f.cycle(case)
    axes[0].plot(*f.sorted_xy(d, f.traces[case]["s"][sl]), "C0", label="yoke / spring displacement (MuJoCo)")
    axes[0].plot(deg, analytic.spring_displacement(params, rad), "k--", lw=1, label="closed form x_max sin(phi), eq. 15")
    f.finish(axes[0], "x [m]", "displacement")
    forces = f.traces[case]["spring_force"][sl]
    axes[1].plot(*f.sorted_xy(d, forces[:, :2].sum(1)), "C2", lw=1, label="upper pair force (MuJoCo)")
    axes[1].plot(*f.sorted_xy(d, forces[:, 2:].sum(1)), "C1", lw=1, label="lower pair force (MuJoCo)")
    x = analytic.spring_displacement(params, rad)
    axes[1].plot(deg, params.k * np.abs(x), "k--", lw=1, label="closed form k |x|, eq. 14-15")
    f.finish(axes[1], "spring pair force [N]", "spring forces")
    fig.suptitle(f"{f.head}spring displacement (Fig. 3), {case.replace('_', ' + ')}")
    return save_png(fig, f.out_dir / "fig3_spring_displacement.png", f.plt)


def _reaction_figure(f: _CycleFigures) -> Path | None:
    """Figure 6: |F01| and |F21| of the cases against Newton's closed form (eq. 2-4)."""
    cases = [c for c in ("unbalanced", "balanced") if c in f.traces] or \
        [c for c in ("unbalanced_friction", "balanced_friction") if c in f.traces]
    if not cases:
        return None
    fig, axes = f.panels(2)
    for ax, joint, col in ((axes[0], "O", "F01"), (axes[1], "A", "F21")):
        for k, name in enumerate(cases):
            sl, d = f.cycle(name)
            ax.plot(*f.sorted_xy(d, in_plane(f.traces[name][col][sl])), "C0" if name.startswith("un") else "C3",
                    label=f"{name.replace('_', ' + ')} (MuJoCo)")
            p = f.params.replace(springs=name.startswith("balanced"))
            ax.plot(f.deg, analytic.constant_speed_reaction_magnitudes(p, f.rad)[col], "k--", lw=1,
                    label="closed form (Newton, eq. 2-4)" if k == 0 else None)
        f.finish(ax, f"|{col}| [N]", f"joint {joint}")
    fig.suptitle(f"{f.head}reactions at the revolute joints (Fig. 6)")
    return save_png(fig, f.out_dir / "fig6_reactions.png", f.plt)


def _prismatic_figure(f: _CycleFigures) -> Path | None:
    """The slot's |F23| and the rail's |M03|, one panel a case (balanced: 1e-4 N against 493 N)."""
    cases = [c for c in ("unbalanced", "balanced") if c in f.traces]
    if not cases:
        return None
    fig, axes = f.panels(len(cases))
    for ax, name in zip(axes, cases):
        sl, d = f.cycle(name)
        style = "C0" if name == "unbalanced" else "C3"
        ax.plot(*f.sorted_xy(d, in_plane(f.traces[name]["F23"][sl])), style, label="|F23| slot [N] (MuJoCo)")
        ax.plot(*f.sorted_xy(d, np.abs(f.traces[name]["M03"][sl])), style + ":", label="|M03| rail [N m] (MuJoCo)")
        p = f.params.replace(springs=name == "balanced")
        ax.plot(f.deg, analytic.constant_speed_reaction_magnitudes(p, f.rad)["F23"], "k--", lw=1,
                label="closed form |F23|")
        f.finish(ax, "[N], [N m]", name)
    fig.suptitle(f"{f.head}prismatic joint reactions")
    return save_png(fig, f.out_dir / "prismatic_reactions.png", f.plt)


def save_png(fig, path: Path, plt) -> Path:
    """Draw `fig` as PNG into memory and write it atomically (`<name>.part`, fsync, rename):
    a full disk gives RecordingError and no PNG under its final name. A figure made without a
    layout engine is laid out tight first; one made with its own (constrained) keeps it."""

    if fig.get_layout_engine() is None:
        fig.tight_layout()
    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png", dpi=110)
    finally:
        plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def closed_loop_figures(out_dir: Path, trace: Trace | History, title: str) -> list[Path]:
    """Redraw Figures 8 (speed) and 9 (control and disturbance) for one run, plus the joint
    reactions during the run; return the files."""
    plt = pyplot()
    t = trace["t"]
    fig, (ax, ax_e) = plt.subplots(2, 1, figsize=(7, 6), sharex=True, height_ratios=(2, 1))
    ax.plot(t, trace["dphi"], "C0", label="crank speed phi'")
    ax.plot(t, trace["dphi_ref"], "k--", lw=1, label="reference phi_R'")
    ax.plot(t, trace["dphi_hat"], "C1", lw=0.8, alpha=0.7, label="observer phi_hat'")
    ax.set(ylabel="[rad/s]", title=f"Angular velocity (Fig. 8): {title}")
    ax.grid(alpha=0.3)
    ax.legend()
    ax_e.plot(t, trace["dphi"] - trace["dphi_ref"], "C0", lw=0.8)
    ax_e.set(xlabel="t [s]", ylabel="speed error [rad/s]")
    ax_e.grid(alpha=0.3)
    paths = [save_png(fig, out_dir / "fig8_speed.png", plt)]
    if np.isfinite(trace["F01"]).any():
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(t, in_plane(trace["F01"]), "C0", lw=0.8, label="|F01| joint O")
        ax.plot(t, in_plane(trace["F21"]), "C3", lw=0.8, label="|F21| joint A")
        ax.set(xlabel="t [s]", ylabel="[N]", title=f"Joint reactions during the run: {title}")
        ax.grid(alpha=0.3)
        ax.legend()
        paths.append(save_png(fig, out_dir / "reactions_during_run.png", plt))
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(t, trace["tau"], "C0", lw=0.8, label="control torque tau [N m]")
    ax.plot(t, -trace["fric_total"], "k--", lw=1, label="-friction torque [N m]")
    ax.plot(t, -trace["D_hat"], "C3", lw=1, label="-D_hat [N m]")
    ax.set(xlabel="t [s]", ylabel="[N m]", title=f"Control and disturbance (Fig. 9): {title}")
    ax.grid(alpha=0.3)
    ax.legend()
    paths.append(save_png(fig, out_dir / "fig9_control.png", plt))
    return paths
