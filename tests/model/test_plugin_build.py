"""The friction plugin compiled on first use against the MuJoCo installed here
(scotch_yoke_sim.model.plugin_build): into the cache, once, keyed by what it depends on; for one
process where the cache cannot be written; and without a compiler, the Python path, said loudly.
Each case runs in a fresh interpreter with a cache of its own (SCOTCH_YOKE_CACHE)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from scotch_yoke_sim.model import plugin_build

STATUS = ("import scotch_yoke_sim.model.plugin as p, scotch_yoke_sim.model.plugin_build as b; "
          "print(p.status()); print(b.library().path)")


def _status(tmp_path: Path, **env: str) -> tuple[str, str]:
    full = {k: v for k, v in os.environ.items() if k not in ("SCOTCH_YOKE_CACHE", "CC")} | env
    done = subprocess.run([sys.executable, "-c", STATUS], env=full, cwd=tmp_path, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    status, path = done.stdout.strip().splitlines()
    return status, path


def test_compiled_once_into_the_cache_and_reused(tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    status, path = _status(tmp_path, SCOTCH_YOKE_CACHE=str(cache))
    assert status == f"crank bearing friction: the compiled MuJoCo plugin {plugin_build_name()}"
    built = Path(path)
    assert built.parent.parent == cache / "plugin" and built.name == plugin_build.LIBRARY_NAME
    assert [p.name for p in built.parent.iterdir()] == [plugin_build.LIBRARY_NAME]  # no temporary left
    stamp = built.stat().st_mtime_ns
    again, path2 = _status(tmp_path, SCOTCH_YOKE_CACHE=str(cache))
    assert again == status and path2 == path and built.stat().st_mtime_ns == stamp  # reused, not rebuilt


def plugin_build_name() -> str:
    from scotch_yoke_sim.model import plugin

    return plugin.NAME


def test_without_a_compiler_the_runs_take_the_python_path_and_say_why(tmp_path: Path) -> None:
    status, path = _status(tmp_path, SCOTCH_YOKE_CACHE=str(tmp_path / "cache"), CC=str(tmp_path / "no-such-cc"))
    assert status.startswith("crank bearing friction: stepped in Python (slower, the same figures): no C compiler")
    assert "no-such-cc" in status and path == "None"
    assert not (tmp_path / "cache").exists()
    exe = Path(sys.executable).parent / "scotch-yoke"
    env = {k: v for k, v in os.environ.items()} | {"SCOTCH_YOKE_CACHE": str(tmp_path / "cache2"),
                                                    "CC": str(tmp_path / "no-such-cc")}
    checked = subprocess.run([str(exe), "check"], env=env, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert checked.returncode == 0, checked.stdout + checked.stderr  # the same figures on the Python path
    assert "crank bearing friction: stepped in Python (slower, the same figures): no C compiler" in checked.stdout


def test_a_compiler_that_fails_is_reported_with_its_message(tmp_path: Path) -> None:
    fake = tmp_path / "fake-cc"
    fake.write_text("#!/bin/sh\necho 'fake-cc: error: cannot compile this' >&2\nexit 3\n")
    fake.chmod(0o755)
    status, path = _status(tmp_path, SCOTCH_YOKE_CACHE=str(tmp_path / "cache"), CC=str(fake))
    assert "compiling the friction plugin failed" in status and "exit 3" in status
    assert "cannot compile this" in status and path == "None"
    assert not list((tmp_path / "cache").rglob("*.so"))  # no half-written library in the cache


def test_an_unwritable_cache_gets_a_build_for_the_process_alone_removed_at_exit(tmp_path: Path) -> None:
    blocked = tmp_path / "a-file"
    blocked.write_text("not a folder")
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    status, path = _status(tmp_path, SCOTCH_YOKE_CACHE=str(blocked / "cache"), TMPDIR=str(scratch))
    assert status.endswith(plugin_build_name())  # in use
    assert Path(path).is_relative_to(scratch)
    assert list(scratch.iterdir()) == []  # removed when the process exited


def test_the_key_follows_the_headers_the_library_and_the_compiler(tmp_path: Path) -> None:
    found = plugin_build._mujoco_files()
    assert not isinstance(found, str), found
    real_dir, lib = found
    fake = tmp_path / "mujoco"
    shutil.copytree(real_dir / "include", fake / "include")
    base = plugin_build.key("cc", fake, lib)
    assert plugin_build.key("cc", fake, lib) == base
    assert plugin_build.key("gcc-14", fake, lib) != base
    assert plugin_build.key("cc", fake, lib.with_name("libmujoco.so.9.9.9")) != base
    header = fake / "include" / "mujoco" / "mjmodel.h"
    header.write_text(header.read_text() + "\n/* another release's layout */\n")
    assert plugin_build.key("cc", fake, lib) != base
