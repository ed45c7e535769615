"""The package as a user installs it: a wheel built from the checkout, in a fresh virtualenv
outside it, run from an empty folder; beside a MuJoCo the user already has (kept), alone (the
newest 4.x), and on another minor Python where one is installed.

Honest isolation: each virtualenv is new (no --system-site-packages) and pip installs the wheel
with its declared dependencies as it normally does, from the package index or pip's own cache
(so a missing dependency in pyproject.toml fails here), with no constraints file of the
project's. Only the test dependencies are absent. Nothing of the checkout is importable from
the empty folder: PYTHONPATH is cleared. The friction plugin is compiled on first use into a
cache of the test's own (SCOTCH_YOKE_CACHE), so each environment really builds it against its
MuJoCo. The wheel is built from a copy of the checkout's files (setuptools builds in the source
tree, and a stale build/ folder there could slip deleted modules into the wheel).
"""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import mujoco
import pytest

from install_support import OLDER_MUJOCO, check_says_the_plugin_is_in_use, clean_env, installed_version, venv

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
                   check=True, cwd=tmp, env=clean_env(), timeout=600)
    (built,) = dist.glob("scotch_yoke_sim-*.whl")
    return built


def _requires_dist(wheel: Path) -> list[str]:
    with zipfile.ZipFile(wheel) as z:
        (meta,) = [n for n in z.namelist() if n.endswith(".dist-info/METADATA")]
        text = z.read(meta).decode()
    return [line.split(":", 1)[1].strip() for line in text.splitlines() if line.startswith("Requires-Dist:")]


def _runs_from_an_empty_folder(env_dir: Path, env: dict[str, str], tmp_path: Path) -> None:
    """`list` and `check` from an empty folder: the shipped files are packaged, the plugin is
    compiled and in use, the package is the virtualenv's, and nothing is written where it ran."""
    py, exe = env_dir / "bin" / "python", env_dir / "bin" / "scotch-yoke"
    empty = tmp_path / "empty"
    empty.mkdir()
    listed = subprocess.run([str(exe), "list"], cwd=empty, env=env, capture_output=True, text=True, timeout=300)
    assert listed.returncode == 0, listed.stderr
    assert "paper_closed_loop" in listed.stdout and "paper_study" in listed.stdout
    assert "off_design" in listed.stdout and "tolerance" in listed.stdout  # scenarios/studies/ is packaged
    assert "spring_mismatch" in listed.stdout  # and scenarios/sweeps/
    assert "band_k_star" in listed.stdout  # and scenarios/optimize/
    check_says_the_plugin_is_in_use(exe, env, empty)
    where = subprocess.run([str(py), "-c", "import scotch_yoke_sim, scotch_yoke_sim.controllers as c; "
                            "print(scotch_yoke_sim.__file__); print(c.__file__)"],
                           cwd=empty, env=env, capture_output=True, text=True, timeout=300)
    assert all(str(env_dir) in line for line in where.stdout.splitlines()), where.stdout
    assert list(empty.iterdir()) == []  # nothing written where it ran
    toplevel = subprocess.run([str(py), "-c", "import controllers"], cwd=empty, env=env, capture_output=True, timeout=300)
    assert toplevel.returncode != 0  # no top-level package named `controllers`


def test_the_wheel_is_pure_and_takes_any_mujoco_4(wheel: Path) -> None:
    """No compiled code in the wheel (the plugin is built on first use against the MuJoCo it runs
    with): one wheel for every Python and MuJoCo 4.x, and a MuJoCo requirement as loose as that."""
    assert wheel.name.endswith("-py3-none-any.whl"), wheel.name
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
    assert not [n for n in names if n.endswith((".so", ".pyd", ".dylib"))]
    assert "scotch_yoke_sim/model/_crank_friction_plugin.c" in names
    (mujoco_req,) = [r for r in _requires_dist(wheel) if r.startswith("mujoco")]
    assert mujoco_req.replace(" ", "") in ("mujoco<5,>=4.0.1", "mujoco>=4.0.1,<5"), mujoco_req


@pytest.mark.slow
def test_the_wheel_keeps_the_users_mujoco_and_builds_its_plugin_against_it(wheel: Path, tmp_path: Path) -> None:
    env_dir = tmp_path / "venv"
    py, env = venv(env_dir, sys.executable, tmp_path / "cache")
    subprocess.run([str(py), "-m", "pip", "install", "-q", f"mujoco=={OLDER_MUJOCO}"], check=True, env=env, timeout=900)
    subprocess.run([str(py), "-m", "pip", "install", "-q", str(wheel)], check=True, env=env, timeout=900)
    assert installed_version(py, env, "mujoco") == OLDER_MUJOCO  # not replaced by the newest
    _runs_from_an_empty_folder(env_dir, env, tmp_path)


@pytest.mark.slow
def test_the_wheel_alone_gets_the_newest_mujoco_4_and_runs_with_its_plugin(wheel: Path, tmp_path: Path) -> None:
    env_dir = tmp_path / "venv"
    py, env = venv(env_dir, sys.executable, tmp_path / "cache")
    subprocess.run([str(py), "-m", "pip", "install", "-q", str(wheel)], check=True, env=env, timeout=900)
    version = tuple(int(v) for v in installed_version(py, env, "mujoco").split(".")[:3])
    assert (4,) <= version < (5,) and version >= tuple(int(v) for v in mujoco.__version__.split(".")[:3])
    _runs_from_an_empty_folder(env_dir, env, tmp_path)


@pytest.mark.slow
def test_the_same_wheel_runs_on_another_minor_python(wheel: Path, tmp_path: Path) -> None:
    """A pure wheel: built on this Python, it installs and compiles its plugin on 3.12, 3.13, ..."""
    other = _other_minor_python()
    if other is None:
        pytest.skip("no CPython 3 of another minor release on this machine")
    env_dir = tmp_path / "venv"
    py, env = venv(env_dir, str(other), tmp_path / "cache")
    subprocess.run([str(py), "-m", "pip", "install", "-q", str(wheel)], check=True, env=env, timeout=900)
    version = subprocess.run([str(py), "-c", "import sys; print(sys.version_info[:2])"], env=env,
                             capture_output=True, text=True, timeout=60).stdout
    assert version.strip() != str(sys.version_info[:2])
    empty = tmp_path / "empty"
    empty.mkdir()
    check_says_the_plugin_is_in_use(env_dir / "bin" / "scotch-yoke", env, empty)
    assert list(empty.iterdir()) == []
