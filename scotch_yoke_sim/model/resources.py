"""The files that travel inside the package: the MJCF model and the shipped scenarios.

In the repository they live in `models/` and `scenarios/` at the top (the design card's layout);
the build maps them into the package as `scotch_yoke_sim.models` and `scotch_yoke_sim.scenarios`,
so an installed wheel and an editable checkout find them the same way, through
`importlib.resources`, never through a path relative to a source file.
"""

from __future__ import annotations

import contextlib
from importlib import resources
from pathlib import Path
from typing import Iterator

PATH_RULE = ("a SCENARIO or STUDY ending in .toml or holding a / is a file's path; "
             "any other is the name of a shipped one (`scotch-yoke list`), whatever the working folder holds")
"""How the commands tell a shipped name from a file's path (config.files.is_path), as each
command's --help and docs/commands.md say it."""

MODEL_FILE = "scotch_yoke.xml"
STUDY_FILE = "paper_study.toml"


def model_xml() -> str:
    """The text of the shipped MJCF model (models/scotch_yoke.xml)."""
    return resources.files("scotch_yoke_sim.models").joinpath(MODEL_FILE).read_text(encoding="utf-8")


@contextlib.contextmanager
def scenarios_dir() -> Iterator[Path]:
    """The folder of the shipped scenario and study files, as a real path while in use."""
    with resources.as_file(resources.files("scotch_yoke_sim.scenarios")) as path:
        yield Path(path)


STUDIES_DIR = "studies"
"""Subfolder of the shipped scenarios holding the design studies' base scenarios
(off-design-study, tolerance-study): shipped and found by name, not in the paper's study."""


SWEEPS_DIR = "sweeps"
"""Subfolder of the shipped scenarios holding example sweeps (scenarios with a [sweep], run
batched by `scotch-yoke run NAME`): shipped and found by name, not in the paper's study."""


DRIVES_DIR = "drives"
"""Subfolder of the shipped scenarios holding duty cycles (CSV: `scotch-yoke size-motor --duty`)
and the closed-loop scenarios that follow them: shipped and found by name, not in the paper's study."""
CATALOGUES_DIR = "catalogues"
"""Subfolder of the shipped scenarios holding catalogues of motors and bearings
(`scotch-yoke size-motor --catalogue`)."""


def shipped_file(folder: str, name: str) -> Path:
    """The path of a shipped file `name` in the scenarios' subfolder `folder` (DRIVES_DIR,
    CATALOGUES_DIR); FileNotFoundError naming both."""
    with scenarios_dir() as d:
        path = d / folder / name
    if not path.is_file():
        raise FileNotFoundError(f"no shipped file {name!r} in {d / folder}")
    return path


def shipped_files(folder: str) -> list[Path]:
    """The shipped files in the scenarios' subfolder `folder` (DRIVES_DIR, CATALOGUES_DIR), sorted."""
    with scenarios_dir() as d:
        return sorted(p for p in (d / folder).iterdir() if p.is_file() and not p.name.startswith(("_", ".")))


OPTIMIZE_DIR = "optimize"
"""Subfolder of the shipped scenarios holding example optimisation studies (an [optimize] table,
run by `scotch-yoke optimize NAME`): shipped and found by name, not scenarios themselves."""


def shipped_optimizations() -> dict[str, Path]:
    """Shipped optimisation study files by name (file stem) -> path (OPTIMIZE_DIR); their names
    differ from every shipped scenario's (ValueError if not)."""
    with scenarios_dir() as d:
        out = {p.stem: p for p in sorted((d / OPTIMIZE_DIR).glob("*.toml"))}
    clash = sorted(set(out) & set(shipped_scenarios()))
    if clash:
        raise ValueError(f"shipped optimisation studies named like shipped scenarios: {', '.join(clash)}")
    return out


def shipped_scenarios() -> dict[str, Path]:
    """Shipped scenario and study files by name (file stem) -> path: the paper's (top level),
    then the design studies' (STUDIES_DIR), the example sweeps (SWEEPS_DIR) and the duty cycles'
    closed loops (DRIVES_DIR). Names are
    unique across all (ValueError if not).

    The paths stay valid while the package is installed as files (a wheel or a checkout), which
    is how pip installs it; a zipped install would need `scenarios_dir()` held open.
    """
    with scenarios_dir() as d:
        found = [p for sub in ("", STUDIES_DIR, SWEEPS_DIR, DRIVES_DIR) for p in sorted((d / sub).glob("*.toml"))]
    out = {p.stem: p for p in found}
    if len(out) != len(found):
        raise ValueError(f"shipped scenario names must be unique across {d} and its {STUDIES_DIR}, {SWEEPS_DIR} and "
                         f"{DRIVES_DIR} folders")
    return out
