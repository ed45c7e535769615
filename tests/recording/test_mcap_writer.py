"""McapRecorder's files are byte for byte those of the recorder it replaced: mcap's own
`mcap.writer.Writer` with one protobuf message per row and channel (mcap_reference). Compared
at every write (the `.part` a killed run would leave) and at the end, for chunks that split
inside a write, one-row writes, every compression, interrupted runs, and a real closed loop."""

from __future__ import annotations

import dataclasses
import struct
from pathlib import Path

import numpy as np
import pytest
from mcap.writer import CompressionType, Writer
from mcap_reference import ReferenceMcapRecorder
from support import GEOMETRY, MJCF, SCENARIO, constant_speed_trace, read_mcap

from scotch_yoke_sim.config import scenario as scenario_mod
from scotch_yoke_sim.runner.closed_loop import run_closed_loop
from scotch_yoke_sim.recording import McapRecorder
from scotch_yoke_sim.recording.mcap_writer import ChunkedWriter

ROOT = Path(__file__).resolve().parents[2]


def record_both(tmp_path: Path, tr, *, rows: int, controller: bool, stop_after: int | None = None,
                **kwargs) -> tuple[Path, Path]:
    """The trace written by McapRecorder and by the reference, `rows` rows a write; the two
    `.part` files compared after open() and after every write."""
    new, ref = McapRecorder(tmp_path / "new.mcap", **kwargs), ReferenceMcapRecorder(tmp_path / "ref.mcap", **kwargs)
    recs = (new, ref)
    for r in recs:
        r.open(mjcf_xml=MJCF, scenario=SCENARIO, geometry=GEOMETRY, has_controller=controller)
    assert new.part_path.read_bytes() == ref.part_path.read_bytes()
    for k, start in enumerate(range(0, tr.n, rows)):
        if k == stop_after:
            break
        for r in recs:
            r.write(tr.columns(start, start + rows))
        assert new.part_path.read_bytes() == ref.part_path.read_bytes(), f"after write {k}"
    for r in recs:
        if stop_after is None:
            r.close(complete=True)
        else:
            r.close(complete=False, reason="stopped by the test")
    return new.path, ref.path


@pytest.mark.parametrize("controller, rows, kwargs, duration", [
    (True, 97, {}, 2.0),  # chunks that do not divide the run
    (False, 100, {}, 2.0),
    (True, 1001, {}, 2.0),  # the whole run in one write: chunks close at 512 KiB inside it
    (True, 100, {"chunk_size": 16 * 1024}, 2.0),  # several chunks per write
    (True, 1, {"chunk_size": 2000}, 0.2),  # one row a write
    (True, 50, {"chunk_size": 1}, 0.2),  # a chunk per message
    (True, 100, {"compression": "lz4"}, 2.0),
    (False, 100, {"compression": "none"}, 2.0),
])
def test_files_equal_mcaps_own_writer(tmp_path: Path, controller: bool, rows: int, kwargs: dict,
                                      duration: float) -> None:
    tr = constant_speed_trace(duration, 500.0, controller=controller)
    new, ref = record_both(tmp_path, tr, rows=rows, controller=controller, **kwargs)
    assert new.read_bytes() == ref.read_bytes()
    got = read_mcap(new)
    assert got["metadata"]["run_status"]["rows"] == str(tr.n)
    assert len(got["messages"]["/reactions"]) == tr.n


def test_an_interrupted_run_equals_mcaps_own_writer(tmp_path: Path) -> None:
    tr = constant_speed_trace(2.0, 500.0, controller=True)
    new, ref = record_both(tmp_path, tr, rows=100, controller=True, stop_after=3)
    assert new.read_bytes() == ref.read_bytes()
    assert read_mcap(new)["metadata"]["run_status"]["rows"] == "300"


def test_a_closed_loop_run_equals_mcaps_own_writer(tmp_path: Path) -> None:
    """The paper's closed loop for 1.5 s (friction from 1 s), both recorders on the same run."""
    s = scenario_mod.load(ROOT / "scenarios" / "paper_closed_loop.toml")
    s = dataclasses.replace(s, loop=dataclasses.replace(s.loop, duration=1.5))
    new, ref = McapRecorder(tmp_path / "new.mcap"), ReferenceMcapRecorder(tmp_path / "ref.mcap")
    result, _ = run_closed_loop(s.params, s.controller, s.loop, s.numerics, recorders=(new, ref), verdict=s.verdict)
    assert result.complete
    assert new.path.read_bytes() == ref.path.read_bytes()
    assert len(read_mcap(new.path)["messages"]["/tf"]) == 300  # 200 Hz


def test_negative_times_are_refused_with_a_clear_error(tmp_path: Path) -> None:
    tr = constant_speed_trace(0.1, 100.0, controller=False)
    cols = dict(tr.columns())
    cols["t"] = cols["t"] - 1.0
    rec = McapRecorder(tmp_path / "run.mcap")
    rec.open(mjcf_xml=MJCF, scenario=SCENARIO, geometry=GEOMETRY, has_controller=False)
    with pytest.raises(ValueError, match="MCAP times are >= 0"):
        rec.write(cols)
    rec.close(complete=False, reason="test")
    assert read_mcap(tmp_path / "run.mcap")["metadata"]["run_status"]["rows"] == "0"


@pytest.mark.parametrize("chunk_size", [1, 300, 1 << 20])
def test_chunked_writer_equals_mcaps_writer_call_for_call(tmp_path: Path, chunk_size: int) -> None:
    """The calls McapRecorder does not make in this order too: messages one by one and many at
    once, attachments and metadata between chunks, a flush with nothing to flush."""
    paths = tmp_path / "new.mcap", tmp_path / "ref.mcap"
    files = [open(p, "wb") for p in paths]
    new = ChunkedWriter(files[0], chunk_size=chunk_size, compression=CompressionType.ZSTD)
    ref = Writer(files[1], chunk_size=chunk_size, compression=CompressionType.ZSTD)
    rng = np.random.default_rng(1)
    records = [(int(c), int(t), rng.bytes(int(n))) for c, t, n in
               zip(rng.integers(1, 3, 40), np.sort(rng.integers(0, 10**12, 40)), rng.integers(0, 200, 40))]
    for w in (new, ref):
        w.start(profile="p", library="lib")
        s = w.register_schema(name="s", encoding="protobuf", data=b"schema")
        w.register_channel(topic="/a", message_encoding="protobuf", schema_id=s, metadata={"k": "v"})
        w.register_channel(topic="/b", message_encoding="protobuf", schema_id=s)
        w.flush()
        w.add_message(2, 5, b"first", 5)
        w.add_attachment(1, 2, "a.txt", "text/plain", b"attached")
        w.add_metadata("m", {"x": "y"})
    for c, t, data in records[:10]:
        ref.add_message(c, t, data, t)
    for c, t, data in records[10:]:
        ref.add_message(c, t, data, t)
    head = struct.Struct("<BQHIQQ")  # a message record: opcode, length, channel, sequence, log, publish
    for part in (records[:10], records[10:]):
        recs = [head.pack(5, 22 + len(d), c, 0, t, t) + d for c, t, d in part]
        new.add_messages(b"".join(recs), np.array([c for c, _, _ in part]), np.array([t for _, t, _ in part]),
                         np.cumsum([len(r) for r in recs]))
    for w in (new, ref):
        w.add_metadata("late", {"after": "messages"})
        w.flush()
        w.flush()
        w.finish()
    for f in files:
        f.close()
    assert paths[0].read_bytes() == paths[1].read_bytes()
