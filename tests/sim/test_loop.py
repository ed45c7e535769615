"""The run loop: decimated chunks, faults that end a run early, and bad settings."""

import math

import numpy as np
import pytest

from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.model.plant import Plant
from scotch_yoke_sim.sim.loop import RunConfig, run
from scotch_yoke_sim.config.settings import RunConfigError


class ListRecorder:
    """A real recorder that keeps the chunks it is given in memory."""

    def __init__(self):
        self.chunks, self.closed, self.opened = [], None, None

    def open(self, *, mjcf_xml, scenario, geometry, has_controller):
        self.opened = dict(xml=mjcf_xml, scenario=scenario, geometry=geometry, has_controller=has_controller)

    def write(self, chunk):
        self.chunks.append({k: v.copy() for k, v in chunk.items()})

    def close(self, *, complete, reason=None, verdict=None):
        self.closed = (complete, reason)
        self.verdict = verdict


def test_recorders_get_decimated_chunks_on_one_grid():
    rec = ListRecorder()
    cfg = RunConfig(duration=0.05, speed=10 * math.pi, record_rate_hz=1000.0, chunk_seconds=0.013)
    result = run(Plant(Params()), cfg, recorders=[rec])
    assert result.complete and rec.closed == (True, None)
    t = np.concatenate([c["t"] for c in rec.chunks])
    assert len(rec.chunks) > 2
    assert np.allclose(np.diff(t), 1e-3) and t[0] == 0.0  # every 10th step, across chunk boundaries
    assert len(t) == result.steps // 10
    assert "<mujoco" in rec.opened["xml"] and rec.opened["has_controller"] is False
    assert rec.opened["geometry"]["crank_length"] == 0.1


def test_an_exception_midway_ends_the_run_and_keeps_what_was_done():
    rec = ListRecorder()

    def fault(i):
        if i == 1234:
            raise RuntimeError("sensor cable cut")

    result = run(Plant(Params()), RunConfig(duration=0.3, speed=10 * math.pi, record_rate_hz=None),
                 recorders=[rec], on_step=fault)
    assert not result.complete and "sensor cable cut" in result.reason
    assert result.steps == 1235 and result.trace.n == 1235
    assert rec.closed[0] is False and "sensor cable cut" in rec.closed[1]
    assert sum(len(c["t"]) for c in rec.chunks) == 1235  # everything up to the fault was written


def test_keyboard_interrupt_is_reported_as_such():
    def ctrl_c(i):
        if i == 100:
            raise KeyboardInterrupt

    result = run(Plant(Params()), RunConfig(duration=0.1, speed=10 * math.pi), on_step=ctrl_c)
    assert not result.complete and result.reason.startswith("interrupted")


class RunawayController:
    """Applies a huge torque: the crank speed runs away."""

    period = 1e-3
    estimates = {k: 0.0 for k in ("phi_ref", "dphi_ref", "phi_hat", "dphi_hat", "d_hat", "D_hat", "u")}

    def update(self, t, phi):
        return 1e4


def test_divergence_is_detected_and_reported():
    result = run(Plant(Params()), RunConfig(duration=1.0, max_speed=500.0), controller=RunawayController())
    assert not result.complete and result.reason.startswith("diverged")
    assert abs(result.trace["dphi"][-1]) <= 600 and result.steps < 10000


@pytest.mark.parametrize("kwargs, field", [
    (dict(duration=0.0, speed=1.0), "duration"),
    (dict(duration=1.0, speed=1.0, record_rate_hz=-5.0), "record_rate_hz"),
    (dict(duration=1.0, speed=1.0, friction_start=-1.0), "friction_start"),
    (dict(duration=float("nan"), speed=1.0), "duration"),
])
def test_bad_run_settings_are_refused(kwargs, field):
    with pytest.raises(RunConfigError, match=field):
        RunConfig(**kwargs)


def test_speed_and_controller_are_exclusive():
    with pytest.raises(RunConfigError, match="either"):
        run(Plant(Params()), RunConfig(duration=0.01))
