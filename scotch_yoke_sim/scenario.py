"""Scenario files: one TOML file per study, validated before anything is simulated.

A scenario names its kind and overrides what differs from the paper:

    [scenario]  name = "...", kind = "constant-speed" | "closed-loop", description = "..."
    [params]    any `Params` field (masses, crank_length, design_speed, springs, ...)
    [numerics]  timestep, constraint_timeconst_steps, impedance
    [run]       constant-speed: cases = [...], cycles = 2, record_rate_hz
                closed-loop:    duration, friction_start (s, or false), reference,
                                ramp_time, record_rate_hz (a number, or false for every step),
                                plant ("mujoco", or "ideal": the paper's double integrator)
    [controller] closed-loop only: mode, T_P, T_R, rate_hz, compensate_residual,
                encoder_counts, noise_std, torque_limit, seed
    [verdict]   thresholds of the run's verdict: band, hold [s], oscillation, speed_tolerance
                (see figures.verdict); [scenario] expected = the verdict the runs should get
    [sweep]     field = "table.key", values = [...]: one variant per value

Every error names the file, the table and field, the value and what is allowed.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from .controllers import ControllerConfigError, VelocityController, check_rate, make_design
from .controllers.reference import ConstantSpeed

from .figures.verdict import (CLOSED_LOOP_VERDICTS, CONSTANT_SPEED_VERDICTS, LEGACY_EXPECTED, VerdictSettings,
                              VerdictSettingsError, expected_verdict, settings_from_table)
from .closed_loop import PLANTS, REFERENCES, ControllerSettings, LoopSettings
from .constant_speed import CASES
from .params import ParameterError, Params, from_mapping
from .plant import Numerics, NumericsError
from .run import DEFAULT_RECORD_RATE_HZ, RunConfigError, record_every
from .suggest import did_you_mean

KINDS = ("constant-speed", "closed-loop")
EXPECTED = CLOSED_LOOP_VERDICTS + CONSTANT_SPEED_VERDICTS[:2] + tuple(LEGACY_EXPECTED)
"""What a scenario's runs may be expected to do: a verdict of its kind (see figures.verdict), or
"completes" (settled, or held) and "diverges" (a demonstration of instability)."""
CASE_NAMES = tuple(c.name for c in CASES)
_TABLES = ("scenario", "params", "numerics", "run", "controller", "verdict", "sweep")
_RUN_KEYS = {
    "constant-speed": ("cases", "cycles", "record_rate_hz"),
    "closed-loop": ("duration", "friction_start", "reference", "ramp_time", "record_rate_hz", "plant"),
}


class ScenarioError(ValueError):
    """A scenario file cannot be read or holds a value that is not allowed."""


@dataclass(frozen=True)
class Scenario:
    """A validated scenario. `variants()` expands its sweep, if any."""

    name: str
    kind: str
    description: str = ""
    params: Params = field(default_factory=Params)
    numerics: Numerics = field(default_factory=Numerics)
    cases: tuple[str, ...] = CASE_NAMES
    cycles: int = 2
    controller: ControllerSettings = field(default_factory=ControllerSettings)
    loop: LoopSettings = field(default_factory=LoopSettings)
    sweep_field: str | None = None
    sweep_values: tuple[Any, ...] = ()
    source: str = "<scenario>"
    expected: str = "settled"
    verdict: VerdictSettings = field(default_factory=VerdictSettings)

    def resolved(self) -> dict[str, Any]:
        """Every setting, derived values included, as plain data (for scenario.json)."""
        out: dict[str, Any] = {"name": self.name, "kind": self.kind, "description": self.description,
                               "expected": self.expected, "source": self.source, "params": self.params.resolved(),
                               "numerics": asdict(self.numerics), "verdict": asdict(self.verdict)}
        if self.kind == "constant-speed":
            out["run"] = {"cases": list(self.cases), "cycles": self.cycles,
                          "record_rate_hz": self.loop.record_rate_hz}
        else:
            out["run"] = asdict(self.loop)
            out["controller"] = asdict(self.controller)
        if self.sweep_field:
            out["sweep"] = {"field": self.sweep_field, "values": list(self.sweep_values)}
        return out

    def variants(self) -> list[tuple[str, "Scenario"]]:
        """(variant name, scenario) per sweep value; the scenario itself when there is no sweep."""
        if not self.sweep_field:
            return [(self.name, self)]
        table, key = self.sweep_field.split(".", 1)
        out = []
        for value in self.sweep_values:
            raw = _raw_with(self, table, key, value)
            out.append((f"{key}={value}", _build(raw, self.source, allow_sweep=False)))
        return out


def load(path: Path | str) -> Scenario:
    """Read and validate a scenario file; raise ScenarioError naming the file and field."""
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such scenario file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: cannot be read: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    return from_dict(raw, source=str(path))


def from_dict(raw: dict[str, Any], source: str = "<scenario>") -> Scenario:
    """Validate a scenario given as nested tables (what a TOML file parses to)."""
    return _build(raw, source, allow_sweep=True)


def _fail(source: str, table: str, message: str) -> ScenarioError:
    return ScenarioError(f"{source}: [{table}] {message}")


def _table(raw: dict[str, Any], name: str, source: str) -> dict[str, Any]:
    value = raw.get(name, {})
    if not isinstance(value, dict):
        raise ScenarioError(f"{source}: [{name}] must be a table, got {value!r}")
    return value


def _keys(table: dict[str, Any], allowed: tuple[str, ...], source: str, name: str) -> None:
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        hint = "".join(did_you_mean(u, allowed) for u in unknown[:1])
        raise _fail(source, name, f"unknown field(s) {', '.join(unknown)}{hint}; allowed: {', '.join(allowed)}")


def _build(raw: dict[str, Any], source: str, allow_sweep: bool) -> Scenario:
    unknown = sorted(set(raw) - set(_TABLES))
    if unknown:
        hint = "".join(did_you_mean(u, _TABLES) for u in unknown[:1])
        raise ScenarioError(f"{source}: unknown table(s) {', '.join(unknown)}{hint}; allowed: {', '.join(_TABLES)}")
    head = _table(raw, "scenario", source)
    _keys(head, ("name", "kind", "description", "expected"), source, "scenario")
    name, kind = head.get("name"), head.get("kind")
    expected = head.get("expected", "completes")
    if not isinstance(name, str) or not name or "/" in name:
        raise _fail(source, "scenario", f"name = {name!r} is not allowed: must be a non-empty string without '/'")
    if kind not in KINDS:
        raise _fail(source, "scenario", f"kind = {kind!r} is not allowed: must be one of {', '.join(KINDS)}")
    try:
        expected = expected_verdict(expected, kind)
    except ValueError as exc:
        raise _fail(source, "scenario", str(exc)) from None
    try:
        verdict = settings_from_table(_table(raw, "verdict", source))
    except (VerdictSettingsError, TypeError) as exc:
        raise _fail(source, "verdict", str(exc)) from None
    description = head.get("description", "")

    try:
        params = from_mapping(_table(raw, "params", source), source=f"{source}: [params]")
    except ParameterError as exc:
        raise ScenarioError(str(exc)) from None
    numerics_raw = _table(raw, "numerics", source)
    _keys(numerics_raw, tuple(f.name for f in fields(Numerics)), source, "numerics")
    try:
        numerics = Numerics(**numerics_raw)
    except (NumericsError, TypeError) as exc:
        raise _fail(source, "numerics", str(exc)) from None

    run_raw = _table(raw, "run", source)
    _keys(run_raw, _RUN_KEYS[kind], source, "run")
    rate = _rate(run_raw, source)
    if rate is not None:
        try:
            record_every(run_raw.get("record_rate_hz", rate), numerics.timestep)  # the value as written
        except RunConfigError as exc:
            raise _fail(source, "run", str(exc)) from None
    scenario = Scenario(name=name, kind=kind, description=str(description), params=params,
                        numerics=numerics, source=source, loop=LoopSettings(record_rate_hz=rate),
                        expected=expected, verdict=verdict)
    if kind == "constant-speed":
        if "controller" in raw:
            raise _fail(source, "controller", "is not allowed in a constant-speed scenario (the crank motion is prescribed)")
        cases = run_raw.get("cases", list(CASE_NAMES))
        if not (isinstance(cases, list) and cases and all(c in CASE_NAMES for c in cases)):
            raise _fail(source, "run", f"cases = {cases!r} is not allowed: must be a non-empty list of {', '.join(CASE_NAMES)}")
        cycles = run_raw.get("cycles", 2)
        if isinstance(cycles, bool) or not isinstance(cycles, int) or not 2 <= cycles <= 1000:
            raise _fail(source, "run", f"cycles = {cycles!r} is not allowed: must be an integer in [2, 1000]")
        scenario = replace(scenario, cases=tuple(cases), cycles=cycles)
    else:
        scenario = replace(scenario, loop=_loop(run_raw, rate, source),
                           controller=_controller(_table(raw, "controller", source), params, numerics, source))

    sweep = _table(raw, "sweep", source)
    if sweep:
        if not allow_sweep:
            raise _fail(source, "sweep", "a sweep cannot sweep itself")
        _keys(sweep, ("field", "values"), source, "sweep")
        target, values = sweep.get("field"), sweep.get("values")
        parts = target.split(".", 1) if isinstance(target, str) else []
        if len(parts) != 2 or parts[0] not in ("params", "numerics", "run", "controller"):
            raise _fail(source, "sweep", f"field = {target!r} is not allowed: must be 'table.key' with table params, numerics, run or controller")
        if not isinstance(values, list) or not values:
            raise _fail(source, "sweep", f"values = {values!r} is not allowed: must be a non-empty list")
        names = [f"{parts[1]}={v}" for v in values]
        if len(set(names)) != len(names):
            raise _fail(source, "sweep", f"values = {values!r} is not allowed: each value must appear once")
        bad = [v for v in values if "/" in str(v) or str(v).startswith(".")]
        if bad:
            raise _fail(source, "sweep", f"values {bad!r} are not allowed: they name run folders, so no '/' or leading '.'")
        scenario = replace(scenario, sweep_field=target, sweep_values=tuple(values))
        for value in values:  # every variant must be valid before anything runs
            _build(_raw_with(scenario, parts[0], parts[1], value, raw), source, allow_sweep=False)
    return scenario


def _raw_with(s: Scenario, table: str, key: str, value: Any, raw: dict[str, Any] | None = None) -> dict[str, Any]:
    """The scenario's tables with one field replaced (for sweep variants)."""
    base = raw if raw is not None else _to_raw(s)
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in base.items() if k != "sweep"}
    out.setdefault(table, {})[key] = value
    return out


def _to_raw(s: Scenario) -> dict[str, Any]:
    from .params import _FIELD_NAMES

    out: dict[str, Any] = {"scenario": {"name": s.name, "kind": s.kind, "description": s.description,
                                        "expected": s.expected},
                           "verdict": asdict(s.verdict),
                           "params": {k: getattr(s.params, k) for k in _FIELD_NAMES},
                           "numerics": asdict(s.numerics)}
    rate = s.loop.record_rate_hz if s.loop.record_rate_hz is not None else False
    if s.kind == "constant-speed":
        out["run"] = {"cases": list(s.cases), "cycles": s.cycles, "record_rate_hz": rate}
    else:
        loop = asdict(s.loop) | {"record_rate_hz": rate}
        loop["friction_start"] = loop["friction_start"] if loop["friction_start"] is not None else False
        out["run"] = loop
        out["controller"] = {k: v for k, v in asdict(s.controller).items() if v is not None}
    out["params"] = {k: v for k, v in out["params"].items() if v is not None}
    return out


def _rate(run_raw: dict[str, Any], source: str) -> float | None:
    rate = run_raw.get("record_rate_hz", DEFAULT_RECORD_RATE_HZ)
    if rate is False:
        return None
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not math.isfinite(rate) or rate <= 0:
        raise _fail(source, "run", f"record_rate_hz = {rate!r} is not allowed: must be a number > 0 [Hz], or false for every physics step")
    return float(rate)


def _loop(run_raw: dict[str, Any], rate: float | None, source: str) -> LoopSettings:
    def number(key: str, default: float, low: float, allowed: str) -> float:
        v = run_raw.get(key, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < low or (low == 0 and key != "friction_start" and v == 0):
            raise _fail(source, "run", f"{key} = {v!r} is not allowed: must be {allowed}")
        return float(v)

    duration = number("duration", 20.0, 0.0, "a number > 0 [s]")
    fs = run_raw.get("friction_start", 4.0)
    friction_start = None if fs is False else number("friction_start", 4.0, 0.0, "a number >= 0 [s], or false for no friction")
    reference = run_raw.get("reference", "constant")
    if reference not in REFERENCES:
        raise _fail(source, "run", f"reference = {reference!r} is not allowed: must be one of {', '.join(REFERENCES)}")
    ramp = number("ramp_time", 2.0, 0.0, "a number > 0 [s]")
    plant = run_raw.get("plant", "mujoco")
    if plant not in PLANTS:
        raise _fail(source, "run", f"plant = {plant!r} is not allowed: must be one of {', '.join(PLANTS)}")
    if plant == "ideal" and reference != "constant":
        raise _fail(source, "run", "plant = 'ideal' runs the paper's constant reference only: set reference = 'constant'")
    if friction_start is not None and friction_start >= duration:
        raise _fail(source, "run", f"friction_start = {friction_start!r} is not allowed: must be before the end of "
                                   f"the run (duration = {duration!r} s), or false for no friction")
    return LoopSettings(duration=duration, friction_start=friction_start, reference=reference,
                        ramp_time=ramp, record_rate_hz=rate, plant=plant)


_CONTROLLER_TYPES: dict[str, tuple[str, Any]] = {
    # field: (what is allowed, check)
    "mode": ("a string", lambda v: isinstance(v, str)),
    "T_P": ("a number [s]", lambda v: _is_number(v)),
    "T_R": ("a number [s]", lambda v: _is_number(v)),
    "rate_hz": ("a number [Hz]", lambda v: _is_number(v)),
    "compensate_residual": ("true or false", lambda v: isinstance(v, bool)),
    "encoder_counts": ("a whole number of counts per revolution", lambda v: isinstance(v, int) and not isinstance(v, bool)),
    "noise_std": ("a number [rad]", lambda v: _is_number(v)),
    "torque_limit": ("a number [N m]", lambda v: _is_number(v)),
    "seed": ("a whole number", lambda v: isinstance(v, int) and not isinstance(v, bool)),
}


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _controller(table: dict[str, Any], params: Params, numerics: Numerics, source: str) -> ControllerSettings:
    allowed = tuple(f.name for f in fields(ControllerSettings))
    _keys(table, allowed, source, "controller")
    for key, value in table.items():
        what, ok = _CONTROLLER_TYPES[key]
        if not ok(value):
            raise _fail(source, "controller", f"{key} = {value!r} is not allowed: must be {what}")
    settings = ControllerSettings(**table)
    try:  # the controllers package checks its own settings; build one to let it
        check_rate(settings.rate_hz, numerics.timestep)
        VelocityController(make_design(settings.T_P, settings.T_R), ConstantSpeed(params.design_speed),
                           mode=settings.mode, rate_hz=settings.rate_hz,
                           residual=lambda phi, dphi: 0.0, compensate_residual=settings.compensate_residual,
                           encoder_counts=settings.encoder_counts, noise_std=settings.noise_std,
                           torque_limit=settings.torque_limit, seed=settings.seed)
    except (ControllerConfigError, TypeError, ValueError) as exc:
        raise _fail(source, "controller", str(exc)) from None
    return settings
