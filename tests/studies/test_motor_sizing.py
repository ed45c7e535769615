"""studies.motor_sizing: a duty's figures from its operating points, against closed forms and
first principles: the RMS-optimal k = m3 E_t[w^2] of a two-speed duty found by simulation, the
balanced crank bearing's constant 197.39 N, L10 ratios, and the rotor's inertia in the peak."""

import math

import numpy as np
import pytest

from scotch_yoke_sim.config import duty as duties
from scotch_yoke_sim.config.duty import OperatingPoint
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.model.resources import CATALOGUES_DIR, shipped_file
from scotch_yoke_sim.runner.sweep import run_batch
from scotch_yoke_sim.config import catalogue
from scotch_yoke_sim.sizing.bearings import life_ratio
from scotch_yoke_sim.sizing.motor import Motor
from scotch_yoke_sim.studies import motor_sizing as sizing, spring_design as design

P = Params()
W0 = P.design_speed
CATALOGUE = catalogue.read(shipped_file(CATALOGUES_DIR, "example_catalogue.toml"))


def test_the_rms_optimal_k_of_a_two_speed_duty_minimises_the_simulated_rms_torque():
    """Without friction the residual torque's mean square over the duty is a parabola in k with its
    vertex at m3 E_t[w^2]; three simulated stiffnesses around it find the vertex within 1e-3."""
    duty = duties.two_speed(0.8 * W0, 2.0, 1.2 * W0, 3.0)
    k_rms = sizing.rms_optimal_stiffness(P, duty)
    assert k_rms == pytest.approx(P.yoke_mass * (2 * (0.8 * W0) ** 2 + 3 * (1.2 * W0) ** 2) / 5, rel=1e-14)
    ks = {f"k{i}": k_rms * f for i, f in enumerate((0.9, 1.0, 1.1))}
    points = duty.operating_points()
    assert [(op.speed, op.seconds) for op in points] == [(0.8 * W0, 2.0), (1.2 * W0, 3.0)]
    cases = {name: ("balanced", None) for name in ks}
    variants = design.speed_variants(P, ks, [op.speed for op in points], cases, cycles=2)
    rows = run_batch([(name, s) for name, _, s in variants])
    rms = {}
    for name in ks:
        figs = [(op, {k.split(".", 1)[1]: v for k, v in row.figures.items() if k.startswith("balanced.")})
                for (_, (mech, w), _), row in zip(variants, rows) if mech == name
                for op in points if op.speed == w]
        rms[name] = sizing.combine(figs)["input_torque_rms"]
    k = np.array(list(ks.values()))
    a, b, _ = np.polyfit(k, np.array(list(rms.values())) ** 2, 2)
    assert -b / (2 * a) == pytest.approx(k_rms, rel=1e-3)
    assert rms["k1"] < min(rms["k0"], rms["k2"])


def test_one_hold_gives_the_points_figures_and_weights_follow_time_and_revolutions():
    a = {"input_torque_rms": 3.0, "input_torque_peak": 5.0, "power_mean": 10.0, "power_peak": 20.0, "power_min": -4.0,
         "energy_per_rev": 2.0, "regenerated_energy_per_rev": -1.0, "shaking_force_max": 100.0,
         "shaking_moment_max": 5.0, "slot_sliding_work_per_rev": 1.0, "rail_sliding_work_per_rev": 0.5,
         "bearing_O_load_ball": 200.0, "bearing_O_load_roller": 200.0, "bearing_A_load_ball": 50.0,
         "bearing_A_load_roller": 50.0}
    one = sizing.combine([(OperatingPoint(10.0, 2.0), a)])
    assert one["input_torque_rms"] == 3.0 and one["energy_per_cycle"] == pytest.approx(2.0 * 20.0 / (2 * math.pi))
    b = a | {"input_torque_rms": 4.0, "bearing_O_load_ball": 400.0}
    two = sizing.combine([(OperatingPoint(10.0, 1.0), a), (OperatingPoint(30.0, 1.0), b)])
    assert two["input_torque_rms"] == pytest.approx(math.sqrt((9 + 16) / 2))  # by time
    assert two["bearing_O_load_ball"] == pytest.approx(((1 * 200.0**3 + 3 * 400.0**3) / 4) ** (1 / 3))  # by revolutions


@pytest.fixture(scope="module")
def at_w0():
    """size-motor at the paper's constant 10 pi rad/s (one hold), the shipped catalogue."""
    study = sizing.plan(P, duties.points([[0.0, W0], [1.0, W0]]), CATALOGUE)
    return study, {r.name: r for r in sizing.results(study, sizing.simulate(study))}


def test_at_the_design_speed_the_balanced_crank_bearing_carries_a_constant_197_39_n(at_w0):
    study, res = at_w0
    assert res["eq14"].stiffness == res["k*"].stiffness == pytest.approx(res["k_rms"].stiffness, rel=1e-14)
    for kind in ("ball", "roller"):
        assert res["eq14"].simulated[f"bearing_O_load_{kind}"] == pytest.approx(197.39, rel=1e-3)  # the paper's |F01|
        assert res["eq14"].simulated[f"bearing_A_load_{kind}"] == pytest.approx(49.35, rel=1e-3)  # the paper's |F21|
    for r in res.values():
        assert r.off() == [], (r.name, {k: (r.simulated[k], r.closed_form[k]) for k in r.off()})
    for j in ("O", "A"):  # L10 of balanced over unbalanced, from the closed-form reaction curves
        for (joint, name), (rev, _) in res["eq14"].lives.items():
            if joint != j:
                continue
            kind = next(b.type for b in CATALOGUE.bearings if b.name == name)
            closed = life_ratio(res["eq14"].closed_form[f"bearing_{j}_load_{kind}"],
                                res["unbalanced"].closed_form[f"bearing_{j}_load_{kind}"], kind)
            assert rev / res["unbalanced"].lives[(j, name)][0] == pytest.approx(closed, rel=3e-3)
            assert closed > 1.0
    # unbalanced: its inertial torque's RMS 0.5 l^2 m3 w^2 / sqrt 2 plus the friction's share
    assert res["unbalanced"].simulated["input_torque_rms"] > 0.5 * 0.1**2 * 5.0 * W0**2 / math.sqrt(2)
    assert study.acceleration_peak == 0.0


def test_the_shaking_force_is_the_same_with_and_without_springs(at_w0):
    _, res = at_w0
    top = res["unbalanced"].simulated["shaking_force_max"]
    m1r, l = P.crank_mass * P.r_S1, P.crank_length
    assert top == pytest.approx((m1r + (P.block_mass + P.yoke_mass) * l) * W0**2, rel=1e-3)
    assert all(r.simulated["shaking_force_max"] == pytest.approx(top, rel=1e-3) for r in res.values())


def test_a_heavier_rotor_raises_the_peak_by_the_ramps_acceleration_times_its_inertia():
    duty = duties.points([[0.0, 0.8 * W0], [1.0, 0.8 * W0], [1.5, 1.2 * W0], [3.0, 1.2 * W0]])
    study = sizing.plan(P, duty, CATALOGUE)
    assert study.acceleration_peak == pytest.approx(0.4 * W0 / 0.5)
    light = Motor("light", 10.0, 30.0, 50.0, 60.0, 0.0, 1.0, 1.0)
    heavy = Motor("heavy", 10.0, 30.0, 50.0, 60.0, 1e-3, 1.0, 1.0, gear_ratio=3.0)
    figs = {"input_torque_rms": 5.0, "input_torque_peak": 8.0, "power_mean": 1.0, "crank_speed_peak": 38.0}
    d = sizing.motor_load(study, figs, heavy).torque_peak - sizing.motor_load(study, figs, light).torque_peak
    assert d == pytest.approx(study.acceleration_peak * 9e-3)  # a J_r N^2
    assert sizing.motor_load(study, figs, light).torque_peak == pytest.approx(8.0 + study.acceleration_peak * 0.065)


def test_imperfect_springs_are_refused():
    with pytest.raises(design.DesignError, match="spring_factor_"):
        sizing.plan(P.replace(spring_factor_upper_left=1.1), duties.points([[0, W0], [1, W0]]), CATALOGUE)
