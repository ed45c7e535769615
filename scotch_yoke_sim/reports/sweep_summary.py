"""What a finished sweep prints: its verdicts counted, and each figure's extreme variants."""

from __future__ import annotations

import math
from collections import Counter
from typing import Sequence

from .sweep_table import Row, figure_unit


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


__all__ = ["extremes", "summary_table", "verdict_counts"]
