"""What a finished sweep prints and its report opens with (reports.sweep_report), one definition
for both: its verdicts counted (`verdict_line`), its variants with their verdicts and the kind's
main figures (`variants_table`; metrics.catalogue.MAIN), and each figure's extreme variants
(`extremes`)."""

from __future__ import annotations

import math
from collections import Counter
from typing import Any, Sequence

from ..config.sweep_spec import unit as field_unit
from ..metrics.catalogue import main_figures
from .comparison import grid_table
from .sweep_table import Row, figure_unit

COLUMNS_MAX = 8
"""A sweep of at most this many variants is shown a column per variant (quantities as rows);
a larger one a row per variant, the first ROWS_MAX of them."""
ROWS_MAX = 40


def verdict_counts(rows: Sequence[Row]) -> str:
    """'38 settled, 2 oscillating': the verdicts, most common first."""
    counts = Counter(r.verdict or "no verdict" for r in rows)
    return ", ".join(f"{n} {v}" for v, n in counts.most_common())


def extremes(rows: Sequence[Row]) -> list[tuple[str, str, float, str, float, str]]:
    """Each figure (in the rows' order): (name, unit, smallest value, its variant, largest, its
    variant), over the variants where it is finite; figures no variant has are left out."""
    names: dict[str, None] = {}
    for r in rows:
        names.update(dict.fromkeys(r.figures))
    out = []
    for name in names:
        values = [(v, r.name) for r in rows if isinstance(v := r.figures.get(name), (int, float)) and math.isfinite(v)]
        if values:
            lo, hi = min(values), max(values)
            out.append((name, figure_unit(name), lo[0], lo[1], hi[0], hi[1]))
    return out


def summary_table(rows: Sequence[Row]) -> str:
    """The extremes as an aligned text table (figure, unit, min and its variant, max and its variant)."""
    found = extremes(rows)
    if not found:
        return "(no figures: no variant completed)"
    w_name = max(len("figure"), *(len(e[0]) for e in found))
    w_unit = max(len("unit"), *(len(e[1]) for e in found))
    w_var = max(len("variant"), *(len(v) for e in found for v in (e[3], e[5])))
    head = f"{'figure':{w_name}s}  {'unit':{w_unit}s}  {'min':>12s}  {'variant':{w_var}s}  {'max':>12s}  variant"
    lines = [head] + [f"{n:{w_name}s}  {u:{w_unit}s}  {lo:12.6g}  {vlo:{w_var}s}  {hi:12.6g}  {vhi}"
                      for n, u, lo, vlo, hi, vhi in found]
    return "\n".join(lines)


def verdict_line(rows: Sequence[Row], expected: str) -> str:
    """'3 of 3 variants held (3 held)': how many have the expected verdict, and the counts."""
    ok = sum(r.verdict == expected for r in rows)
    return f"{ok} of {len(rows)} variants {expected} ({verdict_counts(rows)})"


def shown_figures(rows: Sequence[Row], kind: str) -> list[str]:
    """The kind's main figures (metrics.catalogue.MAIN) that the rows have, in its order."""
    have = {k for r in rows for k in r.figures}
    return [f for f in main_figures(kind) if f in have]


def variants_table(rows: Sequence[Row], kind: str) -> tuple[list[str], list[list[str]], str]:
    """The variants, their varied values, verdicts and the kind's main figures, as (head, body,
    note): a column per variant up to COLUMNS_MAX variants, else a row per variant (the first
    ROWS_MAX; `note` then says how many are left out, else "")."""
    varied = list(dict.fromkeys(k for r in rows for k in r.varied))
    figures = shown_figures(rows, kind)
    if len(rows) <= COLUMNS_MAX:
        body = [[k, field_unit(k)] + [cell(r.varied.get(k)) for r in rows] for k in varied]
        body.append(["verdict", ""] + [str(r.verdict) + ("" if r.complete else " (ended early)") for r in rows])
        body += [[f, figure_unit(f)] + [cell(r.figures.get(f)) for r in rows] for f in figures]
        return ["quantity", "unit", *(r.name for r in rows)], body, ""
    head = ["variant", *(_with_unit(k, field_unit(k)) for k in varied), "verdict",
            *(_with_unit(f, figure_unit(f)) for f in figures)]
    body = [[r.name, *(cell(r.varied.get(k)) for k in varied), str(r.verdict) + ("" if r.complete else " (ended early)"),
             *(cell(r.figures.get(f)) for f in figures)] for r in rows[:ROWS_MAX]]
    left = len(rows) - ROWS_MAX
    return head, body, (f"the first {ROWS_MAX} of {len(rows)} variants; every variant is a row of the table" if left > 0 else "")


def cell(v: Any) -> str:
    """A value in a table: numbers to 6 significant digits, "-" for none (not measured)."""
    if v is None or isinstance(v, float) and math.isnan(v):
        return "-"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def variants_text(rows: Sequence[Row], kind: str) -> str:
    """`variants_table` as aligned plain text (the note, if any, on a last line)."""
    head, body, note = variants_table(rows, kind)
    left = 2 if head[:2] == ["quantity", "unit"] else 1
    return grid_table(head, body, first_left=left) + (f"\n({note})" if note else "")


def _with_unit(name: str, unit: str) -> str:
    return f"{name} [{unit}]" if unit and unit != "1" else name


__all__ = ["COLUMNS_MAX", "ROWS_MAX", "cell", "extremes", "shown_figures", "summary_table", "variants_table",
           "variants_text", "verdict_counts", "verdict_line"]
