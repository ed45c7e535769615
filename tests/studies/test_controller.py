"""The controller study on the real MuJoCo plant: its stability boundary, its rule of thumb, reproducibility.

Short runs, few variants, each batch through sweep.run_batch as the study runs them."""

import math

import pytest

from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.studies import controller as cs
from scotch_yoke_sim.studies import linear_loop as ll
from scotch_yoke_sim.studies.controller_checks import checks

SETTINGS = cs.quick_settings()
FP = cs.first_principles(Params(), SETTINGS.inertias)


def _run(variants):
    return cs.run(SETTINGS, variants).rows


def _variant(name, mode, T_P, T_R, rate, duration, part="rate", encoder=None):
    return cs.make_variant(name, part, mode, T_P, T_R, rate, encoder, duration, SETTINGS)


def test_stability_boundary_from_simulation_agrees_with_the_poles_sign_change():
    """torque-observer at 100 Hz: the poles cross the unit circle at h / T about 1; T a third
    below and above it bracket the boundary; the simulation must say unstable and stable."""
    rate, h = 100.0, 0.01
    T_unstable, T_stable = h / 1.3, h / 0.7
    r_unstable = ll.worst_radius(T_unstable, T_unstable, rate, "torque-observer", [FP.delta_min], 1e-4)
    r_stable = ll.worst_radius(T_stable, T_stable, rate, "torque-observer", [FP.delta_min], 1e-4)
    assert r_stable < 1 < r_unstable  # the poles' sign change lies between the two
    rows = _run([_variant("a", "torque-observer", T_unstable, T_unstable, rate, 2.5),
                 _variant("b", "torque-observer", T_stable, T_stable, rate, 2.5)])
    a, b = rows
    assert (a.extra["pole_stability"], b.extra["pole_stability"]) == ("unstable", "stable")
    assert a.verdict in ("diverged", "oscillating") and a.extra["sim_stability"] == "unstable"
    assert b.verdict == "settled" and b.extra["sim_stability"] == "stable"
    (name, ok, detail), *_ = checks(rows, FP, Params().design_speed)
    assert ok and detail == "2 of 2 decisive points agree", (name, detail)


def test_speed_dip_follows_the_rule_of_thumb():
    """At T = 0.1 and 0.2 s (baseline line) the dip lies above c T D / Delta_max and within -35 % to +5 %
    of the docs' rule c T D / Delta_min (c and D from first principles; controller_checks states why)."""
    assert FP.c == pytest.approx(ll.dip_coefficient())
    assert FP.dip_rule(0.1) == pytest.approx(FP.c * 0.1 * FP.D / FP.delta_min)
    rows = _run([_variant(f"T{T}", "torque-observer", T, T, 1000.0, SETTINGS.friction_start + 1.2, part="performance")
                 for T in (0.1, 0.2)])
    for r, T in zip(rows, (0.1, 0.2)):
        f = r.figures
        assert f["speed_dip_rule"] == pytest.approx(FP.dip_rule(T))
        assert f["speed_dip_bracket"] < f["speed_dip"], (T, f["speed_dip"])
        assert -0.35 <= f["speed_dip_vs_rule_rel_error"] <= 0.05, (T, f["speed_dip_vs_rule_rel_error"])


def test_the_study_is_reproducible():
    variants = [_variant("a", "acceleration-observer", 0.02, 0.02, 250.0, 1.2),
                _variant("p", "paper", 0.002, 0.5, 1000.0, 1.2, part="paper")]
    first, second = _run(variants), _run(variants)
    assert [r.figures for r in first] == [r.figures for r in second]  # bit for bit (NaN-free figures)
    assert all(math.isfinite(v) for r in first for v in r.figures.values() if v == v and not math.isinf(v))
    assert [r.extra for r in first] == [r.extra for r in second]


def test_variants_are_validated_and_named():
    s = SETTINGS
    vs = cs.build_variants(s)
    parts = [v.part for v in vs]
    assert parts.count("performance") == len(s.T) * len(s.lines)
    assert parts.count("rate") == 2 * len(s.rates) * len(s.rate_T)
    assert parts.count("paper") == len(s.paper_T_P) * len(s.paper_T_R)
    assert len({v.name for v in vs}) == len(vs)
    assert vs[0].scenario.loop.friction_start == s.friction_start
    assert cs.full_settings().after(1.0) == 24.0 and cs.full_settings().after(0.02) == 4.0
    from scotch_yoke_sim.config.scenario import ScenarioError

    with pytest.raises(ScenarioError, match="rate_hz"):
        _variant("bad", "torque-observer", 0.1, 0.1, 300.0, 2.0)
