"""RunFolder: created up front or not at all; files appear under their final names only when whole.

Disk errors are real ones: a full disk is a 64 kB tmpfs (needs root and a
permitted `mount`; skipped otherwise), a file size limit (RLIMIT_FSIZE, EFBIG)
is set in a child process and works for any user.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path
from typing import Iterator

import numpy as np
import pytest
from support import GEOMETRY
import rerun as rr
from mcap.reader import make_reader

from scotch_yoke_sim.recording import McapRecorder, RecordingError, RerunRecorder, RunFolder
from scotch_yoke_sim.trace import COLUMNS

OPEN = dict(mjcf_xml="<mujoco/>", scenario={"name": "noise"}, geometry=GEOMETRY, has_controller=True)


def noise_chunk(start: int, n: int, rate: float = 1000.0, seed: int = 0) -> dict[str, np.ndarray]:
    """Rows start..start+n of incompressible data in every trace column (t increasing)."""
    rng = np.random.default_rng(seed + start)
    chunk = {c.name: rng.normal(size=(n, *c.shape)) for c in COLUMNS}
    chunk["t"] = (start + np.arange(n)) / rate
    return chunk


def listing(d: Path) -> list[str]:
    return sorted(p.name for p in d.iterdir())


# --- creation ---------------------------------------------------------------------------------


def test_create_makes_the_folder_and_names_the_files(tmp_path: Path) -> None:
    folder = RunFolder.create(tmp_path / "runs" / "nested", "run-001")
    assert folder.dir == tmp_path / "runs" / "nested" / "run-001" and folder.dir.is_dir()
    assert folder.mcap_path == folder.dir / "run.mcap"
    assert folder.rrd_path == folder.dir / "run.rrd"
    assert listing(folder.dir) == []  # the write probe is gone


def test_out_dir_under_a_regular_file_raises_and_creates_nothing(tmp_path: Path) -> None:
    blocker = tmp_path / "not_a_dir"
    blocker.write_text("I am a file")
    for out_dir in (blocker / "runs", blocker / "a" / "b"):
        with pytest.raises(RecordingError) as err:
            RunFolder.create(out_dir, "run-001")
        assert str(out_dir) in str(err.value)
        assert err.value.path == out_dir
    assert listing(tmp_path) == ["not_a_dir"] and blocker.read_text() == "I am a file"


def test_out_dir_that_is_a_file_raises(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(RecordingError, match=str(blocker)):
        RunFolder.create(blocker, "run-001")
    assert listing(tmp_path) == ["file"]


@pytest.mark.skipif(not Path("/proc/self").exists(), reason="needs Linux /proc")
def test_out_dir_where_no_folder_can_be_made_raises(tmp_path: Path) -> None:
    for out_dir in (Path("/proc"), Path("/proc/scotch_yoke_runs")):
        with pytest.raises(RecordingError) as err:
            RunFolder.create(out_dir, "run-001")
        assert str(out_dir) in str(err.value)
    assert not Path("/proc/scotch_yoke_runs").exists()


def test_existing_run_folder_is_not_reused(tmp_path: Path) -> None:
    first = RunFolder.create(tmp_path, "run-001")
    first.write_text("notes.txt", "first run")
    with pytest.raises(RecordingError, match="exists already"):
        RunFolder.create(tmp_path, "run-001")
    assert first.path("notes.txt").read_text() == "first run"


@pytest.mark.parametrize("name", ["", ".", "..", "a/b", "a\\b"])
def test_run_names_are_plain(tmp_path: Path, name: str) -> None:
    with pytest.raises(ValueError):
        RunFolder.create(tmp_path, name)
    assert listing(tmp_path) == []


# --- small files ------------------------------------------------------------------------------


def test_write_json_and_text_are_atomic_and_complete(tmp_path: Path) -> None:
    folder = RunFolder.create(tmp_path, "run")
    summary = {"max_F01": np.float64(197.392), "series": np.arange(3), "ok": True}
    p = folder.write_json("summary.json", summary)
    assert json.loads(p.read_text()) == {"max_F01": 197.392, "series": [0, 1, 2], "ok": True}
    folder.write_json("summary.json", {"replaced": 1})
    assert json.loads(p.read_text()) == {"replaced": 1}
    folder.write_text("report.md", "# Report\n")
    assert listing(folder.dir) == ["report.md", "summary.json"]  # no .part left
    with pytest.raises(ValueError):
        folder.write_json("bad.json", {"x": float("nan")})  # NaN is not JSON
    assert not folder.path("bad.json").exists() and listing(folder.dir) == ["report.md", "summary.json"]


# --- a run with both recorders ------------------------------------------------------------------


def test_interrupted_run_leaves_both_files_readable(tmp_path: Path) -> None:
    folder = RunFolder.create(tmp_path, "interrupted")
    recs = [McapRecorder(folder.mcap_path), RerunRecorder(folder.rrd_path)]
    rows = 0
    try:
        for r in recs:
            r.open(**OPEN)
        for k in range(10):
            if k == 4:
                raise RuntimeError("simulation diverged")
            chunk = noise_chunk(rows, 50)
            for r in recs:
                r.write(chunk)
            rows += 50
    except RuntimeError as exc:
        for r in recs:
            r.close(complete=False, reason=str(exc))
    assert listing(folder.dir) == ["run.mcap", "run.rrd"]
    with open(folder.mcap_path, "rb") as f:
        reader = make_reader(f)
        status = {m.name: m.metadata for m in reader.iter_metadata()}["run_status"]
        counts = reader.get_summary().statistics.channel_message_counts
    assert status["complete"] == "false" and status["reason"] == "simulation diverged"
    assert status["rows"] == str(rows) == "200"
    assert set(counts.values()) == {rows, 1}  # every channel one message a row, /scene one
    n_tau = sum(c.num_rows for c in rr.chunk.RrdReader(folder.rrd_path).stream()
                if c.entity_path == "/plots/torque/tau" and not c.is_static)
    assert n_tau == rows


# --- disk errors --------------------------------------------------------------------------------


@pytest.fixture
def tiny_fs() -> Iterator[Path]:
    """A 64 kB tmpfs: writes past it fail with ENOSPC."""
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    mnt = Path(tempfile.mkdtemp(prefix="tiny-fs-"))
    res = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mnt)], capture_output=True)
    if res.returncode != 0:
        mnt.rmdir()
        pytest.skip(f"cannot mount a tmpfs here: {res.stderr.decode().strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", str(mnt)], check=False)
        mnt.rmdir()


def test_full_disk_small_file(tiny_fs: Path) -> None:
    folder = RunFolder.create(tiny_fs, "run")
    with pytest.raises(RecordingError) as err:
        folder.write_text("big.txt", "x" * 200_000)
    assert "No space left on device" in str(err.value) and "big.txt" in str(err.value)
    assert listing(folder.dir) == []  # neither big.txt nor big.txt.part


def test_full_disk_mcap(tiny_fs: Path) -> None:
    folder = RunFolder.create(tiny_fs, "run")
    rec = McapRecorder(folder.mcap_path, chunk_size=16 * 1024)
    rec.open(**OPEN)
    with pytest.raises(RecordingError) as err:
        for k in range(100):
            rec.write(noise_chunk(50 * k, 50))
    assert "No space left on device" in str(err.value) and "run.mcap.part" in str(err.value)
    rec.close(complete=False, reason=str(err.value))  # after the error: releases, does not raise
    assert not folder.mcap_path.exists()  # nothing poses as a complete file


def test_full_disk_rrd(tiny_fs: Path) -> None:
    folder = RunFolder.create(tiny_fs, "run")
    rec = RerunRecorder(folder.rrd_path)
    rec.open(**OPEN)
    for k in range(10):
        rec.write(noise_chunk(100 * k, 100))
    with pytest.raises(RecordingError) as err:
        rec.close(complete=True)
    assert "No space left on device" in str(err.value) and "run.rrd.part" in str(err.value)
    assert listing(folder.dir) == []  # no run.rrd, and the useless .part is removed
    rec.close(complete=True)  # idempotent, no second error


_FSIZE_SCRIPT = textwrap.dedent(
    """
    import sys
    from pathlib import Path
    import numpy as np
    from scotch_yoke_sim.recording import McapRecorder, RecordingError, RerunRecorder, RunFolder
    from scotch_yoke_sim.trace import COLUMNS

    def chunk(start, n):
        rng = np.random.default_rng(start)
        c = {col.name: rng.normal(size=(n, *col.shape)) for col in COLUMNS}
        c["t"] = (start + np.arange(n)) / 1000.0
        return c

    geometry, opened = eval(sys.argv[2]), eval(sys.argv[3])
    folder = RunFolder.create(Path(sys.argv[1]), "run")
    errors = []
    try:
        folder.write_text("big.txt", "x" * 300_000)
    except RecordingError as e:
        errors.append(str(e))
    for cls in (McapRecorder, RerunRecorder):
        rec = cls(folder.mcap_path if cls is McapRecorder else folder.rrd_path)
        rec.open(mjcf_xml="<mujoco/>", scenario={}, geometry=geometry, has_controller=True)
        try:
            for k in range(60):
                rec.write(chunk(50 * k, 50))
            rec.close(complete=True)
        except RecordingError as e:
            errors.append(str(e))
            rec.close(complete=False, reason=str(e))
    print("\\n".join(errors))
    """
)


def _limit_file_size() -> None:
    import resource
    import signal

    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # write() then fails with EFBIG instead of killing
    resource.setrlimit(resource.RLIMIT_FSIZE, (100_000, 100_000))


@pytest.mark.skipif(sys.platform == "win32", reason="RLIMIT_FSIZE is POSIX")
def test_file_size_limit_gives_recording_errors_and_no_complete_files(tmp_path: Path) -> None:
    res = subprocess.run(
        [sys.executable, "-c", _FSIZE_SCRIPT, str(tmp_path), repr(GEOMETRY), "None"],
        capture_output=True, text=True, timeout=120, preexec_fn=_limit_file_size,
        cwd=Path(__file__).resolve().parents[2],
    )
    assert res.returncode == 0, res.stderr[-3000:]
    errors = res.stdout.strip().splitlines()
    assert len(errors) == 3, res.stdout
    for e, name in zip(errors, ("big.txt", "run.mcap.part", "run.rrd.part")):
        assert name in e and "File too large" in e, e
    # only the MCAP's .part remains (recoverable with `mcap recover`); nothing under a final name
    assert listing(tmp_path / "run") == ["run.mcap.part"]
