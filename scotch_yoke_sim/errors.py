"""Errors that cross the package's layers (kept here so that no layer imports another's to catch them),
and the "did you mean ...?" hint their messages give for a mistyped name."""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Iterable

DASK_EXTRA = "pip install 'scotch-yoke-sim[dask]'"
"""How to install what a run on Dask needs (dask and distributed): runner.distributed's DaskMissing
says it, and so does the help of every option that runs on Dask (kept here, light, for that help)."""


class Error(Exception):
    """The base of every error scotch_yoke_sim raises on bad input or on a run, a file or a
    folder that cannot be done (`scotch_yoke_sim.Error`): a scenario, parameter, sweep, study,
    catalogue or duty refused (each also a ValueError), a recording or folder that cannot be
    written (also a RuntimeError), Dask missing (also an ImportError). Its message names the file,
    the field and what is allowed. Not under it: the signals' Interrupted (a KeyboardInterrupt),
    and the controller design's own ControllerConfigError (scotch_yoke_sim.controllers is free of
    the rest of the package), which the scenario loader turns into a ScenarioError."""


class RecordingError(Error, RuntimeError):
    """A run folder or a recording file could not be created or written.

    `path` is the file or folder concerned; the message names it and says why.
    The OSError behind it, if any, is the exception's `__cause__`.
    """

    def __init__(self, message: str, path: Path | str | None = None) -> None:
        super().__init__(message)
        self.path = None if path is None else Path(path)



def did_you_mean(word: str, allowed: Iterable[str]) -> str:
    """' (did you mean "x"?)' for the closest allowed names to `word`, or "" when none is close.

    >>> did_you_mean("yoke_mas", ["yoke_mass", "crank_mass"])
    ' (did you mean "yoke_mass"?)'
    """
    matches = difflib.get_close_matches(str(word), [str(a) for a in allowed], n=2, cutoff=0.6)
    if not matches:
        return ""
    return " (did you mean " + " or ".join(f'"{m}"' for m in matches) + "?)"
