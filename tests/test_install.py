"""README's test command as a new user types it, on a machine where a MuJoCo is installed
already: its install step in a fresh virtualenv, from a copy of the checkout, with no constraints
file (today's releases of everything the project does not pin); the user's MuJoCo is kept, the
friction plugin is compiled against it and in use, and the code is clean under the style tools
that this install gives (the [test] extra pins them exactly, so the result does not depend on the
day it runs)."""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from install_support import OLDER_MUJOCO, check_says_the_plugin_is_in_use, installed_version, venv

ROOT = Path(__file__).resolve().parent.parent


def readme_test_command() -> list[list[str]]:
    """README's "Run the tests" command, as its steps (split at &&)."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    (line,) = [m.strip() for m in re.findall(r"^    (python3 -m venv .*pytest)$", text, re.M)]
    return [shlex.split(step) for step in line.split("&&")]


def test_readme_test_command_is_venv_install_pytest() -> None:
    steps = readme_test_command()
    assert steps == [["python3", "-m", "venv", ".venv"], [".venv/bin/pip", "install", "-e", ".[test]"],
                     [".venv/bin/python", "-m", "pytest"]]
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    code = [line for line in ci.splitlines() if not line.lstrip().startswith("#")]
    assert not [line for line in code if "PIP_CONSTRAINT" in line or "constraint" in line]  # what a new user sees


@pytest.mark.slow
def test_readme_install_step_keeps_the_users_mujoco_and_the_code_is_style_clean(tmp_path: Path) -> None:
    src = tmp_path / "src"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(".git", ".venv", "build", "dist", "logs", "*.egg-info",
                                                              "__pycache__", ".hypothesis", ".mypy_cache", ".ruff_cache"))
    venv_step, install_step, _ = readme_test_command()
    py, env = venv(src / ".venv", sys.executable, tmp_path / "cache")  # README's first step, as `python3 -m venv .venv`
    assert venv_step[1:] == ["-m", "venv", ".venv"]
    subprocess.run([str(py), "-m", "pip", "install", "-q", f"mujoco=={OLDER_MUJOCO}"], check=True, env=env,
                   cwd=src, timeout=900)
    done = subprocess.run([str(src / install_step[0]), *install_step[1:], "-q"], env=env, cwd=src,
                          capture_output=True, text=True, timeout=1800)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert installed_version(py, env, "mujoco") == OLDER_MUJOCO  # the user's MuJoCo, not replaced
    check_says_the_plugin_is_in_use(src / ".venv" / "bin" / "scotch-yoke", env, tmp_path)
    bin_dir = src / ".venv" / "bin"
    ruff = subprocess.run([str(bin_dir / "ruff"), "check", "--no-cache", "."], cwd=src, env=env,
                          capture_output=True, text=True, timeout=300)
    assert ruff.returncode == 0, ruff.stdout + ruff.stderr
    mypy = subprocess.run([str(bin_dir / "mypy"), "--cache-dir", str(tmp_path / "mypy")], cwd=src, env=env,
                          capture_output=True, text=True, timeout=900)
    assert mypy.returncode == 0, mypy.stdout + mypy.stderr
