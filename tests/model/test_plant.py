"""The compiled model: parameters reach MuJoCo, numerics converge, the layout is as documented."""

import math

import mujoco
import numpy as np
import pytest

from scotch_yoke_sim.runner.constant_speed import run_case
from scotch_yoke_sim.config.settings import Case
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.model import resources
from scotch_yoke_sim.model.plant import Numerics, Plant
from scotch_yoke_sim.model.numerics import NumericsError


def test_model_file_compiles_on_its_own_with_the_papers_names():
    m = mujoco.MjModel.from_xml_string(resources.model_xml())
    for name in ("crank", "block", "yoke"):
        assert m.body(name).id > 0
    assert m.joint("O").type == mujoco.mjtJoint.mjJNT_HINGE
    assert m.joint("rail").type == m.joint("slot").type == mujoco.mjtJoint.mjJNT_SLIDE
    assert m.equality("A").type == mujoco.mjtEq.mjEQ_CONNECT
    assert m.ntendon == 4 and np.all(m.geom_contype == 0) and np.all(m.geom_conaffinity == 0)
    assert np.allclose(m.opt.gravity, [0, 0, -9.81])  # along the hinge axes


def test_parameters_reach_the_compiled_model():
    p = Params(crank_length=0.15, crank_mass=4.0, block_mass=0.7, yoke_mass=6.0, design_speed=9 * math.pi)
    m = Plant(p).model
    assert m.body("crank").mass[0] == 4.0 and m.body("block").mass[0] == 0.7 and m.body("yoke").mass[0] == 6.0
    assert m.body("crank").ipos[0] == pytest.approx(0.075) and m.body("crank").inertia[2] == pytest.approx(4 * 0.15**2 / 12)
    assert m.site("crank_pin").pos[0] == pytest.approx(0.15)
    assert m.tendon_stiffness.sum() == pytest.approx(2 * p.k)  # two pairs, k each (eq. 14)
    assert np.all(m.tendon_lengthspring[:, 0] - 0.15 > 0)  # the springs never close up solid
    assert Plant(Params(springs=False)).model.tendon_stiffness.sum() == 0.0


def test_each_springs_stiffness_and_seat_gap_reach_the_compiled_model():
    """Factors scale each tendon's stiffness; a seat gap delta shortens its pair's free length by
    delta from the length at s = 0 (an overlap lengthens it); the springs stay vertical, so
    their arms on the yoke are the seats' x."""
    p = Params(crank_length=0.15, spring_factor_upper_left=1.05, spring_factor_lower_right=0.9,
               seat_gap_upper=0.004, seat_gap_lower=-0.003)
    plant, nominal = Plant(p), Plant(Params(crank_length=0.15))
    np.testing.assert_allclose(plant.spring_stiffnesses, np.array([1.05, 1.0, 1.0, 0.9]) * p.k / 2)
    np.testing.assert_allclose(plant.spring_free_lengths - nominal.spring_free_lengths, [-0.004, -0.004, 0.003, 0.003],
                               atol=1e-15)
    plant.set_state(0.0, 0.0)  # s = 0: each spring at its drawn length
    np.testing.assert_allclose(nominal.spring_free_lengths, plant.data.ten_length[plant.tendons], atol=1e-15)
    m = plant.model
    seats = np.array([m.site_pos[m.site(f"seat_{n}").id][0] for n in ("upper_left", "upper_right", "lower_left", "lower_right")])
    np.testing.assert_allclose(plant.spring_arms, seats)
    np.testing.assert_allclose(plant.spring_arms, [-0.15, 0.15, -0.15, 0.15])  # drawn at +-l, scaled with it


def test_set_state_closes_the_loop():
    plant = Plant(Params())
    plant.set_state(0.7, 20.0)
    d, l = plant.data, 0.1
    assert np.allclose(d.site_xpos[plant.model.site("crank_pin").id], d.site_xpos[plant.site_block], atol=1e-12)
    assert d.qpos[plant.qpos_rail] == pytest.approx(l * math.sin(0.7))


def test_bad_numerics_are_refused():
    with pytest.raises(NumericsError, match="constraint_timeconst_steps"):
        Numerics(constraint_timeconst_steps=1.0)
    with pytest.raises(NumericsError, match="timestep"):
        Numerics(timestep=0.0)
    with pytest.raises(NumericsError, match="impedance"):
        Numerics(impedance=1.0)


def test_reaction_error_shrinks_with_the_timestep_and_meets_1e_4_by_default():
    errors = {}
    for dt in (4e-4, 2e-4, 1e-4):
        for springs in (True, False):
            _, _, f = run_case(Case("c", springs, False), Params(), Numerics(timestep=dt), record_rate_hz=None)
            errors[dt, springs] = max(f["F01_max_rel_error"], f["F21_max_rel_error"])
    for springs in (True, False):
        e = [errors[dt, springs] for dt in (4e-4, 2e-4, 1e-4)]
        assert e[0] > 2 * e[1] > 4 * e[2]  # second order in dt
        assert e[2] <= 1e-4  # the default timestep
    assert Numerics().timestep == 1e-4


def test_force_sensors_count_tendon_springs_as_external():
    """MuJoCo 4 attributes spring forces to the bodies, so the rail sensor sees no spring load."""
    p, result, _ = run_case(Case("c", True, False), Params(), record_rate_hz=None)
    spring_load = result.trace["spring_force"].sum(axis=1).max()
    assert spring_load > 400  # the springs do carry the yoke's inertia ...
    assert np.abs(result.trace["F03"][:, 1]).max() < 1e-6  # ... and none of it goes through the rail


def _one_step_at_speed(springs: bool, friction: bool = False):
    """Step the paper's mechanism at constant speed for 0.07 s through the step kernel (with
    the bearing friction from t = 0 if `friction`); return its parameters, plant and a Trace
    whose row 0 is the last step, decoded."""
    from scotch_yoke_sim.sim.backends import SingleSim
    from scotch_yoke_sim.sim.kernel import Drive, StepKernel
    from scotch_yoke_sim.model.trace import Trace

    p = Params(springs=springs)
    plant = Plant(p)
    w = p.design_speed
    plant.start(0.0, w, w)
    drive = Drive(np.array([w]), np.zeros(1), np.array([0.0 if friction else math.inf]), np.array([1e3]))
    kernel = StepKernel(SingleSim(plant), [plant], drive, 700)
    for i in range(700):
        kernel.step(i, i + 1)
    tr = Trace(701)
    kernel.decode(0, tr.buffers, 700, 0)
    tr.n = 701
    last = Trace(1)
    for name, col in tr.buffers.items():
        last.buffers[name][0] = col[700]
    last.n = 1
    return p, plant, last


@pytest.mark.parametrize("springs", [False, True])
def test_reaction_vectors_have_the_papers_signs(springs):
    """F_ji is the force of link j on link i: each decoded vector equals its closed form (eq. 2-4
    and Newton per link), not just its magnitude."""
    from scotch_yoke_sim.model import analytic

    p, plant, tr = _one_step_at_speed(springs)
    ideal = analytic.reactions(p, tr["phi"][0], tr["dphi"][0], tr["ddphi"][0])
    for name in ("F01", "F21", "F23"):
        np.testing.assert_allclose(tr[name][0, :2], ideal[name], rtol=2e-4, atol=1e-3, err_msg=name)
    assert tr["M03"][0] == pytest.approx(float(analytic.rail_moment(p, tr["phi"][0], tr["dphi"][0], tr["ddphi"][0])),
                                         rel=2e-4, abs=1e-4)  # balanced: 2e-5 N m left by the soft loop


@pytest.mark.parametrize("springs", [False, True])
def test_joint_A_and_the_input_torque_equal_the_constraint_forces(springs):
    """F21 from the block's Newton law equals the connect equality's force, and the input torque
    (the sensor at O minus the applied friction) equals the drive equality's force: the decoding
    needs no constraint rows, which a mujoco.batch.Batch does not expose."""

    _, plant, tr = _one_step_at_speed(springs, friction=True)
    d = plant.data
    assert d.efc_type[0] == mujoco.mjtConstraint.mjCNSTR_EQUALITY and d.efc_id[3] == plant.eq_drive
    np.testing.assert_allclose(tr["F21"][0, :2], d.efc_force[:2], rtol=1e-9, atol=1e-9)
    assert tr["tau"][0] == pytest.approx(d.efc_force[3], rel=1e-9, abs=1e-10)
    assert tr["fric_total"][0] < -0.2  # applied against the rotation
    assert tr["fric_total"][0] == tr["fric_O"][0] + tr["fric_A"][0]


def test_plants_from_the_parsed_model_are_independent_and_as_a_fresh_parse():
    """build_spec copies one parsed MjSpec: a plant's parameters must not reach the next plant."""
    Plant(Params(yoke_mass=9.0, crank_length=0.2, spring_factor_upper_left=0.5))  # changes its copy
    cached = Plant(Params()).model
    fresh = Plant(Params(), model_xml=resources.model_xml() + "\n<!-- parsed again -->\n").model
    for name in dir(fresh):
        ref = getattr(fresh, name)
        if isinstance(ref, np.ndarray) and not name.startswith("name"):
            assert getattr(cached, name).tobytes() == ref.tobytes(), name
    assert cached.body("yoke").mass[0] == Params().yoke_mass


def test_the_model_file_is_parsed_once_and_copied_for_every_plant():
    """Parsing the MJCF costs about ten times a copy of the parsed spec: a sweep's plants copy."""
    from scotch_yoke_sim.model import spec as plant_module

    plant_module._parsed_once.cache_clear()
    for m in (4.0, 5.0, 6.0):
        Plant(Params(yoke_mass=m))
    info = plant_module._parsed_once.cache_info()
    assert (info.misses, info.hits) == (1, 2)


from hypothesis import HealthCheck, given, seed, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_TEMPLATE = Plant(Params())  # the paper's geometry, compiled once


@seed(19)
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(crank_mass=st.floats(0.5, 10.0), block_mass=st.floats(0.1, 3.0), yoke_mass=st.floats(1.0, 20.0),
       com=st.one_of(st.none(), st.floats(0.0, 0.1)), inertia=st.one_of(st.none(), st.floats(1e-4, 0.05)),
       factor=st.floats(0.8, 1.2), gap=st.floats(-0.002, 0.002), springs=st.booleans(),
       speed=st.floats(5.0, 60.0), mu=st.floats(0.0, 0.3))
def test_a_plant_made_on_a_template_has_the_compiled_models_fields_bit_for_bit(
        crank_mass, block_mass, yoke_mass, com, inertia, factor, gap, springs, speed, mu):
    """Its `fields`, set into a copy of the template's model, and mj_setConst for the fields derived
    from them, give every array of the model that compiling its parameters gives, bit for bit."""
    import copy

    p = Params(crank_mass=crank_mass, block_mass=block_mass, yoke_mass=yoke_mass, crank_com=com,
               crank_inertia=inertia, spring_factor_upper_left=factor, seat_gap_lower=gap, springs=springs,
               design_speed=speed, friction_slot=mu)
    template = _TEMPLATE if com is None or com >= 1e-6 else Plant(Params(crank_com=0.0))  # (geometry_key: a "simple" crank)
    made, compiled = Plant(p, template=template), Plant(p)
    assert made.model is template.model and made.params is p
    m = copy.copy(template.model)
    for name, value in made.fields.items():
        getattr(m, name)[...] = value
    mujoco.mj_setConst(m, mujoco.MjData(m))
    for name in dir(compiled.model):
        value = getattr(compiled.model, name, None)
        if isinstance(value, np.ndarray):
            assert value.tobytes() == getattr(m, name).tobytes(), name
    np.testing.assert_array_equal(made.spring_stiffnesses, compiled.spring_stiffnesses)
    np.testing.assert_array_equal(made.spring_free_lengths, compiled.spring_free_lengths)
    assert made.xml == compiled.xml  # its own MJCF, not the template's


def test_a_template_must_share_the_geometry_numerics_and_mjcf():
    with pytest.raises(ValueError, match="geometry_key, numerics and MJCF"):
        Plant(Params(crank_length=0.12), template=_TEMPLATE)
    with pytest.raises(ValueError, match="geometry_key, numerics and MJCF"):
        Plant(Params(), Numerics(timestep=5e-5), template=_TEMPLATE)
