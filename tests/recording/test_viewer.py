"""viewer.view: never hangs; clear messages and non-zero codes when it cannot show the run."""

from __future__ import annotations

import io
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from support import GEOMETRY, Rrd

from scotch_yoke_sim.recording import RerunRecorder, RunFolder, view
from scotch_yoke_sim.recording.viewer import (
    EXIT_HEADLESS,
    EXIT_MISSING,
    EXIT_VIEWER_FAILED,
    has_display,
    viewer_command,
)
from scotch_yoke_sim.model.trace import Trace



def headless_env() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}


@pytest.fixture
def run_dir(tmp_path: Path) -> Path:
    """A run folder with a small, real run.rrd."""
    folder = RunFolder.create(tmp_path, "run")
    tr = Trace(11)
    for name, buf in tr.buffers.items():
        buf[...] = 0.0
    tr.buffers["t"][:] = [i / 10 for i in range(11)]
    tr.n = 11
    rec = RerunRecorder(folder.rrd_path)
    rec.open(mjcf_xml="<mujoco/>", scenario={}, geometry=GEOMETRY, has_controller=False)
    rec.write(tr.columns())
    rec.close(complete=True)
    return folder.dir


def test_display_detection() -> None:
    assert has_display({"DISPLAY": ":0"}, "linux")
    assert has_display({"WAYLAND_DISPLAY": "wayland-0"}, "linux")
    assert not has_display({}, "linux")
    assert not has_display({"DISPLAY": ""}, "linux")
    assert has_display({}, "darwin") and has_display({}, "win32")


@pytest.mark.skipif(not os.sys.platform.startswith("linux"), reason="headless detection is for Linux")
def test_headless_says_how_to_view_elsewhere_and_fails_fast(run_dir: Path) -> None:
    out = io.StringIO()
    t0 = time.monotonic()
    code = view(run_dir, env=headless_env(), out=out)
    assert code == EXIT_HEADLESS != 0
    assert time.monotonic() - t0 < 1.0
    msg = out.getvalue()
    assert "DISPLAY" in msg and str(run_dir / "run.rrd") in msg
    assert "rerun run.rrd" in msg and "rerun --web-viewer" in msg and "Foxglove" in msg


def test_missing_run_folder(tmp_path: Path) -> None:
    out = io.StringIO()
    assert view(tmp_path / "nope", env=headless_env(), out=out) == EXIT_MISSING
    assert "No run folder" in out.getvalue() and str(tmp_path / "nope") in out.getvalue()


def test_missing_rrd_points_to_the_mcap(tmp_path: Path) -> None:
    folder = RunFolder.create(tmp_path, "run")
    (folder.dir / "run.mcap").write_bytes(b"")
    out = io.StringIO()
    assert view(folder.dir, env={"DISPLAY": ":0"}, out=out) == EXIT_MISSING
    assert "has no run.rrd" in out.getvalue() and "run.mcap" in out.getvalue()


def test_unfinished_rrd_is_reported(tmp_path: Path) -> None:
    folder = RunFolder.create(tmp_path, "run")
    (folder.dir / "run.rrd.part").mkdir()  # the segments folder, without a whole segment
    out = io.StringIO()
    assert view(folder.dir, env={"DISPLAY": ":0"}, out=out) == EXIT_MISSING
    assert "never finished" in out.getvalue() and "scotch-yoke recover" in out.getvalue()


def test_the_segments_of_an_unfinished_run_are_what_the_viewer_opens(tmp_path: Path) -> None:
    """A recording never closed (as a killed run leaves it): `view` says so and opens its
    segments folder. What the viewer loads from that folder is checked with the same CLI
    saving what it loaded (`rerun --save`), read back with Rerun's reader: every row written."""
    folder = RunFolder.create(tmp_path, "run")
    tr = Trace(41)
    for buf in tr.buffers.values():
        buf[...] = 0.0
    tr.buffers["t"][:] = [i / 10 for i in range(41)]
    tr.buffers["tau"][:] = 0.25
    tr.n = 41
    rec = RerunRecorder(folder.rrd_path, batch_rows=10)
    rec.open(mjcf_xml="<mujoco/>", scenario={}, geometry=GEOMETRY, has_controller=False)
    for start in range(0, 40, 10):
        rec.write(tr.columns(start, start + 10))  # never closed: the 41st row is not on disk
    part = folder.dir / "run.rrd.part"
    out = io.StringIO()
    assert view(folder.dir, env=headless_env(), out=out) == EXIT_HEADLESS
    msg = out.getvalue()
    assert "never finished" in msg and "5 segments" in msg and "rerun run.rrd.part/" in msg, msg
    assert viewer_command(part)[-1] == str(part)
    saved = tmp_path / "loaded.rrd"
    res = subprocess.run([sys.executable, "-m", "rerun_cli", "--save", str(saved), str(part)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and saved.is_file(), res.stderr[-2000:]
    np.testing.assert_array_equal(Rrd(saved).scalars("/plots/torque/tau"), np.full(40, 0.25))


@pytest.mark.skipif(not os.sys.platform.startswith("linux"), reason="X11 display names are Linux")
def test_viewer_that_cannot_open_its_window_is_reported_not_waited_for(run_dir: Path) -> None:
    env = headless_env()
    env["DISPLAY"] = ":4242"  # no X server there
    out = io.StringIO()
    t0 = time.monotonic()
    code = view(run_dir, env=env, out=out, startup_wait_s=20.0)
    assert code == EXIT_VIEWER_FAILED, out.getvalue()
    assert time.monotonic() - t0 < 20.0
    assert "failed to start" in out.getvalue() and "rerun --web-viewer" in out.getvalue()
