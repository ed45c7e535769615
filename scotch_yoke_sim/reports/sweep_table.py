"""A sweep's results: one table, one row per variant, as Parquet and CSV (its plots: reports.sweep_plots).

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


def read_rows(path: Path | str, extra: Sequence[str] = ()) -> list[Row]:
    """The Rows of a table written by `write_table` (.parquet or .csv): the varied fields are the
    columns between "variant" and "verdict", the figures those after "reason" but `extra` (the
    plain columns the rows had). A figure a row did not have reads as NaN."""
    table = read_table(path)
    names = table.column_names
    varied = names[1:names.index("verdict")]
    figures = [n for n in names[names.index("reason") + 1:] if n not in extra]
    return [Row(r["variant"], {k: r[k] for k in varied}, r["verdict"], bool(r["complete"]), r["reason"],
                {k: math.nan if r[k] is None else r[k] for k in figures}, {k: r[k] for k in extra if k in r})
            for r in table.to_pylist()]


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
