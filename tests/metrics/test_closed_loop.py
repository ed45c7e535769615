"""Closed-loop figures streamed chunk by chunk equal those of the whole trace, to round-off."""

import math

import numpy as np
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


def synthetic(back_at: dict[float, float], t_end: float = 20.0, dt: float = 1e-3, t_ev: float = 4.0):
    """Trace columns of a speed error that is 2 % from t_ev and steps to 0.0 % at each `back_at`
    time down the bands: {band: time it enters and stays inside}, on a reference of 10 rad/s."""
    n = int(round(t_end / dt)) + 1
    t = np.arange(n) * dt
    rel = np.where(t >= t_ev, 0.02, 0.0)
    for band, when in sorted(back_at.items(), reverse=True):
        rel = np.where(t >= when, 0.5 * band, rel)  # inside `band` (and every wider one) from `when`
    ref = np.full(n, 10.0)
    zeros3 = np.zeros((n, 3))
    c = {"t": t, "dphi": ref * (1 - rel), "dphi_ref": ref, "tau": np.zeros(n), "F01": zeros3, "F21": zeros3}
    c |= {k: np.zeros(n) for k in ("fric_total", "D_hat", "d_hat", "u")}
    return c, n, dt, t_ev


def test_a_band_entered_less_than_the_hold_before_the_end_is_not_settled():
    """paper_gains_modes once reported "0.1 % band from t = 19.9853 s" in a 20 s run: a band the
    signal enters 15 ms before the end (here 19.985 s) has not been held; settling times need the verdict's hold."""
    from scotch_yoke_sim.metrics.closed_loop import ClosedLoopFigures

    c, n, dt, t_ev = synthetic({0.01: 11.652, 0.001: 18.9, 1e-4: 19.985})
    for hold, want in ((1.0, {"1pct": 11.652, "0.1pct": 18.9, "0.01pct": math.inf}),
                       (0.01, {"1pct": 11.652, "0.1pct": 18.9, "0.01pct": 19.985}),
                       (1.2, {"1pct": 11.652, "0.1pct": math.inf, "0.01pct": math.inf})):
        f = ClosedLoopFigures(n, dt, t_ev, 1.0, 1e-4, None, hold)
        f.update(c, 0)
        got = f.result(False)
        for band, t_back in want.items():
            expected = t_back - t_ev if math.isfinite(t_back) else math.inf
            assert got[f"speed_settle_{band}"] == pytest.approx(expected, abs=1e-6), (hold, band, got)
        assert got["speed_settle_verdict_band"] == got["speed_settle_0.01pct"]
    f = ClosedLoopFigures(n, dt, t_ev, 1.0, 0.01, None, 1.0)  # held exactly the hold: settled
    c, *_ = synthetic({0.01: 19.0, 0.001: 19.0, 1e-4: 19.0})
    f.update(c, 0)
    assert f.result(False)["speed_settle_1pct"] == pytest.approx(15.0, abs=1e-6)


def test_the_verdict_and_the_settling_times_agree_on_a_run_of_paper_gains_modes():
    """The scenario's torque-observer run, cut at 20 s as shipped: the 0.1 % band entered in its
    last 15 ms is "not settled" (inf), the 1 % band (entered near 15.7 s) is settled, as is the
    verdict on the verdict's 1 % band."""
    import scotch_yoke_sim as sy

    sc = sy.with_values("paper_gains_modes", {"sweep": None, "controller.mode": "torque-observer",
                                              "run.record_rate_hz": None})
    [run] = sy.run_scenario(sc, out=None, record=False).runs
    f = run.figures
    assert run.verdict == "settled" and math.isfinite(f["speed_settle_1pct"])
    assert f["t_end"] - (f["t_event"] + f["speed_settle_1pct"]) >= 1.0
    assert f["speed_settle_0.1pct"] == math.inf  # reported as "not settled", not "from t = 19.9853 s"
    assert f["speed_settle_0.01pct"] == math.inf
