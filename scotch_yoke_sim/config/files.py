"""Scenario and study files, given by path or by the name of a shipped one.

`scotch-yoke run paper_closed_loop` and `scotch-yoke run scenarios/paper_closed_loop.toml` are
the same; a study file given to `run`, or a scenario file given to `study`, is refused with the
command that takes it.

A name and a path are never confused (`is_path`, the rule PATH_RULE every command's --help
quotes): an argument ending in .toml or holding a / is a path, any other a shipped name, whatever
the working folder holds (`off-design-study --out off_design` creates a folder `off_design`
before it reads the shipped scenario `off_design`).
"""

from __future__ import annotations

import os
from pathlib import Path

from ..model import resources
from .scenario import ScenarioError
from .tables import read_toml
from ..errors import did_you_mean


def file_kind(path: Path) -> str | None:
    """"study" for a file with a [study] table, "optimize" for one with [optimize] (an
    optimisation study), "scenario" for one with [scenario], else None (unreadable files too,
    nested too deeply included: the loader then says what is wrong)."""
    try:
        raw = read_toml(path, "scenario or study")
    except ScenarioError:
        return None
    if "study" in raw:
        return "study"
    if "optimize" in raw:
        return "optimize"
    return "scenario" if "scenario" in raw else None


def shown(source: str) -> str:
    """A scenario's source as its user names it: a shipped file by its name (what the user typed:
    `paper_closed_loop`, not the package's path to it), any other source as given."""
    for name, path in resources.shipped_scenarios().items():
        if str(path) == source:
            return name
    return source


def is_path(arg: str | Path, suffixes: tuple[str, ...] = (".toml",)) -> bool:
    """Whether `arg` names a file (True) or a shipped scenario, study, optimisation study, duty or
    catalogue (False).

    A `Path` object is a path; a string is a path when it ends in one of `suffixes` (.toml; a
    duty's .csv too) or holds a path separator (`./off_design`, `scenarios/x.toml`, `my.toml`),
    else a shipped name (`off_design`), even when a file or folder of that name is in the working
    folder: a folder created by a command's --out never changes what a name means."""
    if isinstance(arg, Path):
        return True
    seps = [s for s in (os.sep, os.altsep) if s]
    return arg.lower().endswith(suffixes) or any(sep in arg for sep in seps)


def resolve(arg: str | Path, want: str) -> Path:
    """The file `arg` names (`is_path`): a path as given, else a shipped scenario or study (`want`
    "scenario" or "study"), or optimisation study (`want` "optimize"), by name. Raises
    ScenarioError saying what exists, or which command takes the file."""
    shipped = resources.shipped_optimizations() if want == "optimize" else resources.shipped_scenarios()
    what, named = ("optimisation study", "optimisation study") if want == "optimize" else (want, "scenario or study")
    if is_path(arg):
        path = Path(arg)
        try:
            exists = path.exists()
        except OSError as exc:  # a name over NAME_MAX, a path over PATH_MAX (pathlib raises ENAMETOOLONG)
            raise ScenarioError(f"{str(arg)[:80]}...: cannot be a {want} file ({exc.strerror})") from None
        if not exists:
            stem = path.name[:-len(".toml")] if path.name.lower().endswith(".toml") else path.name
            hint = (f"; the shipped {named} of that name is given without .toml: `{stem}`"
                    if isinstance(arg, str) and path.parent == Path(".") and stem in shipped else "")
            raise ScenarioError(f"{arg}: no such {what} file{hint}")
    else:
        name = str(arg)
        if name in shipped:
            path = shipped[name]
        elif want != "optimize" and name in resources.shipped_optimizations():
            raise ScenarioError(f"{arg} is a shipped optimisation study: run it with `scotch-yoke optimize {arg}`")
        else:
            try:
                here = Path(name).exists()
            except OSError:
                here = False
            hint = (f"; {name!r} in the working folder is not read: a file is given by a path ending in .toml or "
                    f"holding a /, e.g. ./{name}" if here else did_you_mean(name, shipped))
            raise ScenarioError(f"{arg}: no such {what} file, and no shipped {named} of that name{hint} "
                                "(`scotch-yoke list` shows them)")
    kind = file_kind(path)
    if kind == "optimize" and want != "optimize":
        raise ScenarioError(f"{arg} is an optimisation study (an [optimize] table): run it with "
                            f"`scotch-yoke optimize {arg}`")
    if want == "optimize" and kind in ("scenario", "study"):
        raise ScenarioError(f"{arg} is a {kind} file, not an optimisation study (an [optimize] table): run it with "
                            f"`scotch-yoke {'run' if kind == 'scenario' else 'study'} {arg}`")
    if want == "scenario" and kind == "study":
        raise ScenarioError(f"{arg} is a study file (a [study] table): run it with `scotch-yoke study {arg}`")
    if want == "study" and kind == "scenario":
        raise ScenarioError(f"{arg} is a scenario file (a [scenario] table): run it with `scotch-yoke run {arg}`")
    return path
