"""Tolerance study: Monte Carlo reproducible with a fixed seed, zero tolerances give the nominal
run exactly, and the one-at-a-time sensitivity matches its closed form (real MuJoCo, batched)."""

import pytest

from scotch_yoke_sim.model import analytic

from scotch_yoke_sim.reports import sweep_table as tables
from scotch_yoke_sim.runner.constant_speed import run_case
from scotch_yoke_sim.config.settings import CASES
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.config.scenario import ScenarioError
from scotch_yoke_sim.studies.tolerance import (DEFAULT_TOLERANCES, OUTPUTS, ToleranceError, failures, plan, scaled,
                                               sensitivity, simulate, with_verdicts)

P = Params()
FEW = {k: DEFAULT_TOLERANCES[k] for k in ("params.yoke_mass", "params.spring_factor_upper_left", "params.seat_gap_upper")}


def test_a_fixed_seed_gives_the_same_table_twice_and_another_seed_another():
    a = with_verdicts(simulate(plan(P, FEW, samples=3, seed=7), nthread=2))
    b = with_verdicts(simulate(plan(P, FEW, samples=3, seed=7), nthread=2))
    assert tables.to_arrow(a).equals(tables.to_arrow(b))
    other = plan(P, FEW, samples=3, seed=8).monte_carlo.sweep_table()
    assert [r.varied for r in a] != other


def test_with_all_tolerances_zero_every_sample_is_the_nominal_run():
    study = plan(P, scaled(DEFAULT_TOLERANCES, 0.0), samples=3, seed=1)
    assert study.one_at_a_time == []  # no spread: nothing to vary one at a time
    result = simulate(study, nthread=2)
    single = {c.name: run_case(c, study.nominal.params)[2] for c in CASES if c.name in ("balanced", "balanced_friction")}
    for o, (case, _, _) in OUTPUTS.items():
        assert result.nominal[o] == (single[case][f"{o}_sim"], single[case][f"{o}_analytic"])  # batched = single, exactly
    for r in result.samples:
        assert all(r.varied[f] == getattr(P, f.split(".", 1)[1]) for f in DEFAULT_TOLERANCES)
        for o in OUTPUTS:
            assert (r.figures[f"{o}_sim"], r.figures[f"{o}_analytic"]) == result.nominal[o]
    assert failures(result) == []


def test_one_at_a_time_yoke_mass_costs_its_closed_form_and_the_springs_are_fixed():
    """A yoke sigma heavier or lighter with the nominal springs: residual 0.5 l^2 sigma w^2."""
    study = plan(P, {"params.yoke_mass": DEFAULT_TOLERANCES["params.yoke_mass"]}, samples=1)
    assert {s.params.spring_stiffness for _, _, s in study.one_at_a_time} == {P.k}
    result = simulate(study, nthread=2)
    (item,) = sensitivity(result)
    sigma = 0.01 * P.yoke_mass
    closed = 0.5 * P.crank_length**2 * sigma * P.design_speed**2
    assert item.sigma == pytest.approx(sigma)
    for change in (item.minus, item.plus):
        assert abs(change["torque_amplitude"] - closed) <= 1e-3 * closed
    assert item.cost("F21_max") > 0 and failures(result) == []


def test_bad_tolerances_are_refused_naming_the_field():
    with pytest.raises(ToleranceError, match="scale = -1 is not allowed"):
        scaled(DEFAULT_TOLERANCES, -1)
    with pytest.raises(ScenarioError, match=r'random."params.yoke_mass" distribution = \'weird\' is not allowed'):
        plan(P, {"params.yoke_mass": {"distribution": "weird"}}, samples=2)
    with pytest.raises(ScenarioError, match="yoke_mass = .* is not allowed: must be a finite number > 0"):
        plan(P, {"params.yoke_mass": {"distribution": "normal", "mean": -5.0, "std": 0.1}}, samples=2)
    with pytest.raises(ToleranceError, match="draw at least one field"):
        plan(P, {}, samples=2)
    assert plan(P, FEW, samples=1).samples == 1


def test_the_stepped_peak_error_is_gone_against_the_closed_forms_true_extreme():
    """A drawn mechanism (sample mc-0009 of 200 at seed 0) whose pairs engage within one step of
    each other: the residual torque peaks at a kink between two samples, so the largest sample
    reads 0.56 % low and so does the closed form at the run's angles (the comparison saw 0.0 %).
    The refined amplitude (metrics.peaks) meets the closed form's true one (model.extremes)."""
    drawn = Params(yoke_mass=4.981868680519424, block_mass=0.4873457852895395, crank_length=0.10003444877381806,
                   seat_gap_upper=-0.00026907790462172296, seat_gap_lower=0.0003884898869115002,
                   spring_factor_upper_left=1.0092032591042197, spring_factor_upper_right=0.9668529401644462,
                   spring_factor_lower_left=0.9688580751306762, spring_factor_lower_right=1.0416991518702512,
                   spring_stiffness=P.k)
    study = plan(drawn, scaled(DEFAULT_TOLERANCES, 0.0), samples=1)
    sim, closed = simulate(study, nthread=2).nominal["torque_amplitude"]
    balanced = next(c for c in CASES if c.name == "balanced")
    _, run, figures = run_case(balanced, study.nominal.params)
    tau = run.trace["tau"][-2000:]  # the last revolution's samples
    phi = run.trace["phi"][-2000:]
    at_samples = analytic.residual_torque(drawn, phi, drawn.design_speed)
    for stepped in ((tau.max() - tau.min()) / 2, (at_samples.max() - at_samples.min()) / 2):
        assert stepped < (1 - 4e-3) * closed  # the samples and the closed form at their angles: both low
    assert abs(sim / closed - 1) < 3e-4  # the refined peak: the model's own error, 1.7e-4
    assert (sim, closed) == (figures["torque_amplitude_sim"], figures["torque_amplitude_analytic"])  # batched = single
