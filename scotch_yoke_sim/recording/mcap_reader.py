"""Reading a run's `run.mcap` back into trace columns (for `scotch-yoke report`).

The recorder writes every column of `trace.COLUMNS` at the recording rate (see
mcap_recorder's channel table); this decodes the messages with the same protobuf classes,
so no schema compiler or `mcap-protobuf-support` is needed. Columns without a channel in the
file (the controller's, in a constant-speed run) stay NaN.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

from foxglove_schemas_protobuf.JointStates_pb2 import JointStates
from mcap.reader import make_reader

from ..model.trace import SPRING_NAMES, Trace
from .mcap_recorder import PROTO

_TOPICS = ("/joint_states", "/reactions", "/springs", "/friction", "/controller")


def read_trace(path: Path | str) -> Trace:
    """Every recorded row of `path` as a `Trace` (rows in time order, at the recording rate)."""
    classes = {"/joint_states": JointStates, "/reactions": PROTO["Reactions"], "/springs": PROTO["Springs"],
               "/friction": PROTO["Friction"], "/controller": PROTO["Controller"]}
    by_topic: dict[str, list[tuple[int, object]]] = defaultdict(list)
    with open(path, "rb") as f:
        reader = make_reader(f)
        for _, channel, message in reader.iter_messages(topics=list(_TOPICS), log_time_order=True):
            msg = classes[channel.topic]()
            msg.ParseFromString(message.data)
            by_topic[channel.topic].append((message.log_time, msg))
    rows = by_topic["/joint_states"]
    tr = Trace(max(1, len(rows)))
    tr.n = len(rows)
    b = tr.buffers
    n = len(rows)
    if n == 0:
        return tr
    b["t"][:n] = [t * 1e-9 for t, _ in rows]
    for i, (_, js) in enumerate(rows):
        O, rail, slot = js.joints[0], js.joints[1], js.joints[2]
        b["phi"][i], b["dphi"][i], b["ddphi"][i], b["tau"][i] = O.position, O.velocity, O.acceleration, O.effort
        b["s"][i], b["ds"][i], b["block_x"][i] = rail.position, rail.velocity, slot.position
    for i, (_, r) in enumerate(by_topic["/reactions"][:n]):
        for col, m in (("F01", r.O), ("F21", r.A), ("F23", r.slot), ("F03", r.rail)):
            b[col][i] = (m.fx, m.fy, m.fz)
        b["M03"][i] = r.rail.moment_z
    for i, (_, s) in enumerate(by_topic["/springs"][:n]):
        springs = [getattr(s, name) for name in SPRING_NAMES]
        b["spring_length"][i] = [m.length for m in springs]
        b["spring_force"][i] = [m.force for m in springs]
    for i, (_, fr) in enumerate(by_topic["/friction"][:n]):
        b["fric_O"][i], b["fric_A"][i], b["fric_total"][i] = fr.fric_O, fr.fric_A, fr.fric_total
        b["fric_slot"][i], b["fric_rail"][i] = fr.fric_slot, fr.fric_rail
    for i, (_, c) in enumerate(by_topic["/controller"][:n]):
        b["phi_ref"][i], b["dphi_ref"][i] = c.reference.phi_ref, c.reference.dphi_ref
        o = c.observer
        b["phi_hat"][i], b["dphi_hat"][i], b["d_hat"][i], b["D_hat"][i] = o.phi_hat, o.dphi_hat, o.d_hat, o.D_hat_torque
        b["u"][i] = c.command.u
    return tr


__all__ = ["read_trace"]
