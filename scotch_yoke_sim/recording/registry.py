"""The recorders every recorded run writes, by name: a registry, so that a new recorder is one
module and one `register_recorder` line (docs/architecture.md).

A recorder factory gets the run's folder (rundir.RunFolder: `path(name)` for its files) and the
live viewer's URL (None: not streaming) and returns an object with the Recorder protocol
(sim.loop.Recorder: open, write every chunk of samples at the recording rate, close, always).
"""

from __future__ import annotations

from typing import Callable

from ..registry import Registry
from ..rundir.run_folder import RunFolder
from ..sim.loop import Recorder

RecorderFactory = Callable[[RunFolder, "str | None"], Recorder]

RECORDERS: Registry[RecorderFactory] = Registry("recorder")


def register_recorder(name: str, factory: RecorderFactory) -> None:
    """Record every recorded run with `factory(folder, live_url)` too; recorders run in the order
    they were registered. A name already registered is refused (ValueError)."""
    RECORDERS.register(name, factory)


def unregister_recorder(name: str) -> None:
    """Take a recorder out again (KeyError naming the registered ones if it is not there)."""
    RECORDERS.unregister(name)


def recorder_names() -> tuple[str, ...]:
    return tuple(RECORDERS.names())


def make_recorders(folder: RunFolder, live_url: str | None = None) -> list[Recorder]:
    """One recorder of each registered kind for this run's folder."""
    return [factory(folder, live_url) for factory in RECORDERS]


__all__ = ["RECORDERS", "RecorderFactory", "make_recorders", "recorder_names", "register_recorder", "unregister_recorder"]
