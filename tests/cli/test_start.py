"""The command's start loads only what the command uses: `scotch-yoke --help` and every
`scotch-yoke COMMAND --help` import none of the heavy libraries (the registry takes each
command's options from cli.arguments or studies.options, light modules, and imports the
command's own module only when it runs).

Asserted on modules, not on time: each is a fresh process under `python -X importtime`, as a
user starts it, and the test reads which top-level modules it imported. The times are
benchmarks/cli_start.py's.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from scotch_yoke_sim.cli.main import _commands

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("mujoco", "numpy", "scipy", "dask", "distributed", "rerun", "foxglove", "matplotlib", "pyarrow", "control",
         "mcap", "pandas", "PIL")


def imported(argv: list[str]) -> set[str]:
    """The top-level modules a fresh `python -X importtime -m scotch_yoke_sim ARGV` imports."""
    proc = subprocess.run([sys.executable, "-X", "importtime", "-m", "scotch_yoke_sim", *argv],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    names = set()
    for line in proc.stderr.splitlines():  # "import time: self [us] | cumulative | <indent>name"
        if line.startswith("import time:") and "|" in line:
            name = line.rsplit("|", 1)[1].strip()
            names.add(name.split(".")[0])
    assert "scotch_yoke_sim" in names, "no import times read: has -X importtime's format changed?"
    return names


def test_help_imports_nothing_heavy():
    assert sorted(imported(["--help"]) & set(HEAVY)) == []


@pytest.mark.parametrize("command", [c.name for c in _commands()])
def test_every_commands_help_imports_nothing_heavy(command):
    assert sorted(imported([command, "--help"]) & set(HEAVY)) == [], command


def test_the_checker_sees_a_heavy_import():
    """A command that runs imports what it uses: `gains` designs with numpy and scipy."""
    assert {"numpy", "scipy"} <= imported(["gains"])
