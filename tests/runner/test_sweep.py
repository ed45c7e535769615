"""The batched sweep runner (real MuJoCo): its rows equal the single runs' figures, a diverging
variant is reported as such and the others complete.

Exactness: a single run is the step kernel at N = 1 on one MjData (floats), a sweep the same
kernel on a mujoco.batch.Batch (arrays): the same lines and the same IEEE operations (the loads'
norms are sqrt(u u + v v) on both), the same chunks and the same streamed figures. So every
figure is compared exactly, with friction too.
"""

import math

import pytest

from scotch_yoke_sim.config import scenario as sc
from scotch_yoke_sim.runner.closed_loop import run_closed_loop
from scotch_yoke_sim.runner.constant_speed import run_case
from scotch_yoke_sim.config.settings import CASES
from scotch_yoke_sim.runner.sweep import run_batch

def closed_loop_sweep(modes=("torque-observer",)):
    return sc.from_dict({
        "scenario": {"name": "cl", "kind": "closed-loop"}, "run": {"duration": 1.0, "friction_start": 0.3},
        "controller": {"T_P": 0.1, "T_R": 0.1},
        "sweep": {"product": {"params.yoke_mass": [5.0, 6.0], "controller.mode": list(modes)}}}, batched=True)


def assert_figures(single, batched):
    assert set(single) == set(batched)
    for k, v in single.items():
        assert v == batched[k] or (math.isnan(v) and math.isnan(batched[k])), (k, v, batched[k])


def test_closed_loop_rows_equal_single_runs_and_a_diverging_variant_is_reported():
    s = closed_loop_sweep(("torque-observer", "paper"))  # "paper" (tau = u) diverges on the MuJoCo plant
    rows = run_batch(s.variants(), nthread=2)
    assert [r.name for r in rows] == [n for n, _ in s.variants()]
    for (name, v), row in zip(s.variants(), rows):
        result, figures = run_closed_loop(v.params, v.controller, v.loop, v.numerics, verdict=v.verdict)
        assert row.varied == v.varied and row.verdict == result.verdict and row.complete == result.complete
        assert row.reason == result.reason
        assert_figures(figures, dict(row.figures))
    by_mode = {r.varied["controller.mode"]: r for r in rows}
    assert by_mode["torque-observer"].complete and by_mode["torque-observer"].figures["D_hat_mean_last_s"] < 0
    paper = [r for r in rows if r.varied["controller.mode"] == "paper"]
    assert paper and all(r.verdict == "diverged" and not r.complete and r.figures == {} for r in paper)
    assert all(r.reason.startswith("diverged: at t = ") and "crank speed" in r.reason for r in paper)
    assert all(r.complete and r.verdict != "diverged" for r in rows if r not in paper)


def test_a_duty_reference_gives_the_same_rows_batched_as_one_by_one():
    """A closed loop following a duty (holds, a ramp, a step): each sweep row equals its single run
    bit for bit (one SpeedProfile, its floats broadcast to the variants)."""
    s = sc.from_dict({"scenario": {"name": "duty", "kind": "closed-loop"},
                      "duty": {"points": [[0, 25.0], [0.3, 25.0], [0.6, 35.0], [0.8, 35.0], [0.8, 30.0], [1.0, 30.0]]},
                      "run": {"friction_start": 0.0}, "controller": {"compensate_residual": True},
                      "sweep": {"field": "params.yoke_mass", "values": [5.0, 5.5]}}, batched=True)
    rows = run_batch(s.variants(), nthread=2)
    for (_, v), row in zip(s.variants(), rows):
        assert v.loop.reference == "duty" and v.loop.duration == 1.0
        result, figures = run_closed_loop(v.params, v.controller, v.loop, v.numerics, verdict=v.verdict)
        assert row.complete and row.verdict == result.verdict
        assert_figures(figures, dict(row.figures))
        assert figures["crank_speed_peak"] > 34.0  # it followed the ramp up


def test_a_batch_whose_variants_all_diverge_stops_and_reports_each():
    s = sc.from_dict({"scenario": {"name": "lost", "kind": "closed-loop"}, "run": {"duration": 1.0, "friction_start": 0.3},
                      "controller": {"mode": "paper", "T_P": 0.1, "T_R": 0.1},
                      "sweep": {"field": "params.yoke_mass", "values": [5.0, 5.5]}}, batched=True)
    rows = run_batch(s.variants(), nthread=1)
    for (_, v), row in zip(s.variants(), rows):
        result, _ = run_closed_loop(v.params, v.controller, v.loop, v.numerics, verdict=v.verdict)
        assert row.verdict == result.verdict == "diverged" and row.reason == result.reason and not row.complete


def test_constant_speed_rows_equal_single_runs_case_by_case():
    s = sc.from_dict({
        "scenario": {"name": "cs", "kind": "constant-speed"},
        "run": {"cycles": 2, "cases": ["unbalanced", "balanced", "balanced_friction"]},
        "sweep": {"product": {"params.yoke_mass": [5.0, 6.0], "params.friction_slot": [0.0, 0.1]}}}, batched=True)
    rows = run_batch(s.variants(), nthread=2)
    for (name, v), row in zip(s.variants(), rows):
        assert row.complete and row.verdict == "held" and row.reason is None
        for case in (c for c in CASES if c.name in v.cases):
            _, result, figures = run_case(case, v.params, v.numerics, v.cycles, verdict=v.verdict)
            assert result.verdict == "held"
            got = {k.split(".", 1)[1]: x for k, x in row.figures.items() if k.startswith(case.name + ".")}
            assert_figures(figures, got)
        assert 60 < row.figures["reduction.joint_O_sim"] < 80  # the paper: about 72 % at O


def test_groups_that_cannot_step_together_run_as_separate_batches():
    """Different lengths and kinds in one call: each group is its own batch; rows keep the order."""
    cl = closed_loop_sweep().variants()[:1]
    short = sc.from_dict({"scenario": {"name": "short", "kind": "closed-loop"},
                          "run": {"duration": 0.2, "friction_start": False}})
    cs = sc.from_dict({"scenario": {"name": "cs", "kind": "constant-speed"},
                       "run": {"cycles": 2, "cases": ["balanced"]}, "params": {"design_speed": 40.0}})
    rows = run_batch([short, *cl, cs], nthread=1)
    assert [r.name for r in rows] == ["short", cl[0][0], "cs"]
    result, figures = run_closed_loop(short.params, short.controller, short.loop, short.numerics, verdict=short.verdict)
    assert_figures(figures, dict(rows[0].figures))
    _, _, figures = run_case(CASES[2], cs.params, cs.numerics, cs.cycles, verdict=cs.verdict)
    assert_figures(figures, {k.split(".", 1)[1]: x for k, x in rows[2].figures.items()})
    assert rows[1].complete and rows[2].verdict == "held"


def test_a_group_split_into_batches_gives_the_same_rows():
    s = sc.from_dict({"scenario": {"name": "split", "kind": "closed-loop"},
                      "run": {"duration": 0.2, "friction_start": 0.05},
                      "sweep": {"field": "params.yoke_mass", "values": [4.5, 5.0, 5.5]}}, batched=True)
    whole, split = run_batch(s.variants(), nthread=2), run_batch(s.variants(), nthread=2, max_batch=2)
    assert all(r.complete for r in whole) and [r.name for r in whole] == [r.name for r in split]
    for a, b in zip(whole, split):  # every simulation steps bit for bit, in whichever batch
        assert (a.varied, a.verdict, a.complete, a.reason) == (b.varied, b.verdict, b.complete, b.reason)
        assert_figures(dict(a.figures), dict(b.figures))
    with pytest.raises(ValueError, match="max_batch"):
        run_batch(s.variants(), max_batch=0)


def test_the_ideal_plant_runs_one_by_one_as_the_single_run():
    s = sc.from_dict({"scenario": {"name": "ideal", "kind": "closed-loop"},
                      "run": {"duration": 2.0, "friction_start": 0.5, "plant": "ideal"},
                      "controller": {"mode": "paper", "T_P": 0.1, "T_R": 0.1}})
    (row,) = run_batch([s])
    _, figures = run_closed_loop(s.params, s.controller, s.loop, s.numerics, verdict=s.verdict)
    assert row.complete and dict(row.figures) == pytest.approx(figures, rel=0, abs=0, nan_ok=True)


def test_variants_that_differ_in_spring_imperfections_batch_as_their_single_runs():
    """Spring factors and seat gaps live in the compiled model (tendon_stiffness,
    tendon_lengthspring): BatchSim copies them per simulation, so each row equals its single run."""
    s = sc.from_dict({
        "scenario": {"name": "imperfect", "kind": "constant-speed"}, "run": {"cycles": 2, "cases": ["balanced"]},
        "sweep": {"zip": {"params.spring_factor_upper_left": [1.0, 1.05, 1.0],
                          "params.seat_gap_upper": [0.0, 0.0, 0.003], "params.seat_gap_lower": [0.0, 0.0, 0.003]}}},
        batched=True)
    rows = run_batch(s.variants(), nthread=2)
    amplitudes = []
    for (_, v), row in zip(s.variants(), rows):
        _, _, figures = run_case(CASES[2], v.params, v.numerics, v.cycles, verdict=v.verdict)
        assert_figures(figures, {k.split(".", 1)[1]: x for k, x in row.figures.items()})
        amplitudes.append(row.figures["balanced.torque_amplitude_sim"])
    assert rows[1].figures["balanced.M03_max_sim"] > 1e4 * rows[0].figures["balanced.M03_max_sim"]  # mismatch: a couple
    assert amplitudes[2] > 1e4 * amplitudes[0]  # the seat gap: a residual torque


def test_off_design_speeds_step_in_one_batch_each_to_its_own_end_as_single_runs():
    """Whole revolutions at other speeds are runs of other lengths: they share a batch (sorted by
    length, stepped to the longest's end) and each keeps exactly its own steps, so its figures
    are its single run's, bit for bit; the progress counts each one's own simulated time."""
    from scotch_yoke_sim.runner.sweep import CHUNK_SECONDS, Sim, _jobs

    s = sc.from_dict({
        "scenario": {"name": "speeds", "kind": "constant-speed"},
        "run": {"cycles": 2, "cases": ["balanced_friction"]},
        "sweep": {"field": "params.design_speed", "values": [36.0, 30.0, 33.0, 25.0]}}, batched=True)
    case = next(c for c in CASES if c.name == "balanced_friction")
    sims = [Sim(i, v, case) for i, (_, v) in enumerate(s.variants())]
    jobs = _jobs(sims, CHUNK_SECONDS, 64, 1)
    assert len(jobs) == 1 and [x.index for x in jobs[0][0]] == [0, 2, 1, 3]  # one batch, shortest first
    assert jobs[0][1][0] == max(x.n_steps for x in sims) > min(x.n_steps for x in sims)
    told = []
    rows = run_batch(s.variants(), nthread=1, progress=told.append)
    assert told[-1] == pytest.approx(sum(x.n_steps for x in sims) * 1e-4)
    for (name, v), row in zip(s.variants(), rows):
        _, result, figures = run_case(case, v.params, v.numerics, v.cycles, verdict=v.verdict)
        assert row.complete and row.verdict == result.verdict
        assert_figures(figures, {k.split(".", 1)[1]: x for k, x in row.figures.items()})
