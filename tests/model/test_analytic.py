"""The closed forms against hand-derived values and against each other."""

import math

import numpy as np
import pytest

from scotch_yoke_sim.model import analytic
from scotch_yoke_sim.model.params import Params

P = Params()


def test_eq6_amplitude_and_sign():
    phi = np.linspace(0, 2 * np.pi, 1441)
    m_in = analytic.inertial_input_torque(P, phi)
    assert m_in.max() == pytest.approx(0.5 * 5 * 0.01 * (10 * math.pi) ** 2, rel=1e-6)  # 24.674 N m
    # eq. 6 comes from eq. 1: M_IN = (1/phi') dT/dt with T of eq. 5 at constant speed
    w = P.design_speed
    T = 0.5 * w**2 * analytic.inertia(P, phi)
    dT_dt = np.gradient(T, phi) * w
    assert np.allclose(m_in[5:-5], dT_dt[5:-5] / w, atol=1e-3)


def test_balanced_reactions_are_constant_and_match_hand_values():
    phi = np.linspace(0, 2 * np.pi, 361)
    mags = analytic.constant_speed_reaction_magnitudes(P, phi)
    F01, F21 = analytic.balanced_reactions(P)
    assert F01 == pytest.approx((3 * 0.05 + 0.5 * 0.1) * (10 * math.pi) ** 2)
    assert F21 == pytest.approx(0.5 * 0.1 * (10 * math.pi) ** 2)
    assert np.allclose(mags["F01"], F01) and np.allclose(mags["F21"], F21)
    assert np.allclose(mags["F23"], 0.0, atol=1e-9)


def test_unbalanced_peaks_and_reductions():
    u = Params(springs=False)
    phi = np.linspace(0, 2 * np.pi, 3601)
    mags = analytic.constant_speed_reaction_magnitudes(u, phi)
    peaks = analytic.unbalanced_peaks(u)
    assert mags["F01"].max() == pytest.approx(peaks["F01"], rel=1e-6) == pytest.approx(690.87, abs=0.01)
    assert mags["F21"].max() == pytest.approx(peaks["F21"], rel=1e-6) == pytest.approx(542.83, abs=0.01)
    assert mags["F23"].max() == pytest.approx(493.48, abs=0.01)
    F01b, F21b = analytic.balanced_reactions(P)
    assert 100 * (1 - F21b / peaks["F21"]) == pytest.approx(90.9, abs=0.05)
    assert 100 * (1 - F01b / peaks["F01"]) == pytest.approx(71.4, abs=0.05)


def test_reactions_balance_forces_on_every_link():
    rng = np.random.default_rng(1)
    phi, dphi, ddphi = rng.uniform(-3, 3, 50), rng.uniform(-40, 40, 50), rng.uniform(-100, 100, 50)
    r = analytic.reactions(P, phi, dphi, ddphi)
    l = P.crank_length
    a_A = l * np.stack([-np.sin(phi) * ddphi - np.cos(phi) * dphi**2, np.cos(phi) * ddphi - np.sin(phi) * dphi**2], -1)
    # crank: F01 + F21 = m1 a_S1
    assert np.allclose(r["F01"] + r["F21"], P.crank_mass * 0.5 * a_A)
    # moment balance about O: tau + (r_A x F21)_z = I_O phi'' gives the same torque as Lagrange's EOM
    r_A = l * np.stack([np.cos(phi), np.sin(phi)], -1)
    moment_A = r_A[:, 0] * r["F21"][:, 1] - r_A[:, 1] * r["F21"][:, 0]
    I_O = P.I_S1 + P.crank_mass * P.r_S1**2
    tau = I_O * ddphi - moment_A
    assert np.allclose(tau, analytic.drive_torque(P, phi, dphi, ddphi), rtol=1e-9, atol=1e-9)


def test_springs_cancel_residual_only_at_design_speed():
    phi = np.linspace(0, np.pi, 181)
    assert np.allclose(analytic.residual_torque(P, phi, P.design_speed), 0.0, atol=1e-9)
    off = analytic.residual_torque(P, phi, 0.8 * P.design_speed)
    assert np.abs(off).max() == pytest.approx(0.5 * 0.01 * (P.k - 5 * (0.8 * P.design_speed) ** 2), rel=1e-3)


def test_spring_displacement_and_bearing_friction():
    assert analytic.spring_displacement(P, math.pi / 2) == pytest.approx(0.1)
    M_O, M_A = analytic.bearing_friction(P, *analytic.balanced_reactions(P))
    assert M_O + M_A == pytest.approx(0.01 * 0.2 * math.cos(math.atan(0.2)) * (197.392 + 49.348), rel=1e-4)
    assert M_O + M_A == pytest.approx(0.4839, abs=1e-4)


def test_spring_forces_with_factors_and_seat_gaps():
    p = Params(spring_factor_upper_left=1.1, seat_gap_upper=0.01, seat_gap_lower=-0.01)
    k2 = P.k / 2
    f = analytic.spring_forces(p, np.array([0.05, 0.0, -0.05]))
    np.testing.assert_allclose(f[0], [1.1 * k2 * 0.04, k2 * 0.04, 0.0, 0.0])  # upper engaged past the 1 cm gap
    np.testing.assert_allclose(f[1], [0.0, 0.0, k2 * 0.01, k2 * 0.01])  # lower preloaded by its 1 cm overlap
    np.testing.assert_allclose(f[2], [0.0, 0.0, k2 * 0.06, k2 * 0.06])
    assert analytic.spring_restoring_force(P, 0.03) == pytest.approx(P.k * 0.03)  # perfect: R = k s
    assert analytic.pair_peak_forces(p) == pytest.approx((2.1 * k2 * 0.09, P.k * 0.11))
    assert analytic.pair_peak_forces(P) == pytest.approx((P.k * P.x_max,) * 2)


@pytest.mark.parametrize("upper, lower, count", [
    (-3e-4, 4e-4, 4),  # an overlap and a gap: each pair at its own two angles
    (0.01, -0.01, 2),  # the upper pair engages where the lower (preloaded) lets go
    (0.0, 0.0, 2),  # a perfect set: both at s = 0
    (0.1, 0.05, 2),  # a gap of the whole crank: that pair only touches, at the stroke's end
])
def test_spring_engagement_angles_are_where_a_spring_touches_its_seat(upper, lower, count):
    p = Params(seat_gap_upper=upper, seat_gap_lower=lower)
    angles = analytic.spring_engagement_angles(p)
    assert len(angles) == count and all(0 <= a < 2 * np.pi for a in angles) and angles == sorted(angles)
    for a in angles:  # one spring's compression is zero there: its force starts
        c = analytic.SIDES * p.crank_length * np.sin(a) - np.array(p.spring_gaps)
        assert np.min(np.abs(c)) <= 1e-15
        before, after = analytic.spring_forces(p, p.crank_length * np.sin(np.array([a - 1e-6, a + 1e-6])))
        assert not np.array_equal(before > 0, after > 0)  # a pair engages or lets go


def test_general_residual_torque_reduces_to_the_perfect_sets():
    phi = np.linspace(-np.pi, np.pi, 721)
    tiny = Params(seat_gap_upper=1e-300)  # not "perfect", so the general branch runs
    for w in (0.7 * P.design_speed, P.design_speed, 1.3 * P.design_speed):
        np.testing.assert_allclose(analytic.residual_torque(tiny, phi, w), analytic.residual_torque(P, phi, w),
                                   atol=1e-12)
        assert np.abs(analytic.residual_torque(P, phi, w)).max() == pytest.approx(
            float(analytic.residual_amplitude(P, w)), rel=1e-4)
    with pytest.raises(ValueError, match="perfect spring set"):
        analytic.residual_amplitude(tiny, P.design_speed)


@pytest.mark.parametrize("gap", [0.002, -0.002, 0.03, -0.05, 0.08])
def test_seat_gap_amplitude_is_the_largest_residual_over_the_cycle(gap):
    """The closed form k |delta| sqrt(l^2 - delta^2) (or 0.5 k l^2 past 45 deg) against a dense
    evaluation of the EOM's residual r(phi) at the tuned speed."""
    p = Params(seat_gap_upper=gap, seat_gap_lower=gap)
    phi = np.linspace(-np.pi, np.pi, 2_000_001)
    r = analytic.residual_torque(p, phi, p.design_speed)
    assert (r.max() - r.min()) / 2 == pytest.approx(analytic.seat_gap_residual_amplitude(p), rel=1e-6)


def test_a_left_right_mismatch_loads_the_rail_with_the_springs_couple():
    arms = np.array([-0.1, 0.1, -0.1, 0.1])
    p = Params(spring_factor_upper_left=1.025, spring_factor_upper_right=0.975)
    phi = np.linspace(0, np.pi, 181)
    M = analytic.rail_moment(p, phi, p.design_speed, arms=arms)
    # the upper pair's total is k, so F23 = 0 at the tuned speed; the couple is 0.1 arm (0.05 k/2) s
    np.testing.assert_allclose(M, -0.1 * 0.05 * P.k / 2 * 0.1 * np.sin(phi), atol=1e-12)
    with pytest.raises(ValueError, match="arms"):
        analytic.rail_moment(p, phi, p.design_speed)
    assert np.abs(analytic.rail_moment(P, phi, P.design_speed)).max() < 1e-12


@pytest.mark.parametrize("k_over_m3w2", [0.0, 0.64, 1.0, 1.04, 1.44])
@pytest.mark.parametrize("speed_factor", [0.8, 1.0, 1.2])
def test_constant_speed_loads_are_the_extremes_and_means_of_the_reactions_over_a_cycle(k_over_m3w2, speed_factor):
    """Peaks and mean friction of the closed-form ellipses against `reactions` sampled densely."""
    p = Params(spring_stiffness=k_over_m3w2 * P.k)
    w = speed_factor * P.design_speed
    got = analytic.constant_speed_loads(p, w)
    phi = np.linspace(0, 2 * np.pi, 400_000, endpoint=False)
    m = analytic.constant_speed_reaction_magnitudes(p, phi, w)
    fO, fA = analytic.bearing_friction(p, m["F01"], m["F21"])
    assert got["F01_max"] == pytest.approx(m["F01"].max(), rel=1e-9)
    assert got["F21_max"] == pytest.approx(m["F21"].max(), rel=1e-9)
    assert got["friction_mean"] == pytest.approx((fO + fA).mean(), rel=1e-9)
    assert got["friction_O_max"] == pytest.approx(fO.max(), rel=1e-9)
    r = analytic.residual_torque(p, phi, w)
    assert got["torque_amplitude"] == pytest.approx((r.max() - r.min()) / 2, rel=1e-9, abs=1e-12)


def test_constant_speed_loads_at_the_papers_two_ends():
    assert analytic.constant_speed_loads(P)["friction_mean"] == pytest.approx(0.4839, abs=1e-4)  # balanced, constant
    u = analytic.constant_speed_loads(Params(springs=False))
    assert u["F01_max"] == pytest.approx(690.87, abs=0.01) and u["F21_max"] == pytest.approx(542.83, abs=0.01)
    assert u["torque_amplitude"] == pytest.approx(24.674, abs=1e-3)
