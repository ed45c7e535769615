"""`scotch-yoke optimize [STUDY]`: a design optimised by differential evolution (studies.optimize),
each generation one batched sweep, into one output folder.

The study file is read and every field checked first (config.optimize_spec), the base's models at
the decision's ends compiled (runner.preflight): bad input exits 2 naming the file, table and
field, with nothing written. Then the folder's lock is taken (rundir.lock), and every generation
prints one line (best and mean objective, the population's spread) and rewrites the table of
every evaluation so far (evaluations.parquet, .csv). At the end: convergence.png (pareto.png for
two objectives), summary.json, report.md, and the best design run again at each operating point
as normal recorded runs under best/<point>/ (runner.folders), which `scotch-yoke view` and
`report` take. A signal stops it after writing what finished: the table of the evaluations so
far, the plots, summary.json saying it was interrupted; exit 128 + the signal number.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from ..config.changes import with_changes
from ..config.files import resolve, shown
from ..config.optimize_spec import OptimizeSpec, load_spec, members
from ..config.scenario import ScenarioError
from ..errors import RecordingError
from ..rundir.lock import FolderRefused, claim
from ..rundir.preflight import default_out
from ..runner.folders import run_into_folders
from ..runner.preflight import check_runnable
from ..sim import interrupts as signals
from ..studies import optimize_report as files
from ..studies.optimize import Generation, Optimization
from .console import Console

BEST = "best"


def run(args: argparse.Namespace, console: Console) -> int:
    """Check, optimise, write; the exit code (cli.options.OPTIMIZE)."""
    try:
        spec = load_spec(resolve(args.study, "optimize"), args.settings)
        if args.threads < 0:
            raise ScenarioError(f"--threads {args.threads!r} is not allowed: must be >= 0 (0: all CPUs)")
        check_runnable(_corners(spec))  # the models compile, the memory fits: before anything is written
    except ScenarioError as exc:
        console.error(str(exc))
        return 2
    out = getattr(args, "out", None) or default_out(spec.name)
    command = canonical(args, spec)
    try:
        lock = claim(out, [], command, own=True)
    except FolderRefused as exc:
        console.error(str(exc))
        return 2
    try:
        return _optimize(spec, out, command, args, console)
    finally:
        lock.release()


def canonical(args: argparse.Namespace, spec: OptimizeSpec) -> str:
    """The command that reproduces this optimisation."""
    sets = "".join(f" --set {s}" for s in args.settings)
    return f"scotch-yoke optimize {args.study}{sets}" + (" --no-record" if args.no_record else "")


def _corners(spec: OptimizeSpec) -> list:
    """The scenarios of every operating point with the decision fields at their low and high ends."""
    ends = [spec.design([d.bounds[e] for d in spec.decisions]) for e in (0, 1)]
    return [with_changes(spec.base, {**design, **p.changes}) for design in ends for p in spec.points]


def _optimize(spec: OptimizeSpec, out: Path, command: str, args: argparse.Namespace, console: Console) -> int:
    n, points = members(spec), len(spec.points)
    runs = spec.optimizer.front_points if len(spec.objectives) == 2 else 1
    console.info(f"{spec.name}: {n} designs a generation x {points} operating point{'s' * (points != 1)} of "
                 f"{shown(spec.base.source)}, one batched sweep a generation, at most {spec.optimizer.maxiter + 1} "
                 f"generations{f' in each of {runs} runs (a Pareto scan)' if runs > 1 else ''}; writing to {out}")
    progress = console.progress(spec.name, None)
    opt = Optimization(spec, args.threads, on_evaluated=lambda o: _checkpoint(o, out),
                       on_generation=lambda g: _say(g, spec, console), progress=progress)
    start = time.monotonic()
    ended, code = None, 0
    try:
        opt.run()
    except KeyboardInterrupt as exc:  # Ctrl-C, SIGTERM, SIGHUP: what finished is written below
        ended, code = signals.describe(exc), signals.exit_code(exc)
    except (RecordingError, OSError) as exc:  # the checkpoint could not be written
        ended, code = f"stopped: {exc}", 1
    finally:
        progress.close()
    wall = time.monotonic() - start
    try:
        with signals.deferred_interrupts():
            data = _write(opt, out, command, wall, ended)
    except (RecordingError, OSError) as exc:
        console.error(f"{spec.name}: could not write its table, plots and report into {out}: {exc}")
        return code or 1
    if ended is not None:
        console.error(f"{spec.name}: {ended}; {len(opt.evaluations)} evaluations kept in {out / 'evaluations.parquet'} "
                      f"and evaluations.csv; summary.json says so")
        return code
    return _finish(opt, out, command, wall, data, args, console)


def _checkpoint(opt: Optimization, out: Path) -> None:
    """The table of every evaluation so far, rewritten after each batch (atomically)."""
    with signals.deferred_interrupts():
        files.write_evaluations(opt, out)


def _say(g: Generation, spec: OptimizeSpec, console: Console) -> None:
    goal = spec.objectives[0]
    run = f"run {g.run} " if len(spec.objectives) == 2 else ""
    console.info(f"{run}generation {g.generation}: best {_n(g.best)} {goal.unit}, population mean {_n(g.mean)} "
                 f"{goal.unit} ({g.feasible} of {g.members} feasible), spread {g.spread:.2g} of the range; "
                 f"{g.evaluations} evaluations")


def _n(v: float) -> str:
    return "-" if math.isnan(v) else f"{v:.6g}"


def _write(opt: Optimization, out: Path, command: str, wall: float, ended: str | None,
           best_runs: tuple[str, ...] = ()) -> dict:
    """The table, plots, summary.json and report.md of what finished; summary.json's content."""
    opt.mark_front()
    files.write_evaluations(opt, out)
    plots = [p for p in (files.convergence_plot(opt, out), files.pareto_plot(opt, out)) if p is not None]
    data = files.summary(opt, wall, command, ended, best_runs)
    files.write_summary(out, data)
    files.write_report(out, files.report(opt, data, plots))
    return data


def _finish(opt: Optimization, out: Path, command: str, wall: float, data: dict, args: argparse.Namespace,
            console: Console) -> int:
    """Record the best design's runs, write the summary again with them, say the answer."""
    spec, best = opt.spec, opt.best
    recorded: tuple[str, ...] = ()
    bad = 0
    if best is not None:
        try:
            recorded, bad = _record_best(opt, out, not args.no_record, console)
        except KeyboardInterrupt as exc:
            console.error(f"{spec.name}: {signals.describe(exc)} while running the best design; the optimisation's "
                          f"files are written in {out}")
            return signals.exit_code(exc)
        except (RecordingError, OSError) as exc:
            console.error(f"{spec.name}: the best design's runs could not be written into {out / BEST}: {exc}")
            return 1
        with signals.deferred_interrupts():
            data = _write(opt, out, command, wall, None, recorded)
    for r in opt.runs:
        (console.result if r.converged else console.warning)(f"{spec.name} run {r.run}: {r.why}")
    console.document({"out": str(out), "name": spec.name, "converged": data["converged"], "why": data["why"],
                      "best": data["best"], "evaluations": data["evaluations"], "generations": data["generations"],
                      "pareto_front": data["pareto_front"], "best_runs": list(recorded),
                      "files": sorted(p.relative_to(out).as_posix() for p in out.rglob("*")
                                      if p.is_file() and not p.name.startswith("."))})
    console.final(_answer(opt, data, out, wall))
    return 0 if data["converged"] and best is not None and not bad else 1


def _record_best(opt: Optimization, out: Path, record: bool, console: Console) -> tuple[tuple[str, ...], int]:
    """The best design at each operating point as a normal run under best/<point>/; (their
    folders relative to `out`, how many runs did not get their expected verdict)."""
    spec, best = opt.spec, opt.best
    assert best is not None
    folders, bad = [], 0
    progress = console.progress(spec.name, None)
    try:
        for p in spec.points:
            s = with_changes(spec.base, {**best.design, **p.changes, "scenario.name": p.name})
            outcome = run_into_folders(s, out / BEST / p.name, record=record, log=console.detail, progress=progress,
                                       own_folder=True)
            folders.append(f"{BEST}/{p.name}")
            bad += sum(not r.as_expected for r in outcome.runs)
            console.info(f"{spec.name}: the best design at {p.name} recorded in {out / BEST / p.name}, verdict "
                         + ", ".join(str(r.verdict) for r in outcome.runs))
    finally:
        progress.close()
    return tuple(folders), bad


def _answer(opt: Optimization, data: dict, out: Path, wall: float) -> str:
    spec, best = opt.spec, opt.best
    if best is None:
        return f"{spec.name}: no feasible design in {data['evaluations']} evaluations ({wall:.1f} s); table {out / files.TABLE}.parquet"
    values = ", ".join(f"{k} = {v:.6g} {d.unit}" if isinstance(v, float) else f"{k} = {v!r}"
                       for d, (k, v) in zip(spec.decisions, best.design.items()))
    goal = spec.objectives[0]
    front = f", a Pareto front of {len(data['pareto_front'])} designs" if data["pareto_front"] is not None else ""
    return (f"{spec.name}: {values}; {goal.column} = {_n(best.objectives[0])} {goal.unit}{front}; "
            f"{data['evaluations']} evaluations, {data['generations']} generations, {wall:.1f} s; "
            f"{'converged' if data['converged'] else 'NOT converged'}; table {out / files.TABLE}.parquet")


__all__ = ["canonical", "run"]
