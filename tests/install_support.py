"""Fresh virtualenvs for the install tests (test_install.py, test_wheel.py): pip as a user runs
it, with no constraints file of the project's, and the friction plugin compiled into a cache of
the test's own."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

OLDER_MUJOCO = "4.1.0"
"""A MuJoCo 4.x older than the newest, as a user may have it installed already."""


def clean_env(cache: Path | None = None) -> dict[str, str]:
    """This process's environment less what would make pip or Python see anything but the new
    virtualenv: no PYTHONPATH, no active virtualenv, no PIP_CONSTRAINT (CI's old pins are not a
    user's); SCOTCH_YOKE_CACHE = `cache`, so the plugin is compiled afresh."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PIP_CONSTRAINT")}
    if cache is not None:
        env["SCOTCH_YOKE_CACHE"] = str(cache)
    return env


def venv(env_dir: Path, python: str, cache: Path) -> tuple[Path, dict[str, str]]:
    """A new virtualenv of `python` at `env_dir`: its python and the environment to run it in."""
    subprocess.run([python, "-m", "venv", str(env_dir)], check=True, timeout=300)
    return env_dir / "bin" / "python", clean_env(cache)


def installed_version(py: Path, env: dict[str, str], package: str) -> str:
    """The version of `package` installed in the virtualenv of `py`."""
    code = f"import importlib.metadata as m; print(m.version({package!r}))"
    done = subprocess.run([str(py), "-c", code], env=env, capture_output=True, text=True, timeout=120, check=True)
    return done.stdout.strip()


def check_says_the_plugin_is_in_use(exe: Path, env: dict[str, str], cwd: Path) -> None:
    """`scotch-yoke check` passes and says the crank friction is the compiled plugin (built now,
    into the environment's SCOTCH_YOKE_CACHE, against that virtualenv's MuJoCo)."""
    checked = subprocess.run([str(exe), "check"], cwd=cwd, env=env, capture_output=True, text=True, timeout=600)
    assert checked.returncode == 0, checked.stdout + checked.stderr
    assert "39 of 39 checks hold" in checked.stdout
    assert "crank bearing friction: the compiled MuJoCo plugin scotch_yoke.crank_friction" in checked.stdout
    built = list(Path(env["SCOTCH_YOKE_CACHE"]).glob("plugin/*/libscotch_yoke_crank_friction.so"))
    assert len(built) == 1, built
