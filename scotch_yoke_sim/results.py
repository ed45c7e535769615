"""What the Python API's runs return: verdicts, figures, signals and the paths written.

    Result        one scenario run by `scotch_yoke_sim.run_scenario` (a closed loop: one run; a constant-
                  speed scenario: one run per case), `runs` in order
    RunResult     one run: its verdict, figures (summary.json's, NaN where not measured, inf
                  where a band was never reached), folder, the files in it, and its signals
    SweepResult   a sweep by `scotch_yoke_sim.run_sweep`: the table (one row per variant)

Signals are the trace columns (`scotch_yoke_sim.model.trace.COLUMNS`: `t` [s], `phi` [rad], `dphi`
[rad/s], `tau` [N m], `F01` (n, 3) [N], ...) as numpy arrays: `signals("window")` is the run's
last second (closed loop) or revolution (constant speed) at the full physics rate, kept in
memory; `signals("recording")` reads the whole run back from its `run.mcap`, at its recording
rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Mapping

import numpy as np
from .recording import read_columns

Source = Literal["window", "recording"]


def _files(folder: Path | None) -> dict[str, Path]:
    """Every file under `folder`, by its path relative to it (POSIX)."""
    if folder is None or not folder.is_dir():
        return {}
    return {p.relative_to(folder).as_posix(): p for p in sorted(folder.rglob("*")) if p.is_file()}


@dataclass(frozen=True)
class RunResult:
    """One run.

    Attributes:
        name: the run's name (the scenario's, the sweep variant's, or the constant-speed case's).
        folder: its run folder (summary.json, scenario.json, model.xml, run.mcap, run.rrd, figures);
            None for a run made in memory (`out=None`).
        verdict: settled, oscillating, not settled, diverged (closed loop), held, not held
            (constant speed), or incomplete (see docs/verdicts.md).
        expected: the verdict the scenario expects.
        complete: the run reached its end; `reason` says why not otherwise.
        figures: the run's figures by name, as in its summary.json (SI units: N, N m, rad/s, s;
            NaN where summary.json has null because not measured, inf where a band was never
            reached).
        wall_seconds: how long it took [s].
        variant, case: the sweep variant and the constant-speed case it belongs to, if any.
    """

    name: str
    folder: Path | None
    verdict: str | None
    expected: str
    complete: bool
    reason: str | None
    figures: Mapping[str, float]
    wall_seconds: float
    variant: str | None = None
    case: str | None = None
    _window: Any = field(default=None, repr=False, compare=False)

    @property
    def as_expected(self) -> bool:
        """The verdict is the expected one."""
        return self.verdict == self.expected

    @property
    def paths(self) -> dict[str, Path]:
        """The files written in the run's folder, by name."""
        return _files(self.folder)

    def signals(self, source: Source = "window") -> dict[str, np.ndarray]:
        """The run's signals by column name (SI units, see trace.COLUMNS): "window", the run's
        last second or revolution at the full physics rate; "recording", the whole run read
        back from its run.mcap at the recording rate (only when it was recorded)."""
        if source == "window":
            if self._window is None:
                raise ValueError(f"run {self.name}: no full-rate window kept")
            return {k: np.array(v) for k, v in self._window.columns().items()}
        if source == "recording":
            mcap = self.folder / "run.mcap" if self.folder is not None else None
            if mcap is None or not mcap.is_file():
                raise FileNotFoundError(f"run {self.name}: no recording at {mcap} (was it run with record=False?)")

            return read_columns(mcap)
        raise ValueError(f"source = {source!r} is not allowed: must be 'window' or 'recording'")


@dataclass(frozen=True)
class Result:
    """A scenario's runs (`scotch_yoke_sim.run_scenario`).

    Attributes:
        scenario: the scenario's name.
        kind: "closed-loop" or "constant-speed".
        folder: the scenario's folder (out/<scenario>/: summary.json, report.md, report.html);
            None when run with `out=None` (nothing written).
        runs: the runs in order (a closed loop: one; constant speed: one per case).
    """

    scenario: str
    kind: str
    folder: Path | None
    runs: tuple[RunResult, ...]

    @property
    def run(self) -> RunResult:
        """The only run (a closed-loop scenario); ValueError naming the runs when there are several."""
        if len(self.runs) != 1:
            raise ValueError(f"{self.scenario} has {len(self.runs)} runs ({', '.join(r.name for r in self.runs)}): "
                             "pick one from .runs")
        return self.runs[0]

    @property
    def verdict(self) -> str | None:
        """The runs' verdict when they agree (one run: its verdict), else "mixed" (see .verdicts)."""
        found = {r.verdict for r in self.runs}
        return found.pop() if len(found) == 1 else "mixed"

    @property
    def verdicts(self) -> dict[str, str | None]:
        """Each run's verdict, by run name."""
        return {r.name: r.verdict for r in self.runs}

    @property
    def as_expected(self) -> bool:
        """Every run got the verdict the scenario expects."""
        return all(r.as_expected for r in self.runs)

    @property
    def figures(self) -> dict[str, float]:
        """One run: its figures. Several (constant-speed cases): "<case>.<figure>" for each."""
        if len(self.runs) == 1:
            return dict(self.runs[0].figures)
        return {f"{r.name}.{k}": v for r in self.runs for k, v in r.figures.items()}

    @property
    def paths(self) -> dict[str, Path]:
        """Every file written under the scenario's folder, by its path relative to it."""
        return _files(self.folder)

    def signals(self, source: Source = "window") -> dict[str, np.ndarray]:
        """The only run's signals (RunResult.signals); with several runs pick one from .runs."""
        return self.run.signals(source)


@dataclass(frozen=True)
class SweepResult:
    """A sweep's variants (`scotch_yoke_sim.run_sweep`).

    Attributes:
        scenario: the sweep scenario's name.
        expected: the verdict its variants should get.
        folder: out/<scenario>/, holding <scenario>.parquet and .csv, the plots, report.md and
            report.html (reports.sweep_report), and with recorded variants their run folders;
            None when run with `out=None`.
        table: one row per variant (pyarrow Table): `variant`, the varied fields ("params.
            yoke_mass", ...), `verdict`, `complete`, `reason`, every figure (float64, NaN where
            not measured); units in the schema's metadata (scotch_yoke_sim.reports.sweep_table).
    """

    scenario: str
    expected: str
    folder: Path | None
    table: Any  # pyarrow.Table (pyarrow is imported only when a sweep runs)

    @property
    def verdicts(self) -> dict[str, str | None]:
        """Each variant's verdict, by variant name."""
        return dict(zip(self.table.column("variant").to_pylist(), self.table.column("verdict").to_pylist()))

    @property
    def as_expected(self) -> bool:
        """Every variant got the expected verdict."""
        return all(v == self.expected for v in self.verdicts.values())

    @property
    def figures(self) -> dict[str, dict[str, float]]:
        """Each variant's figures, by variant name, then figure name."""
        fixed = {"variant", "verdict", "complete", "reason", "worker", "chunk", "folder", "wall_seconds"}
        names = [n for n in self.table.column_names if n not in fixed and not self._varied(n)]
        rows = self.table.select(["variant", *names]).to_pylist()
        return {r.pop("variant"): {k: (math.nan if v is None else v) for k, v in r.items()
                                   if isinstance(v, (int, float)) or v is None} for r in rows}

    def _varied(self, name: str) -> bool:
        return "." in name and name.split(".", 1)[0] in ("params", "numerics", "run", "controller")

    @property
    def paths(self) -> dict[str, Path]:
        """Every file written under the sweep's folder, by its path relative to it."""
        return _files(self.folder)

    def to_pandas(self) -> Any:
        """The table as a pandas DataFrame (pandas must be installed: pip install pandas)."""
        try:
            import pandas  # noqa: F401
        except ImportError:
            raise ImportError("SweepResult.to_pandas() needs pandas: pip install pandas "
                              "(.table is the same data as a pyarrow Table)") from None
        return self.table.to_pandas()
