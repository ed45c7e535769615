"""Changing fields of a loaded scenario: `with_changes` (the Python API's `with_values`) and the
commands' `--set FIELD=VALUE` (`parse_setting`), validated again as a whole, with the same names
as a scenario file (`table.key`)."""

from __future__ import annotations

import copy
import tomllib
from typing import Any, Mapping, Sequence

from .files import shown
from .scenario import Scenario, ScenarioError, from_dict
from .tables import check_nesting


def with_changes(scenario: Scenario, changes: Mapping[str, Any], source: str | None = None) -> Scenario:
    """A copy of `scenario` with fields changed, validated again as a whole; errors name `source`
    (default: the scenario's own file).

    `changes`: {"table.key": value}, e.g. {"params.yoke_mass": 7.0, "run.duration": 0.5}; a value
    None removes the field (back to its default); a key without a dot replaces or, with None,
    removes a whole table ({"sweep": None}: no sweep).

    A shortened run.duration that leaves friction_start (the file's, or the default 4 s) at or
    after the new end is not refused: that run has no friction, and the scenario's `notes` say
    so (config.tables.parse_loop); a friction_start changed here too must be before the end."""
    source = scenario.source if source is None else source
    late = "run.friction_start" not in changes and ("run.duration" in changes or scenario.friction_cut is not None)
    raw = scenario.tables()
    for target, value in changes.items():
        if not isinstance(target, str) or not target or target.startswith(".") or target.endswith("."):
            raise ScenarioError(f"{source}: change {target!r} is not allowed: must be 'table.key' or 'table'")
        check_nesting(value, source, f"change {target!r}")
        table, _, key = target.partition(".")
        if not key:
            if value is None:
                raw.pop(table, None)
            else:
                raw[table] = copy.deepcopy(value)
            continue
        entries = raw.setdefault(table, {})
        if not isinstance(entries, dict):
            raise ScenarioError(f"{source}: [{table}] must be a table, got {entries!r}")
        if value is None:
            entries.pop(key, None)
        else:
            entries[key] = copy.deepcopy(value)
    return from_dict(raw, source=source, batched=True, late_friction=late)


def parse_setting(text: str) -> tuple[str, Any]:
    """`--set`'s 'table.key=VALUE' as (target, value): VALUE read as a TOML value (2, 0.5, 1e-4,
    true, "paper", [4.5, 5.0]), or else as the text itself (paper); ScenarioError naming --set."""
    target, sep, raw = text.partition("=")
    target = target.strip()
    table, dot, key = target.partition(".")
    if not sep or not dot or not table or not key or "." in key:
        raise ScenarioError(f"--set {text!r} is not allowed: must be FIELD=VALUE with FIELD as a scenario file "
                            "names it, table.key (e.g. --set params.yoke_mass=6, --set run.duration=2)")
    raw = raw.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        if not raw or any(c in raw for c in "[]{}\"'=\n"):
            raise ScenarioError(f"--set {text!r}: {raw!r} is not a value: write a number, true/false, a word, "
                                "\"a text\" or [a, list]") from None
        value = raw  # a bare word: a string (--set controller.mode=paper)
    return target, value


def apply_settings(scenario: Scenario, settings: Sequence[str], duration: float | None = None) -> Scenario:
    """The scenario with the commands' `--set` assignments (in order) and `--duration` applied;
    unchanged without them. Errors name the file (a shipped one by its name) and the options."""
    changes = dict(parse_setting(s) for s in settings)
    said = [f"--set {s}" for s in settings]
    if duration is not None:
        changes["run.duration"] = duration
        said.append(f"--duration {duration:g}")
    if not changes:
        return scenario
    return with_changes(scenario, changes, source=f"{shown(scenario.source)} with {' '.join(said)}")


__all__ = ["apply_settings", "parse_setting", "with_changes"]
