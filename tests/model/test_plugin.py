"""The crank bearing friction as a MuJoCo engine plugin (scotch_yoke_sim/model/_crank_friction_plugin.c,
scotch_yoke_sim.model.plugin): built, in use, in the shipped MJCF for plain MuJoCo programs, and the
same physics as the per-step Python path, bit for bit."""

import ctypes
import math
import os
import re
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
    assert steps_natively([Plant(Params())])
    assert steps_natively([Plant(Params()), Plant(Params(friction_rail=0.1))])  # prismatic friction too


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


def constant_speed(params: Params, friction_start: float | None, native_steps: bool | None, duration: float = 0.25):
    plant = Plant(params)
    cfg = RunConfig(duration=duration, speed=params.design_speed, friction_start=friction_start,
                    record_rate_hz=None, chunk_seconds=0.0537, window_seconds=duration)
    result = run(plant, cfg, native=native_steps)
    assert result.complete, result.reason
    return result.trace.columns()


@pytest.mark.parametrize("params, friction_start", [
    (Params(), 0.0),  # the paper's balanced case with friction
    (Params(springs=False), None),  # unbalanced, no friction: the drive alone
    (Params(friction_slot=0.1, friction_rail=0.05), 0.0),  # the prismatic joints' friction from the first step
    (Params(friction_slot=0.2, friction_rail=0.0, rail_guide_spacing=0.1, springs=False), 0.1237),  # mid-chunk
])
def test_a_constant_speed_run_stepped_inside_mujoco_equals_the_python_steps_bit_for_bit(params, friction_start):
    """The plugin moves the drive's target and sets the slot's and rail's friction after every
    step (`advance`), as the kernel does before it in Python: every trace column the same bits."""
    inside, python = constant_speed(params, friction_start, None), constant_speed(params, friction_start, False)
    for name in python:
        np.testing.assert_array_equal(inside[name], python[name], err_msg=name)
    if params.friction_slot > 0 and friction_start is not None:
        on = python["t"] > friction_start + 1e-3
        assert (np.abs(python["fric_slot"][on]) > 0).mean() > 0.9  # the slot's friction acted


def test_a_closed_loop_with_prismatic_friction_stepped_inside_mujoco_equals_the_python_steps():
    params = Params(friction_slot=0.1, friction_rail=0.1)
    inside, python = closed_loop(params, 0.02, None, 0.2), closed_loop(params, 0.02, False, 0.2)
    for name in python:
        np.testing.assert_array_equal(inside[name], python[name], err_msg=name)
    assert (np.abs(python["fric_rail"][python["t"] > 0.03]) > 0).mean() > 0.9


def test_plain_mujoco_on_an_armed_driven_model_sets_each_next_steps_inputs():
    """After each mj_step the plugin has written the next step's drive target (target0 + speed t)
    and the slot's and rail's friction levels (Friction.levels on the loads just reported) into
    the model, from t_on on; before t_on the levels are zero."""
    params = Params(friction_slot=0.15, friction_rail=0.08)
    plant = Plant(params)
    plant.start(0.0, params.design_speed, params.design_speed)
    m, d, f = plant.model, plant.data, FRICTION_FIELDS.index
    numeric = m.numeric_data[plant.friction_numeric:]
    numeric[f("t_on")], numeric[f("armed")] = 0.01, 1.0
    numeric[f("driven")], numeric[f("drive_target0")], numeric[f("drive_speed")] = 1.0, 0.25, params.design_speed
    levels = Friction(params)
    for _ in range(300):
        mujoco.mj_step(m, d)
        assert m.eq_data[plant.eq_drive, 0] == 0.25 + params.design_speed * d.time
        lv = levels.levels(*plant.loads(d.sensordata.copy(), d.qacc.copy()))
        on = 1.0 if d.time >= 0.01 else 0.0
        assert m.dof_frictionloss[plant.dof_slot] == lv.slot * on
        assert m.dof_frictionloss[plant.dof_rail] == lv.rail * on
    assert m.dof_frictionloss[plant.dof_slot] > 0 and m.dof_frictionloss[plant.dof_rail] > 0


def test_a_model_written_by_an_earlier_release_keeps_its_crank_friction():
    """A run's recorded MJCF from before the drive moved into the plugin has a five-field numeric:
    the plugin still loads it and applies the crank's friction, and nothing else."""
    xml = MJCF.read_text()
    numeric = re.search(r'<numeric name="scotch_yoke_crank_friction" data="([^"]*)"', xml)
    assert numeric is not None and len(numeric.group(1).split()) == len(FRICTION_FIELDS)
    old = xml.replace(numeric.group(1), " ".join(numeric.group(1).split()[:5]))
    model = mujoco.MjModel.from_xml_string(old)
    assert model.numeric_size[0] == 5 and model.nplugin == 1
    data = mujoco.MjData(model)
    data.qvel[model.joint("O").dofadr[0]] = 10 * math.pi
    mujoco.mj_forward(model, data)
    reader = Plant(Params())
    for _ in range(50):
        F01, F21, *_ = reader.loads(data.sensordata.copy(), data.qacc.copy(), prismatic=False)
        expected = signed(Friction(Params()).crank_level(F01, F21), float(data.qvel[reader.dof_O]))
        mujoco.mj_step(model, data)
        assert data.plugin_state[0] == expected != 0  # the crank's friction, as before
    assert not model.dof_frictionloss.any()
    assert Plant(Params(), model_xml=old).model.numeric_size[0] == len(FRICTION_FIELDS)  # the package's own model: the whole numeric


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
            "print(p.available(), k.steps_natively([Plant(Params())]), Plant(Params()).model.nplugin, p.why_not())")
    env = {**os.environ, "SCOTCH_YOKE_PLUGIN": "0"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False False 0 turned off by SCOTCH_YOKE_PLUGIN=0"


IMPOSTOR = r"""
#include <mujoco/mujoco.h>
static const char* const ATTRIBUTES[] = {"numeric"};
static int nstate(const mjModel* m, int instance) { return 1; }
static void compute(const mjModel* m, mjData* d, int instance, int capability_bit) {}
mjPLUGIN_LIB_INIT(impostor) {
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = "scotch_yoke.crank_friction";
  plugin.capabilityflags |= mjPLUGIN_PASSIVE;
  plugin.nattribute = 1;
  plugin.attributes = ATTRIBUTES;
  plugin.nstate = nstate;
  plugin.compute = compute;
  mjp_registerPlugin(&plugin);
}
"""


def test_a_plugin_of_another_release_registered_first_is_refused_and_runs_take_the_python_path(tmp_path):
    """Another copy of the library, from a release whose plugin did not set the drive, registered
    first in the process (MuJoCo keeps the first of a name): the package finds that out, says so,
    and builds its models without the plugin, so a constant-speed run is still right."""
    import shutil

    gcc = shutil.which("gcc") or shutil.which("cc")
    if gcc is None:
        pytest.skip("no C compiler")
    here = Path(mujoco.__file__).parent
    lib = sorted(here.glob("libmujoco.so.*"))[0]
    so = tmp_path / "impostor.so"
    subprocess.run([gcc, "-shared", "-fPIC", "-o", str(so), "-x", "c", "-", f"-I{here / 'include'}", f"-L{here}",
                    f"-l:{lib.name}", f"-Wl,-rpath,{here}"], input=IMPOSTOR, text=True, check=True)
    code = ("import ctypes, sys; ctypes.CDLL(sys.argv[1]); import math; "
            "from scotch_yoke_sim.model import plugin; from scotch_yoke_sim.model.plant import Plant; "
            "from scotch_yoke_sim.model.params import Params; from scotch_yoke_sim.sim.loop import RunConfig, run; "
            "p = Params(); r = run(Plant(p), RunConfig(duration=0.05, speed=p.design_speed, record_rate_hz=None)); "
            "print(plugin.available(), Plant(p).has_plugin, abs(r.trace.columns()['dphi'][-1] - p.design_speed) < 1e-6); "
            "print(plugin.why_not())")
    out = subprocess.run([sys.executable, "-c", code, str(so)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    first, why = out.stdout.strip().split("\n")
    assert first == "False False True"
    assert "earlier release is registered in this process" in why
