"""The recorders every recorded run writes, by name: a registry, so that a new recorder is one
module and one `register_recorder` line (README, Layout).

A recorder factory gets the run's folder (rundir.RunFolder: `path(name)` for its files) and the
live viewer's URL (None: not streaming) and returns an object with the Recorder protocol
(sim.loop.Recorder: open, write every chunk of samples at the recording rate, close, always).
"""

from __future__ import annotations

from typing import Callable

from ..rundir.run_folder import RunFolder
from ..sim.loop import Recorder

RecorderFactory = Callable[[RunFolder, "str | None"], Recorder]

_RECORDERS: dict[str, RecorderFactory] = {}


def register_recorder(name: str, factory: RecorderFactory) -> None:
    """Record every recorded run with `factory(folder, live_url)` too; recorders run in the order
    they were registered. A name already registered is refused (ValueError)."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"recorder name = {name!r} is not allowed: must be a non-empty string")
    if name in _RECORDERS:
        raise ValueError(f"a recorder named {name!r} is registered already: {sorted(_RECORDERS)}")
    _RECORDERS[name] = factory


def unregister_recorder(name: str) -> None:
    """Take a recorder out again (KeyError naming the registered ones if it is not there)."""
    if name not in _RECORDERS:
        raise KeyError(f"no recorder named {name!r}: registered are {sorted(_RECORDERS)}")
    del _RECORDERS[name]


def recorder_names() -> tuple[str, ...]:
    return tuple(_RECORDERS)


def make_recorders(folder: RunFolder, live_url: str | None = None) -> list[Recorder]:
    """One recorder of each registered kind for this run's folder."""
    return [factory(folder, live_url) for factory in _RECORDERS.values()]


__all__ = ["RecorderFactory", "make_recorders", "recorder_names", "register_recorder", "unregister_recorder"]
