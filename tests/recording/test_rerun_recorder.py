"""RerunRecorder: written with synthetic closed-form motion, read back with Rerun's own reader.

Reading uses `rerun.chunk.RrdReader` (the chunks as stored, as Arrow record
batches) and the `rerun rrd verify` CLI. The data is the same
closed-form balanced motion as in test_mcap_recorder.py (copied, as the test
modules do not import each other): phi = w t, s = l sin phi, |F01| = 197.39 N...
Also here: the size per simulated second of both files (MCAP + RRD).
"""

from __future__ import annotations

import re

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import rerun as rr

from scotch_yoke_sim.recording import DEFAULT_RECORD_RATE_HZ, McapRecorder, RecordingError, RerunRecorder, RunFolder
from scotch_yoke_sim.recording.rerun_layout import GREY, RED
from scotch_yoke_sim.model.trace import SPRING_NAMES, Trace, in_plane
from support import GEOMETRY, MJCF, SCENARIO, L, Rrd, constant_speed_trace, segment_rows
from support import record as support_record

def record(path: Path, tr: Trace, **kwargs) -> int:
    options = {k: kwargs.pop(k) for k in list(kwargs) if k not in ("chunk", "controller", "stop_after", "reason")}
    return support_record(RerunRecorder(path, **options), tr, **kwargs)


@pytest.fixture(scope="module")
def controlled(tmp_path_factory: pytest.TempPathFactory) -> tuple[Trace, Rrd, Path]:
    path = tmp_path_factory.mktemp("rrd") / "run.rrd"
    tr = constant_speed_trace(2.0, 500.0, controller=True)
    record(path, tr, chunk=97, controller=True, batch_rows=300)
    return tr, Rrd(path), path


def test_time_series_read_back_on_sim_time(controlled) -> None:
    tr, rrd, path = controlled
    assert path.exists() and not path.with_name("run.rrd.part").exists()
    assert [r.application_id for r in rrd.recordings] == ["scotch_yoke_sim"]
    ns = np.rint(tr["t"] * 1e9).astype(np.int64)
    expected = {
        "plots/torque/tau": tr["tau"],
        "plots/speed/dphi": tr["dphi"],
        "plots/speed/dphi_ref": tr["dphi_ref"],
        "plots/speed/dphi_hat": tr["dphi_hat"],
        "plots/reactions/F01": in_plane(tr["F01"]),
        "plots/reactions/F21": in_plane(tr["F21"]),
        "plots/reactions/F23": in_plane(tr["F23"]),
        "plots/reactions/F03": in_plane(tr["F03"]),
        "plots/rail_moment/M03": tr["M03"],
        "plots/friction/fric_O": tr["fric_O"],
        "plots/friction/fric_A": tr["fric_A"],
        "plots/friction/fric_total": tr["fric_total"],
        "plots/prismatic_friction/fric_rail": tr["fric_rail"],
        "plots/friction/D_hat": tr["D_hat"],
        "plots/control/u": tr["u"],
        "plots/control/d_hat": tr["d_hat"],
        "plots/stroke/s": tr["s"],
        "plots/tracking/phi_error": tr["phi"] - tr["phi_ref"],
        "plots/tracking/observer_error": tr["phi_hat"] - tr["phi"],
    }
    for k, name in enumerate(SPRING_NAMES):
        expected[f"plots/springs/force/{name}"] = tr["spring_force"][:, k]
        expected[f"plots/springs/length/{name}"] = tr["spring_length"][:, k]
    for entity, values in expected.items():
        key = "/" + entity
        assert key in rrd.rows, entity
        np.testing.assert_array_equal(rrd.times(key), ns, err_msg=entity)
        np.testing.assert_array_equal(rrd.scalars(key), values, err_msg=entity)
        assert rrd.static[key]["SeriesLines:names"][0], entity
    assert rrd.scalars("/plots/reactions/F01").max() == in_plane(tr["F01"]).max()
    assert rrd.scalars("/plots/reactions/F01").max() == pytest.approx(197.392, abs=1e-3)


def test_static_geometry_is_logged_once(controlled) -> None:
    _, rrd, _ = controlled
    for entity, comp in (
        ("/mechanism/frame/rails", "Boxes3D:half_sizes"),
        ("/mechanism/frame/O", "Points3D:positions"),
        ("/mechanism/frame/spring_anchors", "Points3D:positions"),
        ("/mechanism/crank/arm", "Boxes3D:half_sizes"),
        ("/mechanism/crank/pin", "Points3D:positions"),
        ("/mechanism/block/body", "Boxes3D:half_sizes"),
        ("/mechanism/yoke/frame", "Boxes3D:half_sizes"),
        ("/mechanism/yoke/spring_anchors", "Points3D:positions"),
        ("/run/scenario", "TextDocument:text"),
        ("/run/model", "TextDocument:text"),
    ):
        assert comp in rrd.static[entity], entity
        assert entity not in rrd.rows, entity
    np.testing.assert_allclose(rrd.static["/mechanism/crank/pin"]["Points3D:positions"][0], [[L, 0, 0]])
    np.testing.assert_allclose(rrd.static["/mechanism/block/body"]["Boxes3D:half_sizes"][0][0][:2], [0.02, 0.015])
    np.testing.assert_allclose(
        rrd.static["/mechanism/frame/spring_anchors"]["Points3D:positions"][0], GEOMETRY["spring_frame_anchors"]
    )
    assert rrd.static["/run/model"]["TextDocument:text"][0] == [MJCF]


def test_mechanism_animation_is_decimated_to_100_hz(controlled) -> None:
    tr, rrd, _ = controlled
    keep = np.arange(0, tr.n, 5)  # 500 Hz rows -> one pose each 10 ms
    ns = np.rint(tr["t"][keep] * 1e9).astype(np.int64)
    for entity in ("/mechanism/crank", "/mechanism/block", "/mechanism/yoke", "/mechanism/springs",
                   "/mechanism/forces/F01"):
        np.testing.assert_array_equal(rrd.times(entity), ns, err_msg=entity)
    phi = tr["phi"][keep]
    quat = np.array([q[0] for q in rrd.component("/mechanism/crank", "Transform3D:quaternion")])
    np.testing.assert_allclose(quat[:, 2], np.sin(phi / 2), atol=1e-6)
    np.testing.assert_allclose(quat[:, 3], np.cos(phi / 2), atol=1e-6)
    yoke = np.array([p[0] for p in rrd.component("/mechanism/yoke", "Transform3D:translation")])
    np.testing.assert_allclose(yoke[:, 1], tr["s"][keep], atol=1e-7)
    block = np.array([p[0] for p in rrd.component("/mechanism/block", "Transform3D:translation")])
    np.testing.assert_allclose(block[:, 0], tr["block_x"][keep], atol=1e-7)
    arrows = np.array([v[0] for v in rrd.component("/mechanism/forces/F01", "Arrows3D:vectors")])
    np.testing.assert_allclose(arrows[:, :2], tr["F01"][keep, :2] * L / 400.0, rtol=1e-6, atol=1e-7)


def test_springs_are_coloured_by_force(controlled) -> None:
    tr, rrd, _ = controlled
    strips = rrd.component("/mechanism/springs", "LineStrips3D:strips")
    colours = rrd.component("/mechanism/springs", "LineStrips3D:colors")
    assert all(len(s) == 4 for s in strips) and all(len(c) == 4 for c in colours)
    keep = np.arange(0, tr.n, 5)
    i_top = int(np.argmax(tr["s"][keep]))  # s = l: upper springs fully compressed
    rgba = lambda u: ((u >> 24) & 255, (u >> 16) & 255, (u >> 8) & 255)  # noqa: E731
    upper, lower = rgba(colours[i_top][0]), rgba(colours[i_top][2])
    np.testing.assert_allclose(upper, RED, atol=3)
    np.testing.assert_allclose(lower, GREY, atol=0.5)
    # line from the frame anchor to the yoke anchor moved by s
    s = tr["s"][keep][i_top]
    np.testing.assert_allclose(strips[i_top][0], [GEOMETRY["spring_frame_anchors"][0],
                                                  np.add(GEOMETRY["spring_yoke_anchors"][0], [0, s, 0])], atol=1e-7)


def test_blueprint_lays_out_the_papers_figures(controlled) -> None:
    _, rrd, _ = controlled
    assert rrd.blueprints
    assert {
        "Mechanism",
        "Input torque τ [N m] (Fig. 2, 7)",
        "Reactions, in-plane |F| [N] (Fig. 6)",
        "Crank speed φ' [rad/s] (Fig. 8)",
        "Control torque τ and disturbance estimate D̂ [N m] (Fig. 9)",  # the paper's u and d, in N m here
        "Controller's u and d̂ [rad/s²] (on the unit inertia)",
        "Run events",
    } <= rrd.view_names
    plots = rrd.view_names - {"Mechanism", "Run events"}
    assert all(re.search(r"\[[^]]+\]", name) for name in plots), plots  # every panel names its unit


def test_complete_run_logs_its_status(controlled) -> None:
    _, rrd, _ = controlled
    [(t, entry)] = rrd.rows["/events"]
    assert t == 2_000_000_000
    assert entry["TextLog:text"][0].startswith("run complete: 1001 rows")
    assert entry["TextLog:level"] == ["INFO"]


def test_without_controller_no_controller_series_nor_figure(tmp_path: Path) -> None:
    tr = constant_speed_trace(0.5, 200.0, controller=False)
    path = tmp_path / "run.rrd"
    record(path, tr, chunk=1, controller=False)
    rrd = Rrd(path)
    assert not [e for e in rrd.rows if e.startswith(("/plots/control", "/plots/tracking"))]
    assert "/plots/speed/dphi_ref" not in rrd.rows and "/plots/friction/D_hat" not in rrd.rows
    assert "Control u and disturbance d̂ (Fig. 9)" not in rrd.view_names
    assert len(rrd.scalars("/plots/torque/tau")) == tr.n


def test_interrupted_run_is_readable_and_says_why(tmp_path: Path) -> None:
    tr = constant_speed_trace(2.0, 500.0, controller=True)
    path = tmp_path / "run.rrd"
    rows = record(path, tr, chunk=100, controller=True, stop_after=3, reason="diverged: |dphi| > 1e3")
    rrd = Rrd(path)
    np.testing.assert_array_equal(rrd.scalars("/plots/reactions/F01"), in_plane(tr["F01"][:rows]))
    [(t, entry)] = rrd.rows["/events"]
    assert t == round(tr["t"][rows - 1] * 1e9)
    assert "interrupted" in entry["TextLog:text"][0] and "diverged: |dphi| > 1e3" in entry["TextLog:text"][0]
    assert entry["TextLog:level"] == ["WARN"]


def test_pose_decimation_does_not_depend_on_chunk_boundaries(tmp_path: Path) -> None:
    tr = constant_speed_trace(0.5, 1000.0, controller=False)
    record(tmp_path / "a.rrd", tr, chunk=1, controller=False)
    record(tmp_path / "b.rrd", tr, chunk=333, controller=False)
    a, b = Rrd(tmp_path / "a.rrd"), Rrd(tmp_path / "b.rrd")
    assert len(a.times("/mechanism/crank")) == 51  # 0.5 s at 100 Hz, both ends
    np.testing.assert_array_equal(a.times("/mechanism/crank"), b.times("/mechanism/crank"))
    np.testing.assert_array_equal(a.scalars("/plots/reactions/F01"), b.scalars("/plots/reactions/F01"))


def test_two_recorders_in_one_process_keep_their_own_data(tmp_path: Path) -> None:
    slow = constant_speed_trace(0.2, 100.0, controller=False)
    fast = constant_speed_trace(0.3, 100.0, controller=False)
    fast.buffers["tau"][:] = 7.0
    ra, rb = RerunRecorder(tmp_path / "a.rrd"), RerunRecorder(tmp_path / "b.rrd")
    for r in (ra, rb):
        r.open(mjcf_xml=MJCF, scenario=SCENARIO, geometry=GEOMETRY, has_controller=False)
    ra.write(slow.columns())
    rb.write(fast.columns())
    rb.close(complete=True)
    ra.close(complete=True)
    a, b = Rrd(tmp_path / "a.rrd"), Rrd(tmp_path / "b.rrd")
    assert a.recordings[0].recording_id != b.recordings[0].recording_id
    np.testing.assert_array_equal(a.scalars("/plots/torque/tau"), slow["tau"])
    np.testing.assert_array_equal(b.scalars("/plots/torque/tau"), fast["tau"])


def _rerun_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rerun_cli", *args], capture_output=True, text=True, timeout=120)


def _verified(path: Path) -> bool:
    """`rerun rrd verify` passes `path` (`python -m rerun_cli` exits 0 even when verification
    fails, so stderr is checked too)."""
    res = _rerun_cli("rrd", "verify", str(path))
    return res.returncode == 0 and "verified without error" in res.stderr


def test_a_closed_file_is_a_finished_rerun_file(controlled, tmp_path: Path) -> None:
    """close() leaves a finished RRD (the segments joined and compacted by `rerun rrd optimize`,
    with its footer): `rerun rrd verify` passes it as it is, `RrdReader(...).store()` (which needs
    the footer's manifest) reads it, with every row of the run and the blueprint; the segments
    folder and the temporary finished file are gone."""
    tr, _, path = controlled
    assert not path.with_name("run.rrd.part").exists() and not list(path.parent.glob("*.finished.part"))
    assert _verified(path), _rerun_cli("rrd", "verify", str(path)).stderr[-2000:]
    reader = rr.chunk.RrdReader(path)
    reader.store()  # the footer's manifest is there
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1
    chunks = list(reader.stream())
    tau = [c for c in chunks if c.entity_path == "/plots/torque/tau" and not c.is_static]
    assert sum(c.num_rows for c in tau) == tr.n
    assert len(tau) == 1  # compacted: the run's batches of 300 rows are one chunk again
    rrd = Rrd(path)
    np.testing.assert_array_equal(rrd.scalars("/plots/reactions/F01"), in_plane(tr["F01"]))
    assert "Reactions, in-plane |F| [N] (Fig. 6)" in rrd.view_names


def test_the_file_streams_to_disk_as_the_run_goes(tmp_path: Path) -> None:
    """After every batch a new whole segment is on disk in run.rrd.part/, and the segments hold
    every row sent so far, each read by Rerun's reader as a finished file, without close():
    nothing of the recording is held back in memory beyond one batch."""
    tr = constant_speed_trace(2.0, 200.0, controller=True)
    path = tmp_path / "run.rrd"
    rec = RerunRecorder(path, batch_rows=100)
    rec.open(mjcf_xml=MJCF, scenario=SCENARIO, geometry=GEOMETRY, has_controller=True)
    folder = tmp_path / "run.rrd.part"
    assert [p.name for p in folder.iterdir()] == ["000001.rrd"]
    assert Rrd(folder / "000001.rrd").static["/mechanism/frame/rails"]  # the static scene is there at once
    for k, start in enumerate(range(0, 400, 50)):
        rec.write(tr.columns(start, start + 50))
        rows = start + 50
        segments = sorted(p.name for p in folder.iterdir())
        assert segments == [f"{i:06d}.rrd" for i in range(1, 2 + (k + 1) // 2)], segments  # one per batch of 100 rows
        if k % 2 == 1:
            assert segment_rows(folder) == rows
            rrd = Rrd(folder / segments[-1])  # the batch just sent
            np.testing.assert_array_equal(rrd.scalars("/plots/torque/tau"), tr["tau"][rows - 100:rows])
            np.testing.assert_array_equal(rrd.times("/plots/speed/dphi"), np.rint(tr["t"][rows - 100:rows] * 1e9))
    rec.close(complete=True)
    assert not folder.exists() and len(Rrd(path).scalars("/plots/torque/tau")) == 400
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.rrd"]


def test_a_long_run_of_many_segments_is_joined(tmp_path: Path) -> None:
    """150 batches (a 5 minute run at the default batch of 2 s): 152 segments with open() and
    close(); joined into one finished file that verifies and has every row, in order."""
    tr = constant_speed_trace(1.5, 200.0, controller=False)
    path = tmp_path / "run.rrd"
    rec = RerunRecorder(path, batch_rows=2)
    rec.open(mjcf_xml=MJCF, scenario=SCENARIO, geometry=GEOMETRY, has_controller=False)
    for start in range(0, 300, 2):
        rec.write(tr.columns(start, start + 2))
    assert len(list((tmp_path / "run.rrd.part").iterdir())) == 151
    rec.close(complete=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.rrd"]
    assert _verified(path)
    rr.chunk.RrdReader(path).store()
    rrd = Rrd(path)
    np.testing.assert_array_equal(rrd.times("/plots/torque/tau"), np.rint(tr["t"][:300] * 1e9))
    np.testing.assert_array_equal(rrd.scalars("/plots/speed/dphi"), tr["dphi"][:300])


def test_segments_of_another_recording_are_never_joined(tmp_path: Path) -> None:
    """A segments folder already at the path (left by a killed recording) is refused at open()."""
    (tmp_path / "run.rrd.part").mkdir()
    rec = RerunRecorder(tmp_path / "run.rrd")
    with pytest.raises(RecordingError, match="cannot create .*run.rrd.part: File exists"):
        rec.open(mjcf_xml=MJCF, scenario=SCENARIO, geometry=GEOMETRY, has_controller=False)
    rec.close(complete=False)  # nothing to release, no second error
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.rrd.part"]


def test_close_is_idempotent(tmp_path: Path) -> None:
    tr = constant_speed_trace(0.1, 100.0, controller=False)
    rec = RerunRecorder(tmp_path / "run.rrd")
    rec.open(mjcf_xml=MJCF, scenario=SCENARIO, geometry=GEOMETRY, has_controller=False)
    rec.write(tr.columns())
    rec.close(complete=True)
    size = (tmp_path / "run.rrd").stat().st_size
    rec.close(complete=False, reason="again")
    assert (tmp_path / "run.rrd").stat().st_size == size
    with pytest.raises(RuntimeError):
        rec.write(tr.columns())


def _record_both(folder: RunFolder, tr: Trace) -> tuple[int, int]:
    recs = [McapRecorder(folder.mcap_path), RerunRecorder(folder.rrd_path)]
    for r in recs:
        r.open(mjcf_xml=MJCF, scenario=SCENARIO, geometry=GEOMETRY, has_controller=True)
    for start in range(0, tr.n, 500):
        for r in recs:
            r.write(tr.columns(start, start + 500))
    for r in recs:
        r.close(complete=True)
    return folder.mcap_path.stat().st_size, folder.rrd_path.stat().st_size


def test_bytes_per_simulated_second(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """Sizes of MCAP + RRD (controller run: every channel) at 1000 Hz and at the default rate."""
    lines = []
    for rate, duration in ((1000.0, 5.0), (DEFAULT_RECORD_RATE_HZ, 20.0)):
        tr = constant_speed_trace(duration, rate, controller=True)
        mcap, rrd = _record_both(RunFolder.create(tmp_path, f"r{int(rate)}"), tr)
        lines.append(
            f"recording at {rate:g} Hz: MCAP {mcap / duration / 1e3:.1f} kB/s + RRD {rrd / duration / 1e3:.1f} kB/s"
            f" = {(mcap + rrd) / duration / 1e3:.1f} kB per simulated s; a 20 s run: {(mcap + rrd) * 20 / duration / 1e6:.2f} MB"
        )
        if rate == DEFAULT_RECORD_RATE_HZ:
            assert mcap + rrd < 5e6, lines[-1]  # "a few MB at most" for a 20 s run
    with capsys.disabled():
        print("\n" + "\n".join(lines))


_MEMORY_SCRIPT = """
import sys
import numpy as np
sys.path.insert(0, "tests")
from support import GEOMETRY, MJCF, SCENARIO, constant_speed_trace
from scotch_yoke_sim.recording import RerunRecorder

def rss_mb():
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmRSS")) / 1024

tr = constant_speed_trace(10.0, 200.0, controller=True)
rec = RerunRecorder(sys.argv[1])
rec.open(mjcf_xml=MJCF, scenario=SCENARIO, geometry=GEOMETRY, has_controller=True)
for k in range(400):  # 200 s of simulated time in the run loop's 0.5 s writes of 100 rows
    chunk = tr.columns((k % 20) * 100, (k % 20) * 100 + 100)
    chunk["t"] = chunk["t"] + 10.0 * (k // 20)
    rec.write(chunk)
    if k == 49:
        start = rss_mb()
end = rss_mb()
rec.close(complete=True)
print(start, end)
"""


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads VmRSS from /proc")
def test_memory_stays_bounded_while_the_file_grows(tmp_path: Path) -> None:
    """350 writes (175 s simulated, about 25 MB on disk) add no more than a few MB of resident
    memory: the recording is on disk, not in the process."""
    path = tmp_path / "run.rrd"
    res = subprocess.run([sys.executable, "-c", _MEMORY_SCRIPT, str(path)], capture_output=True, text=True,
                         timeout=600, cwd=Path(__file__).resolve().parents[2])
    assert res.returncode == 0, res.stderr[-3000:]
    start, end = map(float, res.stdout.split())
    size_mb = path.stat().st_size / 1e6
    assert size_mb > 20, size_mb
    assert end - start < 8.0, f"resident memory grew by {end - start:.1f} MB while the file grew to {size_mb:.1f} MB"


RECORDED_WITH = Path(__file__).parent / "data"
"""Runs recorded with earlier supported Rerun releases (data/README.md)."""


def _minor(version: str) -> tuple[int, int]:
    major, minor = version.split(".")[:2]
    return int(major), int(minor)


@pytest.mark.parametrize("folder", sorted(RECORDED_WITH.glob("rerun-*")), ids=lambda p: p.name)
def test_a_run_recorded_with_an_earlier_supported_rerun_reads_here(folder: Path, controlled) -> None:
    """A user's recordings outlive an upgrade of Rerun within the supported range (0.46 to 0.47):
    the file `rerun rrd verify` passes, Rerun's reader finds every entity and view that this
    release's recorder writes, and its torque equals the one in the same run's MCAP."""
    written_with = folder.name.removeprefix("rerun-")
    if _minor(written_with) > _minor(rr.__version__):
        pytest.skip(f"recorded with Rerun {written_with}, newer than the {rr.__version__} installed here")
    path = folder / "run.rrd"
    assert _verified(path), _rerun_cli("rrd", "verify", str(path)).stderr[-2000:]
    old = Rrd(path)
    assert old.finished and [r.application_id for r in old.recordings] == ["scotch_yoke_sim"]
    _, now, _ = controlled  # what the installed Rerun gets from this release's recorder
    assert set(now.rows) <= set(old.rows) | {"/events"}, sorted(set(now.rows) - set(old.rows))
    assert now.view_names == old.view_names
    from scotch_yoke_sim.recording.mcap_reader import read_columns

    mcap = read_columns(folder / "run.mcap")
    np.testing.assert_array_equal(old.times("/plots/torque/tau"), np.rint(mcap["t"] * 1e9).astype(np.int64))
    np.testing.assert_array_equal(old.scalars("/plots/torque/tau"), mcap["tau"])
    assert len(mcap["t"]) == 4  # 0.02 s at the default 200 Hz: t = 0, 5, 10, 15 ms
