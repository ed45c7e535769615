"""An optimisation study's motor constraint (config.optimize_goals): `[[constraint]] motor = NAME`
asks every design to fit that motor of a catalogue (sizing.motor.verdict "fits" on the drive's
figures at the constraint's operating points; studies.optimize_eval measures how far it is off)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import did_you_mean
from ..model.resources import CATALOGUES_DIR, shipped_file
from ..sizing.motor import Motor
from . import catalogue as motor_catalogue
from .scenario import Scenario
from .tables import ScenarioError, fail

MOTOR_KEYS = ("motor", "catalogue", "case", "over")
MOTOR_FIGURES = ("input_torque_rms", "input_torque_peak", "crank_speed_peak")
"""The drive's figures a motor constraint reads (metrics.drive): RMS over the points, the largest peaks."""


@dataclass(frozen=True)
class MotorRule:
    """The motor must drive every design at `points` (sizing.motor.verdict "fits"): its verdict on the
    crank torque's RMS over the points, weighted by `weights` [s], and the largest peak torque and
    speed, from the figures `prefix` + MOTOR_FIGURES ("balanced_friction." of a constant-speed base)."""

    motor: Motor
    prefix: str
    points: tuple[int, ...]
    weights: tuple[float, ...]
    catalogue: str



def parse_motor(t: dict[str, Any], base: Scenario, idx: tuple[int, ...], weights: tuple[float, ...], source: str,
           name: str) -> MotorRule:
    """A motor constraint: `motor` (a name in `catalogue`, a file beside the study file or the
    shipped example) and, for a constant-speed base, `case` (its runs' figures; default
    balanced_friction when the base runs it)."""
    extra = sorted(set(t) - set(MOTOR_KEYS))
    if extra:
        raise fail(source, name, f"{', '.join(extra)} not allowed with motor: a motor constraint takes "
                                 f"{', '.join(MOTOR_KEYS)}")
    given = t.get("catalogue")
    if given is not None and (not isinstance(given, str) or not given):
        raise fail(source, name, f"catalogue = {given!r} is not allowed: must be the path of a catalogue file")
    folder = Path(source).parent if Path(source).is_file() else Path(".")
    path = shipped_file(CATALOGUES_DIR, "example_catalogue.toml") if given is None else folder / given
    try:
        motors = {m.name: m for m in motor_catalogue.read(path).motors}
    except ScenarioError as exc:
        raise fail(source, name, f"catalogue = {given!r}: {exc}") from None
    if t["motor"] not in motors:
        raise fail(source, name, f"motor = {t['motor']!r} is not allowed: not in {path}"
                                 f"{did_you_mean(t['motor'], motors)}; its motors: {', '.join(motors)}")
    if base.kind == "closed-loop":
        if "case" in t or base.loop.plant == "ideal":
            raise fail(source, name, "case is not allowed for a closed-loop base" if "case" in t else
                       "a motor constraint needs the drive's figures, which the ideal plant does not make")
        prefix = ""
    else:
        case = t.get("case", "balanced_friction" if "balanced_friction" in base.cases else base.cases[0])
        if case not in base.cases:
            raise fail(source, name, f"case = {case!r} is not allowed: must be one of the base's [run] cases "
                                     f"{', '.join(base.cases)}")
        prefix = f"{case}."
    return MotorRule(motors[t["motor"]], prefix, idx, weights, str(path))


__all__ = ["MOTOR_FIGURES", "MOTOR_KEYS", "MotorRule", "parse_motor"]
