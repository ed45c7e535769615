"""Off-design speed study: the plan, and simulated residual torque, reactions and friction against
their closed forms at every speed (real MuJoCo, batched)."""

import math

import pytest

from scotch_yoke_sim.studies.spring_design import DesignError
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.studies.off_design import failures, plan, rows, simulate

P = Params()
W0 = P.design_speed


def test_the_default_study_spans_half_to_one_and_a_half_with_41_speeds():
    st = plan(P)
    assert len(st.speeds) >= 41 and st.ratios[0] == 0.5 and st.ratios[-1] == 1.5 and 1.0 in st.ratios
    assert round(st.k_eq14, 1) == 4934.8  # the paper's k, eq. 14 at 10 pi
    assert st.k_band == pytest.approx(P.yoke_mass * ((0.8 * W0) ** 2 + (1.2 * W0) ** 2) / 2)


def test_simulated_residual_amplitude_is_the_closed_form_at_every_speed():
    """The issue's check, on 5 of the study's speeds (0.5 to 1.5 w0, the design speed among
    them), 2 revolutions each: |sim - 0.5 l^2 |k - m3 w^2|| <= max(1e-3 relative, 1e-3 N m)."""
    st = plan(P, points=5)
    got = simulate(st, nthread=2)
    residuals = [c for c in got if c.figure == "torque_amplitude"]
    assert len(residuals) == 2 * 5
    for c in residuals:
        k = st.mechanisms()[c.mechanism]
        closed = 0.5 * P.crank_length**2 * abs(k - P.yoke_mass * c.speed**2)  # written out, not looked up
        assert c.closed_form == pytest.approx(closed, rel=1e-12, abs=1e-12)
        assert abs(c.simulated - closed) <= max(1e-3 * closed, 1e-3), c
    tuned = next(c for c in residuals if c.mechanism == "eq14" and c.speed == pytest.approx(W0))
    assert tuned.closed_form < 1e-9 and tuned.simulated < 1e-4  # balanced at the design speed
    fast = {c.mechanism: c.simulated for c in residuals if c.speed == pytest.approx(1.5 * W0)}
    assert fast["k*"] < fast["eq14"]  # the stiffer k* leaves less at the fast end
    assert failures(got) == []  # reactions and friction too
    table = rows(st, got)
    assert len(table) == 10 and {r.verdict for r in table} == {"ok"}
    assert set(table[0].figures) >= {"torque_amplitude_sim", "torque_amplitude_closed_form", "F01_max_vs_closed_form",
                                     "friction_mean_sim"}


@pytest.mark.parametrize("kwargs, message", [
    ({"points": 1}, r"points = 1 is not allowed: must be a whole number in \[2, 1000\]"),
    ({"speeds": (1.5, 0.5)}, r"speeds = \[1.5, 0.5\] is not allowed: must be LOW < HIGH"),
    ({"band": (0.8, 30.0)}, r"band = \[0.8, 30.0\] x design_speed .*w_max = .* is not allowed"),
    ({"speeds": (0.0, 1.0)}, r"speeds = \[0.0, 1.0\] is not allowed: must be two fractions > 0"),
])
def test_bad_settings_are_refused(kwargs, message):
    with pytest.raises(DesignError, match=message):
        plan(P, **kwargs)


def test_imperfect_springs_are_refused():
    with pytest.raises(DesignError, match="spring_factor_\\* and seat_gap_\\* are not allowed here"):
        plan(P.replace(seat_gap_upper=0.001))
    assert math.isfinite(plan(P.replace(yoke_mass=6.0)).k_eq14)
