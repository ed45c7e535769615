"""recording.mcap_messages: the messages of a row, from reused protobuf objects.

Reusing one message object per channel is only right if nothing of an earlier row survives
into a later one: every row's bytes must equal those of messages built new for that row
alone, for any values (0.0, -0.0, NaN, infinities, subnormals, a value that is zero after a
value that was not), and decode back to the values bit for bit.
"""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from support import constant_speed_trace

from scotch_yoke_sim.model.trace import COLUMNS
from scotch_yoke_sim.recording.mcap_messages import TIME, RowMessages
from scotch_yoke_sim.recording.mcap_schema import PROTO, ROW_MESSAGES, row_messages, row_topics, row_values

WIDTH = sum(int(np.prod(c.shape)) for c in COLUMNS)
VALUES = st.one_of(
    st.sampled_from([0.0, -0.0, math.nan, math.inf, -math.inf, 5e-324, -5e-324, 1.0]),
    st.floats(allow_nan=True, allow_infinity=True, width=64),
)
TIMES = st.integers(0, 2**63 - 1)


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


def topics(controller: bool) -> list[str]:
    return row_topics([t for t in ROW_MESSAGES if controller or t != "/controller"])


def bits(x: float) -> bytes:
    return struct.pack("<d", x)


def check_rows(cols: dict[str, np.ndarray], ns: np.ndarray, controller: bool) -> None:
    """Every row's messages equal those of a new RowMessages for that row alone, and decode to
    the row's values bit for bit."""
    names = topics(controller)
    values = row_values(cols)
    reused = list(row_messages(names).rows(values, ns))
    assert [t for t, _ in reused] == ns.tolist()
    for i, (t, payloads) in enumerate(reused):
        alone = {k: v[i:i + 1] for k, v in values.items()}
        (t_alone, fresh), = row_messages(names).rows(alone, ns[i:i + 1])
        assert t_alone == t and payloads == fresh, f"row {i}: a reused message differs from a new one"
        decoded = {topic: ROW_MESSAGES[topic].FromString(data) for topic, data in zip(names, payloads)}
        reactions = decoded["/reactions"]
        for joint, col in (("O", "F01"), ("A", "F21"), ("slot", "F23"), ("rail", "F03")):
            m = getattr(reactions, joint)
            assert [bits(m.fx), bits(m.fy), bits(m.fz)] == [bits(v) for v in cols[col][i].tolist()]
        assert bits(reactions.rail.moment_z) == bits(float(cols["M03"][i]))
        js = decoded["/joint_states"]
        assert js.timestamp.seconds * 1_000_000_000 + js.timestamp.nanos == t
        assert bits(js.joints[0].position) == bits(float(cols["phi"][i]))
        assert bits(decoded["/actuator"].tau) == bits(float(cols["tau"][i]))
        assert [bits(getattr(decoded["/springs"], n).force) for n in ("upper_left", "upper_right", "lower_left",
                "lower_right")] == [bits(v) for v in cols["spring_force"][i].tolist()]
        if controller:
            assert bits(decoded["/controller"].observer.D_hat_torque) == bits(float(cols["D_hat"][i]))
            assert decoded["/controller"].HasField("command")
        crank = decoded["/tf"].transforms[0]
        assert (crank.child_frame_id, bits(crank.rotation.w)) == ("crank", bits(math.cos(0.5 * float(cols["phi"][i]))))


@pytest.mark.filterwarnings("ignore:overflow encountered in hypot:RuntimeWarning")
@settings(max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), n=st.integers(1, 5), controller=st.booleans())
def test_reused_messages_equal_new_ones_and_decode_to_the_values(data, n: int, controller: bool) -> None:
    flat = data.draw(arrays(np.float64, (n, WIDTH), elements=VALUES))
    ns = np.array(sorted(data.draw(st.lists(TIMES, min_size=n, max_size=n))), dtype=np.int64)
    check_rows(columns_from(flat, ns), ns, controller)


def test_a_value_that_becomes_zero_is_left_out_as_in_a_new_message() -> None:
    """A proto3 double that was 2.0 and is then +0.0 leaves the bytes (implicit presence):
    the reused message must not keep the old value."""
    msgs = RowMessages([(PROTO["ActuatorTorque"], (("tau", "tau"),))])
    rows = list(msgs.rows({"tau": np.array([2.0, 0.0, -0.0])}, np.array([0, 1, 2])))
    assert [p for _, (p,) in rows] == [PROTO["ActuatorTorque"](tau=v).SerializeToString() for v in (2.0, 0.0, -0.0)]
    assert rows[1][1][0] == b"" and rows[2][1][0] != b""


@pytest.mark.parametrize("controller", [False, True])
def test_a_recorded_trace(controller: bool) -> None:
    """The synthetic run of the recorder tests: exact zeros (F23, fz, slot friction) among the
    values."""
    tr = constant_speed_trace(0.2, 500.0, controller=controller)
    cols = tr.columns()
    check_rows(cols, np.rint(cols["t"] * 1e9).astype(np.int64), controller)


def test_no_rows_no_messages_and_negative_times_are_refused() -> None:
    msgs = row_messages(topics(True))
    cols = constant_speed_trace(0.1, 100.0, controller=True).columns(0, 2)
    assert list(msgs.rows(row_values(constant_speed_trace(0.1, 100.0, controller=True).columns(0, 0)),
                          np.zeros(0, dtype=np.int64))) == []
    with pytest.raises(ValueError, match=">= 0"):
        list(msgs.rows(row_values(cols), np.array([-1, 0])))


@pytest.mark.parametrize("layout, match", [
    ((("nope", "x"),), "has no field 'nope'"),
    ((("tau", (("fx", "x"),)),), "cannot set a field"),
])
def test_layouts_that_do_not_fit_the_message_are_refused(layout, match) -> None:
    with pytest.raises(ValueError, match=match):
        RowMessages([(PROTO["ActuatorTorque"], layout)])


def test_message_and_time_fields_need_their_kind_of_value() -> None:
    with pytest.raises(ValueError, match="needs a layout"):
        RowMessages([(PROTO["Reactions"], (("O", "F01.x"),))])
    with pytest.raises(ValueError, match="Timestamp"):
        RowMessages([(PROTO["Reactions"], (("O", TIME),))])
