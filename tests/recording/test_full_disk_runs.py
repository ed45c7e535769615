"""A whole run (`python -m scotch_yoke_sim run`) that runs out of disk ends with a clear
RecordingError message, no traceback, and no incomplete file under a final name.

Two real limits: a 1 MB tmpfs (ENOSPC; needs root and a permitted mount, skipped
otherwise), and a file size limit set in the child (RLIMIT_FSIZE: EFBIG, any user, so CI
always goes through these paths). Then every file with its final name is opened with the
reader of its format: JSON parses, a PNG ends with its IEND chunk, an MCAP opens with
mcap's seeking reader and every message reads, an RRD opens with Rerun's reader.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from mcap.reader import make_reader

from scotch_yoke_sim.reports import plots
from scotch_yoke_sim.recording import RecordingError
from scotch_yoke_sim.model.trace import Trace
from support import closed_loop_toml, constant_speed_trace

ROOT = Path(__file__).resolve().parents[2]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
PNG_END = b"IEND\xaeB`\x82"

SCENARIO_TOML = closed_loop_toml("fills_the_disk", "closed loop, 8 s: about 1.6 MB of recordings and figures")


def check_final_files(top: Path) -> list[str]:
    """Open every file under `top` that has its final name (not *.part) with its format's
    reader; returns their names. Fails the test on any incomplete or unknown file."""
    names = []
    for p in sorted(top.rglob("*")):
        if p.is_dir() or p.name.endswith(".part"):
            continue
        names.append(p.name)
        data = p.read_bytes()
        if p.suffix == ".json":
            json.loads(data)
        elif p.suffix == ".png":
            assert data.startswith(PNG_MAGIC) and data.endswith(PNG_END), f"{p} is not a whole PNG"
        elif p.suffix == ".mcap":
            with open(p, "rb") as f:
                reader = make_reader(f)
                assert reader.get_summary() is not None, p
                n = sum(1 for _ in reader.iter_messages())
            assert n > 0, p
        elif p.suffix == ".rrd":
            chunks = list(rr.chunk.RrdReader(p).stream())
            assert chunks, p
        elif p.suffix == ".xml":
            ET.fromstring(data)
        elif p.suffix == ".md":
            assert data.decode("utf-8").endswith("\n"), p
        elif p.suffix == ".html":
            assert data.decode("utf-8").rstrip().endswith("</html>"), p
        else:
            pytest.fail(f"unexpected file {p}")
    return names


def _run(out: Path, scenario: Path, preexec=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "scotch_yoke_sim", "run", str(scenario), "--out", str(out)],
                          cwd=ROOT, capture_output=True, text=True, timeout=600, preexec_fn=preexec)


def _assert_clean_failure(res: subprocess.CompletedProcess, reason: str) -> None:
    """Exit 1 (docs/commands.md: 2 is bad input, nothing simulated; a full disk ends a run that was under way),
    no traceback, the OS's reason in an error line."""
    assert res.returncode == 1, (res.returncode, res.stderr[-3000:])
    assert "Traceback" not in res.stdout and "Traceback" not in res.stderr, res.stderr[-3000:]
    errors = [line for line in res.stderr.splitlines() if line.startswith("scotch-yoke: error:")]
    assert errors and any(reason in e for e in errors), res.stderr[-3000:]


@pytest.mark.slow
def test_a_run_on_a_full_1mb_disk(fs_1mb: Path, tmp_path: Path) -> None:
    scenario = tmp_path / "fills_the_disk.toml"
    scenario.write_text(SCENARIO_TOML)
    res = _run(fs_1mb / "out", scenario)
    _assert_clean_failure(res, "No space left on device")
    names = check_final_files(fs_1mb / "out")
    assert "scenario.json" in names


def _limit_file_size(limit: int):
    def apply() -> None:
        import resource

        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # write() then fails with EFBIG instead of killing
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return apply


@pytest.mark.slow
@pytest.mark.skipif(sys.platform == "win32", reason="RLIMIT_FSIZE is POSIX")
@pytest.mark.parametrize("limit", [60_000, 300_000])
def test_a_run_past_the_file_size_limit(tmp_path: Path, limit: int) -> None:
    """60 kB: the RRD fails as it opens (the run stops at t = 0); 300 kB: it fails at t = 2 s,
    the MCAP is closed with what it holds, the figures are drawn."""
    scenario = tmp_path / "fills_the_disk.toml"
    scenario.write_text(SCENARIO_TOML)
    res = _run(tmp_path / "out", scenario, preexec=_limit_file_size(limit))
    _assert_clean_failure(res, "File too large")
    names = check_final_files(tmp_path / "out")
    assert "scenario.json" in names and "run.rrd" not in names


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
def test_a_figure_that_cannot_be_written_leaves_no_png(tmp_path: Path) -> None:
    """report's figures go through atomic_write_bytes: ENOSPC (/dev/full behind the .part)
    is a RecordingError, and the PNG's final name never appears."""
    tr: Trace = constant_speed_trace(1.0, 200.0, controller=True)
    (tmp_path / "fig8_speed.png.part").symlink_to("/dev/full")
    with pytest.raises(RecordingError, match="fig8_speed.png: No space left on device"):
        plots.closed_loop_figures(tmp_path, tr, "test")
    assert sorted(p.name for p in tmp_path.iterdir()) == []
    paths = plots.closed_loop_figures(tmp_path, tr, "test")  # with space: whole PNGs, no .part left
    assert [p.name for p in paths] == ["fig8_speed.png", "reactions_during_run.png", "fig9_control.png"]
    assert check_final_files(tmp_path) == sorted(p.name for p in paths)
    assert np.all([p.read_bytes().endswith(PNG_END) for p in paths])
