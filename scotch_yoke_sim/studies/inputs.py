"""What the studies' options share: the mechanism from a scenario and --set, the output folder
checked before anything is written, report.md. Every problem is an InputError (or the loader's
ScenarioError / ParameterError) naming the option and what is allowed: the study command exits 2."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from ..config.files import resolve
from ..config.limits import CYCLES_RANGE
from ..config.changes import parse_setting, with_changes
from ..config.scenario import ScenarioError, load
from ..rundir.lock import LOCK_NAME
from ..rundir.preflight import default_out, folder_problem
from ..rundir.run_folder import atomic_write_bytes
from ..errors import Error


class InputError(Error, ValueError):
    """An option the command cannot take; the message names it and what is allowed."""


def load_base(scenario: str, settings: Sequence[str]):
    """(Scenario, Params, description of the source): a constant-speed scenario without a
    [sweep] (a file, or a shipped one by name) with the --set TABLE.KEY=VALUE changes, validated
    as the file would be (config.changes). Raises ScenarioError, ParameterError or InputError
    naming the file, flag or field."""

    s = load(resolve(scenario, "scenario"))
    if settings:
        source = f"{s.source} with --set {', '.join(settings)}"
        s = with_changes(s, dict(parse_setting(t) for t in settings), source=source)
    if s.sweep:
        raise ScenarioError(f"{s.source}: [sweep] is not allowed here: the study makes its own variants; "
                            "give a scenario without a sweep")
    if s.kind != "constant-speed":
        raise ScenarioError(f"{s.source}: [scenario] kind = {s.kind!r} is not allowed here: must be a constant-speed "
                            "scenario (the study drives the crank at constant speed)")
    return s, s.params, s.source


def checked_base(args):
    """(Scenario, Params, source, cycles): load_base of SCENARIO and --set, and the revolutions
    a run makes (--cycles, default the scenario's), with --cycles and --threads checked."""
    s, p, source = load_base(args.scenario, args.settings)
    cycles = getattr(args, "cycles", s.cycles)
    check_cycles(cycles)
    check_threads(args.threads)
    return s, p, source, cycles


def checked_out(args, name: str) -> Path:
    """The output folder: --out, or logs/<date-time>-<name>; checked (check_out), not created."""

    out = getattr(args, "out", None) or default_out(name)
    check_out(out)
    return out


def check_out(out: Path) -> None:
    """Raise InputError unless `out` can be made, or is an empty folder (but for the lock the
    command holds on it: rundir.lock). Nothing is created."""
    problem = folder_problem(out)
    if problem:
        raise InputError(f"--out {out} is not allowed: {problem}; give a new or empty folder")
    if out.is_dir() and any(p.name != LOCK_NAME for p in out.iterdir()):
        raise InputError(f"--out {out} is not allowed: it holds files already; give a new or empty folder")


def check_threads(threads: int) -> None:
    """Raise InputError unless --threads is >= 0 (0: all CPUs)."""
    if threads < 0:
        raise InputError(f"--threads {threads!r} is not allowed: must be >= 0 (0: all CPUs)")


def check_cycles(cycles: int) -> None:
    """Raise InputError unless --cycles lies in limits.CYCLES_RANGE."""

    lo, hi = CYCLES_RANGE
    if not lo <= cycles <= hi:
        raise InputError(f"--cycles {cycles!r} is not allowed: must be a whole number in [{lo}, {hi}] "
                         "(the last revolution is analysed)")


def write_report(out: Path, section: str) -> Path:
    """out/report.md holding the study's section, written atomically."""

    return atomic_write_bytes(out / "report.md", section.encode("utf-8"))


__all__ = ["InputError", "check_cycles", "check_out", "check_threads", "checked_base", "checked_out", "load_base",
           "write_report"]
