"""Before anything runs: the output folder a command or a script writes into.

`default_out` names a new one (logs/<date-time>-<name>); `preflight` says why a folder cannot take
the scenarios (it holds one of them already, two share a name, it cannot be made), creating
nothing. The command line (cli) and the Python API (api) both call these.
"""

from __future__ import annotations

import datetime as _dt
import os
from pathlib import Path


def preflight(out: Path, names: list[str]) -> str | None:
    """Why `out` cannot take these scenarios, or None. Nothing is created."""
    seen = set()
    for n in names:
        if n in seen:
            return f"two scenarios are named {n!r}: they would share the folder {out / n}; rename one"
        seen.add(n)
        if (out / n).exists():
            return f"output folder {out} already holds {n}/ (from an earlier run): choose another --out"
    probe = out
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        return f"cannot create the output folder {out}: {probe} exists and is not a folder"
    if probe.exists() and not os.access(probe, os.W_OK | os.X_OK):
        return f"cannot create the output folder {out}: {probe} is not writable"
    return None


def default_out(name: str, logs: Path = Path("logs")) -> Path:
    """logs/<YYYYmmdd-HHMMSS>-<name>, made unique if it exists."""
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    out = logs / f"{stamp}-{name}"
    k = 1
    while out.exists():
        k += 1
        out = logs / f"{stamp}-{name}-{k}"
    return out


__all__ = ["default_out", "preflight"]
