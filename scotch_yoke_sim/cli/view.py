"""`scotch-yoke view RUN_DIR`: open a run folder's run.rrd in the Rerun viewer."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..recording.viewer import view
from .console import Console


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("run_dir", metavar="RUN_DIR", type=Path, help="a run folder (holding run.rrd)")


def run(args: argparse.Namespace, console: Console) -> int:
    return view(args.run_dir)
