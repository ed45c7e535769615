"""The runs inside a folder: what `view`, `report` and `recover` look for when given the folder a
command printed ("results in OUT"), a scenario's or a study's, or any folder above them (logs/),
rather than a run's own.

The layouts they find (runner.folders): a single scenario's run in OUT itself, or OUT/<run>/
(a case, a variant; constant speed swept: OUT/<variant>/<case>/); a study's, or several
scenarios', OUT/<scenario>/<run>/ (OUT/<scenario>/<variant>/<case>/).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable

DEPTH = 5
"""Levels below the folder given that are searched (logs/ above a study: logs/OUT/scenario/variant/case)."""


def folders_below(folder: Path, holds: Callable[[Path], bool], depth: int = DEPTH) -> list[Path]:
    """The folders at most `depth` levels below `folder` (itself included) for which `holds(path)`
    is true, sorted; hidden folders and the segments of recordings are not entered."""
    return _walk(folder, holds, depth, enter_found=True)


def top_folders_below(folder: Path, holds: Callable[[Path], bool], depth: int = DEPTH) -> list[Path]:
    """The folders at most `depth` levels below `folder` (itself included) for which `holds(path)`
    is true and that are inside no other such folder, sorted: a study's or a scenario's folder,
    not the scenario folders within a study."""
    return _walk(folder, holds, depth, enter_found=False)


def _walk(folder: Path, holds: Callable[[Path], bool], depth: int, enter_found: bool) -> list[Path]:
    found: list[Path] = []
    top = len(folder.parts)
    for root, dirs, _ in os.walk(folder):
        here = Path(root)
        if holds(here):
            found.append(here)
            if not enter_found:
                dirs[:] = []
                continue
        if len(here.parts) - top >= depth:
            dirs[:] = []
        dirs[:] = sorted(d for d in dirs if not d.startswith(".") and not d.endswith(".part") and not d.endswith(".rows"))
    return sorted(found)


def listing(folder: Path, runs: list[Path], what: str, limit: int = 20) -> str:
    """'FOLDER holds N runs ...: give one of them:' and their paths (at most `limit`)."""
    shown = "\n".join(f"  {r}" for r in runs[:limit]) + (f"\n  ... and {len(runs) - limit} more" if len(runs) > limit else "")
    return f"{folder} holds {len(runs)} {what}: give one of them:\n{shown}"


__all__ = ["DEPTH", "folders_below", "listing", "top_folders_below"]
