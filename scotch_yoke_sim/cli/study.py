"""`scotch-yoke study [FILE]`, and the bare `scotch-yoke`: a study file's scenarios into one folder."""

from __future__ import annotations

import argparse

from ..config.files import resolve
from ..config.scenario import ScenarioError, check_command
from ..runner.preflight import check_runnable
from ..runner.folders import load_study
from .console import Console
from .execute import execute
from .options import live_request


def run(args: argparse.Namespace, console: Console) -> int:
    """Load and check every scenario of the study (exit 2, nothing written, if one is bad), then run them."""
    live, code = live_request(args, console)
    if code:
        return code
    no_record = getattr(args, "no_record", False)
    try:
        name, scenarios = load_study(resolve(getattr(args, "file", "paper_study"), "study"))
        check_command(scenarios, record=not no_record)  # folders, run count, disk: before anything runs
        check_runnable(scenarios)  # the models compile, the memory fits
    except ScenarioError as exc:
        console.error(str(exc))
        return 2
    return execute(name, scenarios, getattr(args, "out", None), not no_record, console, study=True, live=live)
