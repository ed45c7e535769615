"""`scotch-yoke view RUN_DIR`: open a run folder's run.rrd in the Rerun viewer; given a folder
above runs (the folder a command printed, a scenario's, a study's), the one run inside, or the
list of them to choose from."""

from __future__ import annotations

import argparse

from ..recording.rrd_segments import segments_folder
from ..recording.viewer import EXIT_MISSING, view
from ..rundir.find import folders_below, listing
from ..rundir.run_folder import RRD_NAME
from .console import Console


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
    return view(target)
