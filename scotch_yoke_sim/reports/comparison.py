"""Reports: the paper-vs-simulation tables, as plain text (terminal) and Markdown (report.md).
The figures that redraw the paper's are in reports.plots."""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

from ..metrics.catalogue import lookup, main_figures, split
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


_CONSTANT_SPEED_ROWS: tuple[tuple[str, str, str, str | float | None, str | float | None, float], ...] = (
    # (case, figure, label, analytic: a figure of the case or a number, paper: a key of paper.CONSTANT_SPEED
    #  or a number, factor on the simulated value); "reduction" is the reductions' "case"
    ("unbalanced", "torque_amplitude_sim", "unbalanced: input torque amplitude (Fig. 2)", "torque_amplitude_analytic", "torque_amplitude_unbalanced", 1),
    ("unbalanced", "F01_max_sim", "unbalanced: peak |F01| joint O (Fig. 6)", "F01_max_analytic", None, 1),
    ("unbalanced", "F21_max_sim", "unbalanced: peak |F21| joint A (Fig. 6)", "F21_max_analytic", None, 1),
    ("unbalanced", "F23_max_sim", "unbalanced: peak |F23| slot", "F23_max_analytic", None, 1),
    ("unbalanced", "M03_max_sim", "unbalanced: peak rail moment M03", "M03_max_analytic", None, 1),
    ("unbalanced_friction", "friction_mean_sim", "unbalanced+friction: mean friction torque", "friction_mean_analytic", None, 1),
    ("unbalanced_friction", "torque_peak_sim", "unbalanced+friction: peak input torque", "torque_peak_analytic", None, 1),
    ("balanced", "F01_min_sim", "balanced: |F01| joint O, min", "F01_min_analytic", "F01_balanced", 1),
    ("balanced", "F01_max_sim", "balanced: |F01| joint O, max", "F01_max_analytic", "F01_balanced", 1),
    ("balanced", "F21_min_sim", "balanced: |F21| joint A, min", "F21_min_analytic", "F21_balanced", 1),
    ("balanced", "F21_max_sim", "balanced: |F21| joint A, max", "F21_max_analytic", "F21_balanced", 1),
    ("balanced", "F23_max_sim", "balanced: peak |F23| slot", 0.0, 0.0, 1),
    ("balanced", "F03_max_sim", "balanced: peak |F03| rail", 0.0, 0.0, 1),
    ("balanced", "torque_peak_sim", "balanced: peak input torque, no friction", 0.0, None, 1),
    ("balanced_friction", "torque_mean_sim", "balanced+friction: input torque, mean (Fig. 7)", "torque_mean_analytic", "torque_balanced_friction", 1),
    ("balanced_friction", "torque_amplitude_sim", "balanced+friction: input torque, max - min", 0.0, None, 2),
    ("balanced", "spring_pair_force_max", "balanced: spring pair peak force", "spring_pair_force_max_analytic", None, 1),
    ("balanced", "spring_x_max_error", "balanced: max |x - l sin(phi)| (Fig. 3)", 0.0, None, 1),
    ("reduction", "joint_A_sim", "reduction of peak |F21|, joint A", "joint_A_analytic", "reduction_joint_A", 1),
    ("reduction", "joint_O_sim", "reduction of peak |F01|, joint O", "joint_O_analytic", "reduction_joint_O", 1),
    ("reduction", "input_torque_sim", "reduction of peak input torque", "input_torque_analytic", "reduction_input_torque", 1),
)
"""The constant-speed table's rows, in order; a main figure of the kind (metrics.catalogue.MAIN)
that none of them shows gets a row of its own after its case's last (`with_main_figures`)."""


def constant_speed_rows(figures: dict[str, dict[str, float]], reductions: dict[str, float] | None,
                        with_paper: bool = True) -> list[Row]:
    """The constant-speed table for whichever cases ran (`figures` by case name): simulated,
    analytic and (for the paper's parameters, `with_paper`) the paper's value for each figure,
    and a row for each main figure of the kind (catalogue.MAIN: the rail moment M03 of the
    balanced case among them) that the table's own rows leave out. The reductions need the
    unbalanced, balanced and balanced_friction cases (else None)."""
    P = paper.CONSTANT_SPEED
    by_case = dict(figures) | ({"reduction": reductions} if reductions is not None else {})
    rows: list[tuple[str, str, Row]] = []
    for case, figure, label, closed, ref, factor in _CONSTANT_SPEED_ROWS:
        f = by_case.get(case)
        if f is None:
            continue
        a = f[closed] if isinstance(closed, str) else closed
        p = None if not with_paper else P[ref] if isinstance(ref, str) else ref
        rows.append((case, figure, (label, _unit(figure), factor * f[figure], a, p)))
    return with_main_figures(rows, by_case, "constant-speed")


def with_main_figures(rows: list[tuple[str, str, Row]], by_case: Mapping[str, Mapping[str, float]], kind: str,
                      prefix: str = "") -> list[Row]:
    """The table's rows, given as (case, figure, row) ("" the case of a closed-loop run), with a
    row added for each of the kind's main figures (catalogue.MAIN, "<case>.<figure>" or
    "<figure>") that `by_case` has and no row shows, after its case's last row: labelled with
    `prefix` and the catalogue's description, its closed form "<figure>_analytic" where the case
    has one."""
    out = list(rows)
    shown = {(case, figure) for case, figure, _ in rows}
    for name in main_figures(kind):
        case, figure = split(name)
        f = by_case.get(case)
        if f is None or figure not in f or (case, figure) in shown:
            continue
        declared = lookup(name)
        analytic = f.get(figure.removesuffix("_sim") + "_analytic") if figure.endswith("_sim") else None
        label = prefix + (f"{case.replace('_friction', '+friction')}: " if case else "")
        row: Row = (label + (declared.description if declared else figure), _unit(name), f[figure], analytic, None)
        last = max((i for i, (c, _, _) in enumerate(out) if c == case), default=len(out) - 1)
        out.insert(last + 1, (case, figure, row))
    return [r for _, _, r in out]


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


ZERO_TO_ROUNDING = 1e-12
"""A closed form smaller than this [SI] is zero to rounding, its terms cancelling (a matched spring
set's rail moment, 5e-15 N m): a relative error against it is not shown."""


def _rel(sim: float | str, ref: float | None) -> str:
    if ref is None or abs(ref) < ZERO_TO_ROUNDING or isinstance(sim, str) or not math.isfinite(sim):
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


def closed_loop_rows(name: str, f: dict[str, float], params: Params, ideal: bool = False,
                     final_speed: float | None = None) -> list[Row]:
    """One closed-loop run's table rows. The analytic column holds the closed form where one
    exists: the bearing friction torque at the speed the run ends at (eq. 20-21 with the
    closed-form reactions, averaged over a revolution), which the control torque must balance and
    D_hat estimate: the design speed, or `final_speed` [rad/s] (a duty's last speed). The paper
    column holds the paper's values for its own (ideal) plant only."""
    P = paper.CLOSED_LOOP
    t_ev = f["t_event"]
    phi = np.linspace(0.0, 2 * math.pi, 3600, endpoint=False)
    mags = (analytic.constant_speed_reaction_magnitudes(params, phi) if final_speed is None
            else analytic.constant_speed_reaction_magnitudes(params, phi, final_speed))
    target = speed_label(params.design_speed) if final_speed is None else "its reference"
    closed_form = float(np.mean(sum(analytic.bearing_friction(params, mags["F01"], mags["F21"]))))
    friction = closed_form if math.isfinite(f["friction_mean_last_s"]) and f["friction_mean_last_s"] != 0 else None
    rows: list[Row] = [
        (f"{name}: peak speed dip after t = {t_ev:g} s", _unit("speed_dip"), f["speed_dip"], None, None),
        (f"{name}: peak speed dip, relative", "%", 100 * f["speed_dip_rel"], None, None),
        (f"{name}: back within 1 % of {target} at t", "s", _at(f, "speed_settle_1pct"), None, None),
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
    return with_main_figures([("", figure, row) for figure, row in zip(_CLOSED_LOOP_SHOWN, rows)], {"": f},
                             "closed-loop", f"{name}: ")


_CLOSED_LOOP_SHOWN = ("speed_dip", "speed_dip_rel", "speed_settle_1pct", "speed_settle_0.1pct", "speed_settle_0.01pct",
                      "speed_error_mean_last_s", "speed_ripple_rms", "torque_mean_last_s", "torque_rms_last_s",
                      "friction_mean_last_s", "D_hat_mean_last_s", "F01_max_last_s", "F21_max_last_s")
"""The figure each row of closed_loop_rows shows, in its order."""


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
