import math

import numpy as np
import pytest

from scotch_yoke_sim.model.friction import Friction, signed
from scotch_yoke_sim.model.params import Params


def test_bearing_levels_follow_eq20():
    f = Friction(Params())
    lv = f.levels(200.0, 50.0, 0.0, 0.0, 0.0)
    c = 0.01 * 0.2 * math.cos(math.atan(0.2))
    assert lv.O == pytest.approx(c * 200.0)
    assert lv.A == pytest.approx(c * 50.0)
    assert lv.slot == 0.0 and lv.rail == 0.0  # off in the paper's case


def test_prismatic_coulomb_levels():
    f = Friction(Params(friction_slot=0.1, friction_rail=0.2, rail_guide_spacing=0.25))
    lv = f.levels(0.0, 0.0, 50.0, 5.0, 2.0)
    assert lv.slot == pytest.approx(0.1 * 50.0)
    assert lv.rail == pytest.approx(0.2 * (5.0 + 2 * 2.0 / 0.25))


def test_levels_work_over_arrays_of_variants():
    f = Friction(Params())
    lv = f.levels(np.array([200.0, 100.0]), np.array([50.0, 0.0]), np.zeros(2), np.zeros(2), np.zeros(2))
    np.testing.assert_allclose(lv.O, [f.levels(200.0, 0, 0, 0, 0).O, f.levels(100.0, 0, 0, 0, 0).O])


def test_signed_opposes_motion():
    assert signed(0.5, 31.4) == -0.5 and signed(0.5, -1.0) == 0.5 and signed(0.5, 0.0) == 0.0
