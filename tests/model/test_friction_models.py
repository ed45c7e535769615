"""A friction model added from outside the package through the registry (model.friction): a
scenario names it in [params] friction_model, the step kernel applies it (step by step: it has
no compiled part) and the trace's fric_* columns show it; a sweep may vary it."""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pytest

import scotch_yoke_sim as sy
from scotch_yoke_sim.model.friction import (FrictionLevels, friction_model, register_friction_model,
                                            unregister_friction_model)
from scotch_yoke_sim.model.params import Params


class ConstantTorque:
    """Toy dry friction: a load-independent torque level at O of friction_O [N m] (its
    parameter, read as a torque), none at A, slot or rail."""

    native = False

    def __init__(self, params: Params | Sequence[Params]) -> None:
        ps = [params] if isinstance(params, Params) else list(params)
        self.level = ps[0].friction_O if isinstance(params, Params) else np.array([p.friction_O for p in ps])

    def crank_level(self, F01, F21):
        return self.level + 0.0 * F01

    def levels(self, F01, F21, N_slot, N_rail, M03) -> FrictionLevels:
        zero = 0.0 * F01
        return FrictionLevels(self.level + zero, zero, zero, zero)


@pytest.fixture
def constant_torque():
    register_friction_model("constant-torque", ConstantTorque)
    try:
        yield
    finally:
        unregister_friction_model("constant-torque")


RUN = {"run.duration": 1.0, "run.friction_start": 0.2}


def test_a_registered_friction_model_acts_in_a_closed_loop(constant_torque) -> None:
    sc = sy.with_values("paper_closed_loop", RUN | {"params.friction_model": "constant-torque", "params.friction_O": 0.3,
                                                    "params.friction_A": 0.0})
    w = sy.run_scenario(sc).run.signals()
    on = w["t"] >= 0.2 - 0.5 * sc.numerics.timestep  # the friction acts from the step at t = 0.2 s
    np.testing.assert_array_equal(w["fric_O"][on], -0.3 * np.sign(w["dphi"][on]))  # eq. 20's sign, its level
    assert np.all(w["fric_A"] == 0) and np.all(w["fric_O"][~on] == 0)
    last = w["t"] >= 0.8  # one revolution: the springs' and the yoke's torques average out
    assert np.mean(w["tau"][last]) == pytest.approx(0.3, rel=0.05)  # the motor holds the speed against it
    paper = sy.run_scenario(sy.with_values("paper_closed_loop", RUN)).run.signals()
    assert not np.allclose(paper["fric_O"][on], w["fric_O"][on])  # not the paper's model


def test_a_sweep_varies_the_friction_model(constant_torque) -> None:
    sweep = sy.with_values("paper_closed_loop", {"run.duration": 0.3, "run.friction_start": 0.1, "params.friction_O": 0.3,
                                                 "sweep": {"field": "params.friction_model",
                                                           "values": ["wilson-sadler", "constant-torque"]}})
    table = sy.run_sweep(sweep, threads=1).table.to_pylist()
    assert [r["complete"] for r in table] == [True, True]
    assert table[0]["torque_mean_last_s"] != pytest.approx(table[1]["torque_mean_last_s"], rel=0.01)


def test_an_unknown_friction_model_is_refused_naming_the_registered_ones() -> None:
    with pytest.raises(sy.ScenarioError, match=r"\[params\] friction_model = 'nope' is not allowed: must be one of "
                                               "wilson-sadler"):
        sy.with_values("paper_closed_loop", {"params.friction_model": "nope"})
    assert friction_model("wilson-sadler").native
    with pytest.raises(ValueError, match="registered already"):
        register_friction_model("wilson-sadler", ConstantTorque)
