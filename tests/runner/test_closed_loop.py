"""The paper's observer-based speed controller on the MuJoCo plant (issue 3's checks)."""

import math

import numpy as np
import pytest

from scotch_yoke_sim.controllers import make_design
from scotch_yoke_sim.model import analytic
from scotch_yoke_sim.runner.closed_loop import run_closed_loop
from scotch_yoke_sim.config.settings import ControllerSettings, LoopSettings
from scotch_yoke_sim.model.params import Params

W = 10 * math.pi
FRICTION = 0.4839  # N m, balanced bearing friction (eq. 21), checked in test_constant_speed


@pytest.fixture(scope="module")
def fast():
    """T_P = T_R = 0.1 s, torque-observer, balanced, friction from t = 4 s, 20 s."""
    return run_closed_loop(Params(), ControllerSettings(T_P=0.1, T_R=0.1), LoopSettings())


@pytest.fixture(scope="module")
def unbalanced():
    return run_closed_loop(Params(springs=False), ControllerSettings(T_P=0.1, T_R=0.1), LoopSettings())


def test_torque_observer_holds_the_speed_and_finds_the_friction(fast):
    result, f = fast
    assert result.complete
    assert abs(f["speed_mean_last_s"] - W) < 1e-3
    assert -f["friction_mean_last_s"] == pytest.approx(FRICTION, rel=1e-3)  # the plant's own friction
    assert abs(f["D_hat_vs_friction"]) < 0.01
    assert abs(f["torque_vs_friction"]) < 0.01
    assert f["speed_dip_rel"] < 0.06  # a few percent
    assert f["speed_settle_0.01pct"] < 3.0  # back to 1e-4 within about 2 s
    assert result.verdict == "settled"
    tr = result.history  # the whole run, every few steps
    assert np.all(np.isnan(tr["D_hat"])) == False  # noqa: E712  (the estimates were recorded)
    # before the friction starts the observer sees no disturbance
    before = (tr["t"] > 1.0) & (tr["t"] < 4.0)
    assert np.abs(tr["D_hat"][before]).max() < 1e-3


def test_encoder_quantisation_4096_counts(fast):
    result, f = run_closed_loop(Params(), ControllerSettings(T_P=0.1, T_R=0.1, encoder_counts=4096), LoopSettings())
    assert result.complete
    assert abs(f["speed_mean_last_s"] - W) < 1e-3
    assert abs(f["D_hat_vs_friction"]) < 0.02 and abs(f["torque_vs_friction"]) < 0.02
    assert f["speed_ripple_rms"] > fast[1]["speed_ripple_rms"]  # quantisation noise is visible


def test_balancing_helps_control(fast, unbalanced):
    (_, b), (ur, u) = fast, unbalanced
    assert ur.complete and ur.verdict == "oscillating"  # stable, but ...
    torque_ratio = u["torque_rms_last_s"] / b["torque_rms_last_s"]
    ripple_ratio = u["speed_ripple_rms"] / b["speed_ripple_rms"]
    assert torque_ratio > 5  # measured about 12
    assert ripple_ratio > 1e3  # measured about 1e6: the sin(2 phi) load is beyond the loop's bandwidth


@pytest.mark.parametrize("mode", ["torque-observer", "acceleration-observer"])
def test_papers_horizons_on_the_mujoco_plant(mode):
    result, f = run_closed_loop(Params(), ControllerSettings(mode=mode, T_P=1.0, T_R=1.0), LoopSettings())
    assert result.complete  # stable
    # the friction torque is an acceleration of 7 to 32 rad/s^2 on the real inertia, not 0.48:
    # the speed dips by about a third and recovers slowly (docs/controller.md)
    assert 0.25 < f["speed_dip_rel"] < 0.45
    assert f["speed_settle_1pct"] > 5.0
    assert abs(f["speed_error_mean_last_s"]) < 0.2
    assert abs(f["D_hat_vs_friction"]) < 0.02


def test_paper_mode_as_torque_is_unstable_on_the_real_inertia():
    """tau = u (unit inertia) on Delta = 0.015..0.065 kg m^2: the linearised loop has right-half-plane poles."""
    d = make_design(1.0, 1.0)
    g1, g2 = d.G
    k1, k2, k3 = d.K
    p = Params()
    for J in (analytic.inertia(p, 0.0), analytic.inertia(p, math.pi / 2)):
        u = np.array([0, 0, -g1, -g2, -1.0])  # states: phi, phi', phi_hat, phi_hat', d_hat
        A = np.zeros((5, 5))
        A[0, 1] = 1
        A[1] = u / J
        A[2] = [k1, 0, -k1, 1, 0]
        A[3] = u + np.array([k2, 0, -k2, 0, 1])
        A[4] = [k3, 0, -k3, 0, 0]
        assert np.linalg.eigvals(A).real.max() > 0
    result, f = run_closed_loop(p, ControllerSettings(mode="paper", T_P=1.0, T_R=1.0), LoopSettings(duration=8.0))
    assert not result.complete and result.reason.startswith("diverged")


def test_paper_mode_on_the_papers_plant_reproduces_figures_8_and_9():
    result, f = run_closed_loop(Params(), ControllerSettings(mode="paper", T_P=1.0, T_R=1.0),
                                LoopSettings(plant="ideal"))
    assert result.complete
    assert f["disturbance"] == pytest.approx(-FRICTION, rel=1e-3)
    assert f["u_final"] == pytest.approx(-f["disturbance"], abs=1e-3)  # u settles at 0.48
    assert f["d_hat_final"] == pytest.approx(f["disturbance"], abs=1e-3)
    assert abs(f["speed_error_mean_last_s"]) < 1e-4
    assert 4.0 + f["speed_settle_0.01pct"] < 12.5  # the paper: back at 10 pi by about t = 12 s


def test_start_up_from_rest_needs_the_residual_compensated():
    """Springs tuned for 10 pi push a slow crank with up to 24.7 N m (eq. 14 at phi' = 0)."""
    loop = LoopSettings(duration=5.0, friction_start=0.0, reference="smooth-start", ramp_time=2.0)
    runs = {comp: run_closed_loop(Params(), ControllerSettings(T_P=0.1, T_R=0.1, compensate_residual=comp), loop,
                                  window_seconds=loop.duration)  # keep the whole run at full rate
            for comp in (True, False)}
    for comp, (result, f) in runs.items():
        assert result.complete and result.trace["dphi"][0] == 0.0
    f = runs[True][1]
    assert abs(f["speed_mean_last_s"] - W) < 1e-3  # compensated: at the design speed 3 s after the ramp
    assert abs(f["D_hat_vs_friction"]) < 0.01
    err = {comp: np.abs(r.trace["dphi"] - r.trace["dphi_ref"]).max() for comp, (r, _) in runs.items()}
    assert err[True] < 0.2 * W  # compensated: follows the ramp (measured 4.3 rad/s at most)
    assert err[False] > 0.5 * W  # uncompensated: the springs throw the crank about (measured 91 rad/s)
    assert runs[False][0].trace["dphi"].min() < 0  # ... even backwards


def test_the_loop_follows_a_duty_its_angle_and_speed():
    """A duty of holds and a ramp (8 pi to 12 pi rad/s) as the reference, friction throughout, the
    springs' off-design residual compensated: the crank turns the duty's angle and ends on its speed."""
    duty = ((0.0, 0.8 * W), (0.5, 0.8 * W), (1.0, 1.2 * W), (2.5, 1.2 * W))
    loop = LoopSettings(duration=2.5, friction_start=0.0, reference="duty", record_rate_hz=None, duty=duty)
    result, f = run_closed_loop(Params(), ControllerSettings(compensate_residual=True), loop)
    assert result.complete and result.verdict != "diverged", result.verdict  # 1 s after the ramp: too short to hold
    turned = (0.5 * 0.8 * W + 0.5 * W + 1.5 * 1.2 * W) / (2 * math.pi)  # int w dt of the duty [rev]
    assert f["revolutions"] == pytest.approx(turned, rel=2e-3)
    assert abs(f["speed_error_mean_last_s"]) < 1e-2 and f["speed_mean_last_s"] == pytest.approx(1.2 * W, rel=1e-3)
    assert f["crank_speed_peak"] == pytest.approx(1.2 * W, rel=0.03)
