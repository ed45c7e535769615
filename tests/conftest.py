"""Shared fixtures: the paper's four constant-speed runs, simulated once per test session."""

from __future__ import annotations

import pytest

from scotch_yoke_sim.constant_speed import CASES, run_case
from scotch_yoke_sim.params import Params


@pytest.fixture(scope="session")
def paper_runs():
    """{case name: (params, RunResult, figures)} for the paper's parameters, full-rate traces."""
    return {case.name: run_case(case, Params()) for case in CASES}
