"""An optimisation study file (`scotch-yoke optimize STUDY.toml`): what is varied, within which
bounds, what is minimised or maximised at which operating points, under which constraints, and how
the optimiser (scipy's differential_evolution) searches.

    [optimize]
    name = "band_k_star"                     # the output folder's default name; a safe name
    description = "..."
    base = "band_springs"                    # the scenario every design is a copy of: a file (relative
                                             # to this one) or a shipped scenario's name; no [sweep]

    [decision]                               # the decision fields: sweep fields (sweep_spec.FIELDS)
    "params.spring_stiffness" = [2000.0, 12000.0]        # [low, high] in the field's unit (N/m)
    "controller.rate_hz" = { values = [250, 500, 1000] } # or a list of choices (rates, names, flags)

    [objective]                              # or [[objective]] twice: two objectives, a Pareto front
    figure = "balanced.torque_peak_sim"      # a figure as the sweep table's columns name it
    sense = "min"                            # or "max"
    combine = "max"                          # over the operating points: max, min, mean, rms
    over = [{ "params.design_speed" = 25.13 }, { "params.design_speed" = 37.70, weight = 2.0 }]

    [[constraint]]                           # optional, any number
    figure = "balanced.F01_max_sim"          # with low and/or high [the figure's unit], combine and
    high = 250.0                             # over as an objective's (default: every point within)
    [[constraint]]
    verdict = ["held"]                       # or the verdict every run of a design must get

    [optimizer]                              # scipy.optimize.differential_evolution's settings
    seed = 1                                 # (config.optimize_goals.OPTIMIZER_DEFAULTS)

Operating points (`over`): each a table of field overrides ("table.key" = value, the sweep fields
but the decision's) with an optional `weight` [s] (the time spent there; default 1) and `name`;
every point of one `over` sets the same fields. A design runs once at every distinct point of all
the objectives and constraints (a constraint without `over` takes the first objective's), all of a
generation's designs and points as one batched sweep. Errors name the file, the table and field,
the value and what is allowed (ScenarioError); nothing is simulated here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

from . import sweep_spec
from .changes import parse_setting, with_changes
from .files import is_path, resolve
from .limits import NAME_RULE, SWEEP_VALUES_MAX, safe_name
from .optimize_goals import (
    Goal,
    OptimizerSettings,
    Point,
    VerdictRule,
    check_field,
    distinct_columns,
    parse_constraints,
    parse_objectives,
    parse_optimizer,
)
from .optimize_motor import MotorRule
from .scenario import Scenario, load
from .tables import ScenarioError, check_keys, check_nesting, fail, read_toml, table_of

TABLES = ("optimize", "decision", "objective", "constraint", "optimizer")
HEAD_KEYS = ("name", "description", "base")
CHOICES = "values"


@dataclass(frozen=True)
class Decision:
    """One decision field ("table.key") and its range: `low`, `high` in the field's `unit`, or
    `choices` (the optimiser then searches an index 0 .. n-1); `whole`: whole numbers only."""

    field: str
    unit: str
    low: float
    high: float
    choices: tuple[Any, ...] | None = None
    whole: bool = False

    @property
    def bounds(self) -> tuple[float, float]:
        """The optimiser's range of this field: (low, high), or (0, n - 1) for choices."""
        return (0.0, float(len(self.choices) - 1)) if self.choices else (self.low, self.high)

    @property
    def integral(self) -> bool:
        """The optimiser searches whole numbers here (scipy's `integrality`)."""
        return self.whole or self.choices is not None

    def value(self, x: float) -> Any:
        """The field's value for the optimiser's coordinate x."""
        if self.choices:
            return self.choices[int(round(x))]
        return int(round(x)) if self.whole else float(x)


@dataclass(frozen=True)
class OptimizeSpec:
    """A validated optimisation study (see the module docstring). `points`: every distinct
    operating point, in order of first use; the goals name them by index."""

    name: str
    description: str
    source: str
    base: Scenario
    decisions: tuple[Decision, ...]
    points: tuple[Point, ...]
    objectives: tuple[Goal, ...]
    constraints: tuple[Goal, ...]
    verdicts: tuple[VerdictRule | MotorRule, ...]
    optimizer: OptimizerSettings

    def design(self, x: Any) -> dict[str, Any]:
        """{"table.key": value} of the decision fields at the optimiser's vector x."""
        return {d.field: d.value(float(v)) for d, v in zip(self.decisions, x)}

    def resolved(self) -> dict[str, Any]:
        """The study as plain data (summary.json): every setting, defaults included."""
        goal = lambda g: g.as_data([p.name for p in self.points])  # noqa: E731
        return {"name": self.name, "description": self.description, "source": self.source,
                "base": self.base.source, "kind": self.base.kind,
                "decision": {d.field: {"unit": d.unit, **({"values": list(d.choices)} if d.choices else
                                                          {"low": d.low, "high": d.high, "whole": d.whole})}
                             for d in self.decisions},
                "points": [{"name": p.name, "set": dict(p.changes)} for p in self.points],
                "objectives": [goal(g) for g in self.objectives], "constraints": [goal(g) for g in self.constraints],
                "verdicts": [{"allowed": list(v.allowed), "points": [self.points[i].name for i in v.points or range(len(self.points))]}
                             for v in self.verdicts if isinstance(v, VerdictRule)],
                "motors": [{"motor": v.motor.name, "catalogue": v.catalogue, "figures": v.prefix + "input_torque_*",
                            "over": [{"point": self.points[i].name, "weight": w} for i, w in zip(v.points, v.weights)]}
                           for v in self.verdicts if isinstance(v, MotorRule)],
                "optimizer": self.optimizer.as_data()}


def load_spec(path: Path | str, settings: Sequence[str] = ()) -> OptimizeSpec:
    """Read and validate an optimisation study file, with `settings` ("table.key=VALUE", the
    command's --set: e.g. optimizer.seed=3) changed first; ScenarioError naming the file and field."""
    path = Path(path)
    raw = read_toml(path, "optimisation study")
    for text in settings:
        table, key, value = _setting(text)
        if table not in TABLES or not isinstance(raw.setdefault(table, {}), dict):
            raise ScenarioError(f"--set {text!r} is not allowed: must change a key of one of the tables "
                                f"{', '.join(t for t in TABLES if isinstance(raw.get(t, {}), dict))} of {path}")
        raw[table][key] = value
    return from_dict(raw, str(path), path.parent)


def _setting(text: str) -> tuple[str, str, Any]:
    """(table, key, value) of --set 'TABLE.KEY=VALUE'; KEY may hold dots (decision.params.spring_stiffness)."""
    target, sep, raw = text.partition("=")
    table, dot, key = target.strip().partition(".")
    if not (sep and dot and table and key):
        raise ScenarioError(f"--set {text!r} is not allowed: must be TABLE.KEY=VALUE, a key of the study file (e.g. "
                            "--set optimizer.seed=3, --set decision.params.spring_stiffness=[3000.0, 8000.0])")
    try:
        _, value = parse_setting(f"{table}.key={raw}")
    except ScenarioError as exc:
        raise ScenarioError(str(exc).replace(repr(f"{table}.key={raw}"), repr(text), 1)) from None
    return table, key, value


def from_dict(raw: dict[str, Any], source: str = "<optimize>", folder: Path = Path(".")) -> OptimizeSpec:
    """Validate a study given as nested tables (what its TOML file parses to); `folder`: where a
    relative `base` is looked for first."""
    check_nesting(raw, source)
    unknown = sorted(set(raw) - set(TABLES))
    if unknown:
        raise ScenarioError(f"{source}: unknown table(s) {', '.join(unknown)}; allowed: {', '.join(TABLES)}"
                            + (" (a scenario file? run it with `scotch-yoke run`)" if "scenario" in unknown else ""))
    head = table_of(raw, "optimize", source)
    check_keys(head, HEAD_KEYS, source, "optimize")
    name, description = head.get("name"), head.get("description", "")
    if not isinstance(name, str) or safe_name(name):
        raise fail(source, "optimize", f"name = {name!r} is not allowed: it {safe_name(name) or 'must be text'}; "
                                       f"{NAME_RULE}")
    if not isinstance(description, str):
        raise fail(source, "optimize", f"description = {description!r} is not allowed: must be text")
    base = _base(head.get("base"), source, folder)
    decisions = tuple(_decision(f, v, base, source) for f, v in _flat(table_of(raw, "decision", source)).items())
    if not decisions:
        raise fail(source, "decision", "holds no field: give at least one, e.g. "
                                       '"params.spring_stiffness" = [2000.0, 12000.0] (its unit: N/m)')
    fields = tuple(d.field for d in decisions)
    points: list[Point] = []
    objectives = parse_objectives(raw.get("objective"), base, fields, points, source)
    constraints, verdicts = parse_constraints(raw.get("constraint", []), base, fields, points, objectives, source)
    goals = distinct_columns(objectives + constraints, points, source)
    objectives, constraints = goals[:len(objectives)], goals[len(objectives):]
    optimizer = parse_optimizer(table_of(raw, "optimizer", source), source, len(objectives))
    spec = OptimizeSpec(name, description, source, base, decisions, tuple(points), objectives, constraints,
                        verdicts, optimizer)
    _check_budget(spec)
    _check_corners(spec)
    return spec


def members(spec: OptimizeSpec) -> int:
    """Designs a generation: scipy's popsize x decision fields, at least 5."""
    return max(5, spec.optimizer.popsize * len(spec.decisions))


def _check_budget(spec: OptimizeSpec) -> None:
    """At most limits.SWEEP_VALUES_MAX designs x operating points over the whole optimisation."""
    runs = spec.optimizer.front_points if len(spec.objectives) == 2 else 1
    total = members(spec) * (spec.optimizer.maxiter + 1) * len(spec.points) * runs
    if total > SWEEP_VALUES_MAX:
        raise fail(spec.source, "optimizer", f"popsize = {spec.optimizer.popsize}, maxiter = {spec.optimizer.maxiter}"
                                             f" with {len(spec.decisions)} decision fields and {len(spec.points)} "
                                             f"operating points{f' and front_points = {runs}' if runs > 1 else ''} may "
                                             f"run up to {total} variants, more than {SWEEP_VALUES_MAX}: lower them")


def _base(given: Any, source: str, folder: Path) -> Scenario:
    """The base scenario `base` names: a path (ending in .toml or holding a /: files.is_path)
    relative to the study's folder, else beside it as NAME.toml, else a shipped name."""
    if not isinstance(given, str) or not given:
        raise fail(source, "optimize", f"base = {given!r} is not allowed: must name a scenario file (relative to "
                                       "this file) or a shipped scenario (`scotch-yoke list`)")
    beside = [p for p in ([folder / given] if is_path(given) else [folder / f"{given}.toml"])
              if not Path(given).is_absolute() and p.is_file()]
    try:
        base = load(beside[0] if beside else resolve(given, "scenario"))
    except ScenarioError as exc:
        raise fail(source, "optimize", f"base = {given!r}: {exc}") from None
    if base.sweep:
        raise fail(source, "optimize", f"base = {given!r} is not allowed: {base.source} has a [sweep]; the optimiser "
                                       "makes its own variants: give a scenario without one")
    return base


def _flat(table: Mapping[str, Any]) -> dict[str, Any]:
    """{"table.key": v} of quoted ("params.x" = ...) and dotted (params.x = ...) keys."""
    out: dict[str, Any] = {}
    for k, v in table.items():
        if k in sweep_spec.TABLES and isinstance(v, dict) and CHOICES not in v:
            out.update({f"{k}.{kk}": vv for kk, vv in v.items()})
        else:
            out[k] = v
    return out


def _decision(name: str, given: Any, base: Scenario, source: str) -> Decision:
    check_field(name, base, "", source, "decision")
    kind, unit = sweep_spec.FIELDS[name][:2]
    where = f'"{name}" = {given!r}'
    if isinstance(given, dict):
        check_keys(given, (CHOICES,), source, f'decision "{name}"')
        choices = given.get(CHOICES)
        if not isinstance(choices, list) or len(choices) < 2 or len({repr(c) for c in choices}) != len(choices):
            raise fail(source, "decision", f"{where} is not allowed: {CHOICES} must list at least two different values")
        for c in choices:
            _check_value(name, c, base, source, f"{where}: the value {c!r}")
        return Decision(name, unit, math.nan, math.nan, tuple(choices))
    if kind not in (sweep_spec.NUMBER, sweep_spec.WHOLE):
        raise fail(source, "decision", f"{where} is not allowed: {name} is not a number of a continuous range "
                                       f"(a {kind}): list its choices, \"{name}\" = {{ {CHOICES} = [...] }}")
    number = (lambda v: isinstance(v, int) and not isinstance(v, bool)) if kind == sweep_spec.WHOLE else _finite
    if not (isinstance(given, list) and len(given) == 2 and all(number(v) for v in given)):
        what = "whole numbers" if kind == sweep_spec.WHOLE else "finite numbers"
        raise fail(source, "decision", f"{where} is not allowed: must be [low, high], two {what} [{unit}]")
    low, high = given
    if not low < high:
        raise fail(source, "decision", f"{where} is not allowed: must be [low, high] with low < high [{unit}] "
                                       "(a fixed value goes into the base scenario)")
    for which, v in (("low", low), ("high", high)):
        _check_value(name, v, base, source, f"{where}: {which} = {v!r}")
    return Decision(name, unit, float(low), float(high), whole=kind == sweep_spec.WHOLE)


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _check_value(name: str, value: Any, base: Scenario, source: str, where: str) -> None:
    """ScenarioError unless the base with `name` = `value` is a valid scenario."""
    try:
        with_changes(base, {name: value})
    except ScenarioError as exc:
        raise fail(source, "decision", f"{where} is not allowed in the base scenario: {exc}") from None


def _check_corners(spec: OptimizeSpec) -> None:
    """Every operating point with the decision fields at their low and at their high ends must be a
    valid scenario (a design between them may still be refused: it is then infeasible)."""
    for end in (0, 1):
        design = spec.design([d.bounds[end] for d in spec.decisions])
        for p in spec.points:
            try:
                with_changes(spec.base, {**design, **p.changes})
            except ScenarioError as exc:
                shown = ", ".join(f"{k} = {v!r}" for k, v in {**design, **p.changes}.items())
                raise ScenarioError(f"{spec.source}: [decision] at its {('low', 'high')[end]} ends with the operating "
                                    f"point {p.name} ({shown}) is not a valid scenario: {exc}") from None


__all__ = ["CHOICES", "Decision", "OptimizeSpec", "TABLES", "from_dict", "load_spec", "members"]
