"""`run`, `study` and the bare command: scenarios into an output folder, then what to read.

Before anything runs: every file is validated, the output folder is checked (a folder that
already holds one of the scenarios is refused: choose another --out; one that cannot be made
is refused naming the path). Then a line per run, the tables, and where the full report is.

Folders: one scenario (`run NAME`) is written into the output folder itself, a scenario of one
run (a closed loop) with that run's files right there, and one of several runs with a folder per
run (a case, a sweep variant); a study, or several scenarios, gets a folder per scenario, each
holding a folder per run (runner.folders).

Printed tables: a study (or several scenarios) prints one headline table (paper, closed form,
simulated, in under 100 columns); one scenario prints its table, a sweep as one table with a
column per value; each controller design once. `--verbose` prints every table in full.
"""

from __future__ import annotations

from pathlib import Path
from typing import cast

from ..controllers import make_design, natural_frequencies, observer_poles, regulator_poles
from ..recording import RecordingError
from ..recording.live import LiveError
from ..reports import comparison as report
from ..reports.folder import load_scenario, write_study_index, write_study_report
from ..reports.headline import headline_rows, headline_table
from ..rundir.lock import FolderRefused, claim
from ..rundir.preflight import default_out
from ..rundir.summary import SUMMARY_NAME
from ..runner.folders import planned_seconds, run_into_folders
from ..sim import interrupts as signals
from .console import EXIT_PIPE, Console, PipeClosed, guard

def start_live(live, console: Console) -> tuple[str | None, bool]:
    """Start the viewer or server of a recording.live.LiveRequest (None: nothing to start);
    returns (the address the runs stream to, or None; True if it could not be started, said)."""
    if live is None:
        return None, False

    try:
        target = live.start()
    except LiveError as exc:
        console.error(str(exc))
        return None, True
    console.info(target.describe())
    return target.url, False


def execute(name: str, scenarios, out: Path | None, record: bool, console: Console, study: bool = False,
            live=None, alone: bool = True) -> int:
    """Run the scenarios into `out` (default logs/<date-time>-<name>); return the exit code.
    `live`: a recording.live.LiveRequest, started after the folder is checked and before
    anything runs (exit 2 if it cannot be used); every run's Rerun recording streams to it.
    One scenario of a `run` goes into `out` itself, unless not `alone` (sweeps share `out`)."""

    out = out or default_out(name)
    own = alone and not study and len(scenarios) == 1  # one scenario: its files in `out` itself
    try:
        lock = claim(out, [] if own else [sc.name for sc in scenarios], f"run {name}", own=own)
    except FolderRefused as exc:
        console.error(str(exc))
        return 2
    try:
        return _execute(name, scenarios, out, record, console, study, live, own)
    finally:
        lock.release()


def say_notes(scenarios, console: Console) -> None:
    """Each scenario's notes (config.scenario.Scenario.notes: a friction starting after the end), as warnings."""
    for sc in scenarios:
        for note in sc.notes:
            console.warning(f"{sc.name}: {note}")


def _execute(name: str, scenarios, out: Path, record: bool, console: Console, study: bool, live, own: bool) -> int:
    say_notes(scenarios, console)
    live_url, no_live = start_live(live, console)
    if no_live:
        return 2
    total = sum(planned_seconds(sc) for sc in scenarios)
    n_runs = sum(len(sc.variants()) * (len(sc.cases) if sc.kind == "constant-speed" else 1) for sc in scenarios)
    console.info(f"{name}: {len(scenarios)} scenario{'s' * (len(scenarios) != 1)}, {n_runs} run{'s' * (n_runs != 1)}, "
                 f"{total:.1f} s simulated; writing to {out}")
    several = study or len(scenarios) > 1
    outcomes: list = []
    code = _run_all(name, scenarios, out, record, console, live_url, several, total, outcomes, own)
    if code is not None:
        return code
    try:
        _print_results(name, outcomes, out, console, several)
        failed = False
        for o in outcomes:
            for r in o.runs:
                if r.as_expected:
                    continue
                failed = True
                ended = "" if r.complete else f", ended early: {str(r.reason).splitlines()[0]}"
                label = o.scenario.name if r.name == o.scenario.name else f"{o.scenario.name}/{r.name}"
                console.error(f"{label}: verdict {r.verdict}, expected {o.scenario.expected}"
                              f"{ended} (see {cast(Path, r.dir) / SUMMARY_NAME})")
    except PipeClosed:
        return EXIT_PIPE
    return 1 if failed else 0


def _run_all(name: str, scenarios, out: Path, record: bool, console: Console, live_url: str | None, several: bool,
             total: float, outcomes: list, own: bool = False) -> int | None:
    """Run the scenarios into `out`, appending their outcomes; None when every run ended, else the
    exit code: 1 for a folder or file that could not be written once a run had started (a full
    disk: 2 means nothing was simulated), 2 before; 128 + n for a signal; 141 a closed pipe."""
    progress = console.progress(name, total if several else None)
    code = None
    try:
        for sc in scenarios:
            outcomes.append(run_into_folders(sc, out, record=record, log=console.log, progress=progress, live=live_url,
                                             own_folder=own))
    except RecordingError as exc:
        code = 1 if progress.runs_started else 2
        progress.close()
        console.error(f"{exc}" + (f"; the runs so far are in {out}" if progress.runs_started else ""))
    except KeyboardInterrupt as exc:  # Ctrl-C, SIGTERM, SIGHUP: the interrupted run's files are written
        code = signals.exit_code(exc)
        progress.close()
        console.error(f"{signals.describe(exc)}; the runs so far are in {out}")
    except PipeClosed:
        code = EXIT_PIPE
    finally:
        progress.close()
        done = [sc.name for sc in scenarios if (out / sc.name / SUMMARY_NAME).is_file()]
        if several and done:
            try:
                write_study_index(out, name, done)
                write_study_report(out)
            except RecordingError as exc:  # the study's own files, after its runs: the disk filled up
                console.error(f"{exc}; the runs are in {out}")
                code = code or 1
    return code


def _views(outcomes):
    return [load_scenario(o.dir) for o in outcomes if o.runs]


def _print_results(name: str, outcomes, out: Path, console: Console, several: bool) -> None:
    views = _views(outcomes)
    console.document(json_document(name, out, views))
    if console.level == "verbose":
        for v in views:
            console.detail("\n" + _title(v))
            console.detail(report.text_table(v.rows()))
    elif several:
        rows = [r for v in views for r in headline_rows(v)]
        if rows:
            console.result("\n" + headline_table(rows))
    else:
        for v in views:
            console.result("\n" + _title(v))
            console.result(scenario_table(v))
    designs = sorted({d for v in views for d in v.designs})
    if designs and console.level != "verbose":
        console.result("\n" + "\n".join(design_line(*d) for d in designs))
    target = out / "report.md" if several else (views[0].dir / "report.md" if views else out)
    runs = [r for o in outcomes for r in o.runs]
    expected = sum(r.as_expected for r in runs)
    console.result("")
    console.final(f"{expected} of {len(runs)} run{'s' * (len(runs) != 1)} as expected; full report: {target} "
                  f"(and report.html beside it); results in {out}")


def _title(view) -> str:
    desc = view.resolved.get("description")
    return f"{view.name}: {desc}" if desc else view.name


def json_document(name: str, out: Path, views) -> dict:
    """The --json document: every run's summary.json as written, by scenario."""
    return {"name": name, "out": str(out),
            "scenarios": [{"name": v.name, "dir": str(v.dir), "report": str(v.dir / "report.md"),
                           "runs": {r.label: dict(r.summary, dir=str(r.dir)) for r in v.runs}} for v in views]}


def scenario_table(view) -> str:
    """One scenario's table for the terminal: a sweep as one table with a column per value."""
    if not view.swept or len(view.sections) < 2:
        return report.text_table([r for s in view.sections for r in s.rows])
    labels: list[tuple[str, str]] = []
    values: dict[str, dict[str, report.Row]] = {}
    for s in view.sections:
        values[s.title] = {r[0]: r for r in s.rows}
        for r in s.rows:
            if (r[0], r[1]) not in labels:
                labels.append((r[0], r[1]))
    titles = [s.title for s in view.sections]
    body = [[lab, unit] + [report.fmt(values[t][lab][2]) if lab in values[t] else "-" for t in titles]
            for lab, unit in labels]
    return report.grid_table(["quantity (simulated)", "unit", *titles], body)


def design_line(T_P: float, T_R: float) -> str:
    """A controller design on three lines: gains and observer coefficients, then the poles."""

    d = make_design(T_P, T_R)
    reg = "; ".join(f"w_n {w:.4g} rad/s, zeta {z:.3f}" for w, z in natural_frequencies(regulator_poles(d)))
    obs = "; ".join(f"w_n {w:.4g} rad/s, zeta {z:.3f}" for w, z in natural_frequencies(observer_poles(d)))
    return (f"design T_P = {T_P:g} s, T_R = {T_R:g} s: g1 = {d.g1:.5g}, g2 = {d.g2:.5g}; "
            f"k1..k3 = {d.K[0]:.5g}, {d.K[1]:.5g}, {d.K[2]:.5g}\n"
            f"  regulator poles: {reg}\n  observer poles: {obs}")


__all__ = ["execute", "guard", "headline_rows", "headline_table", "scenario_table", "json_document",
           "design_line"]
