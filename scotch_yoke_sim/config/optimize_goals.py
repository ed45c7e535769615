"""The goals of an optimisation study file (config.optimize_spec): its [objective] (one or two),
its [[constraint]] tables, their operating points (`over`), and its [optimizer] settings.

A figure is named as the sweep table's columns name it (metrics.catalogue): a constant-speed
base's "<case>.<figure>" for a case its [run] cases hold ("balanced.torque_peak_sim"), and
"reduction.<figure>" when it runs the unbalanced, balanced and balanced_friction cases; a
closed-loop base's figures by their names ("torque_rms_last_s", "speed_dip").

Combining a figure's values v_i at the operating points with weights T_i [s]: "max", "min",
"mean" (sum T_i v_i / sum T_i) and "rms" (sqrt(sum T_i v_i^2 / sum T_i)); a constraint's default,
"each", asks every point's value to lie within [low, high].
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Mapping

from ..errors import did_you_mean
from ..metrics.catalogue import BY_KIND, CLOSED_LOOP, REDUCTIONS
from ..metrics.verdict import CLOSED_LOOP_VERDICTS, CONSTANT_SPEED_VERDICTS
from . import sweep_spec
from .optimize_motor import MotorRule, parse_motor
from .limits import NAME_RULE, safe_name
from .scenario import Scenario
from .tables import ScenarioError, check_keys, fail

COMBINE = ("max", "min", "mean", "rms")
CONSTRAINT_COMBINE = ("each", *COMBINE)
SENSES = ("min", "max")
GOAL_KEYS = ("figure", "sense", "combine", "over")
CONSTRAINT_KEYS = ("figure", "low", "high", "combine", "over", "verdict", "motor", "catalogue", "case")
POINT_KEYS = ("weight", "name")
REDUCTION_CASES = ("unbalanced", "balanced", "balanced_friction")
STRATEGIES = ("best1bin", "best1exp", "rand1bin", "rand1exp", "rand2bin", "rand2exp", "randtobest1bin",
              "randtobest1exp", "currenttobest1bin", "currenttobest1exp", "best2exp", "best2bin")
INITS = ("latinhypercube", "sobol", "halton", "random")


@dataclass(frozen=True)
class Point:
    """An operating point: its name and the fields it sets {"table.key": value}."""

    name: str
    changes: Mapping[str, Any]


@dataclass(frozen=True)
class Goal:
    """A figure combined over operating points (indexes into the spec's points, weights [s]): an
    objective (`sense`) or a constraint (`low`, `high` in the figure's unit). `table` names it in
    messages ("[objective]", "[[constraint]] 2")."""

    table: str
    figure: str
    unit: str
    combine: str
    points: tuple[int, ...]
    weights: tuple[float, ...]
    sense: str = "min"
    low: float = -math.inf
    high: float = math.inf
    at: str = ""  # its points' names, "w_min+w_max", when another goal combines the same figure alike

    @property
    def column(self) -> str:
        """Its column in the evaluations table: "<combine>.<figure>", or "<combine>@<points>.<figure>"
        when two goals would share the first (the catalogue strips the prefix)."""
        return f"{self.combine}{'@' + self.at if self.at else ''}.{self.figure}"

    def as_data(self, names: list[str]) -> dict[str, Any]:
        out: dict[str, Any] = {"figure": self.figure, "unit": self.unit, "combine": self.combine,
                               "over": [{"point": names[i], "weight": w} for i, w in zip(self.points, self.weights)]}
        if self.table.startswith("[objective") or self.table.startswith("[[objective"):
            return out | {"sense": self.sense}
        return out | {"low": None if math.isinf(self.low) else self.low, "high": None if math.isinf(self.high) else self.high}


@dataclass(frozen=True)
class VerdictRule:
    """Every run of a design at `points` (empty: at every point) must get one of the `allowed` verdicts."""

    allowed: tuple[str, ...]
    points: tuple[int, ...]


@dataclass(frozen=True)
class OptimizerSettings:
    """differential_evolution's settings (OPTIMIZER_DEFAULTS; docs/studies/optimize.md says why
    these defaults): `popsize` is scipy's multiplier (popsize x decision fields designs a
    generation, at least 5); `xtol`: converged when every decision field's spread over the
    population is at most xtol times its range; `tol`: scipy's own test on the objective's spread
    (0: off); `front_points`: designs of the Pareto front's epsilon-constraint scan."""

    seed: int = 0
    popsize: int = 8
    maxiter: int = 100
    tol: float = 0.0
    xtol: float = 1e-4
    strategy: str = "currenttobest1bin"
    mutation: tuple[float, float] = (0.5, 1.0)
    recombination: float = 0.7
    init: str = "latinhypercube"
    polish: bool = False
    front_points: int = 5
    extra: dict[str, Any] = field(default_factory=dict, compare=False)

    def as_data(self) -> dict[str, Any]:
        data = asdict(self)
        data.pop("extra")
        return data | {"mutation": list(self.mutation)}


OPTIMIZER_DEFAULTS = OptimizerSettings()


def check_field(name: Any, base: Scenario, where: str, source: str, table: str) -> str:
    """`name` if a sweep may vary it in a scenario of the base's kind, else ScenarioError."""
    allowed = sweep_spec.allowed_fields(base.kind)
    if name not in allowed:
        why = (f"not a field of a {base.kind} scenario" if name in sweep_spec.FIELDS
               else "not a field a sweep varies" if isinstance(name, str) and "." in name else "unknown")
        raise fail(source, table, f"{where}{name!r} is not allowed: {why}{did_you_mean(name, allowed)}; "
                                  f"allowed: {', '.join(allowed)}")
    return name


def figures_of(base: Scenario) -> tuple[str, ...]:
    """The figures the base's runs make, as the sweep table's columns name them."""
    if base.kind == "closed-loop":  # the drive's figures (metrics.drive) but on the ideal plant, which has none
        return tuple(f.name for f in (CLOSED_LOOP if base.loop.plant == "ideal" else BY_KIND["closed-loop"]))
    out = tuple(f"{c}.{f.name}" for c in base.cases for f in BY_KIND["constant-speed"] if f not in REDUCTIONS)
    return out + (tuple(f"reduction.{f.name}" for f in REDUCTIONS) if set(REDUCTION_CASES) <= set(base.cases) else ())


def check_figure(figure: Any, base: Scenario, source: str, table: str) -> str:
    """The unit of `figure` if the base's runs make it, else ScenarioError saying why not."""
    allowed = figures_of(base)
    if figure in allowed:
        return _unit(base.kind, figure.rsplit(".", 1)[-1])
    where = f"figure = {figure!r} is not allowed"
    if not isinstance(figure, str):
        raise fail(source, table, f"{where}: must be a figure's name, e.g. {allowed[0]!r}")
    prefix, _, name = figure.rpartition(".")
    other = "constant-speed" if base.kind == "closed-loop" else "closed-loop"
    if any(f.name == (name if base.kind == "closed-loop" else figure) for f in BY_KIND[other]) or (prefix and base.kind == "closed-loop"):
        raise fail(source, table, f"{where}: it is a {other} figure, and the base {base.source} is {base.kind}; "
                                  f"its figures: {_shown(allowed)}")
    if prefix and any(f.name == name for f in BY_KIND["constant-speed"]):
        runs = ", ".join(base.cases)
        why = (f"reduction figures need the cases {', '.join(REDUCTION_CASES)}" if prefix == "reduction"
               else f"{prefix!r} is not a case the base runs")
        raise fail(source, table, f"{where}: {why} (the base {base.source} runs [run] cases = [{runs}]): add it "
                                  f"there, or choose one of {_shown(allowed)}")
    raise fail(source, table, f"{where}: not a figure of a {base.kind} run{did_you_mean(figure, allowed)}; "
                              f"its figures: {_shown(allowed)}")


def _unit(kind: str, name: str) -> str:
    return next(f.unit for f in BY_KIND[kind] if f.name == name)


def _shown(names: tuple[str, ...], n: int = 8) -> str:
    return ", ".join(names[:n]) + (f", ... ({len(names)} in all)" if len(names) > n else "")


def distinct_columns(goals: tuple[Goal, ...], points: list[Point], source: str) -> tuple[Goal, ...]:
    """The goals, those sharing a column told apart by their points' names (`Goal.at`);
    ScenarioError when two are the same figure combined alike over the same points."""
    out = []
    for g in goals:
        if sum(h.column == g.column for h in goals) > 1:
            g = replace(g, at="+".join(points[i].name for i in g.points))
        out.append(g)
    for i, g in enumerate(out):
        twin = next((h for h in out[:i] if h.column == g.column and h.table[:4] == g.table[:4]), None)
        if twin is not None:
            raise ScenarioError(f"{source}: {g.table} and {twin.table} both {g.combine} {g.figure} over the same operating "
                                "points: give it once")
    return tuple(out)


def parse_objectives(raw: Any, base: Scenario, decisions: tuple[str, ...], points: list[Point],
                     source: str) -> tuple[Goal, ...]:
    """The [objective] table or the two [[objective]] tables; `points` gathers their points."""
    if raw is None:
        raise ScenarioError(f"{source}: [objective] is missing: give the figure to minimise, e.g. figure = "
                            f"{figures_of(base)[0]!r}, sense = \"min\"")
    tables = [raw] if isinstance(raw, dict) else raw
    if not (isinstance(tables, list) and 1 <= len(tables) <= 2 and all(isinstance(t, dict) for t in tables)):
        raise ScenarioError(f"{source}: [objective] must be a table, or two [[objective]] tables (a Pareto front); "
                            f"got {raw!r}")
    out = []
    for i, t in enumerate(tables):
        name = "objective" if len(tables) == 1 else f"objective {i + 1}"
        check_keys(t, GOAL_KEYS, source, name)
        unit = check_figure(t.get("figure"), base, source, name)
        sense, combine = t.get("sense", "min"), t.get("combine", "max")
        if sense not in SENSES:
            raise fail(source, name, f"sense = {sense!r} is not allowed: must be one of {', '.join(SENSES)}")
        if combine not in COMBINE:
            raise fail(source, name, f"combine = {combine!r} is not allowed: must be one of {', '.join(COMBINE)}")
        idx, weights = parse_over(t.get("over"), base, decisions, points, source, name)
        out.append(Goal(f"[{name}]", t["figure"], unit, combine, idx, weights, sense=sense))
    return tuple(out)


def parse_constraints(raw: Any, base: Scenario, decisions: tuple[str, ...], points: list[Point],
                      objectives: tuple[Goal, ...], source: str) -> tuple[tuple[Goal, ...], tuple[VerdictRule | MotorRule, ...]]:
    """The [[constraint]] tables: figures within bounds, verdicts and motors."""
    tables = [raw] if isinstance(raw, dict) else raw
    if not (isinstance(tables, list) and all(isinstance(t, dict) for t in tables)):
        raise ScenarioError(f"{source}: [[constraint]] must be tables, got {raw!r}")
    goals: list[Goal] = []
    verdicts: list[VerdictRule | MotorRule] = []
    for i, t in enumerate(tables):
        name = f"constraint {i + 1}"
        check_keys(t, CONSTRAINT_KEYS, source, name)
        if "over" in t:
            idx, weights = parse_over(t["over"], base, decisions, points, source, name)
        else:  # the first objective's points
            idx, weights = objectives[0].points, objectives[0].weights
        if "verdict" in t:
            verdicts.append(_verdict(t, base, idx if "over" in t else (), source, name))  # (): every point
            continue
        if "motor" in t:
            verdicts.append(parse_motor(t, base, idx, weights, source, name))
            continue
        unit = check_figure(t.get("figure"), base, source, name)
        low, high = t.get("low", -math.inf), t.get("high", math.inf)
        for key, v in (("low", low), ("high", high)):
            if not _number(v):
                raise fail(source, name, f"{key} = {v!r} is not allowed: must be a number [{unit}]")
        if not ("low" in t or "high" in t) or not low <= high:
            raise fail(source, name, f"low = {t.get('low')!r}, high = {t.get('high')!r} are not allowed: give low "
                                     f"and/or high, low <= high [{unit}]")
        combine = t.get("combine", "each")
        if combine not in CONSTRAINT_COMBINE:
            raise fail(source, name, f"combine = {combine!r} is not allowed: must be one of "
                                     f"{', '.join(CONSTRAINT_COMBINE)}")
        goals.append(Goal(f"[{name}]", t["figure"], unit, combine, idx, weights, low=float(low), high=float(high)))
    return tuple(goals), tuple(verdicts)


def _verdict(t: dict[str, Any], base: Scenario, idx: tuple[int, ...], source: str, name: str) -> VerdictRule:
    if "figure" in t or "low" in t or "high" in t or "combine" in t:
        raise fail(source, name, "a verdict constraint takes verdict (and over) only: give a figure's bounds in a "
                                 "[[constraint]] of its own")
    kinds = CLOSED_LOOP_VERDICTS if base.kind == "closed-loop" else CONSTANT_SPEED_VERDICTS
    given = t["verdict"] if isinstance(t["verdict"], list) else [t["verdict"]]
    if not given or any(v not in kinds for v in given):
        raise fail(source, name, f"verdict = {t['verdict']!r} is not allowed: must be one or a list of the "
                                 f"{base.kind} verdicts {', '.join(kinds)}")
    return VerdictRule(tuple(given), idx)


def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and not math.isnan(v)


def parse_over(raw: Any, base: Scenario, decisions: tuple[str, ...], points: list[Point], source: str,
               table: str) -> tuple[tuple[int, ...], tuple[float, ...]]:
    """(point indexes, weights [s]) of an `over` list; new points are appended to `points`."""
    if raw is None:  # the base scenario as it is
        return _add(points, Point("base", {}), 1.0)
    if not (isinstance(raw, list) and raw and all(isinstance(p, dict) for p in raw)):
        raise fail(source, table, f"over = {raw!r} is not allowed: must be a list of operating points, tables of "
                                  'fields, e.g. over = [{ "params.design_speed" = 25.13 }, { "params.design_speed" = '
                                  "37.70, weight = 2.0 }] (weight: the time there [s])")
    idx, weights, fields = [], [], None
    for entry in raw:
        changes = {k: v for k, v in _flat_point(entry).items() if k not in POINT_KEYS}
        for k in changes:
            check_field(k, base, "over: ", source, table)
            if k in decisions:
                raise fail(source, table, f"over: {k!r} is a decision field: an operating point cannot set it")
        if fields is not None and set(changes) != fields:
            raise fail(source, table, f"over: every point must set the same fields ({', '.join(sorted(fields))}); "
                                      f"{entry!r} sets {', '.join(sorted(changes)) or 'none'}")
        fields = set(changes)
        weight = entry.get("weight", 1.0)
        if not (_number(weight) and math.isfinite(weight) and weight > 0):
            raise fail(source, table, f"over: weight = {weight!r} is not allowed: must be a number > 0 [s]")
        i, _ = _add(points, Point(_point_name(entry, points, source, table), changes), float(weight))
        idx.append(i[0])
        weights.append(float(weight))
    return tuple(idx), tuple(weights)


def _flat_point(entry: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in entry.items():
        if k in sweep_spec.TABLES and isinstance(v, dict):
            out.update({f"{k}.{kk}": vv for kk, vv in v.items()})
        else:
            out[k] = v
    return out


def _point_name(entry: dict[str, Any], points: list[Point], source: str, table: str) -> str:
    name = entry.get("name", f"p{len(points) + 1}")
    if name in CONSTRAINT_COMBINE:  # "<point>.<figure>" and "<combine>.<figure>" share the table's columns
        raise fail(source, table, f"over: name = {name!r} is not allowed: it names a way to combine; choose another")
    if not isinstance(name, str) or safe_name(name):
        raise fail(source, table, f"over: name = {name!r} is not allowed: it {safe_name(name) or 'must be text'}; "
                                  f"{NAME_RULE}")
    return name


def _add(points: list[Point], point: Point, weight: float) -> tuple[tuple[int, ...], tuple[float, ...]]:
    """The index of `point` in `points` (appended when new: the same fields and values are one point)."""
    key = sorted((k, repr(v)) for k, v in point.changes.items())
    for i, p in enumerate(points):
        if sorted((k, repr(v)) for k, v in p.changes.items()) == key:
            return (i,), (weight,)
    if any(p.name == point.name for p in points):
        raise ScenarioError(f"two operating points are named {point.name!r}: name each once")
    points.append(point)
    return (len(points) - 1,), (weight,)


def parse_optimizer(table: dict[str, Any], source: str, objectives: int) -> OptimizerSettings:
    """The [optimizer] table, every value checked."""
    check_keys(table, tuple(k for k in asdict(OPTIMIZER_DEFAULTS) if k != "extra"), source, "optimizer")
    d = OPTIMIZER_DEFAULTS
    whole = {"seed": (0, 2**63 - 1), "popsize": (2, 1000), "maxiter": (1, 10_000), "front_points": (2, 50)}
    for key, (lo, hi) in whole.items():
        v = table.get(key, getattr(d, key))
        if not (isinstance(v, int) and not isinstance(v, bool) and lo <= v <= hi):
            raise fail(source, "optimizer", f"{key} = {v!r} is not allowed: must be a whole number in [{lo}, {hi}]")
    if "front_points" in table and objectives == 1:
        raise fail(source, "optimizer", "front_points is for two objectives (a Pareto front); this study has one")
    ranges = {"tol": (0.0, 1.0, "[0, 1]"), "xtol": (0.0, 0.999, "[0, 1)"), "recombination": (0.0, 1.0, "[0, 1]")}
    for key, (low, high, shown) in ranges.items():
        v = table.get(key, getattr(d, key))
        if not (_number(v) and low <= v <= high):
            raise fail(source, "optimizer", f"{key} = {v!r} is not allowed: must be a number in {shown}")
    for key, allowed in (("strategy", STRATEGIES), ("init", INITS)):
        if table.get(key, getattr(d, key)) not in allowed:
            raise fail(source, "optimizer", f"{key} = {table[key]!r} is not allowed: must be one of {', '.join(allowed)}")
    if not isinstance(table.get("polish", d.polish), bool):
        raise fail(source, "optimizer", f"polish = {table['polish']!r} is not allowed: must be true or false")
    given: dict[str, Any] = {k: v for k, v in table.items() if k != "mutation"}
    return OptimizerSettings(**given, mutation=_mutation(table.get("mutation", list(d.mutation)), source))


def _mutation(v: Any, source: str) -> tuple[float, float]:
    pair = v if isinstance(v, list) else [v, v]
    if not (len(pair) == 2 and all(_number(m) for m in pair) and 0 <= pair[0] <= pair[1] < 2):
        raise fail(source, "optimizer", f"mutation = {v!r} is not allowed: must be a number in [0, 2), or [low, high] "
                                        "with 0 <= low <= high < 2 (dithering)")
    return (float(pair[0]), float(pair[1]))


__all__ = ["COMBINE", "CONSTRAINT_COMBINE", "Goal", "OPTIMIZER_DEFAULTS", "OptimizerSettings", "Point", "SENSES",
           "VerdictRule", "check_field", "check_figure", "distinct_columns", "figures_of", "parse_constraints", "parse_objectives",
           "parse_optimizer", "parse_over"]
