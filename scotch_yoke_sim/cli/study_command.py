"""`scotch-yoke <study>`: any registered study (studies.registry) as a command.

Its plan is made from the options first (every option checked, nothing written: bad input exits
2 naming the option), and again once the output folder's lock is taken (rundir.lock: a second
command on the folder exits 2 naming the holder); then its runs are simulated under a progress bar, its files written, its
lines printed, and the exit code is 0 when every check holds, 1 when one does not or when its
files cannot be written (the error says where and why, no traceback)."""

from __future__ import annotations

import argparse
import importlib
import time

from ..config.scenario import ScenarioError
from ..model.params import ParameterError
from ..errors import RecordingError
from ..rundir.lock import FolderRefused, OutputLock
from ..studies.inputs import InputError
from ..studies.registry import StudyType
from .console import Console


def run(study: StudyType, args: argparse.Namespace, console: Console) -> int:
    """Plan, simulate and write the study; its exit code."""
    try:
        plan = importlib.import_module(study.module).plan(args)
    except (ScenarioError, ParameterError, InputError) as exc:
        console.error(str(exc))
        return 2
    try:  # the folder is this command's from here (rundir.lock); checked again under the lock
        lock = OutputLock(plan.out, study.name)
        lock.acquire()
    except FolderRefused as exc:
        console.error(str(exc))
        return 2
    args.out = plan.out  # the folder just locked (a default one is named once)
    try:
        plan = importlib.import_module(study.module).plan(args)
    except (ScenarioError, ParameterError, InputError) as exc:
        lock.release()
        console.error(str(exc))
        return 2
    try:
        return _simulate_and_write(study, plan, console)
    finally:
        lock.release()


def _simulate_and_write(study: StudyType, plan, console: Console) -> int:
    console.info(plan.describe())
    seconds = plan.seconds
    progress = console.progress(plan.name, None)
    progress.start(plan.name, seconds)
    start = time.monotonic()
    try:
        result = plan.simulate(lambda t: progress.update(t, seconds))
    finally:
        progress.close()
    try:
        outcome = plan.write(result, time.monotonic() - start)
    except (OSError, RecordingError) as exc:  # simulated, but its folder cannot take the files
        console.error(f"{study.name}: could not write its table, plots and report into {plan.out}: {exc}")
        return 1
    results = [i for i, (level, _) in enumerate(outcome.lines) if level == "result"]
    last = results[-1] if results else None  # the final line: the study's last result (its count)
    for i, (level, text) in enumerate(outcome.lines):
        if i == last:
            continue
        {"result": console.result, "warning": console.warning, "error": console.error}[level](text)
    console.document({"study": study.name, "out": str(plan.out), "passed": outcome.ok,
                      "messages": [{"level": level, "text": text} for level, text in outcome.lines],
                      "files": sorted(p.relative_to(plan.out).as_posix() for p in plan.out.rglob("*")
                                      if p.is_file() and not p.name.startswith("."))})
    if last is not None:
        console.final(outcome.lines[last][1])
    return 0 if outcome.ok else 1


__all__ = ["run"]
