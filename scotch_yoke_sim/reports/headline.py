"""The answer first: the headline rows of a study (paper, closed form, simulated), and a note on
every row whose columns are not like for like. The console's table and the top of report.md are
both built from these, so they say the same."""

from __future__ import annotations

import textwrap
from typing import Any

from . import comparison as report

HEADLINE_CONSTANT_SPEED = {
    "unbalanced: input torque amplitude (Fig. 2)": "unbalanced: input torque amplitude",
    "balanced: |F01| joint O, max": "balanced: |F01| joint O",
    "balanced: |F21| joint A, max": "balanced: |F21| joint A",
    "balanced+friction: input torque, mean (Fig. 7)": "balanced + friction: input torque",
    "reduction of peak |F21|, joint A": "reduction of peak reaction, joint A",
    "reduction of peak |F01|, joint O": "reduction of peak reaction, joint O",
    "reduction of peak input torque": "reduction of input torque",
}
HEADLINE_CLOSED_LOOP = (("back within 0.1 % at t", "0.1 % band from t"),
                        ("mean control torque, last second", "torque, last s"))

NO_BAND = ('the paper states no band: it says the speed "approaches at t = 12 s the constant reference", '
           "read off its Fig. 8; simulated: the time from which the speed stays within 0.1 %")
NOT_HELD = ("the closed form is the bearing friction at a constant design speed; this run does not hold "
            "the speed (verdict: {verdict}), so its loads and friction differ")
UNIT_INERTIA = ("the paper's d is an acceleration on its unit inertia (rad/s^2); numerically the friction "
                "torque, compared here as one")

Row = tuple[str, str, float, float | None, float | None, str | None]  # report.Row and its note


def notes(rows: list[report.Row], summary: dict[str, Any]) -> dict[str, str]:
    """A note for each row (by label) of one run's table whose columns are not like for like."""
    out = {}
    for label, _unit, _sim, closed_form, stated in rows:
        if label.endswith("back within 0.1 % at t") and stated is not None:
            out[label] = NO_BAND
        elif label.endswith("D_hat, last second") and stated is not None:
            out[label] = UNIT_INERTIA
        elif closed_form not in (None, 0.0) and summary.get("verdict") not in ("settled", "held", None) \
                and "control torque" in label:
            out[label] = NOT_HELD.format(verdict=summary.get("verdict"))
    return out


def headline_rows(view) -> list[Row]:
    """The few numbers of a scenario (reports.folder.ScenarioView) that a study's headline shows."""
    if view.resolved["kind"] == "constant-speed":
        out: list[Row] = []
        for sec in view.sections:
            prefix = f"{sec.title}: " if view.swept else ""
            out += [(prefix + HEADLINE_CONSTANT_SPEED[r[0]], r[1], r[2], r[3], r[4], sec.notes.get(r[0]))
                    for r in sec.rows if r[0] in HEADLINE_CONSTANT_SPEED]
        return out
    out = []
    for sec, run in zip(view.sections, view.runs):
        label = view.name if not view.swept else f"{view.name}/{sec.title.split('=', 1)[-1]}"
        rows = {r[0]: r for r in sec.rows}
        if not run.summary.get("complete"):
            out.append((f"{label}: {run.summary.get('verdict')} at t", "s", run.summary.get("t_end"), None, None, None))
            continue
        for key, short in HEADLINE_CLOSED_LOOP:
            if key in rows:
                r = rows[key]
                out.append((f"{label}: {short}", r[1], r[2], r[3], r[4], sec.notes.get(key)))
    return out


def numbered(rows: list[Row]) -> tuple[list[list[str]], list[str]]:
    """Table cells (quantity, unit, paper, closed form, simulated, note) with notes as [1], [2]
    (one number a distinct note), and the notes in order, each "[n] text"."""
    texts: list[str] = []
    cells = []
    for label, unit, sim, closed_form, stated, note in rows:
        mark = ""
        if note:
            if note not in texts:
                texts.append(note)
            mark = f"[{texts.index(note) + 1}]"
        cells.append([label, unit, report.fmt(stated), report.fmt(closed_form), report.fmt(sim), mark])
    return cells, [f"[{i + 1}] {t}" for i, t in enumerate(texts)]


def headline_table(rows: list[Row]) -> str:
    """The headline for the terminal: under 100 columns (long labels cut), the notes below."""
    cut = lambda s: s if len(s) <= 52 else s[:49] + "..."  # noqa: E731
    cells, texts = numbered(rows)
    body = [[cut(c[0]), *c[1:]] for c in cells]
    table = report.grid_table(["quantity", "unit", "paper", "closed form", "simulated", "note"], body)
    wrapped = [textwrap.fill(t, 98, subsequent_indent="    ") for t in texts]
    return table + ("\n" + "\n".join(wrapped) if wrapped else "")
