"""The package as a user installs it: a wheel built from the checkout, in a fresh virtualenv
outside it, run from an empty folder.

Honest isolation: the virtualenv is new (no --system-site-packages) and pip installs the wheel
with its declared dependencies as it normally does, from the package index or pip's own cache
(so a missing dependency in pyproject.toml fails here). Only the test dependencies are absent.
Nothing of the checkout is importable from the empty folder: PYTHONPATH is cleared. The wheel is
built from a copy of the checkout's files (setuptools builds in the source tree, and a stale
build/ folder there could slip deleted modules into the wheel).
"""

import os
import shutil
import subprocess
import sys
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_a_wheel_installed_elsewhere_runs_list_and_check(tmp_path):
    src = tmp_path / "src"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(".git", ".venv", "build", "dist", "logs", "*.egg-info",
                                                              "__pycache__", ".hypothesis", "tests", "benchmarks"))
    dist = tmp_path / "dist"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist), str(src)],
                   check=True, cwd=tmp_path, timeout=600)
    (wheel,) = dist.glob("scotch_yoke_sim-*.whl")
    assert "-cp311-abi3-" in wheel.name  # the plugin uses no Python API: one wheel for every CPython >= 3.11
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=True).create(env_dir)
    py = env_dir / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    subprocess.run([str(py), "-m", "pip", "install", "-q", "--disable-pip-version-check", str(wheel)],
                   check=True, env=env, timeout=900)
    empty = tmp_path / "empty"
    empty.mkdir()
    exe = env_dir / "bin" / "scotch-yoke"
    listed = subprocess.run([str(exe), "list"], cwd=empty, env=env, capture_output=True, text=True, timeout=300)
    assert listed.returncode == 0, listed.stderr
    assert "paper_closed_loop" in listed.stdout and "paper_study" in listed.stdout
    assert "off_design" in listed.stdout and "tolerance" in listed.stdout  # scenarios/studies/ is packaged
    checked = subprocess.run([str(exe), "check"], cwd=empty, env=env, capture_output=True, text=True, timeout=600)
    assert checked.returncode == 0, checked.stdout + checked.stderr
    assert "39 of 39 checks hold" in checked.stdout
    assert "crank bearing friction: the compiled MuJoCo plugin scotch_yoke.crank_friction" in checked.stdout
    where = subprocess.run([str(py), "-c", "import scotch_yoke_sim, scotch_yoke_sim.controllers as c; "
                            "print(scotch_yoke_sim.__file__); print(c.__file__)"],
                           cwd=empty, env=env, capture_output=True, text=True, timeout=300)
    assert all(str(env_dir) in line for line in where.stdout.splitlines()), where.stdout
    assert list(empty.iterdir()) == []  # nothing written where it ran
    toplevel = subprocess.run([str(py), "-c", "import controllers"], cwd=empty, env=env, capture_output=True, timeout=300)
    assert toplevel.returncode != 0  # no top-level package named `controllers`
