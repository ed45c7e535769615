"""Running scenarios into run folders: recordings, summaries, tables and figures.

Layout of one invocation (`out` defaults to logs/<date-time>-<study or scenario name>/):

    out/<scenario>/<run>/    scenario.json, model.xml, summary.json, run.mcap, run.rrd, figures,
                             mujoco.log (MuJoCo's warnings, if it gave any)
    out/<scenario>/          scenario.json (resolved), summary.json (its runs in order, their
                             verdicts and figures), report.md and report.html, figures across
                             its runs (constant speed; a swept one has them per variant folder)
    out/study.json, out/report.md, out/report.html   a study: its scenarios in order, every report

With `own_folder` (a command's one scenario: `scotch-yoke run NAME`) `out` is the scenario's
folder (out/<run>/ for each run), and a scenario of one run (a closed loop without a sweep) has
its run's files in `out` itself, whose summary.json is then the run's and the scenario's
(rundir.summary).

A constant-speed scenario has one run per case, a closed-loop scenario one per sweep value.
Reports are written from these files only (`folder_report`), as `scotch-yoke report` redoes them.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, cast

from ..metrics.closed_loop import why_null
from ..sim import mujoco_log, interrupts as signals
from ..reports import comparison as report
from ..reports import plots
from .closed_loop import run_closed_loop
from .constant_speed import run_case
from ..config.settings import CASES
from ..recording import RecordingError, RunFolder, make_recorders
from ..rundir.preflight import default_out
from ..rundir.run_folder import to_json
from ..rundir.summary import finite_or_none, run_summary, write_run_summary, write_scenario_index
from ..config.scenario import Scenario, ScenarioError, load
from ..config.tables import read_toml
from ..rundir.run_folder import atomic_write_bytes
from ..reports.folder import write_scenario_report
from ..config.limits import NAME_RULE, safe_name


MUJOCO_LOG = "mujoco.log"
"""MuJoCo's own warnings during a run, in the run's folder (only when it has any)."""


@dataclass
class RunOutcome:
    """One run's folder, how it ended and its verdict; `as_expected` compares the verdict with
    the scenario's `expected` one."""

    name: str
    dir: Path | None  # None: a run made in memory (runner.in_memory)
    complete: bool
    reason: str | None
    figures: dict[str, float]
    wall_seconds: float
    as_expected: bool = True
    verdict: str | None = None
    variant: str | None = None  # the sweep variant (constant speed: its folder), if any
    case: str | None = None  # the constant-speed case
    signals: Any = field(default=None, repr=False, compare=False)  # the full-rate window, if kept


@dataclass
class ScenarioOutcome:
    """A scenario's runs and its table."""

    scenario: Scenario
    dir: Path
    runs: list[RunOutcome] = field(default_factory=list)
    table: list[report.Row] = field(default_factory=list)

    @property
    def complete(self) -> bool:
        return all(r.complete for r in self.runs)

    @property
    def as_expected(self) -> bool:
        return all(r.as_expected for r in self.runs)


def _status(complete: bool, reason: str | None, verdict: str | None, expected: str) -> str:
    finished = "finished" if complete else f"ended early: {str(reason).splitlines()[0]}"
    if verdict == expected:
        return f"{finished}; {verdict}, as expected"
    return f"{finished}; {verdict} (expected {expected})"


def _recorders(folder: RunFolder, record: bool, live: str | None = None):
    return tuple(make_recorders(folder, live)) if record else ()


def _summary(scenario: Scenario, run_name: str, result, figures: dict, as_expected: bool) -> dict[str, Any]:
    return run_summary(
        scenario=scenario.name, run=run_name, complete=result.complete, reason=result.reason, verdict=result.verdict,
        expected=scenario.expected, as_expected=as_expected, figures=figures,
        ended={"verdict_settings": asdict(scenario.verdict), "t_end": result.t_end,
               "samples_full_rate": result.steps, "wall_seconds": result.wall_seconds},
        why_null=why_null(figures) if scenario.kind == "closed-loop" else None, notes=scenario.notes)


def _finish_run(folder: RunFolder, scenario: Scenario, run_name: str, label: str, result, figures: dict,
                outcome: ScenarioOutcome, log, variant: str | None = None, case: str | None = None,
                keep_signals: bool = False) -> None:
    """Everything after a run: its model.xml, summary.json, outcome entry, the scenario's index
    and log line; a run ended by Ctrl-C, SIGTERM or SIGHUP then stops the scenario (raises its
    KeyboardInterrupt)."""
    if result.mjcf_xml:  # the ideal plant has no MuJoCo model
        folder.write_text("model.xml", result.mjcf_xml)
    ok = result.verdict == scenario.expected
    summary = _summary(scenario, run_name, result, figures, ok)
    shared = folder.dir == outcome.dir  # the scenario's one run in its own folder: one summary.json for both
    if not shared:
        write_run_summary(folder, summary)
    outcome.runs.append(RunOutcome(label, folder.dir, result.complete, result.reason, figures,
                                   result.wall_seconds, ok, result.verdict, variant, case,
                                   result.trace if keep_signals else None))
    _write_index(outcome, summary if shared else None)
    status = _status(result.complete, result.reason, result.verdict, scenario.expected)
    log(f"  {_run_label(outcome.scenario.name, label)}: {status} ({result.wall_seconds:.1f} s wall)")
    if not ok:
        log(f"WARNING: {outcome.scenario.name}/{label}: verdict {result.verdict}, expected {scenario.expected} "
            f"(see {folder.dir / 'summary.json'})")
    if result.interrupted:
        raise result.interrupted


def _run_label(scenario: str, run: str) -> str:
    """scenario/run, or the scenario's name alone for its only run of the same name."""
    return scenario if run == scenario else f"{scenario}/{run}"


def planned_seconds(scenario: Scenario) -> float:
    """Simulated seconds the scenario's runs will take (for a study's progress bar)."""
    total = 0.0
    for _, v in scenario.variants():
        if scenario.kind == "constant-speed":
            total += len(v.cases) * v.cycles * 2 * math.pi / abs(v.params.design_speed)
        else:
            total += v.loop.duration
    return total


@signals.deferred_interrupts()  # see the docstring: files under way are finished first
def run_into_folders(scenario: Scenario, out: Path, record: bool = True, log=print, on_step=None,
                     progress=None, live: str | None = None, keep_signals: bool = False,
                     own_folder: bool = False) -> ScenarioOutcome:
    """Run every case or variant of a scenario under out/<scenario name>/ (`own_folder`: under
    `out` itself, a scenario of one run in `out` itself; see the module docstring); write its
    index, figures and report (report.md, report.html, through `folder_report`, from the files only).

    A signal (Ctrl-C, SIGTERM, SIGHUP) ends the run loop under way; one arriving while files
    are written is held until they are, then stops the scenario before its next run or at its
    end.
    `on_step(i)` is passed to every run loop (tests interrupt runs with it). `progress`, if
    given, has `start(label, seconds)`, `update(t, duration)` (the run loop's callback) and
    `end()`, called around each run. `live`: a Rerun gRPC proxy URL (recording.live) every run's
    Rerun recording also streams to while it runs. `keep_signals`: each RunOutcome keeps its
    run's full-rate window (`signals`, bounded: the last second or revolution)."""

    base = out if own_folder else out / scenario.name
    outcome = ScenarioOutcome(scenario, base)
    try:
        if scenario.kind == "constant-speed":
            variants = scenario.variants()
            for name, variant in variants:
                swept = len(variants) > 1 or scenario.sweep_field is not None
                _constant_speed_variant(variant, base / name if swept else base, f"{name}: " if swept else "",
                                        outcome, record, log, on_step, progress, name if swept else None, live,
                                        keep_signals)
        else:
            alone = own_folder and not scenario.sweep  # one run: its folder is the scenario's
            for name, variant in scenario.variants():
                signals.check()  # a signal held while the last run's files were written stops here
                folder = RunFolder.own(base, name) if alone else RunFolder.create(base, name)
                if not outcome.runs and not alone:
                    atomic_write_bytes(base / "scenario.json", (to_json(scenario.resolved()) + "\n").encode())
                run_json = variant.resolved()
                folder.write_json("scenario.json", run_json)
                _start(progress, _run_label(scenario.name, name), variant.loop.duration)
                try:
                    with mujoco_log.log_to(folder.path(MUJOCO_LOG)):
                        result, figures = run_closed_loop(variant.params, variant.controller, variant.loop,
                                                          variant.numerics, _recorders(folder, record, live),
                                                          scenario=run_json, on_step=on_step, verdict=variant.verdict,
                                                          progress=_update(progress))
                finally:
                    _end(progress)
                if result.history.n > 1:
                    plots.closed_loop_figures(folder.dir, result.history, scenario.name if name == scenario.name else f"{scenario.name} {name}")
                _finish_run(folder, variant, name, name, result, figures, outcome, log, name,
                            keep_signals=keep_signals)
    finally:
        if outcome.runs:

            view = write_scenario_report(base)
            outcome.table = view.rows()
    return outcome


def _start(progress, label: str, seconds: float) -> None:
    if progress is not None:
        progress.start(label, seconds)


def _update(progress):
    return None if progress is None else progress.update


def _end(progress) -> None:
    if progress is not None:
        progress.end()


def _write_index(outcome: ScenarioOutcome, run: dict[str, Any] | None = None) -> None:
    """<scenario>/summary.json: the runs so far, in order, with their folders and figures; `run`:
    the summary of the scenario's one run, whose folder is the scenario's own (one file for both)."""
    runs = {r.name: {"order": i, "dir": cast(Path, r.dir).relative_to(outcome.dir).as_posix(), "variant": r.variant,
                     "case": r.case, "complete": r.complete, "reason": r.reason, "verdict": r.verdict,
                     "as_expected": r.as_expected, "figures": finite_or_none(r.figures)}
            for i, r in enumerate(outcome.runs)}
    write_scenario_index(outcome.dir, outcome.scenario.name, outcome.scenario.kind, runs, run)


def _constant_speed_variant(scenario: Scenario, vdir: Path, prefix: str, outcome: ScenarioOutcome, record: bool,
                            log, on_step, progress=None, variant: str | None = None, live: str | None = None,
                            keep_signals: bool = False) -> None:
    """The cases of one constant-speed variant under vdir; its figures there, for whichever
    cases completed."""

    resolved = scenario.resolved()
    traces = {}
    period = 2 * math.pi / abs(scenario.params.design_speed)
    try:
        for case in (c for c in CASES if c.name in scenario.cases):
            signals.check()  # a signal held while the last run's files were written stops here
            folder = RunFolder.create(vdir, case.name)
            if not outcome.runs:
                atomic_write_bytes(outcome.dir / "scenario.json", (to_json(outcome.scenario.resolved()) + "\n").encode())
            run_json = resolved | {"case": {"name": case.name, "springs": case.springs, "friction": case.friction}}
            folder.write_json("scenario.json", run_json)
            label = f"{vdir.name}/{case.name}" if prefix else case.name
            _start(progress, f"{outcome.scenario.name}/{label}", scenario.cycles * period)
            try:
                with mujoco_log.log_to(folder.path(MUJOCO_LOG)):
                    _, result, figures = run_case(case, scenario.params, scenario.numerics, scenario.cycles,
                                                  _recorders(folder, record, live), scenario.loop.record_rate_hz,
                                                  scenario=run_json, on_step=on_step, verdict=scenario.verdict,
                                                  progress=_update(progress))
            finally:
                _end(progress)
            if result.complete:
                traces[case.name] = result.trace
            _finish_run(folder, scenario, case.name, label, result, figures, outcome, log, variant, case.name,
                        keep_signals)
    finally:
        if traces:  # the figures of whichever cases completed, also when a later one was interrupted
            title = outcome.scenario.name + (f" {variant}" if variant else "")
            plots.constant_speed_figures(vdir, scenario.params, traces, title)


def _write(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def load_study(path: Path) -> tuple[str, list[Scenario]]:
    """A study file's name and its scenarios, all validated before anything runs.

    The name (default: the file's stem) names the output folder, so it must be a safe folder name."""

    raw = read_toml(path, "study")
    study = raw.get("study")
    if not isinstance(study, dict) or set(study) - {"name", "scenarios"}:
        raise ScenarioError(f"{path}: [study] must hold name and scenarios, got {study!r}")
    if set(raw) - {"study"}:
        raise ScenarioError(f"{path}: unknown table(s) {', '.join(sorted(set(raw) - {'study'}))}; allowed: study")
    files = study.get("scenarios")
    if not isinstance(files, list) or not files or not all(isinstance(f, str) and f for f in files):
        raise ScenarioError(f"{path}: [study] scenarios = {files!r} is not allowed: must be a non-empty list of file names")
    name = study.get("name", path.stem)
    problem = safe_name(name)
    if problem:
        raise ScenarioError(f"{path}: [study] name = {name!r} is not allowed: it {problem}; {NAME_RULE}")
    return name, [load(path.parent / f) for f in files]


__all__ = ["RunOutcome", "ScenarioOutcome", "run_into_folders", "load_study", "default_out",
           "RecordingError"]
