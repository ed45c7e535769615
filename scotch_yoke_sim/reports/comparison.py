"""Reports: the paper-vs-simulation tables, as plain text (terminal) and Markdown (report.md).
The figures that redraw the paper's are in reports.plots."""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

from ..metrics.catalogue import lookup
from ..model import analytic, paper
from ..model.params import Params
from ..controllers import make_design, natural_frequencies, observer_poles, regulator_poles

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
    if isinstance(v, paper.Stated):
        return v.text  # as the paper writes it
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
    """Rows as a Markdown table (report.md); empty analytic or paper columns are left out."""
    keep = _columns(rows)
    names = ["quantity", "unit", "simulated"] + [("analytic", "paper")[i - 3] for i in keep]
    names += ["sim/analytic - 1"] if 3 in keep else []
    out = ["| " + " | ".join(names) + " |", "|---|---|" + "---:|" * (len(names) - 2)]
    for r in rows:
        cells = [r[0].replace("|", chr(92) + "|"), r[1], _fmt(r[2])] + [_fmt(r[i]) for i in keep]
        cells += [_rel(r[2], r[3])] if 3 in keep else []
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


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
