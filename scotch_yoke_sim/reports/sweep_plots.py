"""A sweep's plots (PNG, matplotlib's Agg backend, each written atomically): its figures against
its varied fields.

- `write_figure_plots`: one file per figure, folder/<name>-<figure>.png, a panel per varied
  field (fields zipped together, which move as one, share the first one's panel) and for Monte
  Carlo a histogram of the figure: what a sweep writes and its report shows (reports.sweep_report).
- `write_plots`: one file per varied field, folder/<name>-<field>.png, a panel per figure, and for
  Monte Carlo folder/<name>-histograms.png (the tolerance study's plots).

In a panel against field x, a grid draws a line per combination of the other fields (those not
fixed by x: a field zipped with x is not another line), up to MAX_LINES, else points; Monte Carlo
draws points; incomplete variants are red crosses. Figures use matplotlib's constrained layout,
so legends, labels and titles stay inside the figure (tests/reports/test_sweep_plots.py draws
them and checks).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from ..config.sweep_spec import unit as field_unit
from ..metrics.catalogue import MAIN, lookup
from .plots import pyplot, save_png  # matplotlib's Agg backend, PNG via BytesIO + atomic rename
from .sweep_table import Row, figure_unit

MAX_PANELS = 6
"""Figures a per-field plot (`write_plots`) shows at most."""
MAX_PLOT_FIELDS = 8
"""Varied fields that get a plot or a panel (the first ones, in column order)."""
MAX_LINES = 8
"""A grid draws one line per combination of the other fields up to this many, else points."""
FLAT = 1e-6
"""Relative spread of a figure over the variants below which its plot is drawn flat (`_flat`)."""
MAX_LABEL = 40
"""Characters of a legend entry at most (longer ones are cut): a legend fits its panel."""


def main_present(rows: Sequence[Row]) -> list[str]:
    """The main figures (metrics.catalogue.MAIN, every kind's, in its order) that the rows have."""
    have = set(_union(r.figures for r in rows))
    return [f for names in MAIN.values() for f in names if f in have]


def plot_path(folder: Path | str, name: str, figure: str) -> Path:
    """The file of one figure's plot: folder/<name>-<figure>.png."""
    return Path(folder) / f"{name}-{figure}.png"


def write_figure_plots(rows: Iterable[Row | Mapping[str, Any]], folder: Path | str, name: str, monte_carlo: bool,
                       figures: Sequence[str] | None = None) -> list[Path]:
    """One PNG per figure (default: the main figures the rows have, `main_present`), written
    atomically, with a panel per distinct varied field (and a histogram for Monte Carlo); returns
    the files, in the figures' order. Nothing is written for a figure no variant has."""
    rows = _rows(rows)
    have = set(_union(r.figures for r in rows))
    figures = [f for f in (main_present(rows) if figures is None else figures) if f in have]
    if not rows or not figures:
        return []
    plt, folder = pyplot(), Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return [save_png(figure_plot(plt, rows, f, monte_carlo, name), plot_path(folder, name, f), plt) for f in figures]


def figure_plot(plt, rows: list[Row], figure: str, monte_carlo: bool, name: str):
    """The matplotlib Figure of one figure of merit against each distinct varied field."""
    fields = distinct_fields(rows, monte_carlo)
    n = len(fields) + (1 if monte_carlo or not fields else 0)
    fig, axes = _panels(plt, n)
    kept = [x for x, _ in fields]
    for ax, (x, zipped) in zip(axes, fields):
        others = [o for o in kept if o != x and not _fixed_by(rows, x, o)]
        title = f"against {_short(x)}" + (f" (and {len(zipped)} zipped with it)" if zipped else "")
        if _panel(ax, rows, x, others, figure, monte_carlo, title):
            ax.legend(fontsize=6, loc="best")
    if n > len(fields):
        _histogram(axes[-1], rows, figure)
    declared = lookup(figure)
    fig.suptitle(f"{name}: {_label(figure, figure_unit(figure))}" + (f"\n{declared.description}" if declared else ""),
                 fontsize=10)
    return fig


def distinct_fields(rows: Sequence[Row], monte_carlo: bool = False) -> list[tuple[str, list[str]]]:
    """The varied fields that get a panel, in column order (at most MAX_PLOT_FIELDS), each with
    the later fields zipped with it (in a grid, their values and its determine each other; Monte
    Carlo draws each field on its own, every value distinct: none is zipped)."""
    out: list[tuple[str, list[str]]] = []
    for f in _union(r.varied for r in rows):
        home = None if monte_carlo else next((x for x, _ in out if _fixed_by(rows, x, f) and _fixed_by(rows, f, x)), None)
        if home is not None:
            next(z for x, z in out if x == home).append(f)
        elif len(out) < MAX_PLOT_FIELDS:
            out.append((f, []))
    return out


def write_plots(rows: Iterable[Row | Mapping[str, Any]], folder: Path | str, name: str, monte_carlo: bool,
                figures: Sequence[str] | None = None) -> list[Path]:
    """One PNG per varied field, folder/<name>-<field>.png, with a panel per figure (default: the
    main figures the rows have, else every figure; at most MAX_PANELS), and for Monte Carlo
    folder/<name>-histograms.png, a histogram per figure; each written atomically; returns the files."""
    rows = _rows(rows)
    figures = list(figures if figures is not None else main_present(rows) or _union(r.figures for r in rows))[:MAX_PANELS]
    fields = _union(r.varied for r in rows)[:MAX_PLOT_FIELDS]
    if not rows or not figures:
        return []
    plt, folder = pyplot(), Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = [save_png(field_plot(plt, rows, x, fields, figures, monte_carlo, name), folder / f"{name}-{x}.png", plt)
             for x in fields]
    if monte_carlo:
        fig, axes = _panels(plt, len(figures))
        for ax, f in zip(axes, figures):
            _histogram(ax, rows, f)
        fig.suptitle(f"{name}: {len(rows)} samples")
        paths.append(save_png(fig, folder / f"{name}-histograms.png", plt))
    return paths


def field_plot(plt, rows: list[Row], x: str, fields: list[str], figures: list[str], monte_carlo: bool, name: str):
    """The matplotlib Figure of one varied field x against the figures, a panel each, the lines'
    legend once below the panels (inside the figure)."""
    others = [o for o in fields if o != x and not _fixed_by(rows, x, o)]
    fig, axes = _panels(plt, len(figures))
    labelled = [_panel(ax, rows, x, others, f, monte_carlo) for ax, f in zip(axes, figures)]
    if any(labelled):
        handles, labels = axes[labelled.index(True)].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncols=min(3, len(labels)), fontsize=7)
    fig.suptitle(f"{name}: figures against {x}")
    return fig


def _panel(ax, rows: list[Row], x: str, others: list[str], figure: str, monte_carlo: bool, title: str = "") -> bool:
    """Draw `figure` against field x on ax, titled `title` (default: the figure) and how many
    variants it has no finite value for; whether it drew labelled lines or crosses (a legend)."""
    values = [r.varied.get(x) for r in rows]
    numeric = all(_finite(v) for v in values)
    ticks = {repr(v): str(v) for v in values}  # names and flags: one position each, in order of appearance
    xs = [v if numeric else list(ticks).index(repr(v)) for v in values]
    groups: dict[tuple, list[int]] = {}
    for i, r in enumerate(rows):
        groups.setdefault(tuple(repr(r.varied.get(f)) for f in others), []).append(i)
    lines = not monte_carlo and len(groups) <= MAX_LINES
    ys = [r.figures.get(figure, math.nan) for r in rows]
    labelled = False
    if lines:
        for key, idx in groups.items():
            pts = sorted((xs[i], ys[i]) for i in idx if _finite(ys[i]))
            label = ", ".join(f"{_short(o)}={rows[idx[0]].varied.get(o)}" for o in others) if len(groups) > 1 else None
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", ms=3, lw=1, label=_cut(label) if label else None)
            labelled = labelled or label is not None
    else:  # one call for all points: thousands of variants draw in a moment
        pts = [(a, b) for a, b in zip(xs, ys) if _finite(b)]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o", ms=2, alpha=0.5, color="C0")
    bad = [(xs[i], ys[i]) for i, r in enumerate(rows) if not r.complete and _finite(ys[i])]
    if bad:
        ax.plot(*zip(*bad), "x", color="C3", label="incomplete")
        labelled = True
    lost = sum(not _finite(y) for y in ys)
    ax.set(xlabel=_label(x, field_unit(x)), ylabel=_label(figure, figure_unit(figure)),
           title=(title or figure) + (f" ({lost} not finite)" if lost else ""))
    ax.title.set_fontsize(9)
    _flat(ax, [y for y in ys if _finite(y)])
    if not numeric:
        ax.set_xticks(range(len(ticks)), list(ticks.values()), rotation=20, fontsize=7)
    ax.grid(alpha=0.3)
    return labelled


def _flat(ax, ys: list[float]) -> None:
    """A figure the same in every variant to FLAT (relative) is drawn flat, +-5 % about its value,
    not its rounding noise magnified by an offset axis."""
    if ys and max(ys) - min(ys) <= FLAT * max(abs(y) for y in ys):
        centre = (max(ys) + min(ys)) / 2
        half = 0.05 * abs(centre) or 1.0
        ax.set_ylim(centre - half, centre + half)
        ax.ticklabel_format(axis="y", useOffset=False)


def _histogram(ax, rows: list[Row], figure: str) -> None:
    ys = [r.figures.get(figure, math.nan) for r in rows]
    good = [y for y in ys if _finite(y)]
    if good:
        ax.hist(good, bins=min(50, max(10, int(math.sqrt(len(good))))), color="C0")
    lost = len(ys) - len(good)
    ax.set(xlabel=_label(figure, figure_unit(figure)), ylabel="variants",
           title=f"{figure}: {len(good)} variants" + (f" ({lost} not finite)" if lost else ""))
    ax.title.set_fontsize(9)
    ax.grid(alpha=0.3)


def _fixed_by(rows: Sequence[Row], x: str, other: str) -> bool:
    """Whether each value of field x goes with one value of `other` only (zipped with it, or constant)."""
    seen: dict[str, str] = {}
    return all(seen.setdefault(repr(r.varied.get(x)), repr(r.varied.get(other))) == repr(r.varied.get(other))
               for r in rows)


def _panels(plt, n: int):
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.3 * rows + 0.4), squeeze=False, layout="constrained")
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, list(axes.flat[:n])


def _rows(rows: Iterable[Row | Mapping[str, Any]]) -> list[Row]:
    return [r if isinstance(r, Row) else Row(**r) for r in rows]


def _union(mappings: Iterable[Mapping[str, Any]]) -> list[str]:
    return list(dict.fromkeys(k for m in mappings for k in m))


def _short(field: str) -> str:
    """A varied field without its table ("params.yoke_mass" -> "yoke_mass")."""
    return field.split(".", 1)[-1]


def _cut(text: str) -> str:
    return text if len(text) <= MAX_LABEL else text[:MAX_LABEL - 3] + "..."


def _label(name: str, unit: str) -> str:
    return f"{name} [{unit}]" if unit and unit != "1" else name


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


__all__ = ["MAX_LINES", "MAX_PANELS", "MAX_PLOT_FIELDS", "distinct_fields", "field_plot", "figure_plot",
           "main_present", "plot_path", "write_figure_plots", "write_plots"]
