"""mcap_rows.RecordEncoder: the MCAP records of many rows at once, byte for byte what protobuf's
serialiser gives for the same values (the reference: mcap_reference.reference_messages, the
per-row protobuf code McapRecorder used before), on generated values with the edge cases of
proto3 (0.0 left out, -0.0 and NaN written) and of varints (times at whole seconds, large)."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.JointStates_pb2 import JointStates
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from mcap_reference import reference_messages
from support import constant_speed_trace

from scotch_yoke_sim.recording.mcap_schema import PROTO, ROW_MESSAGES, row_encoder, row_values
from scotch_yoke_sim.recording.mcap_rows import TIME, RecordEncoder
from scotch_yoke_sim.model.trace import COLUMNS

HEAD = struct.Struct("<BQHIQQ")  # MCAP message record: opcode, length, channel, sequence, log, publish
CHANNELS = {topic: 10 + k for k, topic in enumerate(ROW_MESSAGES)}  # ids other than 1.. on purpose
NO_CONTROLLER = {t: c for t, c in CHANNELS.items() if t != "/controller"}


def split_records(enc) -> list[tuple[int, int, bytes]]:
    """(channel, log time, message bytes) of each record, its head checked."""
    out, start = [], 0
    for ch, t, end in zip(enc.channel_ids.tolist(), enc.log_times.tolist(), enc.ends.tolist()):
        rec = enc.data[start:end]
        opcode, length, channel, sequence, log, pub = HEAD.unpack_from(rec)
        assert (opcode, length, channel, sequence, log, pub) == (0x05, len(rec) - 9, ch, 0, t, t)
        out.append((ch, t, rec[HEAD.size:]))
        start = end
    assert start == len(enc.data)
    return out


def check_against_protobuf(cols: dict[str, np.ndarray], ns: np.ndarray, controller: bool) -> None:
    channels = CHANNELS if controller else NO_CONTROLLER
    with np.errstate(over="ignore"):  # |(fx, fy)| of huge values is inf, in both
        got = split_records(row_encoder(channels).encode(row_values(cols), ns))
        want = [(channels[t], ti, data) for t, ti, data in reference_messages(cols, ns.tolist(), controller)]
    assert len(got) == len(want) == len(ns) * len(channels)
    for g, w in zip(got, want):
        assert g == w


EDGES = [0.0, -0.0, math.nan, -math.nan, math.inf, -math.inf, 5e-324, -5e-324, 2.2250738585072014e-308,
         1.7976931348623157e308, 1.0, -1.0, 0.1]
VALUES = st.one_of(st.sampled_from(EDGES), st.floats(allow_nan=True, allow_infinity=True, width=64))
TIMES = st.one_of(st.integers(0, 10**10), st.integers(0, 2**63 - 1),
                  st.sampled_from([0, 1, 127, 128, 10**9 - 1, 10**9, 10**9 + 1, 2**33 * 10**9, 2**63 - 1]))
WIDTH = sum(int(np.prod(c.shape)) for c in COLUMNS)


def columns_from(flat: np.ndarray, ns: np.ndarray) -> dict[str, np.ndarray]:
    """Trace columns (shapes of COLUMNS) cut from an (n, WIDTH) matrix; t from the times."""
    cols, j = {}, 0
    for c in COLUMNS:
        w = int(np.prod(c.shape))
        cols[c.name] = flat[:, j:j + w].reshape((len(flat),) + c.shape)
        j += w
    cols["t"] = ns / 1e9
    cols["phi"] = np.where(np.isinf(cols["phi"]), 0.0, cols["phi"])  # sin(inf) is an error either way
    return cols


@settings(max_examples=300, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), n=st.integers(1, 6), controller=st.booleans())
def test_records_equal_protobufs_serialisation(data, n: int, controller: bool) -> None:
    flat = data.draw(arrays(np.float64, (n, WIDTH), elements=VALUES))
    ns = np.array(sorted(data.draw(st.lists(TIMES, min_size=n, max_size=n))), dtype=np.int64)
    check_against_protobuf(columns_from(flat, ns), ns, controller)


@pytest.mark.parametrize("controller", [False, True])
def test_a_recorded_trace_equals_protobufs_serialisation(controller: bool) -> None:
    """The synthetic run of the recorder tests: exact zeros (F23, fz, slot friction) among
    the values, 501 rows in one encode."""
    tr = constant_speed_trace(1.0, 500.0, controller=controller)
    cols = tr.columns()
    ns = np.rint(cols["t"] * 1e9).astype(np.int64)
    check_against_protobuf(cols, ns, controller)


def test_no_rows_no_records() -> None:
    tr = constant_speed_trace(0.1, 100.0, controller=True)
    enc = row_encoder(CHANNELS).encode(row_values(tr.columns(0, 0)), np.zeros(0, dtype=np.int64))
    assert enc.data == b"" and len(enc.ends) == len(enc.channel_ids) == len(enc.log_times) == 0


def test_negative_times_are_refused() -> None:
    tr = constant_speed_trace(0.1, 100.0, controller=True)
    with pytest.raises(ValueError, match=">= 0"):
        row_encoder(CHANNELS).encode(row_values(tr.columns(0, 2)), np.array([-1, 0]))


def test_constants_and_a_layout_of_its_own() -> None:
    """A layout other than the recorder's: constant doubles (+0.0 left out, -0.0 written),
    an empty string (left out), a Timestamp, and a repeated message."""
    R = PROTO["Reaction"]
    enc = RecordEncoder([
        (3, R.DESCRIPTOR, (("fx", 0.0), ("fy", -0.0), ("fz", "a"), ("magnitude_xy", 2.5))),
        (4, FrameTransforms.DESCRIPTOR, (
            ("transforms", (("timestamp", TIME), ("parent_frame_id", ""), ("child_frame_id", "c"))),
            ("transforms", (("rotation", (("w", "a"),)),)),
        )),
    ])
    assert enc.keys == ("a",)
    a = np.array([0.0, -3.0])
    ns = np.array([0, 1_500_000_000])
    got = split_records(enc.encode({"a": a}, ns))
    want = []
    for i in range(2):
        r = R(fx=0.0, fy=-0.0, fz=a[i], magnitude_xy=2.5)
        tf = FrameTransforms()
        t0 = tf.transforms.add(parent_frame_id="", child_frame_id="c")
        t0.timestamp.FromNanoseconds(int(ns[i]))
        tf.transforms.add().rotation.w = a[i]
        want += [(3, int(ns[i]), r.SerializeToString()), (4, int(ns[i]), tf.SerializeToString())]
    assert got == want


@pytest.mark.parametrize("layout, match", [
    ((("no_such_field", "a"),), "has no field 'no_such_field'"),
    ((("fy", "a"), ("fx", "a")), "out of field-number order"),
    ((("fx", "a"), ("fx", "a")), "out of field-number order"),
    ((("fx", ("nested",)),), "takes a value column's name or a number"),
])
def test_layouts_that_cannot_be_encoded_are_refused_when_compiled(layout, match) -> None:
    with pytest.raises(ValueError, match=match):
        RecordEncoder([(1, PROTO["Reaction"].DESCRIPTOR, layout)])


def test_other_layouts_that_cannot_be_encoded_are_refused() -> None:
    long_name = (("joints", (("name", "x" * 130),)),)
    with pytest.raises(ValueError, match="at most 127"):
        RecordEncoder([(1, JointStates.DESCRIPTOR, long_name)])
    with pytest.raises(ValueError, match="needs a layout"):
        RecordEncoder([(1, JointStates.DESCRIPTOR, (("joints", "phi"),))])
    with pytest.raises(ValueError, match="takes its text"):
        RecordEncoder([(1, JointStates.DESCRIPTOR, (("joints", (("name", 1.0),)),))])
    with pytest.raises(ValueError, match="integers only inside a TIME"):
        RecordEncoder([(1, JointStates.DESCRIPTOR, (("timestamp", (("seconds", "phi"),)),))])
