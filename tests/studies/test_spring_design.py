"""Spring design for a speed range: k*, eq. 14, the pair, and the batched verification (real MuJoCo)."""


import pytest

from scotch_yoke_sim.model import analytic
from scotch_yoke_sim.studies.spring_design import (DesignError, design, eq14_stiffness, optimal_stiffness, simulate,
                                                   speed_grid, worst_residual)
from scotch_yoke_sim.model.params import Params

P = Params()
W0 = P.design_speed
SCALE = 0.5 * P.crank_length**2 * P.yoke_mass * W0**2  # N m, the unbalanced amplitude at 10 pi


def test_a_single_speed_gives_eq14():
    d = design(P, W0, W0)
    assert d.k_opt == d.k_eq14 == pytest.approx(4934.8, abs=0.05)  # the paper's "4934.8N/m"
    assert d.worst_opt == pytest.approx(0.0, abs=1e-9)
    assert d.pair_opt.peak_force == pytest.approx(d.k_opt * 0.1) and d.pair_opt.stored_energy == pytest.approx(
        0.5 * d.k_opt * 0.01)
    assert d.pair_opt.free_length == pytest.approx(0.195)  # the model's length at s = 0
    assert d.loads["k*"][W0]["friction_mean"] == pytest.approx(0.4839, abs=1e-4)
    assert speed_grid(W0, W0, 5) == [W0]


def test_k_star_equalises_the_ends_and_no_stiffness_does_better():
    lo, hi = 0.8 * W0, 1.2 * W0
    k = optimal_stiffness(P, lo, hi)
    assert k == pytest.approx(P.yoke_mass * (lo**2 + hi**2) / 2)
    ends = [float(analytic.residual_amplitude(P.replace(spring_stiffness=k), w)) for w in (lo, hi)]
    assert ends[0] == pytest.approx(ends[1], rel=1e-12) == pytest.approx(0.40 * SCALE, rel=1e-12)
    assert worst_residual(P, eq14_stiffness(P, W0), lo, hi) == pytest.approx(0.44 * SCALE, rel=1e-12)
    for f in (0.98, 0.995, 1.005, 1.02):  # k* is the minimum of the worst residual
        assert worst_residual(P, f * k, lo, hi) > worst_residual(P, k, lo, hi)


def test_bad_ranges_and_imperfect_springs_are_refused():
    with pytest.raises(DesignError, match="w_min = 40 > w_max = 30"):
        design(P, 40, 30)
    with pytest.raises(DesignError, match=r"w_max = 600 is not allowed: must be a speed within \[0.001, 500\] rad/s"):
        design(P, 30, 600)
    with pytest.raises(DesignError, match="seat_gap_upper = 0.001 is not allowed: design sizes a perfect spring set"):
        design(P.replace(seat_gap_upper=0.001), 30, 40)
    with pytest.raises(DesignError, match="points = 1"):
        speed_grid(30, 40, 1)


def test_the_band_simulated_at_its_ends_gives_equal_residuals_below_eq14s():
    """The issue's check: for [0.8, 1.2] x 10 pi, k* simulated at the band's ends gives equal
    residual amplitudes (each within 1e-3 of 0.5 l^2 |k* - m3 w^2|), and the worse of the two,
    0.40 of 0.5 l^2 m3 (10 pi)^2, is below the worse of eq. 14's k at the same speeds (0.44)."""
    lo, hi = 0.8 * W0, 1.2 * W0
    d = design(P, lo, hi)
    got = {(c.mechanism, round(c.speed, 9), c.figure): c for c in simulate(d, [lo, hi], nthread=2)}
    opt = [got["k*", round(w, 9), "torque_amplitude"] for w in (lo, hi)]
    e14 = [got["eq14", round(w, 9), "torque_amplitude"] for w in (lo, hi)]
    for c in opt + e14:
        assert c.rel_error < 1e-3, c
    assert abs(opt[0].simulated - opt[1].simulated) < 1e-3 * opt[0].closed_form  # equal at both ends
    worse_opt, worse_e14 = max(c.simulated for c in opt), max(c.simulated for c in e14)
    assert worse_opt / SCALE == pytest.approx(0.40, abs=1e-3) and worse_e14 / SCALE == pytest.approx(0.44, abs=1e-3)
    assert worse_opt < worse_e14
    for c in got.values():  # reactions and friction too, against their closed forms
        assert c.rel_error < 1e-3, c
    assert got["k*", round(hi, 9), "F21_max"].simulated < 0.4 * got["unbalanced", round(hi, 9), "F21_max"].simulated
