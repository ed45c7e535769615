"""Scenario and study files, given by path or by the name of a shipped one.

`scotch-yoke run paper_closed_loop` and `scotch-yoke run scenarios/paper_closed_loop.toml` are
the same; a study file given to `run`, or a scenario file given to `study`, is refused with the
command that takes it.
"""

from __future__ import annotations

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


def resolve(arg: str | Path, want: str) -> Path:
    """The file `arg` names: a path, else a shipped scenario or study (`want` "scenario" or
    "study"), or optimisation study (`want` "optimize"), by name (with or without .toml). Raises ScenarioError saying what exists, or which command takes the file."""
    path = Path(arg)
    shipped = resources.shipped_optimizations() if want == "optimize" else resources.shipped_scenarios()
    try:
        exists = path.exists()
    except OSError as exc:  # a name over NAME_MAX, a path over PATH_MAX (pathlib raises ENAMETOOLONG)
        raise ScenarioError(f"{str(arg)[:80]}...: cannot be a {want} file ({exc.strerror})") from None
    if not exists:
        name = path.name.removesuffix(".toml")
        if path.parent == Path(".") and name in shipped:
            path = shipped[name]
        elif want != "optimize" and path.parent == Path(".") and name in resources.shipped_optimizations():
            raise ScenarioError(f"{arg} is a shipped optimisation study: run it with `scotch-yoke optimize {arg}`")
        else:
            hint = did_you_mean(name, shipped) if path.parent == Path(".") else ""
            what, named = ("optimisation study", "optimisation study") if want == "optimize" else (want, "scenario or study")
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
