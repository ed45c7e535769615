"""The Rerun command-line tool of this environment: the binary that rerun-sdk bundles (its
`rerun_cli` package), for the viewer, a live server, and `rerun rrd optimize` at the end of a run."""

from __future__ import annotations

import importlib.util
import os
import sys


def rerun_binary() -> str | None:
    """The Rerun viewer binary of this environment (rerun-sdk's rerun_cli package holds it), or
    None. Started directly, not through `python -m rerun_cli`, whose Python process would stand
    between the pid and the server (a signal to it leaves the server running)."""
    spec = importlib.util.find_spec("rerun_cli")
    if spec is None or not spec.submodule_search_locations:
        return None
    folder = list(spec.submodule_search_locations)[0]
    exe = os.path.join(folder, "rerun" + (".exe" if sys.platform.startswith("win") else ""))
    bundled = os.path.join(folder, "Rerun.app", "Contents", "MacOS", "Rerun")
    exe = bundled if sys.platform == "darwin" and os.path.exists(bundled) else exe
    return exe if os.path.isfile(exe) and os.access(exe, os.X_OK) else None


def rerun_command() -> list[str]:
    """The command that starts the Rerun tool: the bundled binary, else `python -m rerun_cli`."""
    exe = rerun_binary()
    return [exe] if exe else [sys.executable, "-m", "rerun_cli"]
