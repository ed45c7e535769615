"""Shared fixtures: the paper's four constant-speed runs, simulated once per test session."""

from __future__ import annotations

import pytest

from scotch_yoke_sim.constant_speed import CASES, run_case
from scotch_yoke_sim.params import Params


@pytest.fixture(scope="session")
def paper_runs():
    """{case name: (params, RunResult, figures)} for the paper's parameters, full-rate traces."""
    return {case.name: run_case(case, Params()) for case in CASES}


@pytest.fixture(autouse=True, scope="session")
def mujoco_warnings_to_the_console():
    """MuJoCo's warnings of tests that step outside a run folder (kernels, batches made to
    diverge) go to stderr, never to a MUJOCO_LOG.TXT in the working directory."""
    from scotch_yoke_sim import mujoco_log

    with mujoco_log.nowhere_but_console():
        yield
