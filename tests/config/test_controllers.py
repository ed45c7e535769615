"""A controller added from outside the package through the registry (config.controllers): a
scenario names it in [controller] type, its own fields are checked, and a closed loop runs
with it on the MuJoCo plant, into a folder and in memory, recording the estimates it names."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np
import pytest

import scotch_yoke_sim as sy
from scotch_yoke_sim.config.controllers import ControllerType, register_controller, unregister_controller


@dataclass(frozen=True)
class PISettings:
    """A speed PI controller: torque [N m] = kp e + ki int e, e = w - phi' [rad/s]."""

    rate_hz: float = 1000.0
    kp: float = 0.5  # [N m s/rad]
    ki: float = 20.0  # [N m/rad]

    def __post_init__(self) -> None:
        if not (self.kp > 0 and self.ki >= 0):
            raise ValueError(f"kp = {self.kp!r}, ki = {self.ki!r}: kp must be > 0, ki >= 0")


class PIBank:
    """N PI controllers on the measured crank angle (speed by backward difference over a period)."""

    estimate_names = ("dphi_ref", "u")

    def __init__(self, w, settings, floats: bool) -> None:
        self.period = 1.0 / settings[0].rate_hz
        self.w = w[0] if floats else np.array(w)
        self.kp = settings[0].kp if floats else np.array([s.kp for s in settings])
        self.ki = settings[0].ki if floats else np.array([s.ki for s in settings])
        self.phi_prev = None
        self.integral = 0.0 * self.w
        self.estimates: dict = {}

    def update(self, t, phi):
        speed = self.w if self.phi_prev is None else (phi - self.phi_prev) / self.period
        self.phi_prev = phi
        e = self.w - speed
        self.integral = self.integral + e * self.period
        tau = self.kp * e + self.ki * self.integral
        self.estimates = {"dphi_ref": self.w, "u": tau}
        return tau


def build_pi(params, settings, loops, floats):
    return PIBank([p.design_speed for p in params], list(settings), floats)


@pytest.fixture
def pi_controller():
    register_controller(ControllerType("pi", PISettings, build_pi))
    try:
        yield
    finally:
        unregister_controller("pi")


SHORT = {"run.duration": 1.0, "run.friction_start": 0.2, "controller": {"type": "pi", "kp": 0.5, "ki": 20.0}}


def test_a_registered_controller_runs_a_closed_loop(tmp_path, pi_controller) -> None:
    sc = sy.with_values("paper_closed_loop", SHORT)
    result = sy.run_scenario(sc, out=tmp_path / "out", record=False)
    w = result.run.signals()
    design = sc.params.design_speed
    assert result.run.complete and abs(w["dphi"][-1] - design) < 0.01 * design  # it holds the speed
    np.testing.assert_array_equal(w["dphi_ref"], design)  # its estimates are recorded ...
    assert np.all(np.isfinite(w["u"])) and np.all(np.isnan(w["phi_hat"]))  # ... and only those
    resolved = json.loads((result.run.folder / "scenario.json").read_text())
    assert resolved["controller"] == {"type": "pi", "rate_hz": 1000.0, "kp": 0.5, "ki": 20.0}
    assert sy.with_values(sc, {}).controller == PISettings()  # the resolved table loads back
    memory = sy.run_scenario(sc)  # the same loop, nothing written: the same samples
    np.testing.assert_array_equal(memory.run.signals()["dphi"], w["dphi"])
    assert math.isfinite(result.run.figures["speed_dip"])


def test_a_registered_controllers_fields_are_checked(pi_controller) -> None:
    with pytest.raises(sy.ScenarioError, match=r"\[controller\] unknown field\(s\) T_P.*allowed: type, rate_hz, kp, ki"):
        sy.with_values("paper_closed_loop", {"controller": {"type": "pi", "T_P": 0.1}})
    with pytest.raises(sy.ScenarioError, match="kp must be > 0"):
        sy.with_values("paper_closed_loop", {"controller": {"type": "pi", "kp": -1.0}})
    with pytest.raises(sy.ScenarioError, match="rate_hz"):
        sy.with_values("paper_closed_loop", {"controller": {"type": "pi", "rate_hz": 3.0}})
    with pytest.raises(sy.ScenarioError, match="ideal plant"):
        sy.with_values("paper_closed_loop", {"controller": {"type": "pi"}, "run.plant": "ideal"})


def test_an_unknown_controller_type_is_refused_with_the_registered_ones() -> None:
    with pytest.raises(sy.ScenarioError, match=r"type = 'observr' is not allowed: must be one of observer.*did you mean"):
        sy.with_values("paper_closed_loop", {"controller.type": "observr"})
    with pytest.raises(ValueError, match="registered already"):
        register_controller(ControllerType("observer", PISettings, build_pi))
