"""Before anything runs: the output folder a command or a script writes into.

`default_out` names a new one (logs/<date-time>-<name>); `preflight` says why a folder cannot take
the scenarios (it holds one of them already, two share a name, it cannot be made), creating
nothing. The command line (cli) and the Python API (api) both call these.
"""

from __future__ import annotations

import datetime as _dt
import os
from pathlib import Path


NAME_MAX = 255
"""Bytes of one file or folder name (Linux, macOS; the file system's own figure where it says)."""
PATH_MAX = 4096
"""Bytes of a path handed to the system (Linux)."""
INSIDE_RESERVE = 1024
"""Bytes of a path below --out: a scenario and a variant name (100 characters each, up to 4
bytes a character in UTF-8), a case folder, a file name and separators, about 900."""


def out_problem(out: Path, option: str = "--out") -> str | None:
    """Why `out` is too long a path to write into (a name over NAME_MAX bytes, or the absolute
    path over PATH_MAX less INSIDE_RESERVE), or None. One line: long names are shortened."""
    absolute = os.path.abspath(os.fspath(out))
    for part in Path(absolute).parts:
        size = len(os.fsencode(part))
        if size > _limit(absolute, "PC_NAME_MAX", NAME_MAX):
            return (f"{option}: the folder name {_short(part)} is {size} bytes long, more than "
                    f"{_limit(absolute, 'PC_NAME_MAX', NAME_MAX)} (NAME_MAX, the file system's limit): choose a shorter one")
    size, most = len(os.fsencode(absolute)), _limit(absolute, "PC_PATH_MAX", PATH_MAX)
    if size > most - INSIDE_RESERVE:
        return (f"{option}: {_short(absolute)} is {size} bytes long as an absolute path, more than "
                f"{most - INSIDE_RESERVE} (PATH_MAX {most} less {INSIDE_RESERVE} for the names written inside it): "
                "choose a shorter path")
    return None


def _limit(path: str, name: str, default: int) -> int:
    """os.pathconf's figure for the nearest existing folder of `path`, else `default`."""
    probe = path
    while probe and not os.path.isdir(probe) and os.path.dirname(probe) != probe:
        probe = os.path.dirname(probe)
    try:
        return min(int(os.pathconf(probe, name)), default) if probe else default
    except (OSError, ValueError):
        return default


def _short(text: str) -> str:
    return repr(text if len(text) <= 60 else f"{text[:28]}...{text[-28:]}")


def folder_problem(folder: Path) -> str | None:
    """Why no folder can be made or written into at `folder`, or None; creates nothing. Walks up
    to the nearest path that exists: a dangling symbolic link on the way (or at `folder`), a file
    or a symbolic link to a file where a folder must be, or a nearest folder that is not
    writable, each named with its path ("o/sweep is a symbolic link to /gone, which does not
    exist")."""
    p = Path(folder)
    try:
        while not p.exists():
            if p.is_symlink():
                return f"{p} is a symbolic link to {os.readlink(p)}, which does not exist (or is a loop of links)"
            if p.parent == p:
                return None
            p = p.parent
        if not p.is_dir():
            what = f"a symbolic link to the file {os.readlink(p)}" if p.is_symlink() else "a file"
            return f"{p} is {what}, not a folder"
        if not os.access(p, os.W_OK | os.X_OK):
            return f"{p} is not writable"
    except OSError as exc:
        return f"{p} cannot be examined: {exc.strerror or exc}"
    return None


def preflight(out: Path, names: list[str], option: str = "--out", own: bool = False) -> str | None:
    """Why `out` cannot take these scenarios, or None. Nothing is created. `option`: how the caller
    names the folder in what it says ("--out", or the Python API's "out="). `own`: one scenario
    whose files go into `out` itself (a command's single scenario), so `out` must be new or empty
    (hidden files, such as the command's lock, aside)."""
    too_long = out_problem(out, option)
    if too_long:
        return too_long
    if own and out.is_dir():
        try:
            held = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
        except OSError as exc:
            return f"cannot read the output folder {out}: {exc.strerror or exc}"
        if held:
            shown = ", ".join(held[:3]) + (f" and {len(held) - 3} more" if len(held) > 3 else "")
            return (f"output folder {out} is not empty (it holds {shown}): one scenario writes its files into "
                    f"{option} itself; choose a new or empty folder")
    seen = set()
    for n in names:
        if n in seen:
            return f"two scenarios are named {n!r}: they would share the folder {out / n}; rename one"
        seen.add(n)
    problem = folder_problem(out)
    if problem:
        return f"cannot use the output folder {out}: {problem}; choose another {option}"
    for n in names:
        if (out / n).is_dir():
            return f"output folder {out} already holds {n}/ (from an earlier run): choose another {option}"
        if os.path.lexists(out / n):
            return (f"cannot create the folder of {n} in {out}: {folder_problem(out / n)}; remove it or choose "
                    f"another {option}")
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


__all__ = ["INSIDE_RESERVE", "NAME_MAX", "PATH_MAX", "default_out", "folder_problem", "out_problem", "preflight"]
