"""Figures of a run from what its recording holds (for `scotch-yoke recover`).

A killed run has no summary; its MCAP holds the trace columns at the recording rate. The same
figures as a finished run are computed from them, with the recorded samples standing for the
run: the window is the recording's last second (closed loop) or last revolution (constant
speed), sampled at the recording rate, so the figures are coarser than a finished run's.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from ..model.params import from_mapping
from .closed_loop import ClosedLoopFigures
from .constant_speed import CycleFigures
from .drive import DriveFigures
from ..model.plant import Plant  # the springs' arms, for the rail moment of mismatched springs


def figures_from_recording(columns: Mapping[str, np.ndarray], scenario: Mapping[str, Any]) -> dict[str, float]:
    """Figures from recorded columns (recording.recover.read_columns) and the run's resolved
    scenario (its scenario.json); {} when fewer than two samples were recorded."""
    t = columns["t"]
    if len(t) < 2:
        return {}
    dt = float(t[1] - t[0])
    raw = {k: v for k, v in scenario.get("params", {}).items() if k != "derived" and v is not None}
    if scenario.get("kind") == "closed-loop":
        run = scenario.get("run", {})
        fs = run.get("friction_start")
        if fs is not None:
            t_event = float(fs)
        else:
            t_event = float(run.get("ramp_time", 0.0)) if run.get("reference") == "smooth-start" else 0.0
        band = float(scenario.get("verdict", {}).get("band", 0.01))
        hold = float(scenario.get("verdict", {}).get("hold", 1.0))
        params = from_mapping(raw)
        drive = None if run.get("plant") == "ideal" else DriveFigures(params, 0, dt, Plant(params).spring_arms)
        stream = ClosedLoopFigures(len(t), dt, t_event, 1.0, band, drive, hold)
        stream.update(columns, 0)
        return stream.result(fs is not None)
    case = scenario.get("case", {})
    params = from_mapping(raw).replace(springs=bool(case.get("springs", raw.get("springs", True))))

    cycle = CycleFigures(params, len(t), dt, bool(case.get("friction", False)), Plant(params).spring_arms)
    cycle.update(columns, 0)
    return cycle.result()
