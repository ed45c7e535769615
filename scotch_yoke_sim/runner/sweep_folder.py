"""A sweep's folder that never loses finished work: rows checkpointed as they finish, a partial
table when the sweep ends early, and a resume that runs only what is missing.

    out/<name>/<name>.rows/        while the sweep is unfinished (removed when it completes):
        sweep.json                 the sweep's fingerprint and its variants, in order
        rows-000001.json ...       finished rows, one file per batch or chunk, each written atomically
    out/<name>/<name>.partial.parquet, .partial.csv
                                   an unfinished sweep's finished rows, in the variants' order
    out/<name>/<name>.parquet, .csv, plots, sweep.json, report.md, report.html
                                   a finished sweep (reports.sweep_report): the partial files go

The rows are kept as JSON (Python's float repr round-trips every float64 exactly, NaN and
infinities included), so a resumed sweep's table equals an uninterrupted one's value for value:
each variant steps alone whatever batch it is in (runner.sweep), and the table is made from the
rows in the variants' order. A row already kept is never kept twice (a chunk a Dask worker
finished twice counts once).

`CheckpointedSweep(scenario, out, resume=False)`: `todo` (the variants to run), `add(rows)`
(thread-safe; from the runner's `on_rows`), then `finish()` or, when the run ended early,
`keep_partial()`. A resume checks that the folder's sweep is this scenario (ResumeError
otherwise, nothing written).
"""

from __future__ import annotations

import hashlib
import json
import shutil
import threading
from pathlib import Path
from typing import Any

from ..config.scenario import Scenario
from ..errors import RecordingError
from ..reports import sweep_table as tables
from ..reports.sweep_report import write_sweep
from ..reports.sweep_table import Row
from ..rundir.preflight import folder_problem
from ..rundir.run_folder import atomic_write_bytes
from ..sim import interrupts

MANIFEST = "sweep.json"


class ResumeError(RecordingError):
    """A folder that cannot be resumed as this sweep (why: the message); nothing was written."""


def fingerprint(scenario: Scenario) -> str:
    """sha256 of what the sweep's rows depend on: the resolved scenario (its source file's path
    and its description left out) and its variants' names, in order."""
    resolved = {k: v for k, v in scenario.resolved().items() if k not in ("source", "description")}
    text = json.dumps([resolved, [n for n, _ in scenario.variants()]], sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def _row_json(row: Row) -> dict[str, Any]:
    return {"name": row.name, "varied": dict(row.varied), "verdict": row.verdict, "complete": row.complete,
            "reason": row.reason, "figures": dict(row.figures), "extra": dict(row.extra)}


class CheckpointedSweep:
    """The folder out/<scenario name> of one sweep, as the module docstring describes."""

    def __init__(self, scenario: Scenario, out: Path, resume: bool = False) -> None:
        self.scenario = scenario
        self.name = scenario.name
        self.folder = Path(out) / scenario.name
        self.rows_dir = self.folder / f"{self.name}.rows"
        self.variants = [n for n, _ in scenario.variants()]
        self._kept: dict[str, Row] = {}
        self._parts = 0
        self._lock = threading.Lock()
        if resume:
            self._load()
        else:
            problem = folder_problem(self.rows_dir)
            if problem:  # a dangling link, a file, a folder not writable where the sweep's folder goes
                raise RecordingError(f"cannot create the sweep folder {self.folder}: {problem}", self.folder)
            try:
                self.rows_dir.mkdir(parents=True)
            except OSError as exc:
                raise RecordingError(f"cannot create the sweep folder {self.folder}: {exc.strerror or exc}",
                                     self.folder) from exc
            manifest = {"scenario": self.name, "fingerprint": fingerprint(scenario), "variants": self.variants}
            atomic_write_bytes(self.rows_dir / MANIFEST, json.dumps(manifest).encode())

    @property
    def todo(self) -> list[tuple[str, Scenario]]:
        """The variants without a kept row, in order."""
        return [(n, v) for n, v in self.scenario.variants() if n not in self._kept]

    @property
    def kept(self) -> int:
        """Variants with a kept row."""
        return len(self._kept)

    def add(self, rows: list[Row]) -> None:
        """Keep finished rows (those not kept yet) in a new part file, written atomically;
        RecordingError when it cannot be written (the rows kept before stay)."""
        with self._lock:
            new = [r for r in rows if r.name not in self._kept]
            if not new:
                return
            self._parts += 1
            path = self.rows_dir / f"rows-{self._parts:06d}.json"
            with interrupts.deferred_interrupts():  # a Ctrl-C between the file and the count would leave
                atomic_write_bytes(path, json.dumps([_row_json(r) for r in new]).encode())  # kept rows uncounted
                self._kept.update((r.name, r) for r in new)

    def rows(self) -> list[Row]:
        """The kept rows, in the variants' order."""
        return [self._kept[n] for n in self.variants if n in self._kept]

    def finish(self) -> tuple[Path, Path]:
        """Every variant has its row: write the plots, sweep.json, the table (Parquet, CSV) and
        the report (reports.sweep_report.write_sweep), then remove the checkpoint and any partial
        table. Returns the table's two paths."""
        missing = [n for n in self.variants if n not in self._kept]
        if missing:
            raise RuntimeError(f"{self.name}: {len(missing)} variants have no row (first: {missing[0]})")
        parquet, csv = write_sweep(self.rows(), self.folder, self.scenario)  # the checkpoint goes only once they are
        for p in self._partial_paths():
            p.unlink(missing_ok=True)
        shutil.rmtree(self.rows_dir, ignore_errors=True)
        return parquet, csv

    def keep_partial(self) -> Path | None:
        """After an early end: the kept rows as `<name>.partial.parquet` and `.csv` (None when no
        row is kept, or when the partial table cannot be written: the part files stay either
        way, for a resume)."""
        rows = self.rows()
        if not rows:
            return None
        try:
            parquet, _ = tables.write_table(rows, self.folder, f"{self.name}.partial")
        except (RecordingError, OSError):
            return None
        return parquet

    def _partial_paths(self) -> list[Path]:
        return [self.folder / f"{self.name}.partial.{ext}" for ext in ("parquet", "csv")]

    def _load(self) -> None:
        where = self.folder
        if (where / f"{self.name}.parquet").exists() and not self.rows_dir.exists():
            raise ResumeError(f"--resume {where}: the sweep there finished (its table is {self.name}.parquet); "
                              "nothing to resume", where)
        try:
            manifest = json.loads((self.rows_dir / MANIFEST).read_text())
        except (OSError, ValueError) as exc:
            raise ResumeError(f"--resume {where}: not an unfinished sweep of {self.name} (no readable "
                              f"{self.rows_dir.name}/{MANIFEST}: {exc})", where) from exc
        if not isinstance(manifest, dict) or manifest.get("fingerprint") != fingerprint(self.scenario):
            raise ResumeError(f"--resume {where}: that sweep was started from a different scenario than "
                              f"{self.scenario.source} (another sweep, other values or settings): resume it with "
                              "the file it was started with, or run this one into another --out", where)
        for part in sorted(self.rows_dir.glob("rows-*.json")):
            try:
                rows = [Row(**r) for r in json.loads(part.read_text())]
            except (OSError, ValueError, TypeError) as exc:
                raise ResumeError(f"--resume {where}: {part.name} cannot be read ({exc})", where) from exc
            self._parts = max(self._parts, int(part.stem.split("-")[1]))
            self._kept.update((r.name, r) for r in rows if r.name not in self._kept and r.name in self.variants)


__all__ = ["CheckpointedSweep", "ResumeError", "fingerprint"]
