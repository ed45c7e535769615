"""The paper's constant-speed study in MuJoCo (Figures 2, 3, 6, 7) against the closed forms and the paper."""

import math

import numpy as np
import pytest

from scotch_yoke_sim.model import analytic
from scotch_yoke_sim.runner.constant_speed import run_case
from scotch_yoke_sim.config.settings import Case
from scotch_yoke_sim.metrics.constant_speed import last_cycle, reductions
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.model.trace import in_plane

PAPER_F01, PAPER_F21 = 197.39, 49.35  # N, the paper's balanced reactions


def cycle(run):
    params, result, _ = run
    return params, result.trace, last_cycle(result.trace, params.design_speed)


def test_balanced_reactions_constant_at_every_sample(paper_runs):
    p, tr, sl = cycle(paper_runs["balanced"])
    F01, F21 = in_plane(tr["F01"][sl]), in_plane(tr["F21"][sl])
    assert len(F01) >= 1000
    assert np.all(np.abs(F01 / PAPER_F01 - 1) < 5e-4)
    assert np.all(np.abs(F21 / PAPER_F21 - 1) < 5e-4)
    F01_a, F21_a = analytic.balanced_reactions(p)
    assert np.all(np.abs(F01 / F01_a - 1) < 1e-4) and np.all(np.abs(F21 / F21_a - 1) < 1e-4)
    # prismatic reactions vanish, and so does the inertial input torque
    assert in_plane(tr["F23"][sl]).max() < 0.1
    assert in_plane(tr["F03"][sl]).max() < 0.1
    assert np.abs(tr["M03"][sl]).max() < 0.01
    assert np.abs(tr["tau"][sl]).max() < 0.05


def test_unbalanced_torque_and_peaks(paper_runs):
    f = paper_runs["unbalanced"][2]
    assert f["torque_amplitude_sim"] == pytest.approx(24.674, rel=2e-3)
    assert f["F21_max_sim"] == pytest.approx(542.83, rel=2e-3)
    assert f["F01_max_sim"] == pytest.approx(690.87, rel=2e-3)
    assert f["F23_max_sim"] == pytest.approx(493.48, rel=2e-3)
    p, tr, sl = cycle(paper_runs["unbalanced"])
    # sample by sample, the input torque is eq. 6 and the reactions are the closed forms
    assert np.allclose(tr["tau"][sl], analytic.inertial_input_torque(p, tr["phi"][sl]), atol=0.01)
    ideal = analytic.constant_speed_reaction_magnitudes(p, tr["phi"][sl])
    assert np.allclose(in_plane(tr["F01"][sl]), ideal["F01"], rtol=1e-4, atol=0.01)
    assert np.allclose(in_plane(tr["F21"][sl]), ideal["F21"], rtol=1e-4, atol=0.01)
    # the ideal rail carries the off-centre slot force as a moment: M03 = -l cos(phi) F23_y
    assert np.allclose(tr["M03"][sl], -p.crank_length * np.cos(tr["phi"][sl]) * tr["F23"][sl][:, 1], atol=1e-3)


def test_reductions_match_the_paper(paper_runs):
    r = reductions({name: run[2] for name, run in paper_runs.items()})
    assert r["joint_A_sim"] == pytest.approx(90.9, abs=0.1)  # paper: about 91 %
    assert r["joint_O_sim"] == pytest.approx(71.4, abs=0.1)  # paper: about 72 %
    assert r["input_torque_sim"] == pytest.approx(98.0, abs=0.1)  # paper: 98 %


def test_balanced_friction_torque_is_constant_0_4839(paper_runs):
    p, tr, sl = cycle(paper_runs["balanced_friction"])
    tau = tr["tau"][sl]
    assert np.all(np.abs(tau / 0.4839 - 1) < 1e-2)
    assert tau.max() - tau.min() < 1e-3 * tau.mean()  # constant over the cycle: no chattering
    # split between the joints as eq. 20 says: 0.3871 at O, 0.0968 at A
    assert np.abs(tr["fric_O"][sl]).mean() == pytest.approx(0.3871, abs=2e-4)
    assert np.abs(tr["fric_A"][sl]).mean() == pytest.approx(0.0968, abs=2e-4)
    # MuJoCo's dry-friction constraint applied exactly the level set from the reactions
    assert np.allclose(tr["fric_total"][sl], tr["fric_O"][sl] + tr["fric_A"][sl], rtol=1e-6)
    assert np.all(tr["fric_total"][sl] < 0)  # opposing the positive crank speed


def test_unbalanced_friction_follows_the_load_sample_by_sample(paper_runs):
    p, tr, sl = cycle(paper_runs["unbalanced_friction"])
    measured = tr["tau"][sl] - analytic.drive_torque(p, tr["phi"][sl], tr["dphi"][sl], tr["ddphi"][sl])
    eq20 = sum(analytic.bearing_friction(p, in_plane(tr["F01"][sl]), in_plane(tr["F21"][sl])))
    assert np.all(np.abs(measured / eq20 - 1) < 0.02)
    assert eq20.max() / eq20.min() > 4  # it really varies with the load over the cycle
    # and it is eq. 20-21 with the closed-form reactions: e mu cos(atan mu) (|F01| + |F21|)
    ideal = analytic.constant_speed_reaction_magnitudes(p, tr["phi"][sl])
    c = 0.01 * 0.2 * math.cos(math.atan(0.2))
    assert np.allclose(measured, c * (ideal["F01"] + ideal["F21"]), rtol=0.02)


def test_spring_displacement_and_half_strokes(paper_runs):
    p, tr, sl = cycle(paper_runs["balanced"])
    s, forces = tr["s"][sl], tr["spring_force"][sl]
    assert np.allclose(s, p.crank_length * np.sin(tr["phi"][sl]), atol=1e-5)  # eq. 15: x = l_OA sin(phi)
    upper, lower = forces[:, :2].sum(1), forces[:, 2:].sum(1)
    assert upper[s < 0].max() == 0.0 and lower[s > 0].max() == 0.0
    assert np.allclose(upper[s > 0], p.k * s[s > 0], rtol=1e-6)
    assert np.allclose(lower[s < 0], -p.k * s[s < 0], rtol=1e-6)
    assert np.allclose(forces[:, 0], forces[:, 1])  # left and right springs share each pair's load


@pytest.mark.parametrize(
    "changes",
    [
        {"yoke_mass": 7.0},
        {"design_speed": 8 * math.pi},
        {"crank_length": 0.15, "crank_mass": 4.0},
        {"block_mass": 1.2, "yoke_mass": 3.0, "design_speed": 12 * math.pi},
    ],
)
def test_other_parameter_sets_follow_their_closed_forms(changes):
    base = Params(**changes)
    for springs in (True, False):
        p, result, f = run_case(Case("c", springs=springs, friction=False), base, record_rate_hz=None)
        F01_a = analytic.constant_speed_reaction_magnitudes(p, result.trace["phi"])["F01"]
        assert f["F01_max_rel_error"] < 1e-4 and f["F21_max_rel_error"] < 1e-4
        if springs:
            F01, F21 = analytic.balanced_reactions(p)
            assert f["F01_max_sim"] == pytest.approx(F01, rel=2e-4) and f["F21_max_sim"] == pytest.approx(F21, rel=2e-4)
            assert f["torque_peak_sim"] < 1e-3 * analytic.unbalanced_peaks(p)["torque"]
        else:
            assert f["torque_amplitude_sim"] == pytest.approx(analytic.unbalanced_peaks(p)["torque"], rel=2e-3)
            assert f["F01_max_sim"] == pytest.approx(F01_a.max(), rel=2e-4)


def test_coulomb_friction_in_the_slot_dissipates_mu_N_v():
    """Optional prismatic friction: the extra input power is mu |N| |v_slot| sample by sample."""
    base, mu = Params(springs=False), 0.1
    _, dry, _ = run_case(Case("c", False, True), base.replace(friction_O=0.0, friction_A=0.0, friction_slot=mu),
                         record_rate_hz=None)
    tr = dry.trace
    sl = last_cycle(tr, base.design_speed)
    frictionless = analytic.drive_torque(base, tr["phi"][sl], tr["dphi"][sl], tr["ddphi"][sl])
    power = (tr["tau"][sl] - frictionless) * tr["dphi"][sl]  # W, what the slot friction takes
    N = np.hypot(tr["F23"][sl][:, 1], tr["F23"][sl][:, 2])  # across the slot, block weight included
    v_slot = np.abs(np.gradient(tr["block_x"][sl], tr["t"][sl]))
    moving = v_slot > 0.2 * v_slot.max()  # away from the slot's reversal points
    expected = mu * N * v_slot
    assert np.allclose(power[moving], expected[moving], rtol=0.03)
    assert expected.max() > 10.0  # a real load: up to 0.1 * 493 N * 3.1 m/s


def test_a_5_percent_left_right_mismatch_loads_the_rail_with_its_closed_form():
    """Left springs 2.5 % stiffer, right 2.5 % softer (a 5 % mismatch; each pair's total is still
    k): the input torque stays balanced, but the rail carries the couple b (k_right - k_left) s,
    whose peak is 0.05 (k/2) b l (b: the springs' arm); a perfect set leaves M03 at 2e-5 N m."""
    from scotch_yoke_sim.model.plant import Plant

    p = Params(spring_factor_upper_left=1.025, spring_factor_upper_right=0.975,
               spring_factor_lower_left=1.025, spring_factor_lower_right=0.975)
    b = Plant(p).spring_arms[1]
    _, result, f = run_case(Case("balanced", True, False), p, record_rate_hz=None)
    peak = 0.05 * p.k / 2 * b * p.crank_length
    assert peak == pytest.approx(1.2337, rel=1e-4)
    assert f["M03_max_sim"] == pytest.approx(peak, rel=1e-3)
    assert f["M03_max_analytic"] == pytest.approx(peak, rel=1e-4)  # the closed form at the simulated angles
    tr = result.trace
    sl = last_cycle(tr, p.design_speed)
    closed = analytic.rail_moment(p, tr["phi"][sl], tr["dphi"][sl], tr["ddphi"][sl], arms=Plant(p).spring_arms)
    assert np.abs(tr["M03"][sl] - closed).max() < 1e-3 * peak  # sample by sample, sign included
    assert f["torque_amplitude_sim"] < 1e-4  # R(s) = k s still: nothing reaches the input torque


@pytest.mark.parametrize("gap", [0.002, -0.002])
def test_a_seat_gap_leaves_the_residual_input_torque_of_its_closed_form(gap):
    """Both pairs with a 2 mm gap (a dead zone around s = 0) or a 2 mm overlap (preload), at the
    tuned speed: residual amplitude k |delta| sqrt(l^2 - delta^2) = 0.987 N m, peaking where the
    pairs engage; without the gap the amplitude is 2e-5 N m."""
    p = Params(seat_gap_upper=gap, seat_gap_lower=gap)
    _, result, f = run_case(Case("balanced", True, False), p, record_rate_hz=None)
    closed = analytic.seat_gap_residual_amplitude(p)
    assert closed == pytest.approx(p.k * abs(gap) * math.sqrt(p.crank_length**2 - gap**2))
    assert f["torque_amplitude_sim"] == pytest.approx(closed, rel=1e-3)
    tr = result.trace
    sl = last_cycle(tr, p.design_speed)
    tau_closed = analytic.residual_torque(p, tr["phi"][sl], tr["dphi"][sl])
    assert np.abs(tr["tau"][sl] - tau_closed).max() < 1e-3 * closed  # sample by sample, sign included
    np.testing.assert_allclose(tr["spring_force"][sl], analytic.spring_forces(p, tr["s"][sl]), atol=1e-3 * p.k * 1e-3)
