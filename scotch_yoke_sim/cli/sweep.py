"""`run SWEEP.toml` (batched here), `--workers N` or `--scheduler ADDRESS`: a sweep into one table.

The sweep's variants run through the batched runner (scotch_yoke_sim.runner.sweep: mujoco.batch, the
step kernel, the controller over N variants), here or on a Dask cluster in chunks
(scotch_yoke_sim.runner.distributed); nothing is written on the workers. The client keeps each
finished batch's or chunk's rows as they come (runner.sweep_folder: out/<scenario>/<scenario>.rows/),
and writes, under out/<scenario>/, `<scenario>.parquet` and `.csv` (one row per variant: its varied
values, verdict, how it ended, every figure, the chunk and the worker it ran on), the sweep's
plots (PNG, one per main figure) and report.md / report.html (reports.sweep_report: what is
printed at the end, the plots, the recorded variants), then runs the variants chosen with
--record-variants again as single runs with their recordings. The exit code follows the verdicts as for any run: 1 when a variant's verdict is not
the expected one. A sweep that ends early (a signal: 130, 143, 129; a fault, a full disk, memory:
1) keeps its finished rows in `<scenario>.partial.parquet` and `.csv`, says how many, and
`run SWEEP.toml --resume out/<scenario>` runs only the missing variants. The output folder is
locked for the command's life (rundir.lock): a second command on it exits 2 naming the holder.
"""

from __future__ import annotations

from pathlib import Path

from ..config.limits import MAX_RUNS_PER_COMMAND
from ..config.scenario import ScenarioError
from ..errors import RecordingError
from ..rundir.lock import FolderRefused, claim
from ..rundir.run_folder import check_path_name
from ..runner.distributed import VersionMismatch, run_distributed
from ..runner.folders import planned_seconds, run_into_folders
from ..runner.sweep import run_batch
from ..runner.sweep_folder import CheckpointedSweep, ResumeError
from ..reports.folder import ReportError
from ..reports.sweep_report import write_sweep_report
from ..reports.sweep_summary import summary_table, variants_text, verdict_line
from ..sim import interrupts as signals
from .console import Console
from .execute import start_live


def chosen_variants(sweeps, spec: str | None) -> dict[str, list[str]]:
    """The variants `--record-variants SPEC` names, per sweep: {sweep name: [variant names]}.

    SPEC: "all", or comma-separated variant names or 0-based indices into each sweep's variants
    (an index applies to every sweep; a name to the sweep that has it). Raises ScenarioError
    naming what is not a variant, and what is allowed."""

    if spec is None:
        return {}
    items = [x.strip() for x in spec.split(",")]
    if spec.strip() == "" or any(x == "" for x in items):
        raise ScenarioError(f"--record-variants {spec!r}: give 'all', or variant names or 0-based indices "
                            "separated by commas")
    chosen: dict[str, list[str]] = {}
    for s in sweeps:
        names = [n for n, _ in s.variants()]
        if items == ["all"]:
            chosen[s.name] = names
            continue
        pick = set()
        for x in items:
            if x.isdigit() and x not in names:
                if int(x) >= len(names):
                    raise ScenarioError(f"--record-variants: index {x} is not a variant of {s.source}: it has "
                                        f"{len(names)} (0 to {len(names) - 1})")
                pick.add(names[int(x)])
            elif x in names:
                pick.add(x)
            elif not any(x in [n for n, _ in o.variants()] for o in sweeps):
                shown = ", ".join(names[:5]) + (", ..." if len(names) > 5 else "")
                raise ScenarioError(f"--record-variants: {x!r} is not a variant of {s.source} (its variants: {shown}; "
                                    "or give 0-based indices, or 'all')")
        chosen[s.name] = [n for n in names if n in pick]

    total = sum(len(v) for v in chosen.values())
    if total > MAX_RUNS_PER_COMMAND:  # each is a recorded single run (constant speed: its cases too)
        raise ScenarioError(f"--record-variants {spec!r}: {total} variants to record, more than "
                            f"{MAX_RUNS_PER_COMMAND}: choose fewer; the table "
                            "holds every variant's figures without recording them")
    return chosen


def command(scenarios, out: Path, console: Console, *, workers: int | None, scheduler: str | None,
            chunk_size: int, threads: int = 0, record: dict[str, list[str]] | None = None, live=None,
            resume: bool = False) -> int:
    """Each sweep through the batched runner (scotch_yoke_sim.runner.sweep): on Dask when `workers` or
    `scheduler` is given, else here on `threads` threads (0: all CPUs), its rows checkpointed as
    they finish (runner.sweep_folder); `resume`: continue the unfinished sweep in out/<name> (one
    sweep). `record`: {sweep name: variant names} to run again as single runs with recordings,
    under out/<sweep>/<variant>/ (the same step kernel: their figures equal their rows'), streamed
    to `live` (a recording.live target) too when given. The output folder is this command's
    (rundir.lock) until it returns."""
    try:
        lock = claim(out, [] if resume else [s.name for s in scenarios], "run " + " ".join(s.name for s in scenarios))
    except FolderRefused as exc:
        console.error(str(exc))
        return 2
    try:
        return _sweeps(scenarios, out, console, workers, scheduler, chunk_size, threads, record or {}, live, resume)
    finally:
        lock.release()


def _sweeps(scenarios, out, console, workers, scheduler, chunk_size, threads, record, live, resume) -> int:
    live_url, no_live = start_live(live if any(record.values()) else None, console)  # only recorded variants stream
    if no_live:
        return 2
    failed = 0
    done: list[dict] = []  # the --json document's sweeps
    for s in scenarios:
        check_path_name(s.name, "scenario name")
        try:
            sweep = CheckpointedSweep(s, out, resume=resume)
        except (ResumeError, RecordingError) as exc:
            console.error(str(exc))
            return 2
        ended = _run_sweep(sweep, console, workers, scheduler, chunk_size, threads)
        if ended is not None:
            return ended
        try:
            with signals.deferred_interrupts():
                parquet, csv = sweep.finish()
        except RecordingError as exc:
            console.error(f"{s.name}: every variant ran, but its table could not be written: {exc}; the rows are kept "
                          f"in {sweep.rows_dir}: resume with --resume {sweep.folder} once there is room")
            return 1
        table = sweep.rows()
        bad = [r for r in table if r.verdict != s.expected]
        failed += len(bad)
        for r in bad:
            console.warning(f"{s.name}/{r.name}: verdict {r.verdict}, expected {s.expected}")
        console.result(f"{s.name}, its variants:\n{variants_text(table, s.kind)}")
        console.result(f"{s.name}, the extremes over its {len(table)} variants:\n{summary_table(table)}")
        done.append({"name": s.name, "dir": str(sweep.folder), "table": str(parquet), "csv": str(csv),
                     "report": str(sweep.folder / "report.md"), "expected": s.expected, "variants": len(table),
                     "as_expected": len(table) - len(bad), "verdicts": {r.name: r.verdict for r in table}})
        if record.get(s.name):
            _record(s, record[s.name], out, console, live_url)
            try:  # the report again, with the recorded variants' results
                with signals.deferred_interrupts():
                    write_sweep_report(sweep.folder)
            except (RecordingError, ReportError) as exc:
                console.error(f"{s.name}: its report could not be written again with the recorded variants: {exc}")
                return 1
        console.info(f"{s.name}: report {sweep.folder / 'report.md'} (and report.html beside it)")
        console.final(f"{s.name}: {verdict_line(table, s.expected)}; table {parquet} and {csv.name}")
    console.document({"out": str(out), "sweeps": done})
    return 1 if failed else 0


def _run_sweep(sweep: CheckpointedSweep, console: Console, workers, scheduler, chunk_size, threads) -> int | None:
    """Run the sweep's missing variants, keeping rows as they finish; None when all ran, else the
    exit code after saying how it ended and what was kept (2: nothing ran on Dask)."""
    s, todo = sweep.scenario, sweep.todo
    seconds = planned_seconds(s) * len(todo) / max(1, len(sweep.variants))
    kept = f" ({sweep.kept} kept from before)" if sweep.kept else ""
    progress = console.progress(s.name, None)
    progress.start(f"{s.name}: {len(todo)} variants", seconds)
    try:
        if workers is None and scheduler is None:
            console.info(f"{s.name}: {len(todo)} variants{kept}, {seconds:.4g} s simulated, batched here; "
                         f"writing to {sweep.folder}")
            run_batch(todo, nthread=threads, progress=lambda t: progress.update(t, seconds), on_rows=sweep.add)
        else:
            console.info(f"{s.name}: {len(todo)} variants{kept} in chunks of {chunk_size} on "
                         f"{f'{workers} local worker processes' if workers else scheduler}; writing to {sweep.folder}")
            if _on_dask(s.name, todo, chunk_size, workers, scheduler, console, sweep.add,
                        lambda done, total: progress.update(seconds * done / total, seconds)) is None:
                return 2
    except KeyboardInterrupt as exc:  # Ctrl-C, SIGTERM, SIGHUP
        progress.close()
        _say_kept(sweep, console, signals.describe(exc))
        return signals.exit_code(exc)
    except Exception as exc:  # a full disk, no memory left, a failed worker: what finished is kept
        progress.close()
        _say_kept(sweep, console, f"stopped by {type(exc).__name__}: {exc}")
        return 1
    finally:
        progress.close()
    return None


def _say_kept(sweep: CheckpointedSweep, console: Console, how: str) -> None:
    """Keep the finished rows as the partial table and say so, with the command that resumes."""
    with signals.deferred_interrupts():
        partial = sweep.keep_partial()
    n = len(sweep.variants)
    where = f" in {partial}" if partial else (f" in {sweep.rows_dir}" if sweep.kept else "")
    console.error(f"{sweep.name}: {how}; {sweep.kept} of {n} variants finished and kept{where}; run the missing "
                  f"{n - sweep.kept} with: scotch-yoke run {sweep.scenario.source} --resume {sweep.folder}")


def _record(s, names: list[str], out: Path, console: Console, live_url) -> None:
    chosen = s.only(names)
    n = len(chosen.variants())
    console.info(f"{s.name}: recording {n} variant{'s' * (n != 1)} as single runs")
    progress = console.progress(s.name, None)
    try:
        outcome = run_into_folders(chosen, out, record=True, log=console.log, progress=progress, live=live_url)
    finally:
        progress.close()
    for run in outcome.runs:
        console.result(f"{s.name}/{run.name}: recorded in {run.dir}, verdict {run.verdict}")


def _on_dask(name, variants, chunk_size, workers, scheduler, console, on_rows, on_chunk):
    """The rows of a sweep on Dask; None once a VersionMismatch is said (nothing ran: the
    cluster's workers are not this installation, the command exits 2)."""
    try:
        return run_distributed(variants, chunk_size=chunk_size, workers=workers, scheduler=scheduler,
                               on_chunk=on_chunk, log=console.info, on_rows=on_rows)
    except VersionMismatch as exc:
        console.error(f"{name}: {exc}")
        return None
