"""Optimisation study files (config.optimize_spec, config.optimize_goals): what a valid file
resolves to, and every kind of bad input refused with a ScenarioError naming the file, the table
and the field; fuzzed, the parser raises nothing else (hypothesis, fixed seed). Nothing here
simulates."""

from __future__ import annotations

import copy
import math

import pytest
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from scotch_yoke_sim.config.files import resolve
from scotch_yoke_sim.config.optimize_spec import from_dict, load_spec, members
from scotch_yoke_sim.config.tables import ScenarioError

W_MIN, W_MAX = 8 * math.pi, 12 * math.pi  # [rad/s]
BAND = [{"name": "w_min", "params.design_speed": W_MIN}, {"name": "w_max", "params.design_speed": W_MAX}]


def study(**tables) -> dict:
    """A valid two-point study of the shipped band_springs, with tables replaced (None: removed)."""
    raw = {"optimize": {"name": "t", "base": "band_springs"},
           "decision": {"params.spring_stiffness": [2000.0, 12000.0]},
           "objective": {"figure": "balanced.torque_peak_sim", "combine": "max", "over": copy.deepcopy(BAND)},
           "optimizer": {"seed": 1, "popsize": 5, "maxiter": 3}}
    raw.update(tables)
    return {k: v for k, v in raw.items() if v is not None}


def test_the_shipped_band_study_resolves_to_its_decision_points_and_goal():
    spec = load_spec(resolve("band_k_star", "optimize"))
    assert spec.name == "band_k_star" and spec.base.kind == "constant-speed" and spec.base.cases == ("balanced",)
    (d,) = spec.decisions
    assert (d.field, d.unit, d.bounds, d.integral) == ("params.spring_stiffness", "N/m", (2000.0, 12000.0), False)
    assert [p.name for p in spec.points] == ["w_min", "w_max"]
    assert [p.changes["params.design_speed"] for p in spec.points] == [pytest.approx(W_MIN), pytest.approx(W_MAX)]
    (goal,) = spec.objectives
    assert (goal.column, goal.unit, goal.sense, goal.points, goal.weights) == (
        "max.balanced.torque_peak_sim", "N m", "min", (0, 1), (1.0, 1.0))
    assert spec.optimizer.seed == 1 and members(spec) == 8  # popsize 8 x one field
    assert spec.resolved()["decision"]["params.spring_stiffness"] == {"unit": "N/m", "low": 2000.0, "high": 12000.0,
                                                                      "whole": False}


def test_set_changes_a_key_as_the_file_would_and_is_checked_like_it(tmp_path):
    path = resolve("band_k_star", "optimize")
    spec = load_spec(path, ["optimizer.seed=7", "optimizer.maxiter=4"])
    assert (spec.optimizer.seed, spec.optimizer.maxiter) == (7, 4)
    with pytest.raises(ScenarioError, match=r"band_k_star.toml: \[optimizer\] seed = -1 is not allowed"):
        load_spec(path, ["optimizer.seed=-1"])
    with pytest.raises(ScenarioError, match=r"--set 'params.yoke_mass=6' is not allowed: must change a key of one of"):
        load_spec(path, ["params.yoke_mass=6"])


def test_choices_whole_numbers_constraints_verdicts_and_a_second_objective():
    spec = from_dict(study(
        decision={"params.spring_stiffness": [3000.0, 8000.0], "run.cycles": [2, 4]},
        objective=[{"figure": "balanced.torque_peak_sim", "over": [BAND[0]]},
                   {"figure": "balanced.torque_peak_sim", "sense": "min", "over": [BAND[1]]}],
        constraint=[{"figure": "balanced.F01_max_sim", "high": 900.0, "over": copy.deepcopy(BAND)},
                    {"verdict": ["held"]}],
        optimizer={"seed": 0, "popsize": 5, "maxiter": 2, "front_points": 3}))
    cycles = spec.decisions[1]
    assert cycles.integral and cycles.value(2.6) == 3 and cycles.unit == "1"
    assert [p.name for p in spec.points] == ["w_min", "w_max"]  # the constraint's points are the objectives'
    # the same figure combined alike twice: its columns told apart by the points
    assert [g.column for g in spec.objectives] == ["max@w_min.balanced.torque_peak_sim",
                                                   "max@w_max.balanced.torque_peak_sim"]
    (limit,) = spec.constraints
    assert (limit.column, limit.low, limit.high, limit.points) == ("each.balanced.F01_max_sim", -math.inf, 900.0, (0, 1))
    assert spec.verdicts[0].allowed == ("held",) and spec.verdicts[0].points == ()  # every point
    choice = from_dict(study(decision={"params.spring_stiffness": {"values": [4000.0, 5000.0, 6000.0]}}))
    (d,) = choice.decisions
    assert d.bounds == (0.0, 2.0) and d.integral and choice.design([1.4]) == {"params.spring_stiffness": 5000.0}


def test_a_closed_loop_base_takes_its_figures_and_the_controller_fields():
    spec = from_dict(study(optimize={"name": "c", "base": "paper_closed_loop"},
                           decision={"controller.T_P": [0.05, 0.5], "controller.rate_hz": {"values": [500.0, 1000.0]}},
                           objective={"figure": "speed_dip", "over": None}))
    assert [p.name for p in spec.points] == ["base"] and spec.objectives[0].unit == "rad/s"


BAD = [
    (dict(optimize={"base": "band_springs"}), r"\[optimize\] name = None is not allowed"),
    (dict(optimize={"name": "t", "base": "no_such"}), r"\[optimize\] base = 'no_such': no_such: no such scenario"),
    (dict(optimize={"name": "t", "base": "spring_mismatch"}), r"\[optimize\] base = 'spring_mismatch' is not allowed: "
                                                               r".* has a \[sweep\]"),
    (dict(optimize={"name": "t", "base": "band_springs", "colour": 1}), r"\[optimize\].*colour"),
    (dict(decision={}), r"\[decision\] holds no field"),
    (dict(decision={"params.spring_stiffnes": [1.0, 2.0]}), r"\[decision\] 'params.spring_stiffnes' is not allowed: "
                                                            r".*did you mean"),
    (dict(decision={"controller.T_P": [0.1, 0.2]}), r"\[decision\] 'controller.T_P' is not allowed: not a field of a "
                                                    r"constant-speed scenario"),
    (dict(decision={"params.spring_stiffness": [5000.0, 4000.0]}), r"\[decision\] .* low < high \[N/m\]"),
    (dict(decision={"params.spring_stiffness": [1.0, "x"]}), r"\[decision\] .* two finite numbers \[N/m\]"),
    (dict(decision={"params.spring_stiffness": [-10.0, 4000.0]}), r"\[decision\] .* low = -10.0 is not allowed in the "
                                                                  r"base scenario"),
    (dict(decision={"params.spring_stiffness": {"values": [4000.0]}}), r"\[decision\] .* at least two different"),
    (dict(decision={"run.cycles": [2.0, 4.0]}), r"\[decision\] .* two whole numbers"),
    (dict(objective=None), r"\[objective\] is missing"),
    (dict(objective={"figure": "balanced.torque_peek_sim"}), r"\[objective\] figure = 'balanced.torque_peek_sim' is not "
                                                             r"allowed: .*did you mean"),
    (dict(objective={"figure": "unbalanced.torque_peak_sim"}), r"\[objective\] .* 'unbalanced' is not a case the base runs"),
    (dict(objective={"figure": "speed_dip"}), r"\[objective\] .* it is a closed-loop figure"),
    (dict(objective={"figure": "balanced.torque_peak_sim", "sense": "down"}), r"\[objective\] sense = 'down'"),
    (dict(objective={"figure": "balanced.torque_peak_sim", "combine": "sum"}), r"\[objective\] combine = 'sum'"),
    (dict(objective=[{"figure": "balanced.torque_peak_sim"}] * 3), r"\[objective\] must be a table, or two"),
    (dict(objective=[{"figure": "balanced.torque_peak_sim"}] * 2), r"\[objective 2\] and \[objective 1\] both max"),
    (dict(objective={"figure": "balanced.torque_peak_sim", "over": [{"params.spring_stiffness": 5000.0}]}),
     r"\[objective\] over: 'params.spring_stiffness' is a decision field"),
    (dict(objective={"figure": "balanced.torque_peak_sim", "over": [BAND[0], {"params.yoke_mass": 5.0}]}),
     r"\[objective\] over: every point must set the same fields"),
    (dict(objective={"figure": "balanced.torque_peak_sim", "over": [BAND[0] | {"weight": 0.0}]}),
     r"\[objective\] over: weight = 0.0 is not allowed: must be a number > 0 \[s\]"),
    (dict(objective={"figure": "balanced.torque_peak_sim", "over": [BAND[0] | {"name": "rms"}]}),
     r"\[objective\] over: name = 'rms' is not allowed"),
    (dict(objective={"figure": "balanced.torque_peak_sim", "over": [{"params.design_speed": -W_MIN}]}),
     r"with the operating point p1 .* is not a valid scenario"),
    (dict(constraint=[{"figure": "balanced.F01_max_sim"}]), r"\[constraint 1\] low = None, high = None"),
    (dict(constraint=[{"figure": "balanced.F01_max_sim", "low": 5.0, "high": 1.0}]), r"\[constraint 1\] .* low <= high"),
    (dict(constraint=[{"figure": "balanced.F01_max_sim", "high": "x"}]), r"\[constraint 1\] high = 'x' .* \[N\]"),
    (dict(constraint=[{"verdict": "settled"}]), r"\[constraint 1\] verdict = 'settled' is not allowed: .* held"),
    (dict(constraint=[{"verdict": "held", "high": 1.0}]), r"\[constraint 1\] a verdict constraint takes verdict"),
    (dict(optimizer={"seed": -1}), r"\[optimizer\] seed = -1 is not allowed: must be a whole number"),
    (dict(optimizer={"popsize": 1}), r"\[optimizer\] popsize = 1 is not allowed"),
    (dict(optimizer={"maxiter": 1.5}), r"\[optimizer\] maxiter = 1.5 is not allowed"),
    (dict(optimizer={"xtol": 1.0}), r"\[optimizer\] xtol = 1.0 is not allowed: must be a number in \[0, 1\)"),
    (dict(optimizer={"strategy": "best9bin"}), r"\[optimizer\] strategy = 'best9bin' is not allowed"),
    (dict(optimizer={"mutation": [1.5, 0.5]}), r"\[optimizer\] mutation = \[1.5, 0.5\] is not allowed"),
    (dict(optimizer={"polish": 1}), r"\[optimizer\] polish = 1 is not allowed: must be true or false"),
    (dict(optimizer={"front_points": 3}), r"\[optimizer\] front_points is for two objectives"),
    (dict(optimizer={"popsize": 1000, "maxiter": 10_000}), r"\[optimizer\] popsize = 1000, maxiter = 10000 .* lower them"),
    (dict(optimizer={"workers": 2}), r"\[optimizer\].*workers"),
    (dict(sweep={"field": "params.yoke_mass"}), r"unknown table\(s\) sweep"),
]


@pytest.mark.parametrize("tables, message", BAD)
def test_bad_input_is_refused_naming_the_file_the_table_and_the_field(tables, message):
    with pytest.raises(ScenarioError, match=message) as caught:
        from_dict(study(**tables), "bad.toml")
    assert str(caught.value).startswith("bad.toml: ")


def test_a_file_names_itself_and_its_base_is_found_beside_it(tmp_path):
    (tmp_path / "mine.toml").write_text('[scenario]\nname = "mine"\nkind = "constant-speed"\n[run]\ncases = ["balanced"]\n')
    (tmp_path / "opt.toml").write_text('[optimize]\nname = "o"\nbase = "mine"\n[decision]\n'
                                       '"params.spring_stiffness" = [3000.0, 6000.0]\n'
                                       '[objective]\nfigure = "balanced.torque_peak_sim"\n')
    assert load_spec(tmp_path / "opt.toml").base.source.endswith("mine.toml")
    (tmp_path / "opt.toml").write_text('[optimize]\nname = "o"\nbase = "mine"\n[decision]\n"params.spring_stiffness" = 3\n')
    with pytest.raises(ScenarioError, match=r"opt.toml: \[decision\] \"params.spring_stiffness\" = 3 is not allowed"):
        load_spec(tmp_path / "opt.toml")


def test_resolve_sends_each_kind_of_file_to_its_command():
    with pytest.raises(ScenarioError, match="is a shipped optimisation study: run it with `scotch-yoke optimize"):
        resolve("band_k_star", "scenario")
    with pytest.raises(ScenarioError, match="is a scenario file, not an optimisation study .* `scotch-yoke run"):
        resolve(resolve("band_springs", "scenario"), "optimize")
    with pytest.raises(ScenarioError, match="no such optimisation study file, and no shipped optimisation study"):
        resolve("band_k_sta", "optimize")


KEYS = [("optimize", "name"), ("optimize", "base"), ("decision", "params.spring_stiffness"), ("decision", "run.cycles"),
        ("objective", "figure"), ("objective", "sense"), ("objective", "combine"), ("objective", "over"),
        ("optimizer", "seed"), ("optimizer", "popsize"), ("optimizer", "maxiter"), ("optimizer", "xtol"),
        ("optimizer", "mutation"), ("optimizer", "front_points"), ("constraint", "x")]
SCALARS = st.one_of(st.integers(-(2**64), 2**64), st.floats(allow_nan=True, allow_infinity=True), st.booleans(),
                    st.sampled_from(["", "max", "balanced.torque_peak_sim", "held", "w_min", "../x", "\x00"]))
VALUES = st.one_of(SCALARS, st.lists(SCALARS, max_size=3), st.dictionaries(st.sampled_from(["values", "name", "x"]),
                                                                           SCALARS, max_size=2),
                   st.lists(st.dictionaries(st.sampled_from(["params.design_speed", "weight", "name", "verdict",
                                                             "figure", "high"]), SCALARS, max_size=3), max_size=2))


@seed(21)
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(KEYS), st.one_of(st.none(), VALUES)), min_size=1, max_size=3))
def test_fuzzed_studies_parse_or_raise_scenario_error_naming_the_file(changes):
    raw = study()
    for (table, key), value in changes:
        t = raw.setdefault(table, {})
        if table == "constraint":  # a list of tables
            raw[table] = value
        elif value is None:
            t.pop(key, None)
        else:
            t[key] = value
    try:
        spec = from_dict(raw, "fuzz.toml")
    except ScenarioError as exc:
        assert str(exc).startswith("fuzz.toml: "), exc
        return
    assert spec.decisions and spec.objectives and all(d.bounds[0] < d.bounds[1] for d in spec.decisions)
