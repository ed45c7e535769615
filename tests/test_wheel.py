"""The package as a user installs it: a wheel built from the checkout (made manylinux by
auditwheel, as a release is), in a fresh virtualenv outside it, run from an empty folder; and
the same wheel on another minor Python where one is installed.

Honest isolation: the virtualenv is new (no --system-site-packages) and pip installs the wheel
with its declared dependencies as it normally does, from the package index or pip's own cache
(so a missing dependency in pyproject.toml fails here). Only the test dependencies are absent.
Nothing of the checkout is importable from the empty folder: PYTHONPATH is cleared. The wheel is
built from a copy of the checkout's files (setuptools builds in the source tree, and a stale
build/ folder there could slip deleted modules into the wheel).
"""

import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _other_minor_python() -> Path | None:
    """A CPython 3 of another minor release than this one (3.12, 3.13, ...), where installed
    (on PATH or under pyenv), that can make a virtualenv; None if there is none."""
    mine = f"{sys.version_info.major}.{sys.version_info.minor}"
    found = [shutil.which(f"python3.{m}") for m in range(11, 15)]
    found += [str(p) for p in sorted((Path.home() / ".pyenv" / "versions").glob("3.1[1-9]*/bin/python3"))]
    for exe in filter(None, found):
        res = subprocess.run([exe, "-c", "import sys, venv, ensurepip; print(f'{sys.version_info[0]}.{sys.version_info[1]}')"],
                             capture_output=True, text=True, timeout=60)
        if res.returncode == 0 and res.stdout.strip() not in ("", mine):
            return Path(exe)
    return None


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(".git", ".venv", "build", "dist", "logs", "*.egg-info",
                                                              "__pycache__", ".hypothesis", "tests", "benchmarks"))
    dist = tmp / "dist"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist), str(src)],
                   check=True, cwd=tmp, timeout=600)
    (built,) = dist.glob("scotch_yoke_sim-*.whl")
    # manylinux, as a release is published: auditwheel (with patchelf, both from the [test] extra)
    # checks the symbols the plugin uses; libmujoco stays the mujoco wheel's
    house = tmp / "wheelhouse"
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    subprocess.run([sys.executable, "-m", "auditwheel", "repair", "--exclude", "libmujoco.so.*", "-w", str(house),
                    str(built)], check=True, env=env, capture_output=True, timeout=600)
    (repaired,) = house.glob("scotch_yoke_sim-*.whl")
    return repaired


def _install(wheel: Path, env_dir: Path, python: str) -> tuple[Path, dict[str, str]]:
    """A fresh virtualenv of `python` with the wheel and its declared dependencies installed."""
    subprocess.run([python, "-m", "venv", str(env_dir)], check=True, timeout=300)
    py = env_dir / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    subprocess.run([str(py), "-m", "pip", "install", "-q", "--disable-pip-version-check", str(wheel)],
                   check=True, env=env, timeout=900)
    return py, env


def _check_passes_with_the_plugin(env_dir: Path, env: dict[str, str], empty: Path) -> None:
    checked = subprocess.run([str(env_dir / "bin" / "scotch-yoke"), "check"], cwd=empty, env=env,
                             capture_output=True, text=True, timeout=600)
    assert checked.returncode == 0, checked.stdout + checked.stderr
    assert "39 of 39 checks hold" in checked.stdout
    assert "crank bearing friction: the compiled MuJoCo plugin scotch_yoke.crank_friction" in checked.stdout


def _requires_dist(wheel: Path) -> list[str]:
    with zipfile.ZipFile(wheel) as z:
        (meta,) = [n for n in z.namelist() if n.endswith(".dist-info/METADATA")]
        text = z.read(meta).decode()
    return [line.split(":", 1)[1].strip() for line in text.splitlines() if line.startswith("Requires-Dist:")]


@pytest.mark.slow
def test_a_wheel_installed_elsewhere_runs_list_and_check(wheel: Path, tmp_path: Path) -> None:
    assert "-cp311-abi3-" in wheel.name  # the plugin uses no Python API: one wheel for every CPython >= 3.11
    assert "manylinux_2_5_x86_64" in wheel.name
    # the MuJoCo it requires is exactly the release it was built against (the plugin links its libmujoco)
    (mujoco_req,) = [r for r in _requires_dist(wheel) if r.startswith("mujoco")]
    assert re.fullmatch(r"mujoco==\d+\.\d+\.\d+", mujoco_req), mujoco_req
    env_dir = tmp_path / "venv"
    py, env = _install(wheel, env_dir, sys.executable)
    installed = subprocess.run([str(py), "-c", "import mujoco; print(mujoco.__version__)"], env=env,
                               capture_output=True, text=True, timeout=300)
    assert mujoco_req == f"mujoco=={installed.stdout.strip()}"
    empty = tmp_path / "empty"
    empty.mkdir()
    exe = env_dir / "bin" / "scotch-yoke"
    listed = subprocess.run([str(exe), "list"], cwd=empty, env=env, capture_output=True, text=True, timeout=300)
    assert listed.returncode == 0, listed.stderr
    assert "paper_closed_loop" in listed.stdout and "paper_study" in listed.stdout
    assert "off_design" in listed.stdout and "tolerance" in listed.stdout  # scenarios/studies/ is packaged
    assert "spring_mismatch" in listed.stdout  # and scenarios/sweeps/
    assert "band_k_star" in listed.stdout  # and scenarios/optimize/
    _check_passes_with_the_plugin(env_dir, env, empty)
    where = subprocess.run([str(py), "-c", "import scotch_yoke_sim, scotch_yoke_sim.controllers as c; "
                            "print(scotch_yoke_sim.__file__); print(c.__file__)"],
                           cwd=empty, env=env, capture_output=True, text=True, timeout=300)
    assert all(str(env_dir) in line for line in where.stdout.splitlines()), where.stdout
    assert list(empty.iterdir()) == []  # nothing written where it ran
    toplevel = subprocess.run([str(py), "-c", "import controllers"], cwd=empty, env=env, capture_output=True, timeout=300)
    assert toplevel.returncode != 0  # no top-level package named `controllers`


@pytest.mark.slow
def test_the_same_wheel_runs_on_another_minor_python(wheel: Path, tmp_path: Path) -> None:
    """abi3: the wheel built on this Python installs and runs its plugin on 3.12, 3.13, ..."""
    other = _other_minor_python()
    if other is None:
        pytest.skip("no CPython 3 of another minor release on this machine")
    env_dir = tmp_path / "venv"
    py, env = _install(wheel, env_dir, str(other))
    version = subprocess.run([str(py), "-c", "import sys; print(sys.version_info[:2])"], env=env,
                             capture_output=True, text=True, timeout=60).stdout
    assert version.strip() != str(sys.version_info[:2])
    empty = tmp_path / "empty"
    empty.mkdir()
    _check_passes_with_the_plugin(env_dir, env, empty)
    assert list(empty.iterdir()) == []
