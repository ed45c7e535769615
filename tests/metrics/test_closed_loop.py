"""Closed-loop figures streamed chunk by chunk equal those of the whole trace, to round-off."""

import math

import pytest
from figures_reference import closed_loop_figures as whole_trace_figures

from scotch_yoke_sim.runner.closed_loop import run_closed_loop, t_event
from scotch_yoke_sim.config.settings import ControllerSettings, LoopSettings
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.model.plant import Plant


@pytest.mark.parametrize("params, controller, loop", [
    (Params(), ControllerSettings(T_P=0.1, T_R=0.1), LoopSettings(duration=3.2, friction_start=1.0, record_rate_hz=None)),
    (Params(springs=False), ControllerSettings(T_P=0.1, T_R=0.1, encoder_counts=4096),
     LoopSettings(duration=2.3, friction_start=0.7)),
    (Params(), ControllerSettings(T_P=0.1, T_R=0.1, compensate_residual=True),
     LoopSettings(duration=2.6, friction_start=None, reference="smooth-start", ramp_time=1.0)),
], ids=["balanced", "unbalanced-encoder", "smooth-start"])
def test_streamed_figures_equal_the_whole_trace_figures(params, controller, loop):
    result, streamed = run_closed_loop(params, controller, loop, window_seconds=loop.duration)
    assert result.complete and result.trace.n == result.steps  # the whole run was kept
    whole = whole_trace_figures(result.trace, t_event(loop), 1e-4, loop.friction_start is not None,
                                params=params, arms=Plant(params).spring_arms)
    assert "bearing_O_load_ball" in whole  # the drive's figures over the whole run
    for key, value in whole.items():
        got = streamed[key]
        if math.isinf(value) or math.isnan(value):
            assert got == value or (math.isnan(value) and math.isnan(got)), key
        else:
            assert got == pytest.approx(value, rel=1e-9, abs=1e-13), key
    assert streamed["t_end"] == result.trace["t"][-1]


def test_the_window_is_what_stays_in_memory():
    loop = LoopSettings(duration=2.5, friction_start=1.0, record_rate_hz=None)
    result, f = run_closed_loop(Params(), ControllerSettings(), loop)
    assert result.steps == 25000 and result.trace.n == 10001  # the last second (+1 sample) at full rate
    assert result.trace["t"][0] == pytest.approx(1.4999) and result.trace["t"][-1] == pytest.approx(2.4999)
    assert result.history.n == 25000 and result.history.stride == 1  # short: every step in the history
    assert f["speed_mean_last_s"] == pytest.approx(result.trace["dphi"].mean(), rel=1e-12)
