"""Constant-speed figures streamed chunk by chunk equal those of the last revolution's trace."""

import math

import pytest
from figures_reference import cycle_figures as whole_trace_figures

from scotch_yoke_sim.runner.constant_speed import run_case
from scotch_yoke_sim.config.settings import CASES
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.model.plant import Plant


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_streamed_cycle_figures_equal_the_whole_cycle_figures(case):
    params = Params(design_speed=25.0)  # off the design speed: nothing cancels exactly
    p, result, streamed = run_case(case, params, cycles=3, record_rate_hz=None)
    assert result.complete and result.verdict == "held"
    whole = whole_trace_figures(p, result.trace, case.friction, 1e-4, Plant(p).spring_arms)  # the window holds the last revolution
    assert set(whole) == set(streamed)
    for key, value in whole.items():
        got = streamed[key]
        if math.isnan(value):
            assert math.isnan(got), key
        else:
            assert got == pytest.approx(value, rel=1e-9, abs=1e-13), key


def test_peaks_at_two_kinks_within_a_step_and_at_the_revolutions_ends_equal_the_whole_cycle_figures():
    """At the design speed a revolution is 2000 whole steps (periodic: the ends are neighbours);
    an overlap of the upper pair and a gap of the lower put both pairs' engagements within one
    step of each other, near phi = 0 and pi, where the residual torque peaks."""
    params = Params(seat_gap_upper=-2.7e-4, seat_gap_lower=3.9e-4)
    case = next(c for c in CASES if c.name == "balanced")
    p, result, streamed = run_case(case, params, cycles=2, record_rate_hz=None)
    whole = whole_trace_figures(p, result.trace, case.friction, 1e-4, Plant(p).spring_arms)
    for key, value in whole.items():
        assert streamed[key] == pytest.approx(value, rel=1e-9, abs=1e-13), key
