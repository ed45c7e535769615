"""The friction plugin compiled against the MuJoCo installed here, once per MuJoCo release.

The plugin (`_crank_friction_plugin.c`, model.plugin) reads MuJoCo's structs (mjModel, mjData,
mjpPlugin), whose layout may change from one release to the next, and links libmujoco by its
soname: it must be built with the headers and the library of the very MuJoCo that loads it. So
the package ships the C source only, requires any mujoco 4.x and never replaces the one a user
has: on first use (the first `import mujoco` through the package's "mujoco.plugins" entry point,
or the package's first model) the source is compiled with the system's C compiler against the
installed mujoco wheel's own headers (mujoco/include) and libmujoco, about 0.3 s, into a cache
keyed by a hash of the source, the headers, the library's file name and the compiler's command.
Another MuJoCo (an upgrade, another virtualenv) gets another key and its own build.

Where: `$SCOTCH_YOKE_CACHE`, else `$XDG_CACHE_HOME/scotch-yoke-sim`, else
`~/.cache/scotch-yoke-sim`, as plugin/<key>/libscotch_yoke_crank_friction.so. Where that cannot be
written, the library is built in a temporary folder for this process alone, removed when the
process exits. The compiler is `$CC`, else `cc`. Without one (or when compiling fails) there is no
plugin: runs take the per-step Python path (the same figures, slower) and every command says why
in its first lines (model.plugin.status).

Nothing here imports mujoco: the entry point runs while mujoco itself is being imported.
"""

from __future__ import annotations

import atexit
import hashlib
import importlib.util
import os
import platform
import shlex
import shutil
import subprocess
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path

SOURCE = Path(__file__).with_name("_crank_friction_plugin.c")
"""The plugin's C source, shipped in the package."""
LIBRARY_NAME = "libscotch_yoke_crank_friction.so"
"""The compiled library's file name in its cache folder."""
CFLAGS = ("-shared", "-fPIC", "-O3", "-fwrapv", "-DNDEBUG", "-std=c11",
          # no fused multiply-add: the same IEEE operations as the Python path, bit for bit
          "-ffp-contract=off", "-fno-fast-math")
"""The compiler's flags (besides the include and link options)."""
COMPILE_TIMEOUT_S = 120.0
"""Longest a compile may take [s]."""


@dataclass(frozen=True)
class Build:
    """The outcome of `library()`: the compiled library's path (None when there is none), why
    there is none, and whether it was built for this process alone (cache not writable)."""

    path: Path | None
    why_not: str | None = None
    temporary: bool = False


_lock = threading.Lock()
_build: Build | None = None


def cache_root() -> Path:
    """The folder of the compiled plugins (module docstring)."""
    if os.environ.get("SCOTCH_YOKE_CACHE"):
        return Path(os.environ["SCOTCH_YOKE_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "scotch-yoke-sim"


def _mujoco_files() -> tuple[Path, Path] | str:
    """(the mujoco package's folder, its libmujoco) of the mujoco importable here, else why not."""
    spec = importlib.util.find_spec("mujoco")
    if spec is None or not spec.submodule_search_locations:
        return "mujoco is not installed"
    here = Path(next(iter(spec.submodule_search_locations)))
    libraries = sorted(here.glob("libmujoco.so.*"))
    if not libraries:
        return f"no libmujoco.so.* in {here}"
    if not (here / "include" / "mujoco" / "mujoco.h").is_file():
        return f"the mujoco package in {here} has no headers (include/mujoco/mujoco.h)"
    return here, libraries[0]


def _command(compiler: str, mujoco_dir: Path, libmujoco: Path, out: Path) -> list[str]:
    return [*shlex.split(compiler), *CFLAGS, f"-I{mujoco_dir / 'include'}", str(SOURCE),
            f"-L{mujoco_dir}", f"-l:{libmujoco.name}", f"-Wl,-rpath,{mujoco_dir.resolve()}", "-lm", "-o", str(out)]


def key(compiler: str, mujoco_dir: Path, libmujoco: Path) -> str:
    """The cache key: a hash of what the library depends on (module docstring)."""
    h = hashlib.sha256()
    h.update(SOURCE.read_bytes())
    for header in sorted((mujoco_dir / "include" / "mujoco").glob("*.h")):
        h.update(header.name.encode() + b"\0" + header.read_bytes())
    h.update("\0".join([libmujoco.name, str(mujoco_dir.resolve()), platform.machine(), compiler,
                        *CFLAGS]).encode())
    return h.hexdigest()[:20]


def _compile(command: list[str], out: Path) -> str | None:
    """Run the compiler; None when `out` was written, else why not."""
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=COMPILE_TIMEOUT_S)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"compiling the friction plugin failed: {exc}"
    if done.returncode != 0 or not out.is_file():
        lines = (done.stderr or done.stdout).strip().splitlines()
        return f"compiling the friction plugin failed ({' '.join(command[:1])} exit {done.returncode}): " + \
            " | ".join(lines[:3])
    return None


def _build_now() -> Build:
    found = _mujoco_files()
    if isinstance(found, str):
        return Build(None, found)
    mujoco_dir, libmujoco = found
    compiler = os.environ.get("CC") or "cc"
    if shutil.which(shlex.split(compiler)[0] if compiler.strip() else "cc") is None:
        return Build(None, f"no C compiler ({compiler!r} not found; install one, e.g. gcc, or set CC) to build "
                           f"the friction plugin against MuJoCo's {libmujoco.name}")
    folder = cache_root() / "plugin" / key(compiler, mujoco_dir, libmujoco)
    final = folder / LIBRARY_NAME
    if final.is_file():
        return Build(final)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, part = tempfile.mkstemp(dir=folder, prefix=".build-", suffix=".so")
        os.close(fd)
    except OSError:  # the cache cannot be written: a build for this process alone
        scratch = Path(tempfile.mkdtemp(prefix="scotch-yoke-plugin-"))
        atexit.register(shutil.rmtree, scratch, True)
        why = _compile(_command(compiler, mujoco_dir, libmujoco, scratch / LIBRARY_NAME), scratch / LIBRARY_NAME)
        return Build(None, why) if why else Build(scratch / LIBRARY_NAME, temporary=True)
    try:
        why = _compile(_command(compiler, mujoco_dir, libmujoco, Path(part)), Path(part))
        if why:
            return Build(None, why)
        os.replace(part, final)  # atomic: processes building at once each put a whole library there
        return Build(final)
    finally:
        Path(part).unlink(missing_ok=True)


def library() -> Build:
    """The compiled plugin for the mujoco importable here: from the cache, else compiled now
    (once per process); never raises."""
    global _build
    with _lock:
        if _build is None:
            try:
                _build = _build_now()
            except Exception as exc:  # (the entry point must not break `import mujoco`)
                _build = Build(None, f"building the friction plugin failed: {exc!r}")
        return _build


__all__ = ["Build", "CFLAGS", "LIBRARY_NAME", "SOURCE", "cache_root", "key", "library"]
