"""A validated scenario written out again as a scenario file's tables (`scotch-yoke show`'s TOML,
and the tables a scenario built by hand is varied from): every field, defaults included."""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

from ..model.params import FIELD_NAMES
from .controllers import controller_table


def as_tables(s: Any) -> dict[str, Any]:
    """Every field of `s` (a config.scenario.Scenario) written out as a scenario file's tables, defaults included (its sweep left out)."""
    out: dict[str, Any] = {"scenario": {"name": s.name, "kind": s.kind, "description": s.description,
                                        "expected": s.expected},
                           "verdict": asdict(s.verdict),
                           "params": {k: getattr(s.params, k) for k in FIELD_NAMES},
                           "numerics": asdict(s.numerics)}
    rate = s.loop.record_rate_hz if s.loop.record_rate_hz is not None else False
    if s.kind == "constant-speed":
        out["run"] = {"cases": list(s.cases), "cycles": s.cycles, "record_rate_hz": rate}
    else:
        loop = asdict(s.loop) | {"record_rate_hz": rate}
        if loop.pop("duty"):
            out["duty"] = {"points": [list(pt) for pt in s.loop.duty]}
        loop["friction_start"] = loop["friction_start"] if loop["friction_start"] is not None else False
        out["run"] = loop
        out["controller"] = controller_table(s.controller)
    out["params"] = {k: v for k, v in out["params"].items() if v is not None}
    return out


__all__ = ["as_tables"]
