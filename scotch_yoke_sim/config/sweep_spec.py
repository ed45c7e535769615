"""The [sweep] table of a scenario file: which fields vary and each variant's values.

Three forms (one per file; the scenario module docstring shows them in TOML):

- one field:   field = "table.key", values = [...]          variants named key=value
- a grid:      product = {field = [values], ...} and/or zip = {field = [values], ...}
               variants named grid-0000, grid-0001, ...
- Monte Carlo: samples = N, seed = S, random = {field = {distribution, ...}, ...}
               variants named mc-0000, mc-0001, ...

Order of a grid: the product's fields in alphabetical order of "table.key", then the zip group as
one more axis (its fields move together); the last axis varies fastest (as itertools.product).
Monte Carlo: numpy.random.default_rng(seed); the fields in alphabetical order, each drawing all N
samples in one call (rng.normal(mean, std, N) or rng.uniform(low, high, N)): the same file gives
the same values bit for bit (with the same numpy), and adding a field does not change the others'.

This module checks the form of the table and computes the variants' values (a `Sweep`); each
variant is then validated as a whole scenario by scotch_yoke_sim.config.scenario, which turns a
`SweepError` into a ScenarioError naming the file and [sweep].
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from . import limits
from .limits import NAME_RULE, safe_name
from ..errors import Error


class SweepError(Error, ValueError):
    """A [sweep] table that is not allowed; the message names the field and value."""


# The fields a sweep may vary --------------------------------------------------------------------
NUMBER = "number"      # any finite number; may be drawn from a distribution
RATE = "rate"          # a number that must divide the physics rate 1 / timestep: listed values only
WHOLE = "whole"        # a whole number: listed values only
FLAG = "flag"          # true or false
TEXT = "text"          # one of some names
BOTH = ("constant-speed", "closed-loop")
CL = ("closed-loop",)
CS = ("constant-speed",)

FIELDS: dict[str, tuple[str, str, tuple[str, ...]]] = {
    # "table.key": (type, unit, scenario kinds where it exists); unit "1": a plain number
    "params.crank_length": (NUMBER, "m", BOTH), "params.crank_mass": (NUMBER, "kg", BOTH),
    "params.crank_com": (NUMBER, "m", BOTH), "params.crank_inertia": (NUMBER, "kg m^2", BOTH),
    "params.block_mass": (NUMBER, "kg", BOTH), "params.yoke_mass": (NUMBER, "kg", BOTH),
    "params.design_speed": (NUMBER, "rad/s", BOTH),
    "params.bearing_radius_O": (NUMBER, "m", BOTH), "params.bearing_radius_A": (NUMBER, "m", BOTH),
    "params.friction_O": (NUMBER, "1", BOTH), "params.friction_A": (NUMBER, "1", BOTH),
    "params.friction_slot": (NUMBER, "1", BOTH), "params.friction_rail": (NUMBER, "1", BOTH),
    "params.rail_guide_spacing": (NUMBER, "m", BOTH), "params.friction_model": (TEXT, "", BOTH),
    "params.springs": (FLAG, "", BOTH),
    "params.spring_stiffness": (NUMBER, "N/m", BOTH),
    "params.spring_factor_upper_left": (NUMBER, "1", BOTH), "params.spring_factor_upper_right": (NUMBER, "1", BOTH),
    "params.spring_factor_lower_left": (NUMBER, "1", BOTH), "params.spring_factor_lower_right": (NUMBER, "1", BOTH),
    "params.seat_gap_upper": (NUMBER, "m", BOTH), "params.seat_gap_lower": (NUMBER, "m", BOTH),
    "params.drive_inertia": (NUMBER, "kg m^2", BOTH),
    "numerics.timestep": (RATE, "s", BOTH), "numerics.constraint_timeconst_steps": (NUMBER, "1", BOTH),
    "numerics.impedance": (NUMBER, "1", BOTH),
    "run.cycles": (WHOLE, "1", CS), "run.record_rate_hz": (RATE, "Hz", BOTH),
    "run.duration": (NUMBER, "s", CL), "run.friction_start": (NUMBER, "s", CL),
    "run.reference": (TEXT, "", CL), "run.ramp_time": (NUMBER, "s", CL),
    "controller.mode": (TEXT, "", CL), "controller.T_P": (NUMBER, "s", CL), "controller.T_R": (NUMBER, "s", CL),
    "controller.rate_hz": (RATE, "Hz", CL), "controller.compensate_residual": (FLAG, "", CL),
    "controller.encoder_counts": (WHOLE, "1/rev", CL), "controller.noise_std": (NUMBER, "rad", CL),
    "controller.torque_limit": (NUMBER, "N m", CL), "controller.seed": (WHOLE, "1", CL),
}
"""Every field a sweep may vary, its type and unit (SI). Not varied: [scenario] (name, kind, ...),
run.cases (each variant runs its cases anyway), run.plant (a sweep is on one plant: compare
plants with two files), [verdict] (thresholds judge the results; they do not change a run)."""
TABLES = ("params", "numerics", "run", "controller")
DISTRIBUTIONS = {"normal": ("mean", "std", "rel_std"), "uniform": ("low", "high")}
"""Monte Carlo distributions and their keys (besides `distribution`); see `parse`."""
FORMS = {"one field": ("field", "values"), "grid": ("product", "zip"), "Monte Carlo": ("samples", "seed", "random")}
KEYS = tuple(k for keys in FORMS.values() for k in keys)


def allowed_fields(kind: str) -> tuple[str, ...]:
    """The fields a sweep of a scenario of this kind may vary."""
    return tuple(f for f, (_, _, kinds) in FIELDS.items() if kind in kinds)


def unit(name: str) -> str:
    """The unit of a sweep field ("table.key"), "" for names and flags, "1" for plain numbers."""
    return FIELDS[name][1] if name in FIELDS else ""


@dataclass(frozen=True)
class Sweep:
    """A sweep's variants: their names and the values of the varied fields.

    `form` is "values" (one field), "grid" or "monte-carlo"; `fields` are "table.key" names;
    `rows[i][j]` is variant i's value of fields[j]; `spec` is the resolved table (scenario.json)."""

    form: str
    fields: tuple[str, ...]
    names: tuple[str, ...]
    rows: tuple[tuple[Any, ...], ...]
    spec: dict[str, Any] = field(compare=False, hash=False)

    def __len__(self) -> int:
        return len(self.names)

    def points(self) -> list[tuple[str, dict[str, Any]]]:
        """(variant name, {"table.key": value, ...}) per variant, in order."""
        return [(n, dict(zip(self.fields, r))) for n, r in zip(self.names, self.rows)]


def parse(table: Mapping[str, Any], kind: str, nominal: Callable[[str], Any]) -> Sweep:
    """The Sweep of a [sweep] table (keys already checked against KEYS) for a scenario of `kind`.

    `nominal(field)` is the scenario's own value of a field (for Monte Carlo means and relative
    stds; None when the scenario has none). Raises SweepError."""
    given = [form for form, keys in FORMS.items() if any(k in table for k in keys)]
    if len(given) != 1:
        raise SweepError(f"holds {' and '.join(given)} keys: a sweep is one of "
                         + "; ".join(f"{form} ({', '.join(keys)})" for form, keys in FORMS.items()))
    if given[0] == "one field":
        return _one_field(table, kind)
    if given[0] == "grid":
        return _grid(table, kind)
    return _monte_carlo(table, kind, nominal)


def _flat(table: Any) -> dict[str, Any]:
    """{"table.key": v}: accepts quoted keys ("params.yoke_mass" = ...) and dotted ones
    (params.yoke_mass = ..., which TOML reads as a table params)."""
    if not isinstance(table, dict):
        return {}
    out: dict[str, Any] = {}
    for k, v in table.items():
        if k in TABLES and isinstance(v, dict):
            out.update({f"{k}.{kk}": vv for kk, vv in v.items()})
        else:
            out[k] = v
    return out


def _check_field(name: Any, kind: str, where: str) -> str:
    allowed = allowed_fields(kind)
    if name not in allowed:
        why = ("not varied by a sweep (a sweep varies values, not which cases run or which plant)"
               if name in ("run.cases", "run.plant")
               else f"not a field of a {kind} scenario" if name in FIELDS else "unknown")
        raise SweepError(f"{where} {name!r} is not allowed: {why}; allowed: {', '.join(allowed)}")
    return name


def _values(name: str, values: Any, where: str) -> list[Any]:
    if not isinstance(values, list) or not values:
        raise SweepError(f"{where} = {_short(values)} is not allowed: must be a non-empty list of values of {name}")
    keys = [_same(v) for v in values]
    if len(set(keys)) != len(keys):
        raise SweepError(f"{where} = {_short(values)} is not allowed: each value must appear once")
    return values


def _same(v: Any) -> tuple[str, Any]:
    """What makes two values the same variant: numbers by value (1 and 1.0), the rest by repr."""
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        try:
            return ("number", float(v))
        except OverflowError:
            pass
    return (type(v).__name__, repr(v))


def _short(values: Any, n: int = 10) -> str:
    """A value for a message: a list's first n values and how many more."""
    if not isinstance(values, list) or len(values) <= n:
        return repr(values)
    return f"{values[:n]!r}[:{n}] (and {len(values) - n} more)"


def _check_count(n: int, what: str) -> None:
    if n > limits.SWEEP_VALUES_MAX:
        raise SweepError(f"{what}: {n} variants are not allowed: at most {limits.SWEEP_VALUES_MAX}; split the sweep")


def _numbered(prefix: str, n: int) -> tuple[str, ...]:
    width = max(4, len(str(n - 1)))
    return tuple(f"{prefix}-{i:0{width}d}" for i in range(n))


# One field (the original form) ------------------------------------------------------------------
def _one_field(table: Mapping[str, Any], kind: str) -> Sweep:
    target, values = table.get("field"), table.get("values")
    if not (isinstance(target, str) and target.split(".", 1)[0] in TABLES and "." in target):
        raise SweepError(f"field = {target!r} is not allowed: must be 'table.key' with table params, numerics, "
                         "run or controller")
    _check_field(target, kind, "field =")
    if not isinstance(values, list) or not values:
        raise SweepError(f"values = {values!r} is not allowed: must be a non-empty list")
    _check_count(len(values), "values")
    key = target.split(".", 1)[1]
    names = [f"{key}={v}" for v in values]
    if len({n.casefold() for n in names}) != len(names):
        raise SweepError(f"values = {_short(values)} is not allowed: each value must appear once "
                         "(the variant folders key=value must differ, also in upper/lower case)")
    bad = [(v, n, problem) for v, n in zip(values, names) if (problem := safe_name(n))]
    if bad:
        raise SweepError(f"values {_short([v for v, _, _ in bad])} are not allowed: they name run folders "
                         f"key=value, and {bad[0][1]!r} {bad[0][2]}; {NAME_RULE}")
    return Sweep("values", (target,), tuple(names), tuple((v,) for v in values),
                 {"field": target, "values": list(values)})


# A grid: product and zip ---------------------------------------------------------------------------
def _grid(table: Mapping[str, Any], kind: str) -> Sweep:
    for key in ("product", "zip"):
        if key in table and (not isinstance(table[key], dict) or not table[key]):
            raise SweepError(f"{key} = {table[key]!r} is not allowed: must be a table of fields, "
                             f'e.g. {key} = {{ "params.yoke_mass" = [4.0, 5.0] }}')
    product, zipped = _flat(table.get("product", {})), _flat(table.get("zip", {}))
    for key, group in (("product", product), ("zip", zipped)):
        for name, values in group.items():
            _check_field(name, kind, f"{key}:")
            if key == "product":
                _values(name, values, f'product."{name}"')
            elif not isinstance(values, list) or not values:
                raise SweepError(f'zip."{name}" = {_short(values)} is not allowed: must be a non-empty list')
    both = sorted(set(product) & set(zipped))
    if both:
        raise SweepError(f"{', '.join(both)} is in both product and zip: vary each field in one of them")
    if zipped:
        lengths = {name: len(v) for name, v in zipped.items()}
        if len(set(lengths.values())) != 1:
            raise SweepError("zip lists are not allowed with different lengths: "
                             + ", ".join(f"{n} has {k}" for n, k in lengths.items())
                             + "; fields in zip vary together, one value of each per variant")
    axes = sorted(product)
    n = math.prod(len(product[a]) for a in axes) * (len(next(iter(zipped.values()))) if zipped else 1)
    _check_count(n, "product and zip" if zipped and product else "product" if product else "zip")
    zip_fields = sorted(zipped)
    zip_rows = list(zip(*(zipped[f] for f in zip_fields)))
    keys = [tuple(_same(v) for v in r) for r in zip_rows]
    if len(set(keys)) != len(keys):
        raise SweepError(f"zip: the rows ({', '.join(zip_fields)}) must differ, each row once")
    lists = [product[a] for a in axes] + ([zip_rows] if zipped else [])
    rows = []
    for combo in itertools.product(*lists):
        head, tail = (combo[:-1], combo[-1]) if zipped else (combo, ())
        rows.append(tuple(head) + tuple(tail))
    spec = {"order": axes + ([f"zip({', '.join(zip_fields)})"] if zipped else []),
            "product": {a: list(product[a]) for a in axes}, "zip": {f: list(zipped[f]) for f in zip_fields}}
    return Sweep("grid", tuple(axes + zip_fields), _numbered("grid", n), tuple(rows), spec)


# Monte Carlo -----------------------------------------------------------------------------------------
def _monte_carlo(table: Mapping[str, Any], kind: str, nominal: Callable[[str], Any]) -> Sweep:
    n, seed = table.get("samples"), table.get("seed", 0)
    top = limits.SWEEP_VALUES_MAX
    if not (isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= top):
        raise SweepError(f"samples = {n!r} is not allowed: must be a whole number in [1, {top}]")
    if not (isinstance(seed, int) and not isinstance(seed, bool) and 0 <= seed < 2**63):
        raise SweepError(f"seed = {seed!r} is not allowed: must be a whole number >= 0 (numpy default_rng)")
    random = _flat(table.get("random"))
    if not random:
        raise SweepError(f"random = {table.get('random')!r} is not allowed: must be a table of fields and their "
                         'distributions, e.g. random = { "params.yoke_mass" = { distribution = "normal", '
                         "mean = 5.0, std = 0.1 } }")
    rng = np.random.default_rng(seed)
    fields_, columns, resolved = sorted(random), [], {}
    for name in fields_:
        _check_field(name, kind, "random:")
        dist = _distribution(name, random[name], nominal(name))
        resolved[name] = dist
        if dist["distribution"] == "normal":
            draws = rng.normal(dist["mean"], dist["std"], n)
        else:
            draws = rng.uniform(dist["low"], dist["high"], n)
        columns.append(draws.tolist())
    spec = {"samples": n, "seed": seed, "random": resolved}
    return Sweep("monte-carlo", tuple(fields_), _numbered("mc", n), tuple(zip(*columns)), spec)


def _distribution(name: str, d: Any, own: Any) -> dict[str, Any]:
    """The distribution of one field, with its mean and std resolved (see the module docstring)."""
    where = f'random."{name}"'
    kind_ = FIELDS[name][0]
    if kind_ != NUMBER:
        why = {RATE: "must divide the physics rate 1 / timestep", WHOLE: "is a whole number",
               FLAG: "is true or false", TEXT: "is a name"}[kind_]
        raise SweepError(f"{where}: {name} {why}, it cannot be drawn from a distribution: list its values "
                         "in a grid (product) instead")
    if not isinstance(d, dict) or d.get("distribution") not in DISTRIBUTIONS:
        what = d.get("distribution") if isinstance(d, dict) else d
        raise SweepError(f"{where} distribution = {what!r} is not allowed: must be one of "
                         f"{', '.join(DISTRIBUTIONS)}, e.g. {{ distribution = \"normal\", mean = 5.0, std = 0.1 }}")
    dist, keys = d["distribution"], DISTRIBUTIONS[d["distribution"]]
    unknown = sorted(set(d) - {"distribution", *keys})
    if unknown:
        raise SweepError(f"{where}: unknown key(s) {', '.join(unknown)} for distribution = {dist!r}; "
                         f"allowed: distribution, {', '.join(keys)}")
    for k in keys:
        if k in d and not _finite(d[k]):
            raise SweepError(f"{where} {k} = {d[k]!r} is not allowed: must be a finite number")
    u = unit(name)
    if dist == "uniform":
        if "low" not in d or "high" not in d or not d["low"] <= d["high"]:
            raise SweepError(f"{where}: low = {d.get('low')!r}, high = {d.get('high')!r} are not allowed: "
                             f"give both, low <= high [{u}]")
        return {"distribution": "uniform", "low": float(d["low"]), "high": float(d["high"])}
    if ("std" in d) == ("rel_std" in d):
        raise SweepError(f"{where}: give exactly one of std [{u}] and rel_std (std as a fraction of the mean)")
    mean = d.get("mean", own)
    if not _finite(mean):
        raise SweepError(f"{where}: {name} has no value in this scenario ({own!r}) to be the mean: give mean [{u}]")
    for k in ("std", "rel_std"):
        if k in d and d[k] < 0:
            raise SweepError(f"{where} {k} = {d[k]!r} is not allowed: must be >= 0")
    std = float(d["std"]) if "std" in d else float(d["rel_std"]) * abs(float(mean))
    out = {"distribution": "normal", "mean": float(mean), "std": std}
    return out | ({"rel_std": float(d["rel_std"])} if "rel_std" in d else {})


def _finite(v: Any) -> bool:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:
        return False
