"""The drive's figures of real runs against their closed forms (model.drive_loads and first
principles), each within 1e-3: what a motor, a bearing and a frame are chosen by."""

from __future__ import annotations

import math

import pytest

from scotch_yoke_sim.config.settings import CASES, ControllerSettings, LoopSettings
from scotch_yoke_sim.model import analytic, drive_loads
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.runner.closed_loop import run_closed_loop
from scotch_yoke_sim.runner.constant_speed import run_case

P = Params()  # the paper's example (eq. 23): w = 10 pi rad/s
REL = 1e-3


@pytest.fixture(scope="module")
def runs() -> dict[str, dict[str, float]]:
    return {c.name: run_case(c, P, record_rate_hz=None)[2] for c in CASES}


def test_the_unbalanced_drive_torque_rms_and_power_are_eq_6s(runs):
    f, l, m3, w = runs["unbalanced"], P.crank_length, P.yoke_mass, P.design_speed
    assert f["input_torque_rms"] == pytest.approx(0.5 * l**2 * m3 * w**2 / math.sqrt(2), rel=REL)  # 17.447 N m
    assert f["power_peak"] == pytest.approx(0.5 * m3 * l**2 * w**3, rel=REL)  # 24.674 N m x 10 pi = 775.2 W
    assert f["power_min"] == pytest.approx(-0.5 * m3 * l**2 * w**3, rel=REL)  # it regenerates as much
    assert abs(f["power_mean"]) < REL * f["power_peak"]
    assert f["regenerated_energy_per_rev"] == pytest.approx(-m3 * l**2 * w**2, rel=REL)  # half of each revolution
    assert drive_loads.unbalanced_torque_rms(P) == pytest.approx(17.447, abs=5e-4)  # the figure


def test_the_balanced_drive_spends_the_bearing_friction_only(runs):
    f = runs["balanced_friction"]
    F01, F21 = analytic.balanced_reactions(P)
    M_fr = sum(analytic.bearing_friction(P, F01, F21))  # 0.4839 N m, eq. 20-21
    assert f["energy_per_rev"] == pytest.approx(2 * math.pi * M_fr, rel=REL)
    assert f["input_torque_rms"] == pytest.approx(M_fr, rel=REL)
    assert f["regenerated_energy_per_rev"] == 0.0
    assert runs["balanced"]["input_torque_rms"] < 1e-4  # frictionless and balanced: nothing to drive


def test_bearing_equivalent_loads_and_the_life_ratio(runs):
    b, u = runs["balanced"], runs["unbalanced"]
    F01, F21 = analytic.balanced_reactions(P)
    for kind in ("ball", "roller"):  # constant balanced reactions: P = |F| (197.39 N, 49.35 N)
        assert b[f"bearing_O_load_{kind}"] == pytest.approx(F01, rel=REL)
        assert b[f"bearing_A_load_{kind}"] == pytest.approx(F21, rel=REL)
    closed_u = drive_loads.revolution(P.replace(springs=False))
    for j in ("O", "A"):
        for kind, p in (("ball", 3.0), ("roller", 10 / 3)):
            sim_ratio = (u[f"bearing_{j}_load_{kind}"] / b[f"bearing_{j}_load_{kind}"]) ** p  # L10 balanced / unbalanced
            closed = (closed_u[f"bearing_{j}_load_{kind}"] / (F01 if j == "O" else F21)) ** p
            assert sim_ratio == pytest.approx(closed, rel=REL)
            assert sim_ratio > (1.5 if j == "O" else 100)  # the pin bearing lives 300 times longer


def test_the_shaking_force_is_not_reduced_by_the_springs(runs):
    lo, hi = drive_loads.shaking_force_range(P)
    m1r, l, w2 = P.crank_mass * P.r_S1, P.crank_length, P.design_speed**2
    assert (lo, hi) == pytest.approx(((m1r + P.block_mass * l) * w2, (m1r + (P.block_mass + P.yoke_mass) * l) * w2))
    for case in ("unbalanced", "balanced", "balanced_friction"):
        assert runs[case]["shaking_force_min"] == pytest.approx(lo, rel=REL)  # 197.39 N
        assert runs[case]["shaking_force_max"] == pytest.approx(hi, rel=REL)  # 690.87 N
        # the moment through bearing O, the rail and the seats is the input torque at constant speed
        assert runs[case]["shaking_moment_max"] == pytest.approx(runs[case]["input_torque_peak"], rel=REL, abs=1e-4)


def test_sliding_work_of_slot_and_rail(runs):
    u, b = runs["unbalanced"], runs["balanced"]
    l, m3, w = P.crank_length, P.yoke_mass, P.design_speed
    assert u["slot_sliding_work_per_rev"] == pytest.approx(math.pi * m3 * l**2 * w**2, rel=REL)
    assert u["rail_sliding_work_per_rev"] == pytest.approx(8 * m3 * l**3 * w**2 / (3 * P.rail_guide_spacing), rel=REL)
    assert b["slot_sliding_work_per_rev"] < 1e-5 * u["slot_sliding_work_per_rev"]
    assert b["rail_sliding_work_per_rev"] < 1e-5 * u["rail_sliding_work_per_rev"]


def test_every_simulated_figure_matches_its_closed_form(runs):
    for case, f in runs.items():
        for key, closed in f.items():
            if key.endswith("_analytic") and key[:-9] in f and abs(closed) > 1e-2:
                if key.startswith(("torque_", "F", "M03", "friction", "spring")):
                    continue  # the paper's figures, checked by their own tests
                assert f[key[:-9]] == pytest.approx(closed, rel=REL), (case, key)


def test_the_drive_inertia_adds_half_j_w_squared_to_a_start_from_rest():
    """A smooth start from rest to w without friction: the drive puts in the kinetic and spring
    energy; a rotor of inertia J_d on the crank (MuJoCo's armature, the controller's Delta) adds
    exactly 0.5 J_d w^2."""
    loop = LoopSettings(duration=1.6, friction_start=None, reference="smooth-start", ramp_time=1.0, record_rate_hz=None)
    c = ControllerSettings(T_P=0.1, T_R=0.1, compensate_residual=True)
    energy = {}
    for J in (0.0, 0.02):
        result, f = run_closed_loop(P.replace(drive_inertia=J), c, loop)
        assert result.complete and f["speed_settle_1pct"] == f["speed_settle_1pct"]
        energy[J] = f["energy_per_rev"] * f["revolutions"]
    assert energy[0.02] - energy[0.0] == pytest.approx(0.5 * 0.02 * P.design_speed**2, rel=REL)


def test_the_breakpoints_are_where_a_semi_axis_vanishes_and_where_regeneration_starts():
    """drive_loads.breakpoints over 8 pi to 12 pi rad/s for eq. 14's springs: the reaction ellipses'
    semi-axes across the rail vanish at w^2 = k / m3 (F23), k / (m2 + m3) (F21) and
    k l / (m1 r_S1 + (m2 + m3) l) (F01); the other two are where the least input torque of a
    revolution is 0, one on each side of sqrt(k / m3), regenerating outside them, not inside."""
    k, l = P.k, P.crank_length
    m1r, m2, m3 = P.crank_mass * P.r_S1, P.block_mass, P.yoke_mass
    got = drive_loads.breakpoints(P, 8 * math.pi, 12 * math.pi)
    axes = [math.sqrt(k / m3), math.sqrt(k / (m2 + m3)), math.sqrt(k * l / (m1r + (m2 + m3) * l))]
    for w in axes:
        assert min(abs(g - w) for g in got) < 1e-9 * w
    onsets = [g for g in got if min(abs(g - w) for w in axes) > 1e-6]
    assert len(got) == 5 and len(onsets) == 2 and onsets[0] < math.sqrt(k / m3) < onsets[1]
    regen = lambda w: drive_loads.revolution(P, w, friction=True)["regenerated_energy_per_rev"]  # noqa: E731
    assert regen(onsets[0] - 0.01) < 0 and regen(onsets[1] + 0.01) < 0
    assert regen(onsets[0] + 0.01) == regen(onsets[1] - 0.01) == 0.0
    assert drive_loads.breakpoints(P.replace(springs=False), 8 * math.pi, 12 * math.pi) == []
