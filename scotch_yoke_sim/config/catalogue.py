"""A catalogue file of motors and bearings to choose from (TOML):

    [[motor]]
    name = "M1"
    rated_torque = 12.0          # [N m]
    ...                          # every field of sizing.motor.FIELDS
    [[bearing]]
    name = "6205"
    type = "ball"                # or "roller"
    dynamic_load_rating = 14800  # C [N]

Every entry is checked field by field; a problem is a ScenarioError naming the file, the entry
([[motor]] 2, "M1") and the field with what is allowed.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import did_you_mean
from .tables import ScenarioError, read_toml
from ..sizing.bearings import FIELDS as BEARING_FIELDS, Bearing, BearingError
from ..sizing.motor import FIELDS as MOTOR_FIELDS, OPTIONAL, Motor, MotorError

TABLES = ("motor", "bearing")
ENTRIES_MAX = 1000
"""Most motors (and most bearings) a catalogue may hold."""


@dataclass(frozen=True)
class Catalogue:
    """The motors and bearings of a catalogue file (`source`: where it was read)."""

    motors: tuple[Motor, ...]
    bearings: tuple[Bearing, ...]
    source: str = "catalogue"


def read(path: Path) -> Catalogue:
    """The catalogue in `path` (the module docstring); ScenarioError naming the file and field."""
    return from_dict(read_toml(path, "catalogue"), str(path))


def from_dict(raw: dict[str, Any], source: str) -> Catalogue:
    """The catalogue of a parsed file's tables; ScenarioError naming `source`, entry and field."""
    unknown = sorted(set(raw) - set(TABLES))
    if unknown:
        raise ScenarioError(f"{source}: unknown table(s) {', '.join(unknown)}; allowed: [[motor]], [[bearing]]")
    motors = tuple(_entry(e, i, source, "motor", MOTOR_FIELDS, OPTIONAL, Motor, MotorError)
                   for i, e in enumerate(_entries(raw, "motor", source), start=1))
    bearings = tuple(_entry(e, i, source, "bearing", BEARING_FIELDS, {}, Bearing, BearingError)
                     for i, e in enumerate(_entries(raw, "bearing", source), start=1))
    if not motors and not bearings:
        raise ScenarioError(f"{source}: holds no [[motor]] and no [[bearing]]: give at least one")
    for kind, items in (("motor", motors), ("bearing", bearings)):
        names = [m.name for m in items]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ScenarioError(f"{source}: [[{kind}]] name(s) {', '.join(map(repr, twice))} given twice: "
                                "names must differ")
    return Catalogue(motors, bearings, source)


def _entries(raw: dict[str, Any], kind: str, source: str) -> list[Any]:
    entries = raw.get(kind, [])
    if not isinstance(entries, list):
        raise ScenarioError(f"{source}: {kind} must be an array of tables [[{kind}]], got {entries!r}")
    if len(entries) > ENTRIES_MAX:
        raise ScenarioError(f"{source}: {len(entries)} [[{kind}]] entries are not allowed: at most {ENTRIES_MAX}")
    return entries


def _entry(entry: Any, i: int, source: str, kind: str, fields: dict[str, str], optional: dict[str, float],
           make: Any, error: type[ValueError]) -> Any:
    where = f"[[{kind}]] {i}"
    if not isinstance(entry, dict):
        raise ScenarioError(f"{source}: {where} must be a table, got {entry!r}")
    name = entry.get("name")
    if not isinstance(name, str) or not name.strip() or len(name) > 100:
        raise ScenarioError(f"{source}: {where}: name = {name!r} is not allowed: must be a text of 1 to 100 characters")
    where = f"{where} ({name!r})"
    unknown = sorted(set(entry) - set(fields))
    if unknown:
        raise ScenarioError(f"{source}: {where}: unknown field(s) {', '.join(unknown)}"
                            f"{did_you_mean(unknown[0], tuple(fields))}; allowed: {', '.join(fields)}")
    missing = [f for f in fields if f not in entry and f not in optional]
    if missing:
        raise ScenarioError(f"{source}: {where}: missing field(s) {', '.join(missing)} "
                            f"({'; '.join(f'{m}: {fields[m]}' for m in missing)})")
    try:
        return make(**{**optional, **entry})
    except error as exc:
        raise ScenarioError(f"{source}: {where}: {exc}") from None


__all__ = ["Catalogue", "ENTRIES_MAX", "TABLES", "from_dict", "read"]
