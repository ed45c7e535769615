"""Recording a run: one folder per run with an MCAP (and its Foxglove layout) and a Rerun file.

    folder = RunFolder.create(out_dir, name)
    recorders = make_recorders(folder)   # McapRecorder, RerunRecorder and any registered (registry)
    for r in recorders: r.open(mjcf_xml=..., scenario=..., geometry=..., has_controller=...)
    for chunk in ...:  (dict column name -> array, rows at the recording rate)
        for r in recorders: r.write(chunk)
    for r in recorders: r.close(complete=True)   # always, also after an exception

Both files are on disk as the run goes (`<file>.part` until close); a run killed
outright is repaired by `recover(run_dir)` (`scotch-yoke recover RUN_DIR`).
`check_path_name(name, what)` is the rule for names that become folders or files.
`view(run_dir)` opens the run's `run.rrd` in the Rerun viewer.
"""

from __future__ import annotations

from ..config.settings import DEFAULT_RECORD_RATE_HZ
from ..sim.loop import Recorder
from .foxglove_layout import LAYOUT_NAME
from .mcap_recorder import McapRecorder
from .rerun_recorder import RerunRecorder, build_blueprint
from .recover import NothingToRecover, read_columns, recover
from ..rundir.run_folder import RecordingError, RunFolder, check_path_name
from .viewer import view
from .registry import make_recorders, recorder_names, register_recorder, unregister_recorder

register_recorder("mcap", lambda folder, live_url: McapRecorder(folder.mcap_path, foxglove_layout=folder.path(LAYOUT_NAME)))
register_recorder("rerun", lambda folder, live_url: RerunRecorder(folder.rrd_path, live_url=live_url,
                                                                   recording_name=folder.run_name))

__all__ = [
    "DEFAULT_RECORD_RATE_HZ",
    "McapRecorder",
    "NothingToRecover",
    "Recorder",
    "RecordingError",
    "RerunRecorder",
    "RunFolder",
    "build_blueprint",
    "check_path_name",
    "make_recorders",
    "recorder_names",
    "register_recorder",
    "unregister_recorder",
    "read_columns",
    "recover",
    "view",
]
