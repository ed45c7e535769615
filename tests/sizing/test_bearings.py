"""sizing.bearings: ISO 281's L10 = (C / P)^p 10^6 revolutions, in hours, and life ratios."""

import math

import pytest

from scotch_yoke_sim.sizing.bearings import Bearing, BearingError, life_ratio


def test_rating_life_of_a_ball_and_a_roller_bearing():
    ball, roller = Bearing("6204", "ball", 13500.0), Bearing("NA", "roller", 13500.0)
    assert ball.life_revolutions(1350.0) == pytest.approx(1e3 * 1e6)  # (10)^3 million
    assert roller.life_revolutions(1350.0) == pytest.approx(10 ** (10 / 3) * 1e6)
    assert ball.life_hours(1350.0, 3600.0 * 5.0) == pytest.approx(1e9 / 18000.0)  # 5 rev/s
    assert ball.life_revolutions(0.0) == math.inf


def test_life_ratio_is_the_load_ratio_to_the_p():
    # the paper's crank bearing: unbalanced P against balanced 197.39 N: (P_u / P_b)^3
    assert life_ratio(197.39, 400.0, "ball") == pytest.approx((400.0 / 197.39) ** 3)
    b = Bearing("x", "roller", 5000.0)
    assert b.life_revolutions(197.39) / b.life_revolutions(400.0) == pytest.approx(life_ratio(197.39, 400.0, "roller"))


@pytest.mark.parametrize("kind, rating, message", [
    ("needle", 1000.0, "type = 'needle' is not allowed: must be 'ball' or 'roller'"),
    ("ball", 0.0, "dynamic_load_rating = 0.0 is not allowed: must be a finite number > 0"),
    ("ball", math.nan, "dynamic_load_rating = nan is not allowed"),
])
def test_a_bearing_refuses_what_no_bearing_has(kind, rating, message):
    with pytest.raises(BearingError, match=message.replace("[", r"\[")):
        Bearing("b", kind, rating)
