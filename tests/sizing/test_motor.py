"""sizing.motor: a motor's shaft figures, its continuous limit, copper loss and verdict each way,
and its rotor's inertia on the crank: in the controller's computed torque as Delta(phi) + J_d."""

import math

import pytest

from scotch_yoke_sim.controllers import SmoothStart, VelocityController, YokeModel, make_design
from scotch_yoke_sim.model import analytic
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.sizing.motor import Load, Motor, MotorError, verdict

SERVO = Motor("servo", rated_torque=2.0, peak_torque=6.0, rated_speed=300.0, max_speed=500.0, rotor_inertia=1.5e-4,
              torque_constant=0.5, winding_resistance=1.2, gear_ratio=10.0, gear_efficiency=0.8)


def test_the_gear_carries_torque_speed_and_inertia_to_the_crank():
    assert SERVO.motor_torque(-16.0) == pytest.approx(2.0)  # |tau| / (N eta)
    assert SERVO.motor_speed(-30.0) == 300.0
    assert SERVO.drive_inertia == pytest.approx(1.5e-2)  # J_r N^2
    assert SERVO.continuous_torque(250.0) == 2.0 and SERVO.continuous_torque(400.0) == pytest.approx(1.5)  # P = const
    assert SERVO.copper_loss(1.0) == pytest.approx(1.2 * 2.0**2)  # R (tau / k_t)^2


@pytest.mark.parametrize("load, reason", [
    (Load(torque_rms=12.0, torque_peak=40.0, speed_peak=25.0), None),
    (Load(torque_rms=12.0, torque_peak=48.5, speed_peak=25.0), "peak torque exceeded"),  # 48.5 / 8 > 6
    (Load(torque_rms=16.5, torque_peak=40.0, speed_peak=25.0), "thermal (RMS) exceeded"),  # 16.5 / 8 > 2
    (Load(torque_rms=12.5, torque_peak=40.0, speed_peak=40.0), "thermal (RMS) exceeded"),  # 2 x 300/400 < 12.5/8
    (Load(torque_rms=5.0, torque_peak=10.0, speed_peak=50.5), "speed exceeded"),  # 505 > 500 rad/s
])
def test_the_verdict_each_way(load, reason):
    v = verdict(SERVO, load)
    if reason is None:
        assert v.fits and v.text == "fits" and v.reasons == ()
    else:
        assert not v.fits and len(v.reasons) == 1 and v.reasons[0].startswith(reason), v.reasons
    assert v.torque_rms == pytest.approx(load.torque_rms / 8.0)
    assert v.copper_loss == pytest.approx(1.2 * (load.torque_rms / 8.0 / 0.5) ** 2)


def test_a_load_without_figures_does_not_fit():
    assert not verdict(SERVO, Load(math.nan, math.nan, 30.0)).fits


@pytest.mark.parametrize("change, message", [
    ({"rated_torque": 0.0}, "rated_torque = 0.0 is not allowed: must be a finite number > 0"),
    ({"rotor_inertia": -1e-5}, "rotor_inertia = -1e-05 is not allowed: must be a finite number >= 0"),
    ({"gear_ratio": math.inf}, "gear_ratio = inf is not allowed"),
    ({"gear_efficiency": 1.2}, "gear_efficiency = 1.2 is not allowed: must be in (0, 1]"),
    ({"peak_torque": 1.0}, "peak_torque = 1.0 is not allowed: must be >= rated_torque"),
    ({"max_speed": 100.0}, "max_speed = 100.0 is not allowed: must be >= rated_speed"),
    ({"torque_constant": True}, "torque_constant = True is not allowed"),
])
def test_a_motor_refuses_what_no_motor_has(change, message):
    fields = {f: getattr(SERVO, f) for f in ("name", "rated_torque", "peak_torque", "rated_speed", "max_speed",
                                             "rotor_inertia", "torque_constant", "winding_resistance",
                                             "gear_ratio", "gear_efficiency")}
    with pytest.raises(MotorError, match=message.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[")):
        Motor(**(fields | change))


def test_the_rotor_inertia_scales_the_controllers_computed_torque_by_delta_plus_j_d():
    """The motor's J_d in Params.drive_inertia reaches the controller's Delta(phi) (YokeModel):
    fed the same measurements, its torque is (Delta(phi_hat) + J_d) / Delta(phi_hat) times the one
    without, at every sample (its gains in N m per rad/s are Delta times the paper's g)."""
    p = Params()
    taus, hats = {}, {}
    for J in (0.0, SERVO.drive_inertia):
        q = p.replace(drive_inertia=J)
        model = YokeModel.from_params([q])
        assert model.inertia(0.3)[0] == pytest.approx(analytic.inertia(q, 0.3), rel=1e-15)
        c = VelocityController(make_design(0.1, 0.1), SmoothStart(q.design_speed, 0.5),
                               inertia=lambda phi, m=model: m.inertia(phi)[0])
        taus[J], hats[J] = [], []
        for k in range(40):
            t = k * c.period
            taus[J].append(c.update(t, 0.9 * SmoothStart(q.design_speed, 0.5)(t)[0] + 1e-3))
            hats[J].append(c.estimates["phi_hat"])
    assert hats[0.0] == pytest.approx(hats[SERVO.drive_inertia], rel=1e-12, abs=1e-15)  # the same estimates (scaled coordinates)
    for tau0, tauJ, phi in zip(taus[0.0], taus[SERVO.drive_inertia], hats[0.0]):
        delta = analytic.inertia(p, phi)
        assert tauJ == pytest.approx(tau0 * (delta + SERVO.drive_inertia) / delta, rel=1e-6, abs=1e-9)
    assert max(abs(t) for t in taus[0.0]) > 0.1  # the loop did push (N m)
