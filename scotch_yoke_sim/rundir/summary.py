"""summary.json, the one owner: a run's (finished or recovered) and a scenario folder's index.

A run folder's summary.json says how the run ended and holds its figures:

    scenario, run, complete, reason, verdict, expected, as_expected,
    verdict_settings, t_end [s], samples_full_rate, wall_seconds [s]    a run that ended (runner)
    recovered: true, recorded {t_start_s, t_end_s, rows, messages}      a killed run (recover)
    figures {name: value or null}, not_finite {name: "inf" | "nan"}, figures_error (if any),
    why_null {name: reason} (a figure whose window held no sample), notes (the scenario's)

JSON has no inf or NaN: a figure that is not finite is null in `figures` and named in
`not_finite` (`figures_of` restores it). A scenario folder's summary.json lists its runs in order
with their folders, verdicts and figures ("runs"). A scenario of one run written into a command's
output folder itself (`scotch-yoke run NAME`) has one folder for both: its summary.json is the
run's, with the scenario's "kind" and "runs" (its run, in ".") beside. Written atomically
(run_folder.atomic_write_bytes).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Mapping, Sequence

from .run_folder import RunFolder, atomic_write_bytes, to_json

SUMMARY_NAME = "summary.json"
RENAMED: dict[str, str] = {"speed_settle_01pct": "speed_settle_0.1pct"}
"""Figures renamed since older summaries were written (old -> new): `figures_of` reads both."""


def finite_or_none(figures: Mapping[str, Any]) -> dict[str, Any]:
    """Figures for JSON: NaN (not measured, e.g. reactions of the ideal plant) and inf (never
    settled) become null; `not_finite` in the summary lists which were which."""
    return {k: (v if isinstance(v, (int, float)) and math.isfinite(v) else None) for k, v in figures.items()}


def run_summary(*, scenario: str | None, run: str, complete: bool, reason: str | None, verdict: str | None,
                expected: str | None, as_expected: bool, figures: Mapping[str, Any],
                ended: Mapping[str, Any] | None = None, recorded: Mapping[str, Any] | None = None,
                figures_error: str | None = None, why_null: Mapping[str, str] | None = None,
                notes: Sequence[str] = ()) -> dict[str, Any]:
    """A run's summary: `ended` (verdict_settings, t_end, samples_full_rate, wall_seconds) for
    a run that ended, `recorded` for a killed run's recovery (then "recovered": true);
    `why_null`: why a figure is null ({name: reason}, e.g. its window held no sample), `notes`:
    the scenario's (config.scenario.Scenario.notes); each only when it has entries."""
    out: dict[str, Any] = {"scenario": scenario, "run": run, "complete": complete, "reason": reason,
                           "verdict": verdict, "expected": expected, "as_expected": as_expected}
    out |= dict(ended or {})
    if recorded is not None:
        out |= {"recovered": True, "recorded": dict(recorded)}
    shown = finite_or_none(figures)
    out |= {"figures": shown, "not_finite": {k: str(v) for k, v in figures.items() if shown[k] is None}}
    if figures_error:
        out["figures_error"] = figures_error
    why = {k: v for k, v in (why_null or {}).items() if shown.get(k, 0) is None}
    if why:
        out["why_null"] = why
    if notes:
        out["notes"] = list(notes)
    return out


def write_run_summary(folder: RunFolder, summary: Mapping[str, Any]) -> Path:
    """The run folder's summary.json (a run_summary), atomically."""
    return folder.write_json(SUMMARY_NAME, summary)


def write_scenario_index(scenario_dir: Path, scenario: str, kind: str, runs: Mapping[str, Mapping[str, Any]],
                         run: Mapping[str, Any] | None = None) -> Path:
    """<scenario>/summary.json: the scenario's runs so far, in order ({name: entry}); `run`: the
    summary of its one run when that run's folder is the scenario's own (the two in one file)."""
    text = to_json({**(run or {}), "scenario": scenario, "kind": kind, "runs": dict(runs)}) + "\n"
    return atomic_write_bytes(scenario_dir / SUMMARY_NAME, text.encode("utf-8"))


def index_recovered_run(run_dir: Path, summary: Mapping[str, Any]) -> Path | None:
    """Enter a recovered run (its run_summary) in its scenario folder's summary.json, made if
    the kill came before any run of the scenario had finished, so that `report` reads the
    folder like any other; the index's path, or None where no scenario folder is found (the
    first folder above `run_dir`, or the one above that, with the scenario's scenario.json; else
    `run_dir` itself when it is the folder of a scenario's one run, as `scotch-yoke run` makes it)."""
    run_dir = Path(run_dir)
    sc_dir = _scenario_dir_above(run_dir, summary.get("scenario"))
    if sc_dir is None:
        if not _own_scenario_folder(run_dir, summary.get("scenario")):
            return None
        entry = {"order": 0, "dir": ".", "variant": summary.get("run"), "case": None, "complete": False,
                 "reason": summary.get("reason"), "verdict": summary.get("verdict"), "as_expected": False,
                 "figures": summary.get("figures", {})}
        return write_scenario_index(run_dir, str(summary.get("scenario")), "closed-loop", {str(summary.get("run")): entry},
                                    summary)
    resolved = _json_or_empty(sc_dir / "scenario.json")
    parts = run_dir.relative_to(sc_dir).parts
    constant_speed = resolved["kind"] == "constant-speed"
    label = "/".join(parts) if constant_speed else parts[0]
    runs = dict(_json_or_empty(sc_dir / SUMMARY_NAME).get("runs") or {})
    order = runs[label]["order"] if label in runs else len(runs)
    runs[label] = {"order": order, "dir": "/".join(parts), "variant": parts[0] if len(parts) == 2 or not constant_speed
                   else None, "case": parts[-1] if constant_speed else None, "complete": False,
                   "reason": summary.get("reason"), "verdict": summary.get("verdict"), "as_expected": False,
                   "figures": summary.get("figures", {})}
    return write_scenario_index(sc_dir, resolved["name"], resolved["kind"], runs)


def recovered_run_name(run_dir: Path, scenario: str | None) -> str:
    """The name of the killed run in `run_dir`: its folder's, or, for a scenario's one run in the
    scenario's own folder (a command's output folder), the scenario's."""
    run_dir = Path(run_dir)
    if scenario and _scenario_dir_above(run_dir, scenario) is None and _own_scenario_folder(run_dir, scenario):
        return scenario
    return run_dir.name


def _scenario_dir_above(run_dir: Path, scenario: Any) -> Path | None:
    """The scenario folder of a run folder: the first folder above, or the one above that, with the
    scenario's scenario.json; None."""
    for sc_dir in (run_dir.parent, run_dir.parent.parent):
        resolved = _json_or_empty(sc_dir / "scenario.json")
        if resolved.get("name") == scenario and "kind" in resolved:
            return sc_dir
    return None


def _own_scenario_folder(run_dir: Path, scenario: Any) -> bool:
    """`run_dir` holds a scenario's one run as the scenario's own folder: a closed loop, no variant."""
    resolved = _json_or_empty(run_dir / "scenario.json")
    return resolved.get("name") == scenario and resolved.get("kind") == "closed-loop" and "varied" not in resolved


def _json_or_empty(path: Path) -> dict[str, Any]:
    try:
        value = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return value if isinstance(value, dict) else {}


def read_summary(folder: Path) -> dict[str, Any]:
    """A run or scenario folder's summary.json (OSError, ValueError as json raises them)."""
    summary: dict[str, Any] = json.loads((Path(folder) / SUMMARY_NAME).read_text(encoding="utf-8"))
    return summary


def figures_of(summary: Mapping[str, Any]) -> dict[str, float]:
    """A run's figures as the run computed them: nulls restored from `not_finite` (inf, nan)."""
    figs: dict[str, Any] = dict(summary.get("figures") or {})
    for k, v in (summary.get("not_finite") or {}).items():
        figs[k] = float(v)
    return {RENAMED.get(k, k): (math.nan if v is None else v) for k, v in figs.items()}


__all__ = ["RENAMED", "SUMMARY_NAME", "figures_of", "finite_or_none", "index_recovered_run", "read_summary",
           "recovered_run_name", "run_summary", "write_run_summary", "write_scenario_index"]
