"""The reference the fast MCAP path is checked against: McapRecorder as it was written before
mcap_rows and mcap_writer, each row's messages built by setting protobuf fields and
serialised by protobuf, every message added to mcap's own pure-Python `mcap.writer.Writer`.

`reference_messages` yields (topic, log time [ns], serialised message) per row and channel;
`ReferenceMcapRecorder` is McapRecorder with mcap's Writer and those messages, so everything
else it writes (header, schemas, channels, attachments, metadata, /scene, summary) goes
through mcap's Writer too.
"""

from __future__ import annotations

import math
from typing import Iterator, Mapping

import numpy as np
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.JointStates_pb2 import JointStates
from mcap.writer import Writer

from scotch_yoke_sim.recording.mcap_recorder import McapRecorder
from scotch_yoke_sim.recording.mcap_schema import PROTO, WORLD_FRAME
from scotch_yoke_sim.model.trace import SPRING_NAMES, in_plane


def _quat_z(angle: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(0.5 * angle), math.cos(0.5 * angle)


def reference_messages(cols: Mapping[str, np.ndarray], ns: list[int], has_controller: bool
                       ) -> Iterator[tuple[str, int, bytes]]:
    """(topic, t_ns, bytes) of every message of the rows, in the order they are written."""
    L = {k: np.asarray(v).tolist() for k, v in cols.items()}
    mags = {k: in_plane(np.asarray(cols[k])).tolist() for k in ("F01", "F21", "F23", "F03")}
    P = PROTO
    js = JointStates()
    jO, jrail, jslot = js.joints.add(name="O"), js.joints.add(name="rail"), js.joints.add(name="slot")
    act = P["ActuatorTorque"]()
    reac = P["Reactions"]()
    joints = ((reac.O, "F01"), (reac.A, "F21"), (reac.slot, "F23"), (reac.rail, "F03"))
    springs = P["Springs"]()
    spring_msgs = [getattr(springs, name) for name in SPRING_NAMES]
    fric = P["Friction"]()
    tf = FrameTransforms()
    t_crank = tf.transforms.add(parent_frame_id=WORLD_FRAME, child_frame_id="crank")
    t_block = tf.transforms.add(parent_frame_id=WORLD_FRAME, child_frame_id="block")
    t_yoke = tf.transforms.add(parent_frame_id=WORLD_FRAME, child_frame_id="yoke")
    t_block.rotation.w = t_yoke.rotation.w = 1.0
    ctrl = P["Controller"]() if has_controller else None

    for i, t_ns in enumerate(ns):
        phi = L["phi"][i]
        s = L["s"][i]
        js.timestamp.FromNanoseconds(t_ns)
        jO.position, jO.velocity, jO.acceleration, jO.effort = phi, L["dphi"][i], L["ddphi"][i], L["tau"][i]
        jrail.position, jrail.velocity = s, L["ds"][i]
        jslot.position = L["block_x"][i]
        yield "/joint_states", t_ns, js.SerializeToString()

        act.tau = L["tau"][i]
        yield "/actuator", t_ns, act.SerializeToString()

        for m, key in joints:
            m.fx, m.fy, m.fz = L[key][i]
            m.magnitude_xy = mags[key][i]
        reac.rail.moment_z = L["M03"][i]
        yield "/reactions", t_ns, reac.SerializeToString()

        lengths, forces = L["spring_length"][i], L["spring_force"][i]
        for k, m in enumerate(spring_msgs):
            m.length, m.force = lengths[k], forces[k]
        yield "/springs", t_ns, springs.SerializeToString()

        fric.fric_O, fric.fric_A, fric.fric_total = L["fric_O"][i], L["fric_A"][i], L["fric_total"][i]
        fric.fric_slot, fric.fric_rail = L["fric_slot"][i], L["fric_rail"][i]
        yield "/friction", t_ns, fric.SerializeToString()

        if ctrl is not None:
            ctrl.reference.phi_ref, ctrl.reference.dphi_ref = L["phi_ref"][i], L["dphi_ref"][i]
            o = ctrl.observer
            o.phi_hat, o.dphi_hat = L["phi_hat"][i], L["dphi_hat"][i]
            o.d_hat, o.D_hat_torque = L["d_hat"][i], L["D_hat"][i]
            ctrl.command.u = L["u"][i]
            yield "/controller", t_ns, ctrl.SerializeToString()

        for tr in (t_crank, t_block, t_yoke):
            tr.timestamp.FromNanoseconds(t_ns)
        r = t_crank.rotation
        r.x, r.y, r.z, r.w = _quat_z(phi)
        t_block.translation.x, t_block.translation.y = L["block_x"][i], s
        t_yoke.translation.y = s
        yield "/tf", t_ns, tf.SerializeToString()


class ReferenceMcapRecorder(McapRecorder):
    """McapRecorder on mcap's own Writer, one protobuf message and add_message call at a time."""

    def _make_writer(self) -> Writer:
        return Writer(self._file, chunk_size=self._chunk_size, compression=self._compression)

    def _write_rows(self, cols: dict[str, np.ndarray], ns: np.ndarray) -> None:
        add = self._writer.add_message
        for topic, t_ns, data in reference_messages(cols, ns.tolist(), self._has_controller):
            add(self._channels[topic], t_ns, data, t_ns)
