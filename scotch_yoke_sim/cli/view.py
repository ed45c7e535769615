"""`scotch-yoke view RUN_DIR`: open a run folder's run.rrd in the Rerun viewer; given a folder
above runs (the folder a command printed, a scenario's, a study's), the one run inside, or the
list of them to choose from. `--no-spawn` finds the recording and says how to open it, starting
nothing (a machine without a display, a test)."""

from __future__ import annotations

import argparse
import io

from ..recording.rrd_segments import segments_folder
from ..recording.viewer import EXIT_MISSING, EXIT_OK, view
from ..rundir.find import folders_below, listing
from ..rundir.run_folder import RRD_NAME
from .console import Console

OUTCOMES = {0: "started", 1: "no display", 2: "no recording", 3: "failed"}
"""The --json document's `viewer` by exit code (recording.viewer's EXIT_*)."""


def _recorded(folder) -> bool:
    return (folder / RRD_NAME).is_file() or segments_folder(folder / RRD_NAME).is_dir()


def run(args: argparse.Namespace, console: Console) -> int:
    target = args.run_dir
    if target.is_dir() and not _recorded(target):
        runs = folders_below(target, _recorded)
        if len(runs) > 1:
            console.error(listing(target, runs, "recorded runs"))
            return EXIT_MISSING
        if len(runs) == 1:
            console.info(f"{target}: the run in {runs[0]}")
            target = runs[0]
    said = io.StringIO()
    code = view(target, out=said, spawn=not args.no_spawn)
    lines = said.getvalue().rstrip("\n").splitlines()
    if code == EXIT_MISSING:
        console.error("\n".join(lines))
        return code
    rrd = target / RRD_NAME
    console.document({"run_dir": str(args.run_dir), "run": str(target),
                      "recording": str(rrd if rrd.is_file() else segments_folder(rrd)), "exit_code": code,
                      "viewer": "not spawned" if args.no_spawn and code == EXIT_OK else OUTCOMES.get(code, "failed"),
                      "message": "\n".join(lines)})
    if code != EXIT_OK:
        console.error("\n".join(lines))
        return code
    for line in lines[:-1]:
        console.info(line)
    if lines:
        console.final(lines[-1])
    return code
