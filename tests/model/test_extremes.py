"""A closed form's true extremes over a revolution (model.extremes): smooth crests to round-off,
kinks exactly where their angles are given, and the seat gap's residual amplitude of analytic."""

import math

import numpy as np
import pytest

from scotch_yoke_sim.model import analytic
from scotch_yoke_sim.model.extremes import revolution_extremes
from scotch_yoke_sim.model.params import Params


@pytest.mark.parametrize("phase", [0.0, 0.1234567, 1.0, 2.5])
def test_a_smooth_crest_between_grid_points_to_round_off(phase):
    low, high = revolution_extremes(lambda phi: 3.0 * np.sin(2 * phi + phase) + 1.0)
    assert high == pytest.approx(4.0, rel=1e-14) and low == pytest.approx(-2.0, rel=1e-14)


def test_a_kink_at_a_given_angle_is_exact_and_off_the_grid_near():
    kink = 1.2345678  # not a grid angle
    f = lambda phi: -np.abs(np.sin(phi - kink))  # noqa: E731  peaks (0) at the kink, V-shaped
    assert revolution_extremes(f, [kink])[1] == 0.0
    assert -1e-7 < revolution_extremes(f)[1] <= 0.0  # found by zooming in: within the slope times 1.2e-8 rad


def test_two_crests_of_nearly_equal_height_are_both_followed():
    f = lambda phi: np.cos(phi) + 0.999999 * np.cos(phi - math.pi + 1e-3) * (phi > 1)  # noqa: E731
    phi = np.linspace(0, 2 * math.pi, 2_000_001)
    assert revolution_extremes(f)[1] == pytest.approx(f(phi).max(), rel=1e-12)


def test_a_constant_has_itself_as_both_extremes():
    assert revolution_extremes(lambda phi: np.full_like(phi, 0.484)) == (0.484, 0.484)


@pytest.mark.parametrize("gap", [-4e-4, 1e-4, 3e-4])
def test_the_seat_gap_residual_amplitude_is_its_closed_form(gap):
    """Both pairs with the same gap, at the tuned speed: the residual peaks k |delta| sqrt(l^2 -
    delta^2) where a pair engages, a kink (analytic.seat_gap_residual_amplitude)."""
    p = Params(seat_gap_upper=gap, seat_gap_lower=gap)
    kinks = analytic.spring_engagement_angles(p)
    low, high = revolution_extremes(lambda phi: analytic.residual_torque(p, phi, p.design_speed), kinks)
    assert (high - low) / 2 == pytest.approx(analytic.seat_gap_residual_amplitude(p), rel=1e-12)
    stepped = analytic.residual_torque(p, np.arange(2000) * p.design_speed * 1e-4, p.design_speed)
    assert (stepped.max() - stepped.min()) / 2 <= (high - low) / 2  # a run's angles never read above it
