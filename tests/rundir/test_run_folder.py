"""RunFolder: created up front or not at all; files appear under their final names only when whole.

Disk errors are real ones: a full disk is a 64 kB tmpfs (needs root and a
permitted `mount`; skipped otherwise), a file size limit (RLIMIT_FSIZE, EFBIG)
is set in a child process and works for any user.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from support import GEOMETRY, segment_rows
import rerun as rr
from mcap.reader import make_reader

from scotch_yoke_sim.recording import McapRecorder, RecordingError, RerunRecorder, RunFolder
from scotch_yoke_sim.rundir.run_folder import check_path_name
from scotch_yoke_sim.model.trace import COLUMNS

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


HOSTILE_NAMES = [
    "", ".", "..", " ", "\t", "   ", "a/b", "a\\b", "/abs", "../escape", "..\\escape", "a\0b", "line\nbreak",
    "esc\x1b[31m", "del\x7f", "rtl\u202eexe.gpj", "rlm\u200f", "zw\u200bspace", "bom\ufeff", " lead", "trail ",
    "x" * 101,
]


@pytest.mark.parametrize("name", HOSTILE_NAMES, ids=repr)
def test_hostile_names_are_refused_before_anything_is_created(tmp_path: Path, name: str) -> None:
    out = tmp_path / "out"
    with pytest.raises(ValueError, match="run name") as err:
        RunFolder.create(out, name)
    assert repr(name) in str(err.value)  # the message shows the name, escapes visible
    with pytest.raises(ValueError):
        check_path_name(name, "run name")
    assert listing(tmp_path) == []  # not even the output folder


@pytest.mark.parametrize("name", ["run-001", "a.b", "ünïcødé", "名前", "x" * 100, "with space", ".hidden"])
def test_ordinary_names_are_accepted(tmp_path: Path, name: str) -> None:
    check_path_name(name, "run name")
    assert RunFolder.create(tmp_path, name).dir == tmp_path / name


def test_name_check_says_what_and_why() -> None:
    with pytest.raises(ValueError, match=r"scenario name '\.\.' is not allowed"):
        check_path_name("..", "scenario name")
    with pytest.raises(ValueError, match="U\\+202E"):
        check_path_name("a\u202eb", "scenario name")
    with pytest.raises(ValueError, match="101 characters long, more than 100"):
        check_path_name("y" * 101, "scenario name")
    with pytest.raises(ValueError, match="must be a string"):
        check_path_name(None, "scenario name")  # type: ignore[arg-type]


def test_a_symlink_leading_out_of_the_output_folder_is_refused(tmp_path: Path) -> None:
    out, elsewhere = tmp_path / "out", tmp_path / "elsewhere"
    out.mkdir()
    elsewhere.mkdir()
    (out / "link").symlink_to(elsewhere)
    with pytest.raises(ValueError, match="outside"):
        RunFolder.create(out, "link")
    assert listing(elsewhere) == [] and listing(out) == ["link"]
    folder = RunFolder.create(out, "run")
    (folder.dir / "notes.txt").symlink_to(elsewhere / "notes.txt")
    with pytest.raises(ValueError, match="outside"):
        folder.write_text("notes.txt", "x")
    assert listing(elsewhere) == []
    for bad in ("../x.txt", "sub/x.txt", "\u202ex.txt"):
        with pytest.raises(ValueError):
            folder.path(bad)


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


def test_full_disk_rrd(fs_1mb: Path) -> None:
    folder = RunFolder.create(fs_1mb, "run")
    rec = RerunRecorder(folder.rrd_path, batch_rows=100)
    rec.open(**OPEN)
    with pytest.raises(RecordingError) as err:  # raised by a write, not held back until close
        for k in range(100):
            rec.write(noise_chunk(100 * k, 100))
    assert "No space left on device" in str(err.value) and "run.rrd.part/" in str(err.value)
    rec.close(complete=False, reason=str(err.value))  # after the error: releases, does not raise
    assert listing(folder.dir) == ["run.rrd.part"]  # no run.rrd: the segments folder
    rows = segment_rows(folder.dir / "run.rrd.part")  # the unfinished segment removed: each one whole
    assert 0 < rows < 100 * 100 and rows % 100 == 0


def _to_dev_full(part: Path) -> None:
    """Make the next file written at `part` land on /dev/full: every write fails with ENOSPC."""
    part.symlink_to("/dev/full")


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
@pytest.mark.parametrize("cls", [McapRecorder, RerunRecorder])
def test_enospc_on_every_write_is_a_recording_error_not_a_hang(tmp_path: Path, cls) -> None:
    """/dev/full (a real device: write() fails with ENOSPC) behind the recorder's .part (the
    RerunRecorder's: the temporary name of its next segment, once open() has made the folder)."""
    folder = RunFolder.create(tmp_path, "run")
    path = folder.mcap_path if cls is McapRecorder else folder.rrd_path
    if cls is McapRecorder:
        _to_dev_full(folder.dir / (path.name + ".part"))
    rec = cls(path) if cls is McapRecorder else cls(path, batch_rows=1)
    with pytest.raises(RecordingError) as err:
        rec.open(**OPEN)
        if cls is RerunRecorder:
            _to_dev_full(folder.dir / "run.rrd.part" / "000002.rrd.part")
        for k in range(5):
            rec.write(noise_chunk(50 * k, 50))
    assert "No space left on device" in str(err.value) and path.name + ".part" in str(err.value)
    assert "/dev/full" not in _open_files()  # released at once: the run loop closes only opened recorders
    rec.close(complete=False, reason="disk full")  # no second error, no hang
    assert not path.exists()
    if cls is RerunRecorder:  # the segment written at open() stays, whole; the failed one is gone
        assert listing(folder.dir / "run.rrd.part") == ["000001.rrd"]
        assert rr.chunk.RrdReader(folder.dir / "run.rrd.part" / "000001.rrd").store() is not None


def _open_files() -> list[str]:
    fds = Path("/proc/self/fd")
    out = []
    for fd in fds.iterdir():
        try:
            out.append(os.readlink(fd))
        except OSError:
            pass
    return out


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
def test_enospc_small_file_leaves_neither_file_nor_part(tmp_path: Path) -> None:
    folder = RunFolder.create(tmp_path, "run")
    _to_dev_full(folder.dir / "summary.json.part")
    with pytest.raises(RecordingError, match="No space left on device"):
        folder.write_json("summary.json", {"complete": True})
    assert listing(folder.dir) == []


_EACCES_SCRIPT = textwrap.dedent(
    """
    import os, sys
    from pathlib import Path
    import numpy as np
    from scotch_yoke_sim.recording import McapRecorder, RecordingError, RerunRecorder, RunFolder
    from scotch_yoke_sim.model.trace import COLUMNS

    def chunk(start, n):
        rng = np.random.default_rng(start)
        c = {col.name: rng.normal(size=(n, *col.shape)) for col in COLUMNS}
        c["t"] = (start + np.arange(n)) / 1000.0
        return c

    folder = RunFolder.create(Path(sys.argv[1]), "run")
    recs = [McapRecorder(folder.mcap_path), RerunRecorder(folder.rrd_path, batch_rows=50)]
    for r in recs:
        r.open(mjcf_xml="<mujoco/>", scenario={}, geometry=eval(sys.argv[2]), has_controller=True)
    for k in range(4):
        for r in recs:
            r.write(chunk(50 * k, 50))
    os.chmod(folder.dir, 0o555)  # the run folder turns read-only while the run writes
    errors = []
    for r in recs:
        try:
            r.close(complete=True)
        except RecordingError as e:
            errors.append(str(e))
    try:
        folder.write_json("summary.json", {"complete": True})
    except RecordingError as e:
        errors.append(str(e))
    print("\\n".join(errors))
    """
)


# root passes every permission check through CAP_DAC_OVERRIDE: the child runs without it
_NO_DAC = ["setpriv", "--bounding-set=-dac_override,-dac_read_search", "--inh-caps=-dac_override,-dac_read_search"]


_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX permissions")
@pytest.mark.skipif(_ROOT and shutil.which("setpriv") is None,
                    reason="as root, needs util-linux setpriv to drop CAP_DAC_OVERRIDE")
def test_permission_error_while_writing_gives_recording_errors(tmp_path: Path) -> None:
    out = tmp_path / "out"
    cmd = (_NO_DAC if _ROOT else []) + [sys.executable, "-c", _EACCES_SCRIPT, str(out), repr(GEOMETRY)]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=Path(__file__).resolve().parents[2])
    assert res.returncode == 0, res.stderr[-3000:]
    errors = res.stdout.strip().splitlines()
    assert len(errors) == 3, res.stdout
    for e, name in zip(errors, ("run.mcap", "run.rrd", "summary.json")):
        assert name in e and "Permission denied" in e, e
    # the recordings keep their .part names (readable: the RRD's segments folder stays writable,
    # its finished file cannot be made); nothing under a final name
    assert listing(out / "run") == ["run.mcap.part", "run.rrd.part"]
    assert segment_rows(out / "run" / "run.rrd.part") == 200


_FSIZE_SCRIPT = textwrap.dedent(
    """
    import sys
    from pathlib import Path
    import numpy as np
    from scotch_yoke_sim.recording import McapRecorder, RecordingError, RerunRecorder, RunFolder
    from scotch_yoke_sim.model.trace import COLUMNS

    def chunk(start, n):
        rng = np.random.default_rng(start)
        c = {col.name: rng.normal(size=(n, *col.shape)) for col in COLUMNS}
        c["t"] = (start + np.arange(n)) / 1000.0
        return c

    geometry, opened = eval(sys.argv[2]), eval(sys.argv[3])
    folder = RunFolder.create(Path(sys.argv[1]), "run")
    errors = []
    try:
        folder.write_text("big.txt", "x" * 400_000)
    except RecordingError as e:
        errors.append(str(e))
    for cls in (McapRecorder, RerunRecorder):
        rec = McapRecorder(folder.mcap_path) if cls is McapRecorder else RerunRecorder(folder.rrd_path, batch_rows=50)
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
    resource.setrlimit(resource.RLIMIT_FSIZE, (350_000, 350_000))  # an RRD opens with ~270 kB (the static scene, the blueprint)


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
    # the RRD's segments (about 100 kB each) stay under the limit: joining them into run.rrd fails
    for e, name in zip(errors, ("big.txt", "run.mcap.part", "run.rrd.finished.part")):
        assert name in e and "File too large" in e, e
    # the .part files remain (the MCAP repairable with `scotch-yoke recover`); nothing under a final name
    assert listing(tmp_path / "run") == ["run.mcap.part", "run.rrd.part"]
    assert segment_rows(tmp_path / "run" / "run.rrd.part") == 60 * 50  # every row written, in whole segments


@pytest.mark.parametrize("at", ["out", "run"])
@pytest.mark.parametrize("kind", ["dangling link", "link to a file", "file"])
def test_a_hostile_path_where_a_run_folder_goes_is_a_recording_error_naming_it(tmp_path: Path, at, kind) -> None:
    """RunFolder.create and .own: a dangling link, a link to a file or a file where the output
    folder or the run folder goes: a RecordingError naming the path and what is there, nothing made."""
    out = tmp_path / "out"
    if at == "run":
        out.mkdir()
    where = out if at == "out" else out / "run"
    if kind == "dangling link":
        where.symlink_to(where.parent / "gone")  # inside `out`: not a link leading out (a ValueError)
    elif kind == "link to a file":
        (where.parent / "plain.txt").write_text("x")
        where.symlink_to(where.parent / "plain.txt")
    else:
        where.write_text("x")
    words = {"dangling link": "is a symbolic link to .*, which does not exist",
             "link to a file": "is a symbolic link to the file", "file": "is a file, not a folder"}[kind]
    before = sorted(str(p) for p in tmp_path.rglob("*"))
    with pytest.raises(RecordingError, match=f"{where} {words}"):
        RunFolder.create(out, "run")
    if at == "out":
        with pytest.raises(RecordingError, match=f"cannot use the output folder {out}: {out} {words}"):
            RunFolder.own(out, "run")
    assert sorted(str(p) for p in tmp_path.rglob("*")) == before
