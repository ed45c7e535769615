"""McapRecorder: written with synthetic closed-form motion, read back with the real mcap reader.

The data: the balanced mechanism at constant speed w = 10 pi (REFERENCE.md):
phi = w t, s = l sin phi, |F01| = (m1 l/2 + m2 l) w^2 = 197.39 N rotating with
the crank, |F21| = m2 l w^2 = 49.35 N, springs of total stiffness k = m3 w^2 per
pair, compression only; a decaying observer error and a growing disturbance
estimate for the controller columns.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from scotch_yoke_sim.recording import McapRecorder, RecordingError
from scotch_yoke_sim.model.trace import SPRING_NAMES, Trace, in_plane
from support import EXPECTED_TOPICS, GEOMETRY, MJCF, SCENARIO, K, L, constant_speed_trace, read_mcap
from support import record as support_record

def record(path: Path, tr: Trace, **kwargs) -> int:
    return support_record(McapRecorder(path), tr, **kwargs)


@pytest.fixture(scope="module")
def controlled(tmp_path_factory: pytest.TempPathFactory) -> tuple[Trace, dict, Path]:
    path = tmp_path_factory.mktemp("mcap") / "run.mcap"
    tr = constant_speed_trace(2.0, 500.0, controller=True)
    record(path, tr, chunk=97, controller=True)  # chunks that do not divide the run
    return tr, read_mcap(path), path


def test_every_channel_has_its_schema_and_one_message_per_row(controlled) -> None:
    tr, got, path = controlled
    summary = got["summary"]
    topics = {ch.topic: ch for ch in summary.channels.values()}
    assert set(topics) == EXPECTED_TOPICS | {"/controller"}
    expected_schema = {
        "/joint_states": "foxglove.JointStates",
        "/actuator": "scotch_yoke.v1.ActuatorTorque",
        "/reactions": "scotch_yoke.v1.Reactions",
        "/springs": "scotch_yoke.v1.Springs",
        "/friction": "scotch_yoke.v1.Friction",
        "/controller": "scotch_yoke.v1.Controller",
        "/tf": "foxglove.FrameTransforms",
        "/scene": "foxglove.SceneUpdate",
    }
    counts = summary.statistics.channel_message_counts
    for topic, ch in topics.items():
        schema = summary.schemas[ch.schema_id]
        assert schema.name == expected_schema[topic]
        assert schema.encoding == "protobuf" and ch.message_encoding == "protobuf"
        assert len(schema.data) > 0
        units = json.loads(ch.metadata["units"])
        assert units and ch.metadata["doc"]
        n_expected = 1 if topic == "/scene" else tr.n
        assert counts[ch.id] == n_expected == len(got["messages"][topic]), topic
    assert json.loads(topics["/reactions"].metadata["units"])["rail.moment_z"] == "N m"
    assert {ci.compression for ci in summary.chunk_indexes} == {"zstd"}
    assert path.exists() and not path.with_name("run.mcap.part").exists()


def test_timestamps_are_simulation_time_in_ns_and_monotone(controlled) -> None:
    tr, got, _ = controlled
    want = np.rint(tr["t"] * 1e9).astype(np.int64)
    for topic, msgs in got["messages"].items():
        log = np.array([m[0] for m in msgs], dtype=np.int64)
        pub = np.array([m[1] for m in msgs], dtype=np.int64)
        assert np.array_equal(log, pub), topic
        if topic == "/scene":
            assert log.tolist() == [0]
            continue
        assert np.all(np.diff(log) > 0), topic
        assert np.array_equal(log, want), topic


def test_values_read_back_equal_the_written_arrays(controlled) -> None:
    tr, got, _ = controlled
    m = got["messages"]
    reac = [d for _, _, d in m["/reactions"]]
    for field, col in (("O", "F01"), ("A", "F21"), ("slot", "F23"), ("rail", "F03")):
        vec = np.array([[getattr(r, field).fx, getattr(r, field).fy, getattr(r, field).fz] for r in reac])
        mag = np.array([getattr(r, field).magnitude_xy for r in reac])
        np.testing.assert_array_equal(vec, tr[col])
        np.testing.assert_array_equal(mag, in_plane(tr[col]))
    max_f01 = max(r.O.magnitude_xy for r in reac)
    assert max_f01 == in_plane(tr["F01"]).max()
    assert max_f01 == pytest.approx(197.392, abs=1e-3)
    np.testing.assert_array_equal([r.rail.moment_z for r in reac], tr["M03"])

    js = [d for _, _, d in m["/joint_states"]]
    assert [j.name for j in js[0].joints] == ["O", "rail", "slot"]
    np.testing.assert_array_equal([j.joints[0].position for j in js], tr["phi"])
    np.testing.assert_array_equal([j.joints[0].velocity for j in js], tr["dphi"])
    np.testing.assert_array_equal([j.joints[0].effort for j in js], tr["tau"])
    np.testing.assert_array_equal([j.joints[1].position for j in js], tr["s"])
    np.testing.assert_array_equal([j.joints[1].velocity for j in js], tr["ds"])
    np.testing.assert_array_equal([j.joints[2].position for j in js], tr["block_x"])
    np.testing.assert_array_equal([d.tau for _, _, d in m["/actuator"]], tr["tau"])

    springs = [d for _, _, d in m["/springs"]]
    for k, name in enumerate(SPRING_NAMES):
        np.testing.assert_array_equal([getattr(s, name).length for s in springs], tr["spring_length"][:, k])
        np.testing.assert_array_equal([getattr(s, name).force for s in springs], tr["spring_force"][:, k])
    assert max(s.upper_left.force for s in springs) == pytest.approx(K / 2 * L, rel=1e-4)

    fric = [d for _, _, d in m["/friction"]]
    np.testing.assert_array_equal([f.fric_O for f in fric], tr["fric_O"])
    np.testing.assert_array_equal([f.fric_A for f in fric], tr["fric_A"])
    np.testing.assert_array_equal([f.fric_total for f in fric], tr["fric_total"])
    np.testing.assert_array_equal([f.fric_slot for f in fric], tr["fric_slot"])

    ctrl = [d for _, _, d in m["/controller"]]
    np.testing.assert_array_equal([c.reference.phi_ref for c in ctrl], tr["phi_ref"])
    np.testing.assert_array_equal([c.reference.dphi_ref for c in ctrl], tr["dphi_ref"])
    np.testing.assert_array_equal([c.observer.phi_hat for c in ctrl], tr["phi_hat"])
    np.testing.assert_array_equal([c.observer.dphi_hat for c in ctrl], tr["dphi_hat"])
    np.testing.assert_array_equal([c.observer.d_hat for c in ctrl], tr["d_hat"])
    np.testing.assert_array_equal([c.observer.D_hat_torque for c in ctrl], tr["D_hat"])
    np.testing.assert_array_equal([c.command.u for c in ctrl], tr["u"])


def test_frame_transforms_follow_the_mechanism(controlled) -> None:
    tr, got, _ = controlled
    tfs = [d for _, _, d in got["messages"]["/tf"]]
    assert [(f.parent_frame_id, f.child_frame_id) for f in tfs[0].transforms] == [
        ("world", "crank"), ("world", "block"), ("world", "yoke")
    ]
    angle = np.array([2 * math.atan2(f.transforms[0].rotation.z, f.transforms[0].rotation.w) for f in tfs])
    wrapped = np.angle(np.exp(1j * tr["phi"]))
    np.testing.assert_allclose(np.angle(np.exp(1j * (angle - wrapped))), 0.0, atol=1e-12)
    np.testing.assert_array_equal([f.transforms[1].translation.x for f in tfs], tr["block_x"])
    np.testing.assert_array_equal([f.transforms[2].translation.y for f in tfs], tr["s"])
    scene = got["messages"]["/scene"][0][2]
    assert {e.frame_id for e in scene.entities} == {"world", "crank", "block", "yoke"}
    assert all(e.frame_locked for e in scene.entities)


def test_attachments_and_metadata(controlled) -> None:
    _, got, _ = controlled
    assert got["attachments"]["model.xml"].data.decode() == MJCF
    assert got["attachments"]["model.xml"].media_type == "application/xml"
    assert json.loads(got["attachments"]["scenario.json"].data) == SCENARIO
    meta = got["metadata"]
    assert json.loads(meta["scenario"]["json"]) == SCENARIO
    assert meta["run"]["has_controller"] == "true"
    assert json.loads(meta["run"]["geometry"]) == GEOMETRY
    assert meta["run_status"]["complete"] == "true"
    assert meta["run_status"]["rows"] == "1001"
    assert float(meta["run_status"]["t_end_s"]) == pytest.approx(2.0)


def test_the_file_is_written_by_foxglove_sdk_and_says_so(controlled) -> None:
    """The header names the writer library (the application is in the `run` metadata), and
    what the writer adds is consistent: sequence numbers 1..n per channel, statistics that
    count every message, one chunk index per chunk."""
    tr, got, path = controlled
    with open(path, "rb") as f:
        header = make_reader(f).get_header()
    assert header.library.startswith("foxglove-sdk-python/") and header.profile == ""
    assert got["metadata"]["run"]["application"] == "scotch_yoke_sim"
    summary = got["summary"]
    assert summary.statistics.message_count == 7 * tr.n + 1  # 7 channels a row (/controller too), and /scene
    assert summary.statistics.chunk_count == len(summary.chunk_indexes) > 1
    with open(path, "rb") as f:
        seqs: dict[int, list[int]] = defaultdict(list)
        for _, channel, message in make_reader(f).iter_messages(log_time_order=False):
            seqs[channel.id].append(message.sequence)
    assert all(s == list(range(1, len(s) + 1)) for s in seqs.values())


def test_without_controller_there_is_no_controller_channel(tmp_path: Path) -> None:
    tr = constant_speed_trace(0.5, 200.0, controller=False)
    assert np.isnan(tr["u"]).all()
    path = tmp_path / "run.mcap"
    record(path, tr, chunk=1, controller=False)  # one row a chunk: the channel set does not depend on it
    got = read_mcap(path)
    assert {ch.topic for ch in got["summary"].channels.values()} == EXPECTED_TOPICS
    assert got["metadata"]["run"]["has_controller"] == "false"
    assert len(got["messages"]["/reactions"]) == tr.n


def test_interrupted_run_is_readable_with_the_rows_so_far(tmp_path: Path) -> None:
    tr = constant_speed_trace(2.0, 500.0, controller=True)
    path = tmp_path / "run.mcap"
    rows = record(path, tr, chunk=100, controller=True, stop_after=3, reason="diverged: |dphi| > 1e3")
    assert rows == 300
    got = read_mcap(path)
    status = got["metadata"]["run_status"]
    assert status == {"complete": "false", "reason": "diverged: |dphi| > 1e3", "verdict": "", "rows": "300",
                      "t_end_s": repr(299 / 500.0)}
    for topic, msgs in got["messages"].items():
        assert len(msgs) == (1 if topic == "/scene" else rows), topic
    np.testing.assert_array_equal([d.O.fx for _, _, d in got["messages"]["/reactions"]], tr["F01"][:rows, 0])


def test_close_is_idempotent_and_write_after_close_is_refused(tmp_path: Path) -> None:
    tr = constant_speed_trace(0.1, 100.0, controller=False)
    rec = McapRecorder(tmp_path / "run.mcap")
    rec.open(mjcf_xml=MJCF, scenario=SCENARIO, geometry=GEOMETRY, has_controller=False)
    rec.write(tr.columns())
    rec.close(complete=True)
    rec.close(complete=False, reason="again")  # no effect
    assert read_mcap(tmp_path / "run.mcap")["metadata"]["run_status"]["complete"] == "true"
    with pytest.raises(RuntimeError):
        rec.write(tr.columns())


def test_bad_chunks_are_refused(tmp_path: Path) -> None:
    tr = constant_speed_trace(0.1, 100.0, controller=False)
    rec = McapRecorder(tmp_path / "run.mcap")
    rec.open(mjcf_xml=MJCF, scenario=SCENARIO, geometry=GEOMETRY, has_controller=False)
    cols = dict(tr.columns())
    del cols["F01"]
    with pytest.raises(ValueError, match="F01"):
        rec.write(cols)
    rec.write(tr.columns(5, 10))
    with pytest.raises(ValueError, match="time order"):
        rec.write(tr.columns(0, 5))
    rec.close(complete=False, reason="test")


def test_open_in_a_missing_folder_raises_recording_error(tmp_path: Path) -> None:
    path = tmp_path / "no_such_folder" / "run.mcap"
    rec = McapRecorder(path)
    with pytest.raises(RecordingError, match="no_such_folder"):
        rec.open(mjcf_xml=MJCF, scenario=SCENARIO, geometry=GEOMETRY, has_controller=False)
    rec.close(complete=False, reason="open failed")  # still safe to call


def test_rerun_imports_the_mcap(controlled) -> None:
    """Rerun's own MCAP importer (what `rerun run.mcap` uses) decodes the channels."""
    import rerun as rr

    tr, _, path = controlled
    reader = rr.chunk.McapReader(path, timeline_type="duration_ns")
    by_entity: dict[str, list] = defaultdict(list)
    for chunk in reader.stream():
        if not chunk.is_static:
            by_entity[chunk.entity_path].append(chunk.to_record_batch())
    # foxglove.FrameTransforms -> Transform3D, via the Foxglove lens
    tf_fields = {f.name for rb in by_entity["/tf"] for f in rb.schema}
    assert "Transform3D:quaternion" in tf_fields and "Transform3D:translation" in tf_fields
    # the project's own messages -> structs with their fields, via protobuf reflection
    rows = [row for rb in by_entity["/reactions"] for row in rb.column("scotch_yoke.v1.Reactions:message").to_pylist()]
    assert len(rows) == tr.n
    np.testing.assert_array_equal([r[0]["O"]["fx"] for r in rows], tr["F01"][:, 0])
    times = np.concatenate([rb.column("message_log_time").cast("int64").to_numpy() for rb in by_entity["/reactions"]])
    np.testing.assert_array_equal(times, np.rint(tr["t"] * 1e9).astype(np.int64))


def test_every_write_is_on_disk_when_it_returns(tmp_path: Path) -> None:
    """After each write() the .part holds every message so far in closed chunks: mcap's own
    StreamReader reads them all before it meets the (not yet written) end of the file."""
    from mcap.exceptions import EndOfFile
    from mcap.records import Channel, Message
    from mcap.stream_reader import StreamReader

    tr = constant_speed_trace(1.0, 200.0, controller=True)
    path = tmp_path / "run.mcap"
    rec = McapRecorder(path)
    rec.open(mjcf_xml=MJCF, scenario=SCENARIO, geometry=GEOMETRY, has_controller=True)
    part = tmp_path / "run.mcap.part"
    for start in range(0, 200, 50):
        rec.write(tr.columns(start, start + 50))
        topics, times = {}, []
        with open(part, "rb") as f:
            with pytest.raises(EndOfFile):  # no footer yet: the reader runs off the end
                for r in StreamReader(f, validate_crcs=True).records:
                    if isinstance(r, Channel):
                        topics[r.id] = r.topic
                    elif isinstance(r, Message) and topics[r.channel_id] == "/joint_states":
                        times.append(r.log_time)
        np.testing.assert_array_equal(times, np.rint(tr["t"][: start + 50] * 1e9))
    rec.close(complete=True)
    assert read_mcap(path)["summary"].statistics.channel_message_counts
