"""A tiny study run once through the command as a process, recorded, without a terminal
(tests of report, execute and console read its folder and output)."""

from __future__ import annotations

import subprocess
import sys

import pytest
from tiny_study import ROOT, write_tiny_study


@pytest.fixture(scope="session")
def tiny_study(tmp_path_factory):
    """(out folder, completed process) of `scotch-yoke study tiny.toml --out out`, no terminal."""
    d = tmp_path_factory.mktemp("tiny")
    out = d / "out"
    proc = subprocess.run([sys.executable, "-m", "scotch_yoke_sim", "study", str(write_tiny_study(d)), "--out", str(out)],
                          capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return out, proc


@pytest.fixture(scope="session")
def shipped_sweep(tmp_path_factory):
    """(out folder, completed process, wall seconds) of `scotch-yoke run spring_mismatch --out out`
    (the shipped sweep, batched), as a process without a terminal."""
    import time

    out = tmp_path_factory.mktemp("sweep") / "out"
    start = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "scotch_yoke_sim", "run", "spring_mismatch", "--out", str(out)],
                          capture_output=True, text=True, cwd=ROOT, timeout=600)
    wall = time.monotonic() - start
    assert proc.returncode == 0, proc.stderr
    return out, proc, wall
