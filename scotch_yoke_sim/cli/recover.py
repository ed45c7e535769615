"""`scotch-yoke recover RUN_DIR`: repair the folder of a killed run (run.mcap.part left, no summary.json);
given a folder above runs, the killed run inside (or the list of them to choose from)."""

from __future__ import annotations

import argparse
import json

from ..metrics.recorded import figures_from_recording
from ..recording import RecordingError
from ..recording.recover import NothingToRecover, recover
from ..rundir.find import folders_below, listing
from ..rundir.run_folder import MCAP_NAME
from ..rundir.summary import read_summary
from .console import Console


def _killed(folder) -> bool:
    """A run folder a killed run left: its scenario.json, a recording cut short, no summary.json."""
    return ((folder / "scenario.json").is_file() and not (folder / "summary.json").is_file()
            and ((folder / (MCAP_NAME + ".part")).exists() or (folder / MCAP_NAME).exists()))


def _run(folder) -> bool:
    """A run's own folder that ended: its summary.json is a run's (it names the run)."""
    try:
        return "run" in read_summary(folder)
    except (OSError, ValueError):
        return False


def run(args: argparse.Namespace, console: Console) -> int:
    """Exit 0 recovered, 1 nothing to recover or the recovery failed, 2 no such folder (or several
    killed runs inside, listed)."""
    run_dir = args.run_dir
    if not run_dir.is_dir():
        console.error(f"{run_dir} is not a run folder (no such directory)")
        return 2
    if not _killed(run_dir):
        killed = folders_below(run_dir, _killed)  # a folder above runs: the killed one inside
        if len(killed) > 1:
            console.error(listing(run_dir, killed, "killed runs"))
            return 2
        if len(killed) == 1:
            console.info(f"{run_dir}: the killed run in {killed[0]}")
            run_dir = killed[0]
        elif not _run(run_dir):  # a folder above runs, none of them killed: say which it holds
            ended = folders_below(run_dir, _run)
            if ended:
                shown = "\n".join(f"  {r}" for r in ended[:20]) + (f"\n  ... and {len(ended) - 20} more" if len(ended) > 20 else "")
                console.error(f"{run_dir} holds no killed run: the {len(ended)} run{'s' * (len(ended) != 1)} inside "
                              f"ended (each has its summary.json):\n{shown}")
                return 1

    def figures(columns):  # the figures of what was recorded, from the run's own scenario.json
        return figures_from_recording(columns, json.loads((run_dir / "scenario.json").read_text(encoding="utf-8")))

    try:
        recover(run_dir, figures_from_columns=figures)
    except NothingToRecover as exc:
        console.error(str(exc))
        return 1
    except RecordingError as exc:
        console.error(f"recovery of {run_dir} failed: {exc}")
        return 1
    summary = read_summary(run_dir)
    rec = summary["recorded"]
    console.document({"run_dir": str(run_dir), "reason": summary["reason"], "recorded": rec,
                      "written": ["run.mcap", "run.rrd", "summary.json"], "summary": summary})
    console.info(f"{run_dir}: {summary['reason']}")
    console.final(f"recovered {rec['rows']} rows of {run_dir}, t = {rec['t_start_s']} to {rec['t_end_s']} s; "
                  "wrote run.mcap, run.rrd and summary.json (complete: false)")
    return 0
