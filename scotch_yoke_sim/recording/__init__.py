"""Recording a run: one folder per run with an MCAP and a Rerun file.

    folder = RunFolder.create(out_dir, name)
    recorders = [McapRecorder(folder.mcap_path), RerunRecorder(folder.rrd_path)]
    for r in recorders: r.open(mjcf_xml=..., scenario=..., geometry=..., has_controller=...)
    for chunk in ...:  (dict column name -> array, rows at the recording rate)
        for r in recorders: r.write(chunk)
    for r in recorders: r.close(complete=True)   # always, also after an exception

`view(run_dir)` opens the run's `run.rrd` in the Rerun viewer.
"""

from __future__ import annotations

from ..run import DEFAULT_RECORD_RATE_HZ, Recorder
from .mcap_recorder import McapRecorder
from .rerun_recorder import RerunRecorder, build_blueprint
from .run_folder import RecordingError, RunFolder
from .viewer import view

__all__ = [
    "DEFAULT_RECORD_RATE_HZ",
    "McapRecorder",
    "Recorder",
    "RecordingError",
    "RerunRecorder",
    "RunFolder",
    "build_blueprint",
    "view",
]
