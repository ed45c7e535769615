"""The closed forms against hand-derived values and against each other."""

import math

import numpy as np
import pytest

from scotch_yoke_sim import analytic
from scotch_yoke_sim.params import Params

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
