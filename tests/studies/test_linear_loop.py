"""The linearised sampled loop (studies.linear_loop) against the controller it linearises."""

import math

import numpy as np
import pytest

from scotch_yoke_sim.controllers import ConstantSpeed, VelocityControllerBank, make_design
from scotch_yoke_sim.studies import linear_loop as ll


@pytest.mark.parametrize("mode, J, hold, physics_dt", [("torque-observer", 0.04, "foh", None),
                                                       ("acceleration-observer", 0.02, "zoh", 1e-4),
                                                       ("paper", 0.05, "foh", 1e-4)])
def test_the_loop_matrix_steps_like_the_controller_on_a_frozen_inertia(mode, J, hold, physics_dt):
    """x_{k+1} = A x_k + B D reproduces VelocityControllerBank on the plant J phi'' = tau + D (torque
    held, stepped as plant_step does): the matrices are the controller's, not a second copy."""
    rate, D = 200.0, -0.3
    d = make_design(0.05, 0.08)
    loop = ll.sampled_loop(d, rate, mode, J, measurement_hold=hold, physics_dt=physics_dt)
    A, B = np.asarray(loop.A), np.asarray(loop.B)[:, 0]
    Ap, Bp = ll.plant_step(1 / rate, J, physics_dt)
    bank = VelocityControllerBank(d, ConstantSpeed(0.0), mode=mode, rate_hz=rate, inertia=J, phi0=0.0, dphi0=0.0,
                                  measurement_hold=hold, n=1)
    plant = np.array([0.02, 0.3])  # phi [rad], phi' [rad/s]: off the (zero) reference
    x = np.array([*plant, 0.0, 0.0, 0.0])
    worst = 0.0
    for k in range(200):
        tau = float(bank.update(k / rate, np.array([plant[0]]))[0])
        est = bank.estimates
        if k:  # the first update only sets the estimate (phi0, dphi0, bias 0)
            w = np.array([est["phi_hat"][0], est["dphi_hat"][0], est["d_hat"][0]])
            worst = max(worst, float(np.max(np.abs(np.r_[plant, w] - x))))
        else:
            x = np.array([*plant, 0.0, 0.0, 0.0])
        plant = Ap @ plant + Bp * (tau + D)
        x = A @ x + B * D
    assert worst < 1e-9 * max(1.0, float(np.max(np.abs(x))))


def test_dip_coefficient_is_the_readme_rule_of_thumb():
    c = ll.dip_coefficient()
    assert c == pytest.approx(0.45, abs=0.005)  # docs/controller.md: "0.45 measured on the ideal plant"


def test_the_computed_torque_loop_depends_on_h_over_T_only():
    """Exact ZOH, rho = 1: the same h / T gives the same poles at any T."""
    r1 = ll.worst_radius(0.01, 0.01, 100.0, "torque-observer", [0.05])
    r2 = ll.worst_radius(0.001, 0.001, 1000.0, "torque-observer", [0.02])
    assert r1 == pytest.approx(r2, rel=1e-6)
    ratio = ll.critical_ratio()
    assert 0.5 < ratio < 2
    below = ll.worst_radius(1.0, 1.0, 1 / (0.98 * ratio), "torque-observer", [1.0])
    above = ll.worst_radius(1.0, 1.0, 1 / (1.02 * ratio), "torque-observer", [1.0])
    assert below < 1 < above


def test_paper_mode_at_the_papers_horizons_is_unstable_on_the_real_inertia():
    inertias = ll.inertia_range(0.015, 0.065, 5)
    assert inertias[0] == pytest.approx(0.065) and inertias[-1] == pytest.approx(0.015)
    assert ll.worst_radius(1.0, 1.0, 1000.0, "paper", inertias) > 1  # tests/test_closed_loop.py's finding
    assert ll.worst_radius(1.0, 1.0, 1000.0, "paper", [1.0]) < 1  # stable on its own unit inertia
    assert ll.worst_radius(1.0, 1.0, 1000.0, "torque-observer", inertias) < 1


def test_plant_step_is_mujocos_semi_implicit_euler():
    Ap, Bp = ll.plant_step(1e-3, 0.5, 1e-4)
    q, v = 0.0, 1.0
    for _ in range(10):
        v += 1e-4 * 2.0 / 0.5
        q += 1e-4 * v
    assert Ap @ np.array([0.0, 1.0]) + Bp * 2.0 == pytest.approx([q, v], rel=1e-12)
    with pytest.raises(ValueError, match="whole number of physics steps"):
        ll.plant_step(1.5e-4, 0.5, 1e-4)
    with pytest.raises(ValueError, match="mode"):
        ll.command_inertia("torque", 0.1)
    assert math.isclose(ll.command_inertia("paper", 0.1), 1.0)
