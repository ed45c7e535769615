"""MCAP recorder: every signal of a run as protobuf messages on a few named channels.

Encoding: protobuf (schema encoding `protobuf`, message encoding `protobuf`),
zstd-compressed chunks. Why protobuf rather than JSON: the Rerun viewer 0.41
imports MCAP through decoders for ROS 2 and protobuf only (JSON channels come
through its `raw` fallback as opaque blobs), and it turns the Foxglove protobuf
schemas into its own archetypes (`foxglove.FrameTransforms` -> Transform3D);
Foxglove reads protobuf natively, and the `mcap` CLI and Python reader
(`mcap-protobuf-support`'s DecoderFactory) decode it from the schema stored in
the file. Doubles round-trip exactly.

Schemas: Foxglove's published ones where one fits (`foxglove.JointStates`,
`foxglove.FrameTransforms`, `foxglove.SceneUpdate`), and small messages of
doubles in package `scotch_yoke.v1` for the rest (built at import time from a
descriptor, no protoc needed; field names are the `trace.COLUMNS` names where
there is one; D_hat is `D_hat_torque`, as protobuf's camelCase JSON names of
d_hat and D_hat would clash). Each channel's metadata holds `units` (JSON: field -> SI unit)
and `doc`.

Channels (log_time = publish_time = simulation time in ns, round(t * 1e9); one
message per recorded row on each channel, except /scene). Related signals share
a message (nested, named sub-messages) because the pure-Python MCAP writer
costs about 12 us a message: 7 messages a row instead of 15 makes recording
about five times faster.

| topic          | schema                        | fields (paths as Foxglove's Plot panel writes them)      |
|----------------|-------------------------------|----------------------------------------------------------|
| /joint_states  | foxglove.JointStates          | joints O (position phi, velocity dphi, acceleration ddphi, effort tau), rail (s, ds), slot (block_x) |
| /actuator      | scotch_yoke.v1.ActuatorTorque | tau                                                      |
| /reactions     | scotch_yoke.v1.Reactions      | O (F01), A (F21), slot (F23), rail (F03): .fx .fy .fz .magnitude_xy; rail.moment_z (M03) |
| /springs       | scotch_yoke.v1.Springs        | upper_left, upper_right, lower_left, lower_right: .length .force |
| /friction      | scotch_yoke.v1.Friction       | fric_O, fric_A, fric_total [N m]; fric_slot, fric_rail [N] |
| /controller    | scotch_yoke.v1.Controller     | reference.phi_ref/.dphi_ref, observer.phi_hat/.dphi_hat/.d_hat/.D_hat_torque (D_hat), command.u (only if has_controller) |
| /tf            | foxglove.FrameTransforms      | world->crank (rotation phi about z), world->block (block_x, s, 0), world->yoke (0, s, 0) |
| /scene         | foxglove.SceneUpdate          | one message at t = 0: static shapes, frame-locked to the /tf frames (springs not drawn) |

The channel set is fixed at `open()` by `has_controller`, never by the data:
without a controller the /controller channel is absent; with one, NaN
values are recorded as they are. In-plane magnitudes are |(fx, fy)|.

File-level records: attachments `model.xml` (the MJCF, application/xml) and
`scenario.json` (application/json); metadata `run` (application, version,
has_controller, geometry JSON), `scenario` (JSON) and, written by `close()`,
`run_status` (complete "true"/"false", reason, rows, t_end_s).

The file is written as `run.mcap.part` and renamed to its final name by
`close()` (also when `complete=False`: the file is valid and says so in
`run_status`). Every `write()` ends with the writer's current chunk closed
and handed to the OS (`Writer.flush()`: one chunk per write, 0.5 s of
simulation in a run), so a process killed outright (SIGKILL) loses at most the
chunk being written; the `.part` it leaves then lacks only the summary and
footer, and `recording.recover` (`scotch-yoke recover RUN_DIR`) rewrites it as
a valid `run.mcap`. Writes are not fsynced until `close()` (a power loss may
lose more). A write error raises RecordingError and the file keeps its `.part`
name.
"""

from __future__ import annotations

import contextlib
import json
import math
from pathlib import Path
from typing import Any, Iterator, Mapping

import numpy as np
from foxglove_schemas_protobuf.Color_pb2 import Color
from foxglove_schemas_protobuf.CubePrimitive_pb2 import CubePrimitive
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.JointStates_pb2 import JointStates
from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from foxglove_schemas_protobuf.SpherePrimitive_pb2 import SpherePrimitive
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.descriptor import FileDescriptor
from mcap.writer import CompressionType, Writer

from .. import __version__
from ..trace import COLUMN_BY_NAME, SPRING_NAMES, in_plane
from .run_folder import (
    PartFileRecorder,
    RecordingError,
    recording_error,
    seal_part,
    to_json,
)

APPLICATION = "scotch_yoke_sim"
PROTO_PACKAGE = "scotch_yoke.v1"
WORLD_FRAME = "world"

# --- the project's own protobuf messages, built from a descriptor (no protoc) -------------

_D = "double"
_MESSAGES: dict[str, tuple[tuple[str, str], ...]] = {
    # message name: ((field, "double" or the name of another message here), ...)
    "ActuatorTorque": (("tau", _D),),
    "Reaction": (("fx", _D), ("fy", _D), ("fz", _D), ("magnitude_xy", _D)),
    "RailReaction": (("fx", _D), ("fy", _D), ("fz", _D), ("magnitude_xy", _D), ("moment_z", _D)),
    "Reactions": (("O", "Reaction"), ("A", "Reaction"), ("slot", "Reaction"), ("rail", "RailReaction")),
    "Spring": (("length", _D), ("force", _D)),
    "Springs": tuple((name, "Spring") for name in SPRING_NAMES),
    "Friction": (("fric_O", _D), ("fric_A", _D), ("fric_total", _D), ("fric_slot", _D), ("fric_rail", _D)),
    "ControllerReference": (("phi_ref", _D), ("dphi_ref", _D)),
    "ObserverEstimate": (("phi_hat", _D), ("dphi_hat", _D), ("d_hat", _D), ("D_hat_torque", _D)),
    "ControllerCommand": (("u", _D),),
    "Controller": (
        ("reference", "ControllerReference"),
        ("observer", "ObserverEstimate"),
        ("command", "ControllerCommand"),
    ),
}


def _build_proto_classes() -> dict[str, type]:
    F = descriptor_pb2.FieldDescriptorProto
    fdp = descriptor_pb2.FileDescriptorProto(
        name="scotch_yoke/v1/signals.proto", package=PROTO_PACKAGE, syntax="proto3"
    )
    for msg_name, fields in _MESSAGES.items():
        m = fdp.message_type.add(name=msg_name)
        for number, (field, kind) in enumerate(fields, start=1):
            if kind == _D:
                m.field.add(name=field, number=number, type=F.TYPE_DOUBLE, label=F.LABEL_OPTIONAL)
            else:
                m.field.add(
                    name=field,
                    number=number,
                    type=F.TYPE_MESSAGE,
                    type_name=f".{PROTO_PACKAGE}.{kind}",
                    label=F.LABEL_OPTIONAL,
                )
    pool = descriptor_pool.DescriptorPool()
    pool.Add(fdp)
    return {
        name: message_factory.GetMessageClass(pool.FindMessageTypeByName(f"{PROTO_PACKAGE}.{name}"))
        for name in _MESSAGES
    }


PROTO = _build_proto_classes()
"""Message classes of package scotch_yoke.v1, by short name (e.g. PROTO["Reaction"])."""


def file_descriptor_set(message_class: type) -> bytes:
    """Serialized FileDescriptorSet of a message class and its dependencies (the MCAP schema data)."""
    fds = descriptor_pb2.FileDescriptorSet()
    seen: set[str] = set()

    def add(fd: FileDescriptor) -> None:
        for dep in fd.dependencies:
            if dep.name not in seen:
                seen.add(dep.name)
                add(dep)
        fd.CopyToProto(fds.file.add())

    add(message_class.DESCRIPTOR.file)  # type: ignore[attr-defined]
    return fds.SerializeToString()


def _unit(col: str) -> str:
    return COLUMN_BY_NAME[col].unit


def _meta(units: Mapping[str, str], doc: str) -> dict[str, str]:
    return {"units": json.dumps(dict(units)), "doc": doc}


def _columns_meta(fields: Mapping[str, str], prefix: str = "") -> tuple[dict[str, str], str]:
    """Units and doc of message fields that are trace columns (field -> column name)."""
    units = {prefix + f: COLUMN_BY_NAME[c].unit for f, c in fields.items()}
    doc = "; ".join(f"{prefix}{f}: {COLUMN_BY_NAME[c].doc}" for f, c in fields.items())
    return units, doc


def _quat_z(angle: float) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of a rotation by `angle` about z."""
    return 0.0, 0.0, math.sin(0.5 * angle), math.cos(0.5 * angle)


class McapRecorder(PartFileRecorder):
    """Records a run to an MCAP file at `path` (written as `<path>.part`, renamed at close).

    Implements the Recorder protocol: open(...), write(chunk) many times, close(...).
    """

    def __init__(
        self,
        path: Path | str,
        *,
        compression: str = "zstd",
        chunk_size: int = 512 * 1024,
    ) -> None:
        super().__init__(path)
        if compression not in ("zstd", "lz4", "none"):
            raise ValueError(f"compression must be 'zstd', 'lz4' or 'none', got {compression!r}")
        self._compression = {
            "zstd": CompressionType.ZSTD,
            "lz4": CompressionType.LZ4,
            "none": CompressionType.NONE,
        }[compression]
        self._chunk_size = chunk_size
        self._writer: Writer | None = None
        self._channels: dict[str, int] = {}
        self._has_controller = False
        self._rows = 0

    # --- Recorder protocol ---------------------------------------------------------------

    def open(self, *, mjcf_xml: str, scenario: dict, geometry: dict, has_controller: bool) -> None:
        """Create the file, write header, schemas, channels, attachments, metadata and /scene."""
        self._mark_opened()
        self._has_controller = bool(has_controller)
        # JSON first: a scenario or geometry that is not JSON fails before any file exists.
        scenario_json, geometry_json = to_json(scenario), to_json(geometry)
        self._create_part()
        try:
            self._write_start(mjcf_xml, scenario_json, geometry_json, geometry)
        except RecordingError:  # the run loop does not close a recorder whose open() failed
            self._release_file()
            raise

    def _write_start(self, mjcf_xml: str, scenario_json: str, geometry_json: str, geometry: dict) -> None:
        """Everything open() writes, flushed to the OS; RecordingError (remembered) on failure."""
        with self._guard():
            w = Writer(self._file, chunk_size=self._chunk_size, compression=self._compression)
            self._writer = w
            w.start(profile="", library=f"{APPLICATION} {__version__}")
            self._register_channels(w)
            w.add_attachment(0, 0, "model.xml", "application/xml", mjcf_xml.encode("utf-8"))
            w.add_attachment(0, 0, "scenario.json", "application/json", scenario_json.encode("utf-8"))
            w.add_metadata(
                "run",
                {
                    "application": APPLICATION,
                    "version": __version__,
                    "has_controller": "true" if self._has_controller else "false",
                    "geometry": geometry_json,
                    "time": "log_time = publish_time = simulation time in ns",
                },
            )
            w.add_metadata("scenario", {"json": scenario_json})
            self._write_scene(w, geometry)
            w.flush()  # schemas, channels and /scene on disk before the first row

    def write(self, chunk: Mapping[str, np.ndarray]) -> None:
        """Write the rows of `chunk` (every trace column, rows in time order) as messages, then
        close the MCAP chunk and flush it to the OS, so that a killed process loses at most the
        rows of the write under way."""
        accepted = self._accept(chunk, ready=self._writer is not None)
        if accepted is None:
            return
        cols, ns = accepted
        with self._guard():
            self._write_rows(cols, ns.tolist())
            assert self._writer is not None
            self._writer.flush()
            self._rows += len(ns)
            self._last_ns = int(ns[-1])

    def close(self, *, complete: bool, reason: str | None = None, verdict: str | None = None) -> None:
        """Write `run_status` (complete, reason, verdict), the summary and the footer, and rename
        the file. Idempotent.

        Raises RecordingError if finishing or renaming fails (the file then keeps
        its `.part` name). After an earlier write error it only releases the file,
        leaves the `.part` in place and does not raise again.
        """
        if self._closed:
            return
        self._closed = True
        if self._failed is not None or self._writer is None:
            self._release_file()
            return
        try:
            self._writer.add_metadata(
                "run_status",
                {
                    "complete": "true" if complete else "false",
                    "reason": reason or "",
                    "verdict": verdict or "",
                    "rows": str(self._rows),
                    "t_end_s": "" if self._last_ns is None else repr(self._last_ns / 1e9),
                },
            )
            self._writer.finish()
        except OSError as exc:
            self._release_file()
            self._failed = recording_error("could not write", self.part_path, exc)
            raise self._failed from exc
        f, self._file = self._file, None
        assert f is not None
        try:
            seal_part(f, self.part_path, self.path)
        except RecordingError as exc:
            self._failed = exc
            raise

    # --- internals -----------------------------------------------------------------------

    @contextlib.contextmanager
    def _guard(self) -> Iterator[None]:
        """Turn an OSError inside the block into this recorder's RecordingError (remembered)."""
        try:
            yield
        except OSError as exc:
            self._failed = recording_error("could not write", self.part_path, exc)
            raise self._failed from exc

    def _register_channels(self, w: Writer) -> None:
        schema_ids: dict[str, int] = {}

        def channel(topic: str, cls: type, metadata: dict[str, str]) -> None:
            name = cls.DESCRIPTOR.full_name  # type: ignore[attr-defined]
            if name not in schema_ids:
                schema_ids[name] = w.register_schema(
                    name=name, encoding="protobuf", data=file_descriptor_set(cls)
                )
            self._channels[topic] = w.register_channel(
                topic=topic, message_encoding="protobuf", schema_id=schema_ids[name], metadata=metadata
            )

        channel(
            "/joint_states",
            JointStates,
            _meta(
                {
                    "O.position": "rad", "O.velocity": "rad/s", "O.acceleration": "rad/s^2",
                    "O.effort": "N m", "rail.position": "m", "rail.velocity": "m/s",
                    "slot.position": "m",
                },
                "joint O: crank angle phi (unwrapped), speed dphi, acceleration ddphi, effort = "
                "actuator torque tau; joint rail: yoke displacement s, speed ds; joint slot: "
                "block position block_x along the slot",
            ),
        )
        channel("/actuator", PROTO["ActuatorTorque"], _meta(*_columns_meta({"tau": "tau"})))
        units: dict[str, str] = {}
        docs = []
        for joint, col in (("O", "F01"), ("A", "F21"), ("slot", "F23"), ("rail", "F03")):
            for f in ("fx", "fy", "fz", "magnitude_xy"):
                units[f"{joint}.{f}"] = "N"
            docs.append(f"{joint} = {col}: {COLUMN_BY_NAME[col].doc}")
        units["rail.moment_z"] = "N m"
        docs.append(f"rail.moment_z = M03: {COLUMN_BY_NAME['M03'].doc}")
        channel(
            "/reactions",
            PROTO["Reactions"],
            _meta(units, "; ".join(docs) + "; world axes; magnitude_xy = |(fx, fy)| (in-plane)"),
        )
        channel(
            "/springs",
            PROTO["Springs"],
            _meta(
                {f"{n}.{f}": u for n in SPRING_NAMES for f, u in (("length", "m"), ("force", "N"))},
                "per spring tendon (" + ", ".join(SPRING_NAMES) + "): length, compression force (>= 0)",
            ),
        )
        channel(
            "/friction",
            PROTO["Friction"],
            _meta(*_columns_meta({k: k for k in ("fric_O", "fric_A", "fric_total", "fric_slot", "fric_rail")})),
        )
        if self._has_controller:
            units, docs = {}, []
            for part, fields in (
                ("reference", ("phi_ref", "dphi_ref")),
                ("observer", ("phi_hat", "dphi_hat", "d_hat", "D_hat_torque")),
                ("command", ("u",)),
            ):
                # D_hat is D_hat_torque: d_hat and D_hat would clash in protobuf's camelCase names.
                u, d = _columns_meta({f: f.removesuffix("_torque") for f in fields}, prefix=f"{part}.")
                units.update(u)
                docs.append(d)
            channel("/controller", PROTO["Controller"], _meta(units, "; ".join(docs)))
        channel(
            "/tf",
            FrameTransforms,
            _meta(
                {"translation": "m"},
                "poses in frame 'world': crank (rotation phi about z at O), "
                "block (translation (block_x, s, 0)), yoke (translation (0, s, 0))",
            ),
        )
        channel(
            "/scene",
            SceneUpdate,
            _meta({"*": "m"}, "static shapes of the mechanism, frame-locked to the /tf frames"),
        )

    def _write_scene(self, w: Writer, g: Mapping[str, Any]) -> None:
        """One SceneUpdate at t = 0 with the shapes, in the frames that /tf moves."""
        l = float(g["crank_length"])
        r = float(g["pin_radius"])
        bhx, bhy = (float(v) for v in g["block_half_size"])
        yhx, yhy = (float(v) for v in g["yoke_half_size"])
        slot = float(g["slot_half_length"])
        rail = float(g["rail_half_length"])
        hz = max(r, 0.005)  # drawing thickness along z (the plant is planar)
        grey, steel, blue, orange = (
            Color(r=0.6, g=0.6, b=0.6, a=1.0),
            Color(r=0.45, g=0.5, b=0.55, a=1.0),
            Color(r=0.2, g=0.45, b=0.85, a=1.0),
            Color(r=0.95, g=0.55, b=0.1, a=1.0),
        )

        def cube(cx: float, cy: float, cz: float, sx: float, sy: float, sz: float, color: Color) -> CubePrimitive:
            c = CubePrimitive(color=color)
            c.pose.position.x, c.pose.position.y, c.pose.position.z = cx, cy, cz
            c.pose.orientation.w = 1.0
            c.size.x, c.size.y, c.size.z = sx, sy, sz
            return c

        def sphere(p: Any, d: float, color: Color) -> SpherePrimitive:
            s = SpherePrimitive(color=color)
            s.pose.position.x, s.pose.position.y, s.pose.position.z = (float(v) for v in p)
            s.pose.orientation.w = 1.0
            s.size.x = s.size.y = s.size.z = d
            return s

        slot_hw = bhy  # the slot is as wide as the block
        bar_h = max(yhy - slot_hw, 1e-3)
        yoke_cubes = [
            cube(0, +(slot_hw + bar_h / 2), 0, 2 * yhx, bar_h, 2 * hz, steel),
            cube(0, -(slot_hw + bar_h / 2), 0, 2 * yhx, bar_h, 2 * hz, steel),
        ]
        end = yhx - slot
        if end > 1e-6:
            for sgn in (-1, 1):
                yoke_cubes.append(cube(sgn * (slot + end / 2), 0, 0, end, 2 * slot_hw, 2 * hz, steel))
        entities = [
            SceneEntity(
                frame_id=WORLD_FRAME,
                id="frame",
                frame_locked=True,
                cubes=[cube(sgn * yhx, 0, -2 * hz, hz, 2 * rail, hz, grey) for sgn in (-1, 1)],
                spheres=[sphere((0, 0, 0), 2 * r, grey)]
                + [sphere(p, r, grey) for p in g["spring_frame_anchors"]],
            ),
            SceneEntity(
                frame_id="crank",
                id="crank",
                frame_locked=True,
                cubes=[cube(l / 2, 0, 2 * hz, l, 2 * r, hz, orange)],
                spheres=[sphere((l, 0, 0), 2 * r, orange)],
            ),
            SceneEntity(
                frame_id="block",
                id="block",
                frame_locked=True,
                cubes=[cube(0, 0, 0, 2 * bhx, 2 * bhy, 2 * hz, blue)],
            ),
            SceneEntity(
                frame_id="yoke",
                id="yoke",
                frame_locked=True,
                cubes=yoke_cubes,
                spheres=[sphere(p, r, steel) for p in g["spring_yoke_anchors"]],
            ),
        ]
        msg = SceneUpdate(entities=entities)
        w.add_message(self._channels["/scene"], log_time=0, publish_time=0, data=msg.SerializeToString())

    def _write_rows(self, cols: dict[str, np.ndarray], ns: list[int]) -> None:
        w = self._writer
        assert w is not None
        add = w.add_message
        ch = self._channels
        c_js, c_act, c_reac, c_spr, c_fric, c_tf = (
            ch[k] for k in ("/joint_states", "/actuator", "/reactions", "/springs", "/friction", "/tf")
        )
        P = PROTO

        # Python floats once per column: numpy scalar access per element is slow.
        L = {k: v.tolist() for k, v in cols.items()}
        mags = {k: in_plane(cols[k]).tolist() for k in ("F01", "F21", "F23", "F03")}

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
        ctrl = P["Controller"]() if self._has_controller else None

        for i, t_ns in enumerate(ns):
            phi = L["phi"][i]
            s = L["s"][i]
            js.timestamp.FromNanoseconds(t_ns)
            jO.position, jO.velocity, jO.acceleration, jO.effort = phi, L["dphi"][i], L["ddphi"][i], L["tau"][i]
            jrail.position, jrail.velocity = s, L["ds"][i]
            jslot.position = L["block_x"][i]
            add(c_js, t_ns, js.SerializeToString(), t_ns)

            act.tau = L["tau"][i]
            add(c_act, t_ns, act.SerializeToString(), t_ns)

            for m, key in joints:
                m.fx, m.fy, m.fz = L[key][i]
                m.magnitude_xy = mags[key][i]
            reac.rail.moment_z = L["M03"][i]
            add(c_reac, t_ns, reac.SerializeToString(), t_ns)

            lengths, forces = L["spring_length"][i], L["spring_force"][i]
            for k, m in enumerate(spring_msgs):
                m.length, m.force = lengths[k], forces[k]
            add(c_spr, t_ns, springs.SerializeToString(), t_ns)

            fric.fric_O, fric.fric_A, fric.fric_total = L["fric_O"][i], L["fric_A"][i], L["fric_total"][i]
            fric.fric_slot, fric.fric_rail = L["fric_slot"][i], L["fric_rail"][i]
            add(c_fric, t_ns, fric.SerializeToString(), t_ns)

            if ctrl is not None:
                ctrl.reference.phi_ref, ctrl.reference.dphi_ref = L["phi_ref"][i], L["dphi_ref"][i]
                o = ctrl.observer
                o.phi_hat, o.dphi_hat = L["phi_hat"][i], L["dphi_hat"][i]
                o.d_hat, o.D_hat_torque = L["d_hat"][i], L["D_hat"][i]
                ctrl.command.u = L["u"][i]
                add(ch["/controller"], t_ns, ctrl.SerializeToString(), t_ns)

            for tr in (t_crank, t_block, t_yoke):
                tr.timestamp.FromNanoseconds(t_ns)
            r = t_crank.rotation
            r.x, r.y, r.z, r.w = _quat_z(phi)
            t_block.translation.x, t_block.translation.y = L["block_x"][i], s
            t_yoke.translation.y = s
            add(c_tf, t_ns, tf.SerializeToString(), t_ns)
