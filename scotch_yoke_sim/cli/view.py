"""`scotch-yoke view RUN_DIR`: open a run folder's run.rrd in the Rerun viewer."""

from __future__ import annotations

import argparse

from ..recording.viewer import view
from .console import Console


def run(args: argparse.Namespace, console: Console) -> int:
    return view(args.run_dir)
