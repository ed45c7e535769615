"""The crank controllers a closed-loop scenario can choose, by name: `[controller] type`.

A controller type is its name, the dataclass of its `[controller]` fields (with `rate_hz` [Hz],
the rate it is updated at, dividing the physics rate) and its builder, named as
"module:function" (resolved when a run starts, so the configuration imports no simulation) or
given as the function: `build(params, settings, loops, floats) -> controller`, for N
mechanisms (model.params.Params), their settings and their config.settings.LoopSettings; the
controller has `period` [s], `update(t, phi) -> torque` [N m] (numbers with `floats`, else
(N,) arrays), `estimates` (a dict of trace columns, see sim.kernel) and may name them in
`estimate_names` (default: the paper's observer's seven). A new controller is its module and
one `register_controller` line (docs/architecture.md). The paper's observer-based controller is
"observer", the default.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
from dataclasses import asdict, dataclass, fields
from typing import Any, Callable

from ..controllers import ControllerConfigError, VelocityController, check_rate, make_design
from ..controllers.errors import check_positive
from ..controllers.reference import ConstantSpeed
from ..errors import Error, did_you_mean
from ..model.numerics import Numerics
from ..model.params import finite
from ..registry import Registry
from . import limits
from .settings import ControllerSettings

DEFAULT = "observer"


class ControllerTableError(Error, ValueError):
    """A [controller] field that is not allowed; the message names it and what is allowed."""


@dataclass(frozen=True)
class ControllerType:
    """A kind of crank controller (see the module's docstring)."""

    name: str
    settings: type
    build: str | Callable[..., Any]
    check: Callable[[dict[str, Any], Numerics], Any] | None = None  # the table -> settings, or raise

    def builder(self) -> Callable[..., Any]:
        """The build function (imported from "module:function" on first use)."""
        if callable(self.build):
            return self.build
        module, _, name = self.build.partition(":")
        return getattr(importlib.import_module(module), name)


CONTROLLERS: Registry[ControllerType] = Registry("controller")


def register_controller(kind: ControllerType) -> None:
    """Make `kind` available as `[controller] type = "<name>"`; a name is registered once."""
    if not (dataclasses.is_dataclass(kind.settings) and "rate_hz" in {f.name for f in fields(kind.settings)}):
        raise ValueError(f"controller {kind.name!r}: settings must be a dataclass with a rate_hz field [Hz]")
    if any(k.settings is kind.settings for k in CONTROLLERS):
        raise ValueError(f"controller {kind.name!r}: its settings class is registered already")
    CONTROLLERS.register(kind.name, kind, fixed=kind.name == DEFAULT)


def unregister_controller(name: str) -> None:
    CONTROLLERS.unregister(name)


def controller_type(settings: Any) -> ControllerType:
    """The registered type whose settings `settings` are."""
    for kind in CONTROLLERS:
        if type(settings) is kind.settings:
            return kind
    raise TypeError(f"{type(settings).__name__} is no registered controller's settings: {CONTROLLERS.names()}")


def parse_controller(table: dict[str, Any], numerics: Numerics, plant: str = "mujoco") -> Any:
    """The settings of a [controller] table: its `type` (default "observer") and that type's
    fields, checked (ControllerTableError naming the field)."""
    table = dict(table)
    name = table.pop("type", DEFAULT)
    try:
        kind = CONTROLLERS.get(name)
    except KeyError as exc:
        raise ControllerTableError(f"type = {exc.args[0]}") from None
    if name != DEFAULT and plant != "mujoco":
        raise ControllerTableError(f"type = {name!r}: the ideal plant ([run] plant = {plant!r}) runs the paper's "
                                   f"controller only (type = {DEFAULT!r})")
    if kind.check is not None:
        return kind.check(table, numerics)
    _check_keys(table, kind.settings)
    try:
        settings = kind.settings(**table)
    except (TypeError, ValueError) as exc:
        raise ControllerTableError(f"type = {name!r}: {exc}") from None
    try:
        check_rate(settings.rate_hz, numerics.timestep)
    except (ControllerConfigError, TypeError, ValueError) as exc:
        raise ControllerTableError(str(exc)) from None
    return settings


def controller_table(settings: Any, keep_none: bool = False) -> dict[str, Any]:
    """A controller's settings as its [controller] table: its fields (but those None, unless
    `keep_none`: scenario.json), and `type` first unless it is the default."""
    kind = controller_type(settings)
    table = {k: v for k, v in asdict(settings).items() if keep_none or v is not None}
    return table if kind.name == DEFAULT else {"type": kind.name, **table}


def _check_keys(table: dict[str, Any], settings: type) -> None:
    allowed = tuple(f.name for f in fields(settings))
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        hint = did_you_mean(unknown[0], allowed)
        raise ControllerTableError(f"unknown field(s) {', '.join(unknown)}{hint}; allowed: type, {', '.join(allowed)}")


def is_whole(v: Any) -> bool:
    """An int that is not a bool (TOML's whole numbers)."""
    return isinstance(v, int) and not isinstance(v, bool)


_CONTROLLER_TYPES: dict[str, tuple[str, Any]] = {
    # field: (what is allowed, check)
    "mode": ("a string", lambda v: isinstance(v, str)),
    "T_P": ("a number [s]", lambda v: _is_number(v)),
    "T_R": ("a number [s]", lambda v: _is_number(v)),
    "rate_hz": ("a number [Hz]", lambda v: _is_number(v)),
    "compensate_residual": ("true or false", lambda v: isinstance(v, bool)),
    "encoder_counts": ("a whole number of counts per revolution, >= 1", lambda v: is_whole(v) and v >= 1),
    "noise_std": ("a finite number >= 0 [rad]", lambda v: finite(v) and v >= 0),
    "torque_limit": ("a finite number > 0 [N m]", lambda v: finite(v) and v > 0),
    "seed": ("a whole number >= 0", lambda v: is_whole(v) and v >= 0),
}
"""Each field's type and range; T_P, T_R, mode and rate_hz are checked by the controllers package."""


def _is_number(v: Any) -> bool:
    return isinstance(v, float) or finite(v)  # inf and nan pass here, for the controllers' own message


def _observer(table: dict[str, Any], numerics: Numerics) -> ControllerSettings:
    """The paper's controller's [controller] table, checked field by field (ControllerTableError)."""
    _check_keys(table, ControllerSettings)
    for key, value in table.items():
        what, ok = _CONTROLLER_TYPES[key]
        if not ok(value):
            raise ControllerTableError(f"{key} = {value!r} is not allowed: must be {what}")
    settings = ControllerSettings(**table)
    if not settings.rate_hz >= limits.RATE_MIN_HZ:  # also NaN; the upper end is check_rate's
        raise ControllerTableError(f"rate_hz = {settings.rate_hz!r} is not allowed: must be a number of at least "
                                   f"{limits.RATE_MIN_HZ:g} Hz dividing the physics rate 1 / timestep "
                                   f"= {1 / numerics.timestep:g} Hz")
    lo, hi = limits.HORIZON_RANGE_S
    for name in ("T_P", "T_R"):
        value = getattr(settings, name)
        try:
            check_positive(name, value)
        except ControllerConfigError as exc:
            raise ControllerTableError(str(exc)) from None
        if not lo <= value <= hi:
            raise ControllerTableError(f"{name} = {value!r} is not allowed: must be in [{lo:g}, {hi:g}] s "
                                       "(where the design is verified)")
    problem = _controller_problem(settings.mode, settings.rate_hz, settings.compensate_residual, numerics.timestep)
    if problem:
        raise ControllerTableError(problem)
    return settings


@functools.lru_cache(maxsize=1)
def _design_1s():
    return make_design(1.0, 1.0)


@functools.lru_cache(maxsize=1024)
def _controller_problem(mode: str, rate_hz: float, compensate_residual: bool, timestep: float) -> str | None:
    """What the controllers package says of a controller with these settings, or None.

    Built once per distinct (mode, rate, timestep), with the design for T_P = T_R = 1 s (the
    design scales with the horizons, see controllers.design) and the other fields, already
    checked by _CONTROLLER_TYPES, at their defaults: a sweep over T_P, noise_std or seed does
    not solve Riccati equations or take a matrix exponential per value."""
    try:
        check_rate(rate_hz, timestep)
        VelocityController(_design_1s(), ConstantSpeed(1.0), mode=mode, rate_hz=rate_hz,
                           residual=lambda phi, dphi: 0.0, compensate_residual=compensate_residual)
    except (ControllerConfigError, TypeError, ValueError, ArithmeticError) as exc:
        return str(exc)
    return None


register_controller(ControllerType(DEFAULT, ControllerSettings, "scotch_yoke_sim.runner.closed_loop:build_controllers",
                                   _observer))

__all__ = ["CONTROLLERS", "DEFAULT", "ControllerTableError", "ControllerType", "controller_table", "controller_type", "is_whole",
           "parse_controller", "register_controller", "unregister_controller"]
