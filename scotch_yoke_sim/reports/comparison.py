"""Reports: the paper-vs-simulation tables and the figures that redraw the paper's.

Tables are plain text (terminal) and Markdown (report.md); figures are PNG files drawn with
matplotlib's non-interactive backend. Simulated curves are solid, closed forms dashed.
"""

from __future__ import annotations

import math
from pathlib import Path
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from ..metrics.catalogue import lookup
from ..model import analytic, paper
from ..model.params import Params
from ..model.trace import History, Trace, Window, in_plane

Row = tuple[str, str, float, float | None, float | None]  # label, unit, simulated, analytic, paper


def _unit(figure: str) -> str:
    """A figure's unit, as the figure catalogue declares it (metrics.catalogue)."""
    declared = lookup(figure)
    if declared is None:
        raise KeyError(f"figure {figure!r} is not declared in metrics.catalogue")
    return declared.unit


def _at(figures: Mapping[str, float], figure: str) -> float:
    """A time figure [s] as a time since the run's start, by its declared time base: a time
    relative to the event (t_event, the friction's start or the ramp's end) plus t_event."""
    declared = lookup(figure)
    if declared is None or declared.unit != "s" or not declared.time_base:
        raise KeyError(f"figure {figure!r} is not a time with a time base in metrics.catalogue")
    return figures["t_event"] + figures[figure] if declared.time_base == "event" else figures[figure]


def speed_label(w: float) -> str:
    """The design speed as report labels name it: "10 pi" for the paper's, else its value."""
    return "10 pi" if math.isclose(w, 10 * math.pi, rel_tol=1e-12) else f"w = {w:.4g} rad/s"


def constant_speed_rows(figures: dict[str, dict[str, float]], reductions: dict[str, float] | None,
                        with_paper: bool = True) -> list[Row]:
    """The constant-speed table for whichever cases ran (`figures` by case name): simulated,
    analytic and (for the paper's parameters, `with_paper`) the paper's value for each figure.
    The reductions need the unbalanced, balanced and balanced_friction cases (else None)."""
    P = paper.CONSTANT_SPEED if with_paper else {k: None for k in paper.CONSTANT_SPEED}
    rows: list[Row] = []
    if "unbalanced" in figures:
        u = figures["unbalanced"]
        rows += [
            ("unbalanced: input torque amplitude (Fig. 2)", _unit("torque_amplitude_sim"), u["torque_amplitude_sim"], u["torque_amplitude_analytic"], P["torque_amplitude_unbalanced"]),
            ("unbalanced: peak |F01| joint O (Fig. 6)", _unit("F01_max_sim"), u["F01_max_sim"], u["F01_max_analytic"], None),
            ("unbalanced: peak |F21| joint A (Fig. 6)", _unit("F21_max_sim"), u["F21_max_sim"], u["F21_max_analytic"], None),
            ("unbalanced: peak |F23| slot", _unit("F23_max_sim"), u["F23_max_sim"], u["F23_max_analytic"], None),
            ("unbalanced: peak rail moment M03", _unit("M03_max_sim"), u["M03_max_sim"], u["M03_max_analytic"], None),
        ]
    if "unbalanced_friction" in figures:
        uf = figures["unbalanced_friction"]
        rows += [
            ("unbalanced+friction: mean friction torque", _unit("friction_mean_sim"), uf["friction_mean_sim"], uf["friction_mean_analytic"], None),
            ("unbalanced+friction: peak input torque", _unit("torque_peak_sim"), uf["torque_peak_sim"], uf["torque_peak_analytic"], None),
        ]
    if "balanced" in figures:
        b = figures["balanced"]
        rows += [
            ("balanced: |F01| joint O, min", _unit("F01_min_sim"), b["F01_min_sim"], b["F01_min_analytic"], P["F01_balanced"]),
            ("balanced: |F01| joint O, max", _unit("F01_max_sim"), b["F01_max_sim"], b["F01_max_analytic"], P["F01_balanced"]),
            ("balanced: |F21| joint A, min", _unit("F21_min_sim"), b["F21_min_sim"], b["F21_min_analytic"], P["F21_balanced"]),
            ("balanced: |F21| joint A, max", _unit("F21_max_sim"), b["F21_max_sim"], b["F21_max_analytic"], P["F21_balanced"]),
            ("balanced: peak |F23| slot", _unit("F23_max_sim"), b["F23_max_sim"], 0.0, 0.0 if with_paper else None),
            ("balanced: peak |F03| rail", _unit("F03_max_sim"), b["F03_max_sim"], 0.0, 0.0 if with_paper else None),
            ("balanced: peak input torque, no friction", _unit("torque_peak_sim"), b["torque_peak_sim"], 0.0, None),
        ]
    if "balanced_friction" in figures:
        bf = figures["balanced_friction"]
        rows += [
            ("balanced+friction: input torque, mean (Fig. 7)", _unit("torque_mean_sim"), bf["torque_mean_sim"], bf["torque_mean_analytic"], P["torque_balanced_friction"]),
            ("balanced+friction: input torque, max - min", _unit("torque_amplitude_sim"), 2 * bf["torque_amplitude_sim"], 0.0, None),
        ]
    if "balanced" in figures:
        b = figures["balanced"]
        rows += [
            ("balanced: spring pair peak force", _unit("spring_pair_force_max"), b["spring_pair_force_max"], b["spring_pair_force_max_analytic"], None),
            ("balanced: max |x - l sin(phi)| (Fig. 3)", _unit("spring_x_max_error"), b["spring_x_max_error"], 0.0, None),
        ]
    if reductions is not None:
        rows += [
            ("reduction of peak |F21|, joint A", _unit("joint_A_sim"), reductions["joint_A_sim"], reductions["joint_A_analytic"], P["reduction_joint_A"]),
            ("reduction of peak |F01|, joint O", _unit("joint_O_sim"), reductions["joint_O_sim"], reductions["joint_O_analytic"], P["reduction_joint_O"]),
            ("reduction of peak input torque", _unit("input_torque_sim"), reductions["input_torque_sim"], reductions["input_torque_analytic"], P["reduction_input_torque"]),
        ]
    return rows


def _fmt(v: float | str | None) -> str:
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    if math.isinf(v):
        return "not settled" if v > 0 else "-inf"
    if v == 0 or 1e-3 <= abs(v) < 1e5:
        return f"{v:.4f}"
    return f"{v:.3e}"


def _rel(sim: float | str, ref: float | None) -> str:
    if ref is None or ref == 0 or isinstance(sim, str) or not math.isfinite(sim):
        return "-"
    return f"{(sim - ref) / abs(ref):+.2e}"


def _columns(rows: Sequence[Row]) -> list[int]:
    """Which of the analytic (3) and paper (4) columns hold a value in any row: a column the
    rows leave empty is left out of the table."""
    return [i for i in (3, 4) if any(r[i] is not None for r in rows)]


def text_table(rows: Sequence[Row]) -> str:
    """Rows as an aligned plain-text table for the terminal; empty analytic or paper columns
    are left out."""
    keep = _columns(rows)
    head = ["quantity", "unit", "simulated"] + [("analytic", "paper")[i - 3] for i in keep]
    head += ["sim/analytic-1"] if 3 in keep else []
    body = [[r[0], r[1], _fmt(r[2])] + [_fmt(r[i]) for i in keep] + ([_rel(r[2], r[3])] if 3 in keep else [])
            for r in rows]
    widths = [max(len(x[i]) for x in [head, *body]) for i in range(len(head))]
    line = lambda cells: "  ".join(c.ljust(w) if i < 2 else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths))).rstrip()  # noqa: E731
    return "\n".join([line(head), line(["-" * w for w in widths]), *map(line, body)])


def grid_table(head: Sequence[str], body: Sequence[Sequence[str]], first_left: int = 2) -> str:
    """Cells as an aligned plain-text table: the first `first_left` columns left-aligned."""
    widths = [max(len(str(x[i])) for x in [head, *body]) for i in range(len(head))]
    line = lambda cells: "  ".join(str(c).ljust(w) if i < first_left else str(c).rjust(w)  # noqa: E731
                                   for i, (c, w) in enumerate(zip(cells, widths))).rstrip()
    return "\n".join([line(head), line(["-" * w for w in widths]), *map(line, body)])


def fmt(v: float | str | None) -> str:
    """A table cell: 4 decimals, or 4 significant digits in exponent form; "not settled" for
    a settling time that never came (inf)."""
    return _fmt(v)


def verdict_table(runs: Sequence[tuple[str, str | None, str, bool, str | None]]) -> str:
    """Markdown table of runs: (name, verdict, expected verdict, finished, reason if not)."""
    lines = ["| run | verdict | expected | as expected | finished |", "|---|---|---|---|---|"]
    for name, verdict, expected, complete, reason in runs:
        ok = "yes" if verdict == expected else "**NO**"
        finished = "yes" if complete else f"no: {str(reason).splitlines()[0]}"
        lines.append(f"| {name} | {verdict} | {expected} | {ok} | {finished} |")
    return "\n".join(lines) + "\n"


def markdown_table(rows: Sequence[Row]) -> str:
    """Rows as a Markdown table (report.md, README); empty analytic or paper columns are left out."""
    keep = _columns(rows)
    names = ["quantity", "unit", "simulated"] + [("analytic", "paper")[i - 3] for i in keep]
    names += ["sim/analytic - 1"] if 3 in keep else []
    out = ["| " + " | ".join(names) + " |", "|---|---|" + "---:|" * (len(names) - 2)]
    for r in rows:
        cells = [r[0].replace("|", chr(92) + "|"), r[1], _fmt(r[2])] + [_fmt(r[i]) for i in keep]
        cells += [_rel(r[2], r[3])] if 3 in keep else []
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _cycle(trace: Trace | Window, speed: float) -> tuple[slice, np.ndarray]:
    from ..metrics.constant_speed import last_cycle

    sl = last_cycle(trace, speed)
    return sl, np.degrees(np.mod(trace["phi"][sl], 2 * math.pi))


def constant_speed_figures(out_dir: Path, params: Params, traces: Mapping[str, Trace | Window], title: str = "") -> list[Path]:
    """Redraw Figures 2/7 (input torque), 3 (spring displacement), 6 (reactions) and the
    prismatic reactions from whichever cases ran (`traces` by case name, each holding at least
    its last revolution); return the files. `title` (scenario and variant) heads every figure.
    Closed forms are dashed black with their own legend entries; a curve far smaller than
    another (balanced against unbalanced torque, slot force) gets its own panel."""
    f = _CycleFigures(_pyplot(), out_dir, params, traces, f"{title}: " if title else "")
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
        ax.legend(fontsize=8)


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
    return _save(fig, f.out_dir / "fig2_7_input_torque.png", f.plt)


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
    return _save(fig, f.out_dir / "fig3_spring_displacement.png", f.plt)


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
    return _save(fig, f.out_dir / "fig6_reactions.png", f.plt)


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
    return _save(fig, f.out_dir / "prismatic_reactions.png", f.plt)


def _save(fig, path: Path, plt) -> Path:
    """Draw `fig` as PNG into memory and write it atomically (`<name>.part`, fsync, rename):
    a full disk gives RecordingError and no PNG under its final name."""
    import io

    from ..rundir.run_folder import atomic_write_bytes

    fig.tight_layout()
    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png", dpi=110)
    finally:
        plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def closed_loop_rows(name: str, f: dict[str, float], params: Params, ideal: bool = False) -> list[Row]:
    """One closed-loop run's table rows. The analytic column holds the closed form where one
    exists: the bearing friction torque at the design speed (eq. 20-21 with the closed-form
    reactions, averaged over a revolution), which the control torque must balance and D_hat
    estimate. The paper column holds the paper's values for its own (ideal) plant only."""
    P = paper.CLOSED_LOOP
    t_ev = f["t_event"]
    phi = np.linspace(0.0, 2 * math.pi, 3600, endpoint=False)
    mags = analytic.constant_speed_reaction_magnitudes(params, phi)
    closed_form = float(np.mean(sum(analytic.bearing_friction(params, mags["F01"], mags["F21"]))))
    friction = closed_form if math.isfinite(f["friction_mean_last_s"]) and f["friction_mean_last_s"] != 0 else None
    rows: list[Row] = [
        (f"{name}: peak speed dip after t = {t_ev:g} s", _unit("speed_dip"), f["speed_dip"], None, None),
        (f"{name}: peak speed dip, relative", "%", 100 * f["speed_dip_rel"], None, None),
        (f"{name}: back within 1 % of {speed_label(params.design_speed)} at t", "s", _at(f, "speed_settle_1pct"), None, None),
        (f"{name}: back within 0.1 % at t", "s", _at(f, "speed_settle_0.1pct"), None, P["speed_recovered_at"] if ideal else None),
        (f"{name}: back within 0.01 % at t", "s", _at(f, "speed_settle_0.01pct"), None, None),
        (f"{name}: mean speed error, last second", _unit("speed_error_mean_last_s"), f["speed_error_mean_last_s"], 0.0, 0.0 if ideal else None),
        (f"{name}: RMS speed ripple, last second", _unit("speed_ripple_rms"), f["speed_ripple_rms"], None, None),
        (f"{name}: mean control torque, last second", _unit("torque_mean_last_s"), f["torque_mean_last_s"], friction, P["u_final"] if ideal else None),
        (f"{name}: RMS control torque, last second", _unit("torque_rms_last_s"), f["torque_rms_last_s"], None, None),
        (f"{name}: plant's friction torque, last second", _unit("friction_mean_last_s"), -f["friction_mean_last_s"], friction, None),
        (f"{name}: D_hat, last second", _unit("D_hat_mean_last_s"), f["D_hat_mean_last_s"], None if friction is None else -friction,
         P["disturbance"] if ideal else None),
    ]
    if not ideal:
        rows += [
            (f"{name}: |F01| range, last second", _unit("F01_max_last_s"), f["F01_max_last_s"] - f["F01_min_last_s"], None, None),
            (f"{name}: |F21| range, last second", _unit("F21_max_last_s"), f["F21_max_last_s"] - f["F21_min_last_s"], None, None),
        ]
    return rows


def design_rows(T_P: float, T_R: float) -> list[Row]:
    """The controller design: gains, poles' natural frequencies and damping (paper at T = 1 s)."""
    from ..controllers import make_design, natural_frequencies, observer_poles, regulator_poles

    d = make_design(T_P, T_R)
    P = paper.CLOSED_LOOP
    ref = lambda key: P[key] if (T_P == 1.0 and key in ("g1", "g2")) or (T_R == 1.0 and key[0] == "c") else None  # noqa: E731
    rows: list[Row] = [
        (f"design T_P = {T_P:g} s: g1", "1/s^2", d.g1, None, ref("g1")),
        (f"design T_P = {T_P:g} s: g2", "1/s", d.g2, None, ref("g2")),
        (f"design T_R = {T_R:g} s: k1", "1/s", float(d.K[0]), None, ref("c1")),
        (f"design T_R = {T_R:g} s: k2", "1/s^2", float(d.K[1]), None, ref("c2")),
        (f"design T_R = {T_R:g} s: k3", "1/s^3", float(d.K[2]), None, ref("c3")),
    ]
    for label, poles in (("regulator", regulator_poles(d)), ("observer", observer_poles(d))):
        for k, (wn, zeta) in enumerate(natural_frequencies(poles)):
            rows.append((f"design: {label} pole pair/pole {k + 1}, natural frequency", "rad/s", wn, None, None))
            rows.append((f"design: {label} pole pair/pole {k + 1}, damping", "-", zeta, None, None))
    return rows


def closed_loop_figures(out_dir: Path, trace: Trace | History, title: str) -> list[Path]:
    """Redraw Figures 8 (speed) and 9 (control and disturbance) for one run, plus the joint
    reactions during the run; return the files."""
    plt = _pyplot()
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
    paths = [_save(fig, out_dir / "fig8_speed.png", plt)]
    if np.isfinite(trace["F01"]).any():
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(t, in_plane(trace["F01"]), "C0", lw=0.8, label="|F01| joint O")
        ax.plot(t, in_plane(trace["F21"]), "C3", lw=0.8, label="|F21| joint A")
        ax.set(xlabel="t [s]", ylabel="[N]", title=f"Joint reactions during the run: {title}")
        ax.grid(alpha=0.3)
        ax.legend()
        paths.append(_save(fig, out_dir / "reactions_during_run.png", plt))
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(t, trace["tau"], "C0", lw=0.8, label="control torque tau [N m]")
    ax.plot(t, -trace["fric_total"], "k--", lw=1, label="-friction torque [N m]")
    ax.plot(t, -trace["D_hat"], "C3", lw=1, label="-D_hat [N m]")
    ax.set(xlabel="t [s]", ylabel="[N m]", title=f"Control and disturbance (Fig. 9): {title}")
    ax.grid(alpha=0.3)
    ax.legend()
    paths.append(_save(fig, out_dir / "fig9_control.png", plt))
    return paths
