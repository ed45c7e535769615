"""The optimiser (studies.optimize) on real batched MuJoCo runs: it finds the band's k* =
m3 (w_min^2 + w_max^2) / 2 from bounds that do not centre on it, within 1e-3 relative in a bounded
number of evaluations; the same seed gives the same evaluations; a constraint moves the optimum to
the closed form's boundary; two objectives give a non-dominated front, the one the closed form
predicts. Nothing is written (the optimisation lives in memory; the command writes, tests/cli)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from scotch_yoke_sim.config.files import resolve
from scotch_yoke_sim.config.optimize_spec import from_dict, load_spec
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.studies import spring_design
from scotch_yoke_sim.studies.optimize import Optimization
from scotch_yoke_sim.studies.optimize_eval import combine
from support import MOTOR_TOML as MOTOR

P = Params()
W_MIN, W_MAX = 8 * math.pi, 12 * math.pi  # [rad/s]
BAND = [{"name": "w_min", "params.design_speed": W_MIN}, {"name": "w_max", "params.design_speed": W_MAX}]
K1, K2 = P.yoke_mass * W_MIN**2, P.yoke_mass * W_MAX**2  # eq. 14 at each end [N/m]


def residual(k: float, w: float) -> float:
    """The balanced mechanism's peak input torque at constant speed w: 0.5 l^2 |k - m3 w^2| [N m]."""
    return 0.5 * P.crank_length**2 * abs(k - P.yoke_mass * w**2)


def small(**tables) -> dict:
    raw = {"optimize": {"name": "small", "base": "band_springs"},
           "decision": {"params.spring_stiffness": [2000.0, 12000.0]},
           "objective": {"figure": "balanced.torque_peak_sim", "combine": "max", "over": BAND},
           "optimizer": {"seed": 4, "popsize": 5, "maxiter": 3, "xtol": 0.0}}
    return raw | tables


@pytest.fixture(scope="module")
def band():
    """The shipped band_k_star study, optimised (about 160 designs x 2 points)."""
    spec = load_spec(resolve("band_k_star", "optimize"))
    return Optimization(spec, nthread=2).run()


def test_the_band_optimum_is_the_closed_forms_k_star_within_1e_3(band):
    k_star = spring_design.optimal_stiffness(P, W_MIN, W_MAX)
    assert k_star == pytest.approx(520 * math.pi**2) == pytest.approx(5132.19, abs=0.01)  # 5 kg x 208 pi^2 / 2
    assert sum(band.spec.decisions[0].bounds) / 2 == 7000.0  # the search does not start centred on it
    (run,) = band.runs
    assert run.converged and "xtol" in run.why
    k = band.best.design["params.spring_stiffness"]
    assert abs(k - k_star) / k_star < 1e-3, k
    worst = spring_design.worst_residual(P, k_star, W_MIN, W_MAX)  # 0.25 l^2 m3 (w_max^2 - w_min^2)
    assert band.best.objectives[0] == pytest.approx(worst, rel=1e-3)
    assert len(band.evaluations) <= 8 * 25  # a bounded number: 8 designs a generation, under 25 generations
    assert [g.generation for g in band.generations] == list(range(run.generations + 1))
    bests = [g.best for g in band.generations]
    assert all(b <= a for a, b in zip(bests, bests[1:]))  # the best so far never worsens
    assert band.generations[-1].spread <= band.spec.optimizer.xtol < band.generations[-2].spread


def test_every_evaluation_is_each_points_figure_combined(band):
    for e in band.evaluations[:: 17]:
        k = e.design["params.spring_stiffness"]
        at = [e.figures[f"{p}.balanced.torque_peak_sim"] for p in ("w_min", "w_max")]
        assert at == [pytest.approx(residual(k, W_MIN), rel=2e-3, abs=2e-3),
                      pytest.approx(residual(k, W_MAX), rel=2e-3, abs=2e-3)]
        assert e.objectives[0] == max(at) and e.feasible and e.verdict == "held"
    assert [e.index for e in band.evaluations] == list(range(1, len(band.evaluations) + 1))


def test_combining_over_points_weights_by_the_time_there():
    v, w = np.array([1.0, 3.0]), np.array([1.0, 3.0])
    assert (combine("max", v, w), combine("min", v, w)) == (3.0, 1.0)
    assert combine("mean", v, w) == pytest.approx(2.5) and combine("rms", v, w) == pytest.approx(math.sqrt(7.0))
    assert math.isnan(combine("max", np.array([1.0, math.nan]), w))  # not measured


def test_the_same_seed_gives_the_same_evaluations_and_another_seed_others():
    def designs(seed):
        spec = from_dict(small(optimizer={"seed": seed, "popsize": 5, "maxiter": 2, "xtol": 0.0}))
        opt = Optimization(spec, nthread=2).run()
        return [(e.x, e.objectives) for e in opt.evaluations], opt.best.design

    first, again, other = designs(4), designs(4), designs(5)
    assert first == again and len(first[0]) == 15  # 5 designs x (initial + 2 generations)
    assert first[0] != other[0]


def test_a_constraint_moves_the_optimum_to_its_boundary():
    # |M| at w_min at most 5 N m: |k - m3 w_min^2| <= 5 / (0.5 l^2) = 1000 N/m, so k <= 4158.3 N/m, where
    # the worse end is w_max: the optimum is that edge
    limit = 5.0
    k_edge = K1 + limit / (0.5 * P.crank_length**2)
    spec = from_dict(small(constraint=[{"figure": "balanced.torque_peak_sim", "high": limit, "over": [BAND[0]]},
                                       {"verdict": "held"}],
                           optimizer={"seed": 2, "popsize": 6, "maxiter": 30, "xtol": 1e-3}))
    opt = Optimization(spec, nthread=2).run()
    best = opt.best
    k = best.design["params.spring_stiffness"]
    assert best.feasible and best.constraints[0] <= limit
    assert k <= k_edge * (1 + 1e-4) and abs(k - k_edge) / k_edge < 5e-3, k
    assert best.objectives[0] == pytest.approx(residual(k, W_MAX), rel=2e-3)
    refused = [e.design["params.spring_stiffness"] for e in opt.evaluations if not e.feasible]
    assert refused and all(abs(k - K1) > 0.999 * (k_edge - K1) for k in refused)  # outside K1 -+ 1000 N/m


def test_two_objectives_give_a_non_dominated_front_between_the_two_ends_optima():
    spec = from_dict(small(objective=[{"figure": "balanced.torque_peak_sim", "over": [BAND[0]]},
                                      {"figure": "balanced.torque_peak_sim", "over": [BAND[1]]}],
                           optimizer={"seed": 3, "popsize": 5, "maxiter": 3, "xtol": 0.0, "front_points": 3}))
    opt = Optimization(spec, nthread=2).run()
    assert len(opt.runs) == 3 and opt.runs[2].epsilon is not None
    front = opt.mark_front()
    feasible = [e for e in opt.evaluations if e.feasible]
    f = np.array([e.objectives for e in feasible])
    for e in front:  # no evaluated design is at least as good in both and better in one
        assert not np.any(np.all(f <= e.objectives, axis=1) & np.any(f < e.objectives, axis=1))
    for e in feasible:  # and each design off the front is dominated by one on it
        if not e.pareto:
            assert any(all(a <= b for a, b in zip(p.objectives, e.objectives)) for p in front)
    ks = sorted(e.design["params.spring_stiffness"] for e in front)
    inside = sorted(e.design["params.spring_stiffness"] for e in feasible
                    if K1 * 1.001 < e.design["params.spring_stiffness"] < K2 * 0.999)
    assert inside and set(inside) <= set(ks)  # the closed form's front: every k between the ends' optima
    evaluated = [e.design["params.spring_stiffness"] for e in feasible]
    for k in ks:  # one outside [K1, K2] only where no evaluated design lies nearer that end (it would dominate)
        end = K1 if k < K1 else K2 if k > K2 else None
        if end is not None:
            assert not any(0.002 * end < abs(j - k) and abs(j - end) < 0.998 * abs(k - end) for j in evaluated), k
    run_0, run_1 = opt.runs[0].best.design["params.spring_stiffness"], opt.runs[1].best.design["params.spring_stiffness"]
    assert abs(run_0 - K1) < abs(run_0 - K2) and abs(run_1 - K2) < abs(run_1 - K1)  # each end's run nears its optimum


def test_a_closed_loop_design_minimises_the_speed_dip_under_a_verdict(tmp_path):
    (tmp_path / "loop.toml").write_text('[scenario]\nname = "loop"\nkind = "closed-loop"\n[run]\nduration = 1.0\n'
                                        'friction_start = 0.2\n[controller]\nT_P = 0.1\nT_R = 0.1\n[verdict]\nhold = 0.1\n')
    spec = from_dict({"optimize": {"name": "loop", "base": "loop"},
                      "decision": {"controller.T_P": [0.05, 0.3], "controller.rate_hz": {"values": [500.0, 1000.0]}},
                      "objective": {"figure": "speed_dip"},
                      "constraint": [{"verdict": ["settled"]}],
                      "optimizer": {"seed": 0, "popsize": 3, "maxiter": 1, "xtol": 0.0}}, "loop-opt.toml", tmp_path)
    opt = Optimization(spec, nthread=2).run()
    assert len(opt.evaluations) >= 12 and {e.design["controller.rate_hz"] for e in opt.evaluations} <= {500.0, 1000.0}
    settled = [e for e in opt.evaluations if e.verdict == "settled"]
    assert all(e.feasible == (e in settled) for e in opt.evaluations)
    best = opt.best
    assert best in settled and best.objectives[0] == min(e.objectives[0] for e in settled)
    assert best.objectives[0] == best.figures["base.speed_dip"] > 0  # [rad/s]
    assert list(tmp_path.iterdir()) == [tmp_path / "loop.toml"]  # nothing written


def test_a_two_speed_dutys_optimum_is_the_rms_optimal_k_within_1e_3():
    """The shipped two_speed_rms study: the duty's time-weighted RMS torque is least at
    k_rms = m3 E_t[w^2] (studies.motor_sizing), found from bounds that do not centre on it."""
    from scotch_yoke_sim.config.duty import two_speed
    from scotch_yoke_sim.studies.motor_sizing import rms_optimal_stiffness

    opt = Optimization(load_spec(resolve("two_speed_rms", "optimize")), nthread=2).run()
    k_rms = rms_optimal_stiffness(P, two_speed(W_MIN, 2.0, W_MAX, 3.0))
    assert k_rms == pytest.approx(P.yoke_mass * (2 * W_MIN**2 + 3 * W_MAX**2) / 5, rel=1e-14)
    assert abs(k_rms - spring_design.optimal_stiffness(P, W_MIN, W_MAX)) > 300.0  # not the band's k*
    (run,) = opt.runs
    k = opt.best.design["params.spring_stiffness"]
    assert run.converged and abs(k - k_rms) / k_rms < 1e-3, k
    assert len(opt.evaluations) <= 8 * 25


def test_a_motor_constraint_bounds_the_fastest_speed_where_the_motor_still_fits(tmp_path):
    """Springs fixed at eq. 14's k for 10 pi rad/s, the crank as fast as a direct drive rated 5 N m
    allows: the residual's RMS 0.5 l^2 (m3 w^2 - k) / sqrt 2 reaches 5 N m at
    w* = sqrt((k + 5 sqrt 2 / (0.5 l^2)) / m3) (sizing.motor's thermal limit), the optimum."""
    k = P.yoke_mass * (10 * math.pi) ** 2
    (tmp_path / "fixed.toml").write_text('[scenario]\nname = "fixed"\nkind = "constant-speed"\n'
                                         f'[params]\nspring_stiffness = {k!r}\n[run]\ncases = ["balanced"]\n')
    (tmp_path / "cat.toml").write_text(MOTOR)
    spec = from_dict({"optimize": {"name": "fast", "base": "fixed"},
                      "decision": {"params.design_speed": [20.0, 45.0]},
                      "objective": {"figure": "balanced.crank_speed_peak", "sense": "max"},
                      "constraint": [{"motor": "M", "catalogue": str(tmp_path / "cat.toml"), "case": "balanced"}],
                      "optimizer": {"seed": 3, "popsize": 8, "maxiter": 40, "xtol": 1e-4}}, "fast.toml", tmp_path)
    opt = Optimization(spec, nthread=2).run()
    w_star = math.sqrt((k + 5.0 * math.sqrt(2) / (0.5 * P.crank_length**2)) / P.yoke_mass)
    w = opt.best.design["params.design_speed"]
    assert opt.best.feasible and w <= w_star * (1 + 1e-3) and abs(w - w_star) / w_star < 1e-3, (w, w_star)
    refused = [e.design["params.design_speed"] for e in opt.evaluations if not e.feasible]
    assert refused and all(x > w_star * (1 - 1e-3) or x < 26.6 for x in refused)
