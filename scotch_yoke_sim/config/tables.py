"""The scenario file's tables that stand on their own, each checked field by field: [params],
[numerics], [run] (its record rate and the closed loop's settings); the errors they raise
(ScenarioError naming file, table and field) and the helpers every table's check uses.
config.scenario puts them together into a Scenario."""

from __future__ import annotations

import functools
import tomllib
from dataclasses import fields
from pathlib import Path
from typing import Any

from ..errors import Error, did_you_mean
from ..model.friction import friction_model
from ..model.numerics import Numerics, NumericsError
from ..model.params import ParameterError, Params, finite, from_mapping
from . import limits
from .settings import DEFAULT_RECORD_RATE_HZ, PLANTS, REFERENCES, LoopSettings

RUN_KEYS = {
    "constant-speed": ("cases", "cycles", "record_rate_hz"),
    "closed-loop": ("duration", "friction_start", "reference", "ramp_time", "record_rate_hz", "plant"),
}


class ScenarioError(Error, ValueError):
    """A scenario file cannot be read or holds a value that is not allowed."""


def read_toml(path: Path, what: str) -> dict[str, Any]:
    """The tables of a scenario or study file (`what`); ScenarioError naming the file when it is
    missing, unreadable or not TOML (nested too deeply for the parser included)."""
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such {what} file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: cannot be read: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ScenarioError(f"{path}: not valid TOML here: arrays or tables nested too deeply for the parser "
                            f"(at most {limits.NESTING_MAX} levels are allowed)") from None


def check_nesting(value: Any, source: str, what: str = "") -> None:
    """ScenarioError naming `source` (and `what`, e.g. a field) when `value` nests its tables or
    arrays more than limits.NESTING_MAX levels deep (before it is copied or printed: both recurse)."""
    problem = limits.nesting_problem(value)
    if problem:
        raise ScenarioError(f"{source}: {what + ': ' if what else ''}{problem}")


def fail(source: str, table: str, message: str) -> ScenarioError:
    return ScenarioError(f"{source}: [{table}] {message}")


def table_of(raw: dict[str, Any], name: str, source: str) -> dict[str, Any]:
    value = raw.get(name, {})
    if not isinstance(value, dict):
        raise ScenarioError(f"{source}: [{name}] must be a table, got {value!r}")
    return value


def check_keys(table: dict[str, Any], allowed: tuple[str, ...], source: str, name: str) -> None:
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        hint = "".join(did_you_mean(u, allowed) for u in unknown[:1])
        raise fail(source, name, f"unknown field(s) {', '.join(unknown)}{hint}; allowed: {', '.join(allowed)}")


def parse_params(table: dict[str, Any], source: str) -> Params:
    key: tuple[tuple[str, type, Any], ...] | None = tuple((k, type(v), v) for k, v in table.items())  # True == 1,
    try:  # but springs = 1 is refused: with the type in the key
        hash(key)
    except TypeError:  # a list or table as a value: not cached, refused below
        key = None
    try:
        params = _cached_params(key, source) if key is not None else from_mapping(table, source=f"{source}: [params]")
        friction_model(params.friction_model)  # registered (model.friction)
    except ParameterError as exc:
        raise ScenarioError(str(exc)) from None
    except KeyError as exc:
        raise ScenarioError(f"{source}: [params] {exc.args[0]}") from None
    return params


@functools.lru_cache(maxsize=1024)
def _cached_params(items: tuple[tuple[str, type, Any], ...], source: str) -> Params:
    """Params of a [params] table, once per distinct table (a sweep over another table repeats it)."""
    return from_mapping({k: v for k, _, v in items}, source=f"{source}: [params]")


def parse_numerics(table: dict[str, Any], source: str) -> Numerics:
    check_keys(table, tuple(f.name for f in fields(Numerics)), source, "numerics")
    for key, value in table.items():
        if not finite(value):
            raise fail(source, "numerics", f"{key} = {value!r} is not allowed: must be a finite number")
    lo, hi = limits.TIMESTEP_RANGE_S
    dt = table.get("timestep", Numerics.timestep)
    if not lo <= dt <= hi:
        raise fail(source, "numerics", f"timestep = {dt!r} is not allowed: must be in [{lo:g}, {hi:g}] s")
    try:
        return Numerics(**table)
    except (NumericsError, TypeError) as exc:
        raise fail(source, "numerics", str(exc)) from None


def record_rate(run_raw: dict[str, Any], source: str) -> float | None:
    rate = run_raw.get("record_rate_hz", DEFAULT_RECORD_RATE_HZ)
    if rate is False:
        return None
    if not finite(rate) or rate < limits.RATE_MIN_HZ:
        raise fail(source, "run", f"record_rate_hz = {rate!r} is not allowed: must be a number > 0 [Hz], at least "
                                   f"{limits.RATE_MIN_HZ:g} Hz and dividing the physics rate 1 / timestep, "
                                   "or false for every physics step")
    return float(rate)


def parse_loop(run_raw: dict[str, Any], rate: float | None, timestep: float, source: str,
               late_friction: bool = False, duty: Any = None) -> LoopSettings:
    """The closed loop's [run] settings; `duty` (config.duty.Duty, from a [duty] table) is the
    reference (reference = "duty", stated or left out) and sets the default duration (one cycle). A friction_start at or after the run's end is refused when
    the table states it, unless `late_friction` (the duration was shortened by a change, --duration
    or with_values, that left friction_start as it was); then, as when the table leaves it out (its
    default 4 s), the run has no friction (friction_start None; `friction_cut` says what it was)."""
    def number(key: str, default: float, low: float, allowed: str) -> float:
        v = run_raw.get(key, default)
        if not finite(v) or v < low or v > limits.DURATION_MAX_S or (low == 0 and key != "friction_start" and v == 0):
            raise fail(source, "run", f"{key} = {v!r} is not allowed: must be {allowed}, at most "
                                       f"{limits.DURATION_MAX_S:g} s")
        return float(v)

    duration = number("duration", 20.0 if duty is None else duty.duration, 0.0, "a number > 0 [s]")
    if duration <= timestep:
        raise fail(source, "run", f"duration = {duration!r} is not allowed: must be longer than one [numerics] "
                                   f"timestep = {timestep:g} s, at most {limits.DURATION_MAX_S:g} s")
    fs = run_raw.get("friction_start", 4.0)
    friction_start = None if fs is False else number("friction_start", 4.0, 0.0, "a number >= 0 [s], or false for no friction")
    reference = run_raw.get("reference", "constant" if duty is None else "duty")
    if reference not in REFERENCES:
        raise fail(source, "run", f"reference = {reference!r} is not allowed: must be one of {', '.join(REFERENCES)}")
    if reference == "duty" and duty is None:
        raise fail(source, "run", "reference = 'duty' needs a [duty] table: points = [[t, w], ...] or file = \"PATH\"")
    if duty is not None and reference != "duty":
        raise fail(source, "run", f"reference = {reference!r} is not allowed with a [duty] table: the duty is the "
                                   "reference (set reference = 'duty' or leave it out)")
    ramp = number("ramp_time", 2.0, 0.0, "a number > 0 [s]")
    plant = run_raw.get("plant", "mujoco")
    if plant not in PLANTS:
        raise fail(source, "run", f"plant = {plant!r} is not allowed: must be one of {', '.join(PLANTS)}")
    if plant == "ideal" and reference != "constant":
        raise fail(source, "run", "plant = 'ideal' runs the paper's constant reference only: set reference = 'constant'")
    if friction_start is not None and friction_start >= duration:
        if "friction_start" in run_raw and not late_friction:
            raise fail(source, "run", f"friction_start = {friction_start!r} is not allowed: must be before the end of "
                                       f"the run (duration = {duration!r} s), or false for no friction")
        friction_start = None  # it would start after the end: this run has none (friction_cut, the note)
    points = () if duty is None else tuple(zip(duty.times, duty.speeds))
    return LoopSettings(duration=duration, friction_start=friction_start, reference=reference,
                        ramp_time=ramp, record_rate_hz=rate, plant=plant, duty=points)


def friction_cut(run_raw: dict[str, Any], loop: LoopSettings) -> float | None:
    """The friction_start [s] (stated, or the default 4 s) that parse_loop dropped because it is at
    or after the run's end, or None."""
    fs = run_raw.get("friction_start", 4.0)
    return float(fs) if loop.friction_start is None and fs is not False and finite(fs) and fs >= loop.duration else None


def late_friction_note(friction_start: float, duration: float) -> str:
    """What a user is told of a run whose friction would start after its end (both in [s])."""
    earlier = duration / 2
    return (f"the bearing friction would start at friction_start = {friction_start:g} s, after the run's end "
            f"(duration = {duration:g} s): this run has none, and its figures and verdict are those of a run "
            f"without friction; to have it, start it earlier: [run] friction_start = {earlier:g} "
            f"(--set run.friction_start={earlier:g})")


__all__ = ["RUN_KEYS", "friction_cut", "late_friction_note", "read_toml", "ScenarioError", "check_keys", "check_nesting", "fail", "parse_loop", "parse_numerics", "parse_params",
           "record_rate", "table_of"]
