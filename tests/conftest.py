"""Shared fixtures: the paper's four constant-speed runs, simulated once per test session; small real
file systems that fill up (tmpfs)."""

from __future__ import annotations

import contextlib
import os
import subprocess
import tempfile
from pathlib import Path
from typing import Iterator

import pytest

from scotch_yoke_sim.runner.constant_speed import run_case
from scotch_yoke_sim.config.settings import CASES
from scotch_yoke_sim.model.params import Params


@pytest.fixture(autouse=True, scope="session")
def ctrl_c_reaches_the_commands_under_test():
    """A suite started in the background of a non-interactive shell inherits SIGINT ignored, and
    so would every command it starts (an ignored signal stays ignored across exec): the tests
    that press Ctrl-C on a real command would see it ignored. Python's own handler, installed
    here, is reset to the default in each child, which then handles Ctrl-C as a user's would."""
    import signal

    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    yield


@pytest.fixture(scope="session")
def paper_runs():
    """{case name: (params, RunResult, figures)} for the paper's parameters, full-rate traces."""
    return {case.name: run_case(case, Params()) for case in CASES}


@pytest.fixture(autouse=True, scope="session")
def mujoco_warnings_to_the_console():
    """MuJoCo's warnings of tests that step outside a run folder (kernels, batches made to
    diverge) go to stderr, never to a MUJOCO_LOG.TXT in the working directory."""
    from scotch_yoke_sim.sim import mujoco_log

    with mujoco_log.nowhere_but_console():
        yield


@contextlib.contextmanager
def tmpfs(size: str) -> Iterator[Path]:
    """A tmpfs of `size` (mount's syntax, e.g. "64k", "1m"): writes past it fail with ENOSPC.
    Skips the test when this process may not mount (not root, or mount not permitted)."""
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    mnt = Path(tempfile.mkdtemp(prefix=f"tmpfs-{size}-"))
    res = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(mnt)], capture_output=True)
    if res.returncode != 0:
        mnt.rmdir()
        pytest.skip(f"cannot mount a tmpfs here: {res.stderr.decode().strip()}")
    try:
        yield mnt
    finally:
        if subprocess.run(["umount", str(mnt)], capture_output=True).returncode != 0:
            subprocess.run(["umount", "-l", str(mnt)], check=False)  # a file still open: detach lazily
        mnt.rmdir()


@pytest.fixture
def tiny_fs() -> Iterator[Path]:
    """A 64 kB tmpfs."""
    with tmpfs("64k") as mnt:
        yield mnt


@pytest.fixture
def fs_1mb() -> Iterator[Path]:
    """A 1 MB tmpfs."""
    with tmpfs("1m") as mnt:
        yield mnt
