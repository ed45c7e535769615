"""The compiled bearing friction (scotch_yoke_sim/sim/_bearing_friction.c, scotch_yoke_sim.sim.native):
built, in use, and the same physics as the per-step Python path, bit for bit."""

import math

import mujoco
import numpy as np
import pytest

from scotch_yoke_sim.sim import native
from scotch_yoke_sim.runner.closed_loop import build_controller
from scotch_yoke_sim.model.friction import Friction, signed
from scotch_yoke_sim.sim.kernel import steps_natively
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.model.plant import FRICTION_FIELDS, Plant
from scotch_yoke_sim.sim.loop import RunConfig, run
from scotch_yoke_sim.config.scenario import ControllerSettings, LoopSettings


def test_the_callback_is_built_and_in_use():
    assert native.available(), native.why_not()
    assert native.why_not() is None
    assert steps_natively([Plant(Params())], closed_loop=True)
    # what needs Python between two steps keeps the per-step path
    assert not steps_natively([Plant(Params())], closed_loop=False)  # the prescribed drive's target
    assert not steps_natively([Plant(Params()), Plant(Params(friction_rail=0.1))], closed_loop=True)


def closed_loop(params: Params, friction_start: float | None, native_steps: bool | None, duration: float = 0.3):
    loop = LoopSettings(duration=duration, friction_start=friction_start)
    plant = Plant(params)
    ctrl = build_controller(params, plant.model.opt.timestep, ControllerSettings(), loop)
    cfg = RunConfig(duration=duration, dphi0=params.design_speed, friction_start=friction_start,
                    record_rate_hz=None, chunk_seconds=0.0537, window_seconds=duration)
    result = run(plant, cfg, controller=ctrl, native=native_steps)
    assert result.complete, result.reason
    return result.trace.columns()


@pytest.mark.parametrize("params, friction_start", [
    (Params(), 0.0),  # friction from the first step: its loads are those of the initial state
    (Params(), 0.1237),  # switched on mid-chunk, between two controller ticks
    (Params(friction_O=0.3, friction_A=0.05, block_mass=0.8, bearing_radius_A=0.02), 0.05),
    (Params(springs=False, yoke_mass=6.0), 0.0),  # unbalanced: the loads swing over the cycle
])
def test_a_closed_loop_stepped_inside_mujoco_equals_the_python_steps_bit_for_bit(params, friction_start):
    """Chunks of 537 steps (not a multiple of the controller's 10) put blocks across chunk ends."""
    inside, python = closed_loop(params, friction_start, None), closed_loop(params, friction_start, False)
    assert set(inside) == set(python)
    for name in python:
        np.testing.assert_array_equal(inside[name], python[name], err_msg=name)
    on = python["t"] >= friction_start
    assert (python["fric_total"][on] < 0).mean() > 0.99  # the friction acted (against the forward crank)
    assert not python["fric_total"][~on].any()


def test_without_friction_both_ways_agree_and_apply_no_torque():
    inside, python = closed_loop(Params(), None, None, 0.1), closed_loop(Params(), None, False, 0.1)
    for name in python:
        np.testing.assert_array_equal(inside[name], python[name], err_msg=name)
    assert not inside["fric_total"].any()


def test_the_callback_acts_only_on_an_armed_plant():
    """An unarmed plant (every plant until a kernel arms it) and any other model are left alone."""
    assert native.available()
    unarmed, armed = Plant(Params()), Plant(Params())
    i = armed.friction_numeric
    armed.model.numeric_data[i + FRICTION_FIELDS.index("t_on")] = 0.0
    armed.model.numeric_data[i + FRICTION_FIELDS.index("armed")] = 1.0
    other = mujoco.MjModel.from_xml_string('<mujoco><worldbody><body><joint type="hinge"/>'
                                           '<geom size="0.1" mass="1"/></body></worldbody></mujoco>')
    od = mujoco.MjData(other)
    od.qvel[0] = 1.0
    for plant in (unarmed, armed):
        plant.start(0.0, 10 * math.pi, None)
        mujoco.mj_step(plant.model, plant.data, nstep=19)
    mujoco.mj_step(other, od, nstep=20)
    # the level is eq. 20-21 on the loads MuJoCo reported for the step before, as the Python path has it
    d = armed.data
    F01, F21, *_ = armed.loads(d.sensordata.copy(), d.qacc.copy(), prismatic=False)
    expected = signed(Friction(armed.params).crank_level(F01, F21), float(d.qvel[armed.dof_O]))
    for plant in (unarmed, armed):
        mujoco.mj_step(plant.model, plant.data)
    assert not unarmed.data.qfrc_applied.any() and not od.qfrc_applied.any()
    assert d.qfrc_applied[armed.dof_O] == expected < 0 and np.count_nonzero(d.qfrc_applied) == 1


def test_the_switch_turns_it_off_and_says_why():
    import os
    import subprocess
    import sys

    code = ("import scotch_yoke_sim.sim.native as n, scotch_yoke_sim.sim.kernel as k; from scotch_yoke_sim.model.plant import Plant; "
            "from scotch_yoke_sim.model.params import Params; "
            "print(n.available(), k.steps_natively([Plant(Params())], True), n.why_not())")
    env = {**os.environ, "SCOTCH_YOKE_NATIVE": "0"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False False turned off by SCOTCH_YOKE_NATIVE=0"
