"""`scotch-yoke run SCENARIO...`: scenario files or shipped scenarios by name into one folder; a
scenario with a [sweep] batched (here, or on Dask with --workers / --scheduler) into one table."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..config.changes import apply_settings
from ..config.files import resolve
from ..config.scenario import ScenarioError, check_command, load
from ..runner.distributed import DaskMissing, SchedulerError, check_scheduler, require_dask
from ..runner.preflight import check_runnable
from ..rundir.preflight import default_out
from . import sweep
from .console import Console
from .execute import execute, say_notes
from .options import live_request


def run(args: argparse.Namespace, console: Console) -> int:
    live, code = live_request(args, console)
    if code:
        return code
    if not args.one_by_one:
        return _run_batched(args, console, live)
    if args.resume is not None:
        console.error("--resume continues a batched sweep's table: it goes without --one-by-one")
        return 2
    if args.record_variants is not None:
        console.error("--record-variants chooses variants of a batched sweep; with --one-by-one every "
                      "variant is recorded already (or none, with --no-record)")
        return 2
    no_record = getattr(args, "no_record", False)
    try:
        scenarios = [changed(load(resolve(f, "scenario")), args) for f in args.files]  # every file checked first
        check_command(scenarios, record=not no_record)  # folders, run count, disk: before anything runs
        check_runnable(scenarios)  # the models compile, the memory fits
    except ScenarioError as exc:
        console.error(str(exc))
        return 2
    name = scenarios[0].name if len(scenarios) == 1 else "scenarios"
    return execute(name, scenarios, getattr(args, "out", None), not no_record, console, live=live)


def changed(scenario, args: argparse.Namespace):
    """The scenario with the command's --set and --duration applied (config.changes)."""
    return apply_settings(scenario, args.settings, args.duration)


def _run_batched(args, console, live=None) -> int:
    """`run FILES`: a scenario with a [sweep] through the batched path (here, or on Dask with
    --workers / --scheduler) into one table, the others as single runs; all into one folder."""
    if args.workers is not None and args.workers < 1 or args.chunk_size < 1 or args.threads < 0:
        console.error("--workers and --chunk-size must be at least 1, --threads at least 0")
        return 2
    if args.workers is not None or args.scheduler is not None:
        try:
            require_dask()  # Dask is optional: refused here, before anything is loaded or written
        except DaskMissing as exc:
            console.error(f"--{'workers' if args.workers is not None else 'scheduler'}: {exc}")
            return 2
    no_record = getattr(args, "no_record", False)
    try:
        scenarios = [changed(load(resolve(f, "scenario"), batched=True), args) for f in args.files]
        check_command(scenarios, record=False, batched=True)  # distinct names across all of them
        check_runnable(scenarios)  # the models compile, the memory fits
        singles = [s for s in scenarios if s.sweep is None]
        sweeps = [s for s in scenarios if s.sweep is not None]
        if singles and (args.batched or args.workers is not None or args.scheduler is not None):
            raise ScenarioError(f"{', '.join(s.source for s in singles)}: --batched, --workers and --scheduler run "
                                "sweeps; this file has no [sweep]")
        if no_record and args.record_variants is not None:
            raise ScenarioError("--record-variants with --no-record: the chosen variants would not be recorded")
        recorded = sweep.chosen_variants(sweeps, args.record_variants)
        if live is not None and sweeps and not any(recorded.values()):
            raise ScenarioError("--live and --connect stream recorded runs; a sweep's variants go into its table "
                                "unrecorded: choose some with --record-variants, or run --one-by-one")
        check_command(singles + [s.only(recorded[s.name]) for s in sweeps if recorded.get(s.name)], record=not no_record)
    except ScenarioError as exc:
        console.error(str(exc))
        return 2
    if args.trust_scheduler and args.scheduler is None:
        console.error("--trust-scheduler goes with --scheduler (a cluster on another machine)")
        return 2
    if args.scheduler is not None:
        try:  # the address's form, trust, and a scheduler that answers: before anything is written
            check_scheduler(args.scheduler, trust=args.trust_scheduler)
        except SchedulerError as exc:
            console.error(str(exc))
            return 2
    name = scenarios[0].name if len(scenarios) == 1 else ("sweeps" if not singles else "scenarios")
    out = getattr(args, "out", None) or default_out(name)
    if args.resume is not None:
        why = _resume_problem(args, scenarios, sweeps)
        if why:
            console.error(why)
            return 2
        out = args.resume.parent
    code = 0
    say_notes(sweeps, console)  # the single runs' are said by execute
    if singles:
        code = execute(name, singles, out, not no_record, console, live=live, alone=not sweeps)
        if code not in (0, 1):  # refused, interrupted, a full disk: the sweeps do not start
            return code
    if sweeps:
        code = max(code, sweep.command(sweeps, out, console, workers=args.workers, scheduler=args.scheduler,
                                       chunk_size=args.chunk_size, threads=args.threads, record=recorded, live=live,
                                       resume=args.resume is not None))
    return code


def _resume_problem(args, scenarios, sweeps) -> str | None:
    """Why `--resume FOLDER` cannot go with these files and options, or None."""
    if args.one_by_one or args.record_variants is not None:
        return "--resume continues a batched sweep's table: it goes without --one-by-one and --record-variants"
    if len(scenarios) != 1 or len(sweeps) != 1:
        return "--resume continues one sweep: give the one scenario file (with a [sweep]) it was started with"
    folder, s = args.resume, sweeps[0]
    if folder.name != s.name:
        return (f"--resume {folder}: a sweep of {s.source} is in a folder named {s.name} (OUT/{s.name}), "
                f"not {folder.name}")
    out = getattr(args, "out", None)
    if out is not None and Path(out) != folder.parent:
        return f"--resume {folder} writes into {folder.parent}: leave --out out, or give --out {folder.parent}"
    if not folder.is_dir():
        return f"--resume {folder}: no such folder"
    return None
