"""Reference trajectories."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

import scotch_yoke_sim.controllers as c


def test_constant_speed():
    ref = c.ConstantSpeed(10 * math.pi, phi0=0.3)
    assert ref(2.0) == pytest.approx((20 * math.pi + 0.3, 10 * math.pi, 0.0))
    assert ref(0.0)[0] == 0.3


def test_smooth_start_endpoints_and_continuity():
    w, T = 10 * math.pi, 1.5
    ref = c.SmoothStart(w, T, phi0=0.2)
    assert ref(-1.0) == (0.2, 0.0, 0.0) and ref(0.0) == (0.2, 0.0, 0.0)
    assert ref(0.5 * T)[1] == pytest.approx(0.5 * w)
    eps = 1e-9
    for tb in (0.0, T):  # phi, phi', phi'' continuous at both ends (C2 speed ramp)
        lo, hi = ref(tb - eps), ref(tb + eps)
        for a, b, scale in zip(lo, hi, (w * T, w, w / T)):
            assert abs(a - b) < 1e-6 * scale
    assert ref(T + 2.0) == pytest.approx((0.2 + w * (0.5 * T + 2.0), w, 0.0))


def test_smooth_start_derivatives_consistent():
    w, T = 7.0, 0.8
    ref = c.SmoothStart(w, T)
    ts = np.linspace(0.0, 1.2 * T, 37)
    for t in ts:  # phi_R is the exact integral of phi_R'
        integral = quad(lambda s: ref(s)[1], 0.0, t, points=[T] if t > T else None,
                        epsabs=1e-13)[0]
        assert ref(t)[0] == pytest.approx(integral, abs=1e-10)
    h = 1e-6
    for t in ts[1:-1]:  # phi_R'' is the derivative of phi_R'
        fd = (ref(t + h)[1] - ref(t - h)[1]) / (2 * h)
        assert ref(t)[2] == pytest.approx(fd, abs=1e-5 * w / T)
    speeds = [ref(t)[1] for t in ts]
    assert np.all(np.diff(speeds) >= 0) and max(speeds) == pytest.approx(w)
    # the acceleration starts and ends smoothly (zero, not a jump)
    assert ref(1e-4 * T)[2] < 1e-6 * w / T and ref(T * (1 - 1e-4))[2] < 1e-6 * w / T


@pytest.mark.parametrize("ramp", [0.0, -1.0, math.nan])
def test_bad_ramp(ramp):
    with pytest.raises(c.ControllerConfigError, match="ramp_time"):
        c.SmoothStart(1.0, ramp)


def test_bad_omega():
    with pytest.raises(c.ControllerConfigError, match="omega"):
        c.ConstantSpeed(math.inf)


PROFILE = ((0.0, 1.0, 1.0, 3.0, 4.0), (20.0, 20.0, 30.0, 30.0, 25.0))  # hold, step up, hold, ramp down


def test_a_speed_profile_is_its_speeds_exact_integral_with_steps_and_ramps():
    ref = c.SpeedProfile(*PROFILE, phi0=0.5)
    assert ref(0.5) == (0.5 + 10.0, 20.0, 0.0)
    assert ref(1.0) == (0.5 + 20.0, 30.0, 0.0)  # at the step, the speed after it
    assert ref(3.5) == pytest.approx((0.5 + 20.0 + 60.0 + 0.5 * (30.0 + 27.5) / 2, 27.5, -5.0), rel=1e-15)
    assert ref(9.0) == pytest.approx((0.5 + 20.0 + 60.0 + 27.5 + 5 * 25.0, 25.0, 0.0), rel=1e-15)  # held after
    t = np.linspace(0.0, 5.0, 200_001)
    speeds = ref.speed(t)
    integral = 0.5 + np.concatenate([[0.0], np.cumsum(np.diff(t) * (speeds[1:] + speeds[:-1]) / 2)])
    assert np.max(np.abs(ref.angle(t) - integral)) < 1e-3  # the trapezoid rule's error at the step only
    assert [ref(x) for x in (0.3, 2.0, 3.7)] == [(float(ref.angle(x)), float(ref.speed(x)), float(ref.acceleration(x)))
                                                  for x in (0.3, 2.0, 3.7)]


def test_n_variants_of_one_profile_give_its_floats_bit_for_bit():
    ref = c.SpeedProfile(*PROFILE)
    bank = c.SpeedReferences.of([ref, c.SpeedProfile(*PROFILE)])
    for t in (0.0, 0.999, 1.0, 3.25, 7.0):
        rows = bank(t)
        assert all(list(a) == [v, v] for a, v in zip(rows, ref(t)))
    with pytest.raises(c.ControllerConfigError, match="must be one and the same"):
        c.SpeedReferences.of([ref, c.SpeedProfile(PROFILE[0], (20.0, 20.0, 30.0, 30.0, 26.0))])
    with pytest.raises(c.ControllerConfigError, match="must be a ConstantSpeed or a SmoothStart"):
        c.SpeedReferences.of([ref, c.ConstantSpeed(20.0)])


@pytest.mark.parametrize("times, speeds, message", [
    ((0.0,), (1.0,), "must be as many, at least 2"),
    ((0.0, 1.0), (1.0,), "must be as many"),
    ((0.5, 1.0), (1.0, 1.0), "must rise from 0"),
    ((0.0, 2.0, 1.0), (1.0, 1.0, 1.0), "must rise from 0"),
    ((0.0, 1.0, 1.0, 1.0), (1.0, 1.0, 2.0, 3.0), "two points at one time at most"),
    ((0.0, 1.0), (1.0, math.nan), "speeds\\[1\\]"),
])
def test_bad_profiles(times, speeds, message):
    with pytest.raises(c.ControllerConfigError, match=message):
        c.SpeedProfile(times, speeds)
