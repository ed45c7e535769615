"""A sweep's results: one table, one row per variant, as Parquet and CSV, and its plots.

Columns, in this order:

    variant                     the variant's name (grid-0000, mc-0000, T_P=0.1, ...)
    <table.key> ...             its varied values ("params.yoke_mass", ...; sweep_spec.FIELDS)
    verdict, complete, reason   how the run ended (figures.verdict; reason null when complete)
    <extra> ...                 optional plain columns (e.g. worker, chunk, wall_seconds)
    <figure> ...                every figure, float64: NaN where not measured, inf never settled

Units (SI) are in the Parquet schema: each field's metadata {"unit": ...} (a figure's also
"description" and, for a time, "time_base") and the schema's metadata "units" (JSON, column ->
unit). "" for names, flags and text, "1" for plain numbers. A figure's unit and description are
its declaration in metrics.catalogue (`figure_unit`); a name "<prefix>.<figure>" (e.g. a
constant-speed case, "balanced.F01_max_sim") takes those of
<figure>. Both files are written atomically (recording.run_folder.atomic_write_bytes).
"""

from __future__ import annotations

import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from ..config.limits import NAME_RULE, safe_name
from ..rundir.run_folder import atomic_write_bytes
from ..config.sweep_spec import unit as field_unit
from ..metrics.catalogue import lookup
from .plots import pyplot, save_png  # matplotlib's Agg backend, PNG via BytesIO + atomic rename


@dataclass(frozen=True)
class Row:
    """One variant's results: its name, varied values, verdict, how it ended, its figures."""

    name: str
    varied: Mapping[str, Any]
    verdict: str | None
    complete: bool
    reason: str | None
    figures: Mapping[str, float]
    extra: Mapping[str, Any] = field(default_factory=dict)


FIXED = ("verdict", "complete", "reason")


def figure_unit(name: str) -> str:
    """The unit of a figure (metrics.catalogue), "" when it is not declared."""
    f = lookup(name)
    return "" if f is None else f.unit


def _figure_metadata(name: str) -> dict[str, str]:
    f = lookup(name)
    if f is None:
        return {"unit": ""}
    return {"unit": f.unit, "description": f.description} | ({"time_base": f.time_base} if f.time_base else {})


def to_arrow(rows: Iterable[Row | Mapping[str, Any]]) -> pa.Table:
    """The rows as one table (columns and units as in the module docstring)."""
    rows = _rows(rows)
    varied = _union(r.varied for r in rows)
    extra = _union(r.extra for r in rows)
    figures = _union(r.figures for r in rows)
    names = ["variant", *varied, *FIXED, *extra, *figures]
    if len(set(names)) != len(names):
        raise ValueError(f"columns {sorted({n for n in names if names.count(n) > 1})} appear twice: "
                         "varied fields, extra columns and figures must have distinct names")
    columns: list[tuple[str, pa.Array, str]] = [("variant", pa.array([r.name for r in rows], pa.string()), "")]
    columns += [(k, _plain([r.varied.get(k) for r in rows]), field_unit(k)) for k in varied]
    columns += [("verdict", pa.array([r.verdict for r in rows], pa.string()), ""),
                ("complete", pa.array([bool(r.complete) for r in rows], pa.bool_()), ""),
                ("reason", pa.array([None if r.reason is None else str(r.reason) for r in rows], pa.string()), "")]
    columns += [(k, _plain([r.extra.get(k) for r in rows]), "") for k in extra]
    meta = {n: {"unit": u} for n, _, u in columns} | {k: _figure_metadata(k) for k in figures}
    columns += [(k, pa.array([float(r.figures.get(k, math.nan)) for r in rows], pa.float64()), meta[k]["unit"])
                for k in figures]
    schema = pa.schema([pa.field(n, a.type, metadata=meta[n]) for n, a, _ in columns],
                       metadata={"units": json.dumps({n: u for n, _, u in columns})})
    return pa.Table.from_arrays([a for _, a, _ in columns], schema=schema)


def write_table(rows: Iterable[Row | Mapping[str, Any]], folder: Path | str, name: str) -> tuple[Path, Path]:
    """Write folder/<name>.parquet and folder/<name>.csv, each atomically; return both paths.
    RecordingError when a file cannot be written (nothing left under its final name)."""
    problem = safe_name(name)
    if problem:
        raise ValueError(f"table name {name!r} is not allowed: it {problem}; {NAME_RULE}")
    table = to_arrow(rows)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    parquet = io.BytesIO()
    pq.write_table(table, parquet)
    csv = pa.BufferOutputStream()
    pacsv.write_csv(table, csv)
    return (atomic_write_bytes(folder / f"{name}.parquet", parquet.getvalue()),
            atomic_write_bytes(folder / f"{name}.csv", csv.getvalue().to_pybytes()))


def read_table(path: Path | str) -> pa.Table:
    """A table written by `write_table`: the .parquet (with its units), or the .csv (no units; an
    empty field is null, "nan" and "inf" are numbers; column types from the .parquet beside it
    when there is one, else as pyarrow infers them: a float column of whole numbers reads as int)."""
    path = Path(path)
    if path.suffix != ".csv":
        return pq.read_table(path)
    beside = path.with_suffix(".parquet")
    types = ({f.name: f.type for f in pq.read_schema(beside)} if beside.exists() else
             {"variant": pa.string(), "verdict": pa.string(), "complete": pa.bool_(), "reason": pa.string()})
    options = pacsv.ConvertOptions(null_values=[""], strings_can_be_null=True, quoted_strings_can_be_null=False,
                                   column_types=types)
    return pacsv.read_csv(path, convert_options=options)


def units(table: pa.Table) -> dict[str, str]:
    """Column -> unit, from a table read from Parquet."""
    return {f.name: (f.metadata or {}).get(b"unit", b"").decode() for f in table.schema}


def _rows(rows: Iterable[Row | Mapping[str, Any]]) -> list[Row]:
    return [r if isinstance(r, Row) else Row(**r) for r in rows]


def _union(mappings: Iterable[Mapping[str, Any]]) -> list[str]:
    """Every key of the mappings, in the order first seen."""
    return list(dict.fromkeys(k for m in mappings for k in m))


def _plain(values: Sequence[Any]) -> pa.Array:
    """A column of varied or extra values: bool, int64, float64 or string as the values are, or
    text when they mix kinds (e.g. friction_start = 4.0 and false, which is not 0.0)."""
    kinds = {bool if isinstance(v, bool) else float if isinstance(v, (int, float)) else type(v)
             for v in values if v is not None}
    if len(kinds) <= 1:
        try:
            return pa.array(values)
        except (pa.ArrowInvalid, pa.ArrowTypeError, OverflowError):
            pass
    return pa.array([None if v is None else str(v) for v in values], pa.string())


# Plots ---------------------------------------------------------------------------------------------
HEADLINE = ("speed_dip", "speed_settle_1pct", "speed_steady_state_error", "torque_rms_last_s", "torque_peak_abs",
            "D_hat_vs_friction", "torque_amplitude_sim", "torque_mean_sim", "F01_max_sim", "F21_max_sim",
            "friction_mean_sim")
"""The figures plotted by default, when present (also as "<case>.<figure>"), at most MAX_PANELS."""
MAX_PANELS = 6
MAX_PLOT_FIELDS = 8
"""Varied fields that get a plot each (the first ones, in column order)."""
MAX_LINES = 8
"""A grid draws one line per combination of the other fields up to this many, else points."""


def write_plots(rows: Iterable[Row | Mapping[str, Any]], folder: Path | str, name: str, monte_carlo: bool,
                figures: Sequence[str] | None = None) -> list[Path]:
    """The sweep's PNG plots, each written atomically; returns the files.

    One file per varied field, folder/<name>-<field>.png, with one panel per figure against that
    field (a grid: lines over the other fields' combinations, or points; Monte Carlo: points),
    incomplete variants as red crosses; for Monte Carlo also folder/<name>-histograms.png, one
    histogram per figure. `figures`: which ones (default: HEADLINE's that the rows have)."""
    rows = _rows(rows)
    all_figures = _union(r.figures for r in rows)
    if figures is None:
        figures = [f for h in HEADLINE for f in all_figures if f == h or f.endswith("." + h)] or all_figures
    figures = list(figures)[:MAX_PANELS]
    fields = _union(r.varied for r in rows)[:MAX_PLOT_FIELDS]
    if not rows or not figures:
        return []

    plt, folder = pyplot(), Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = [save_png(_against(plt, rows, x, fields, figures, monte_carlo, name), folder / f"{name}-{x}.png", plt)
             for x in fields]
    if monte_carlo:
        paths.append(save_png(_histograms(plt, rows, figures, name), folder / f"{name}-histograms.png", plt))
    return paths


def _panels(plt, n: int):
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.3 * rows), squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, list(axes.flat[:n])


def _label(name: str, unit: str) -> str:
    return f"{name} [{unit}]" if unit and unit != "1" else name


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _against(plt, rows: list[Row], x: str, fields: list[str], figures: list[str], monte_carlo: bool, name: str):
    """One varied field x on the horizontal axis, one panel per figure: a grid draws a line per
    combination of the other fields (up to MAX_LINES), otherwise all variants are points."""
    values = [r.varied.get(x) for r in rows]
    numeric = all(_finite(v) for v in values)
    ticks = {repr(v): str(v) for v in values}  # names and flags: one position each, in order of appearance
    xs = [v if numeric else list(ticks).index(repr(v)) for v in values]
    others = [f for f in fields if f != x]
    groups: dict[tuple, list[int]] = {}
    for i, r in enumerate(rows):
        groups.setdefault(tuple(repr(r.varied.get(f)) for f in others), []).append(i)
    lines = not monte_carlo and len(groups) <= MAX_LINES
    fig, axes = _panels(plt, len(figures))
    for ax, f in zip(axes, figures):
        ys = [r.figures.get(f, math.nan) for r in rows]
        if lines:
            for key, idx in groups.items():
                pts = sorted((xs[i], ys[i]) for i in idx if _finite(ys[i]))
                label = ", ".join(f"{o.split('.', 1)[1]}={k}" for o, k in zip(others, key)) or None
                ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", ms=3, lw=1, label=label)
        else:  # one call for all points: thousands of variants draw in a moment
            pts = [(a, b) for a, b in zip(xs, ys) if _finite(b)]
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o", ms=2, alpha=0.5, color="C0")
        bad = [(xs[i], ys[i]) for i, r in enumerate(rows) if not r.complete and _finite(ys[i])]
        if bad:
            ax.plot(*zip(*bad), "x", color="C3", label="incomplete")
        lost = sum(not _finite(y) for y in ys)
        ax.set(xlabel=_label(x, field_unit(x)), ylabel=_label(f, figure_unit(f)),
               title=f"{f}" + (f" ({lost} not finite)" if lost else ""))
        if not numeric:
            ax.set_xticks(range(len(ticks)), list(ticks.values()), rotation=20, fontsize=7)
        ax.grid(alpha=0.3)
    if lines and others and len(groups) > 1 or any(not r.complete for r in rows):
        axes[0].legend(fontsize=6)
    fig.suptitle(f"{name}: figures against {x}")
    return fig


def _histograms(plt, rows: list[Row], figures: list[str], name: str):
    fig, axes = _panels(plt, len(figures))
    for ax, f in zip(axes, figures):
        ys = [r.figures.get(f, math.nan) for r in rows]
        good = [y for y in ys if _finite(y)]
        bins = min(50, max(10, int(math.sqrt(len(good)))))
        if good:
            ax.hist(good, bins=bins, color="C0")
        lost = len(ys) - len(good)
        ax.set(xlabel=_label(f, figure_unit(f)), ylabel="variants",
               title=f"{f}" + (f" ({lost} not finite)" if lost else ""))
        ax.grid(alpha=0.3)
    fig.suptitle(f"{name}: {len(rows)} samples")
    return fig
