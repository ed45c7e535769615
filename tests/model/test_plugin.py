"""The crank bearing friction as a MuJoCo engine plugin (scotch_yoke_sim/model/_crank_friction_plugin.c,
scotch_yoke_sim.model.plugin): built, in use, in the shipped MJCF for plain MuJoCo programs, and the
same physics as the per-step Python path, bit for bit."""

import ctypes
import math
import os
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from scotch_yoke_sim.model import plugin
from scotch_yoke_sim.runner.closed_loop import build_controller
from scotch_yoke_sim.model.friction import Friction, signed
from scotch_yoke_sim.sim.kernel import steps_natively
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.model.plant import FRICTION_FIELDS, Plant
from scotch_yoke_sim.sim.loop import RunConfig, run
from scotch_yoke_sim.config.scenario import ControllerSettings, LoopSettings

MJCF = Path(__file__).resolve().parents[2] / "models" / "scotch_yoke.xml"  # the shipped model, as a user has it


def test_the_plugin_is_built_and_in_use():
    assert plugin.available(), plugin.why_not()
    assert plugin.why_not() is None and plugin.status().endswith(plugin.NAME)
    assert Plant(Params()).has_plugin and Plant(Params()).model.nplugin == 1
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


def test_the_plugin_acts_only_on_an_armed_model_and_adds_eq_20_21_at_O():
    """An unarmed plant (every plant until a kernel arms it) gets nothing; an armed one gets the
    level of eq. 20-21 on the loads MuJoCo reported for the step before, as the Python path has it,
    in qfrc_passive at O (and in the plugin's state), with qfrc_applied left to the user."""
    unarmed, armed = Plant(Params()), Plant(Params())
    i = armed.friction_numeric
    armed.model.numeric_data[i + FRICTION_FIELDS.index("t_on")] = 0.0
    armed.model.numeric_data[i + FRICTION_FIELDS.index("armed")] = 1.0
    for plant in (unarmed, armed):
        plant.start(0.0, 10 * math.pi, None)
        mujoco.mj_step(plant.model, plant.data, nstep=19)
    d = armed.data
    F01, F21, *_ = armed.loads(d.sensordata.copy(), d.qacc.copy(), prismatic=False)
    expected = signed(Friction(armed.params).crank_level(F01, F21), float(d.qvel[armed.dof_O]))
    for plant in (unarmed, armed):
        mujoco.mj_step(plant.model, plant.data)
    assert not unarmed.data.qfrc_passive[unarmed.dof_O] and not unarmed.data.plugin_state.any()
    assert d.plugin_state[armed.plugin_state_adr] == expected < 0
    assert d.qfrc_passive[armed.dof_O] == expected and not d.qfrc_applied.any()


def test_plain_mujoco_on_the_shipped_mjcf_has_the_friction_bit_for_bit():
    """The shipped models/scotch_yoke.xml, compiled by plain mujoco.MjModel.from_xml_path (the plugin
    loaded) and stepped by mujoco.mj_step: each step's torque at O is eq. 20-21 on the reactions
    of the step before, computed by the package's own functions, bit for bit."""
    model = mujoco.MjModel.from_xml_path(str(MJCF))
    assert model.nplugin == 1
    data = mujoco.MjData(model)
    data.qvel[model.joint("O").dofadr[0]] = 10 * math.pi
    mujoco.mj_forward(model, data)
    reader = Plant(Params())  # the same layout: the package's reading of the loads
    friction = Friction(Params())
    torques = []
    for _ in range(200):
        data.ctrl[0] = 0.5
        F01, F21, *_ = reader.loads(data.sensordata.copy(), data.qacc.copy(), prismatic=False)
        expected = signed(friction.crank_level(F01, F21), float(data.qvel[reader.dof_O]))
        mujoco.mj_step(model, data)
        assert data.plugin_state[0] == expected == data.qfrc_passive[reader.dof_O]
        torques.append(expected)
    assert min(torques) < 0 and len(set(torques)) > 100  # it acted, and followed the load


def test_a_fresh_interpreter_gets_the_plugin_from_import_mujoco_alone():
    """The package's "mujoco.plugins" entry point: a program that imports nothing but mujoco
    compiles the shipped MJCF with its friction plugin."""
    code = ("import mujoco, sys; m = mujoco.MjModel.from_xml_path(sys.argv[1]); "
            "d = mujoco.MjData(m); print(m.nplugin, m.plugin_statenum[0])")
    out = subprocess.run([sys.executable, "-c", code, str(MJCF)], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["1", "1"]


def test_another_passive_callback_leaves_the_runs_unchanged():
    """MuJoCo's process-global mjcb_passive, set by someone else, takes nothing from the runs: the
    friction is the model's plugin, not a callback."""
    before = closed_loop(Params(), 0.05, None, 0.1)
    calls = []
    other = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)(lambda m, d: calls.append(1))  # a C callback
    mujoco.set_mjcb_passive(other)
    try:
        during = closed_loop(Params(), 0.05, None, 0.1)
    finally:
        mujoco.set_mjcb_passive(None)
    assert calls  # it was called
    for name in before:
        np.testing.assert_array_equal(during[name], before[name], err_msg=name)
    assert (during["fric_total"][during["t"] > 0.06] < 0).all()


def test_the_switch_turns_it_off_and_says_why():
    code = ("import scotch_yoke_sim.model.plugin as p, scotch_yoke_sim.sim.kernel as k; from scotch_yoke_sim.model.plant import Plant; "
            "from scotch_yoke_sim.model.params import Params; "
            "print(p.available(), k.steps_natively([Plant(Params())], True), Plant(Params()).model.nplugin, p.why_not())")
    env = {**os.environ, "SCOTCH_YOKE_PLUGIN": "0"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False False 0 turned off by SCOTCH_YOKE_PLUGIN=0"
