"""What run.mcap holds: every signal of a run as protobuf messages on a few named channels.

Encoding: protobuf (schema encoding `protobuf`, message encoding `protobuf`),
zstd-compressed chunks. Why protobuf rather than JSON: the Rerun viewer (0.41, 0.46)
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

Channels (log_time = publish_time = simulation time in ns, round(t * 1e9), so t >= 0;
one message per recorded row on each channel, except /scene). Related signals
share a message (nested, named sub-messages): 7 messages a row instead of 15.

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
"""

from __future__ import annotations

import json
import math
from typing import Any, Collection, Mapping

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

from ..model.trace import COLUMN_BY_NAME, SPRING_NAMES, in_plane
from .mcap_messages import TIME, Layout, RowMessages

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


def _meta(units: Mapping[str, str], doc: str) -> dict[str, str]:
    return {"units": json.dumps(dict(units)), "doc": doc}


def _columns_meta(fields: Mapping[str, str], prefix: str = "") -> tuple[dict[str, str], str]:
    """Units and doc of message fields that are trace columns (field -> column name)."""
    units = {prefix + f: COLUMN_BY_NAME[c].unit for f, c in fields.items()}
    doc = "; ".join(f"{prefix}{f}: {COLUMN_BY_NAME[c].doc}" for f, c in fields.items())
    return units, doc


def channels(has_controller: bool) -> list[tuple[str, type, dict[str, str]]]:
    """(topic, message class, metadata: units and doc) of every channel, in the order they are
    registered; /controller only with a controller."""
    out = [
        ("/joint_states", ROW_MESSAGES["/joint_states"], _meta(
            {"O.position": "rad", "O.velocity": "rad/s", "O.acceleration": "rad/s^2", "O.effort": "N m",
             "rail.position": "m", "rail.velocity": "m/s", "slot.position": "m"},
            "joint O: crank angle phi (unwrapped), speed dphi, acceleration ddphi, effort = "
            "actuator torque tau; joint rail: yoke displacement s, speed ds; joint slot: "
            "block position block_x along the slot")),
        ("/actuator", ROW_MESSAGES["/actuator"], _meta(*_columns_meta({"tau": "tau"}))),
        ("/reactions", ROW_MESSAGES["/reactions"], _reactions_meta()),
        ("/springs", ROW_MESSAGES["/springs"], _meta(
            {f"{n}.{f}": u for n in SPRING_NAMES for f, u in (("length", "m"), ("force", "N"))},
            "per spring tendon (" + ", ".join(SPRING_NAMES) + "): length, compression force (>= 0)")),
        ("/friction", ROW_MESSAGES["/friction"],
         _meta(*_columns_meta({k: k for k in ("fric_O", "fric_A", "fric_total", "fric_slot", "fric_rail")}))),
    ]
    if has_controller:
        out.append(("/controller", ROW_MESSAGES["/controller"], _controller_meta()))
    return out + [
        ("/tf", ROW_MESSAGES["/tf"], _meta(
            {"translation": "m"},
            "poses in frame 'world': crank (rotation phi about z at O), "
            "block (translation (block_x, s, 0)), yoke (translation (0, s, 0))")),
        ("/scene", SceneUpdate, _meta({"*": "m"}, "static shapes of the mechanism, frame-locked to the /tf frames")),
    ]


def _reactions_meta() -> dict[str, str]:
    units: dict[str, str] = {}
    docs = []
    for joint, col in (("O", "F01"), ("A", "F21"), ("slot", "F23"), ("rail", "F03")):
        for f in ("fx", "fy", "fz", "magnitude_xy"):
            units[f"{joint}.{f}"] = "N"
        docs.append(f"{joint} = {col}: {COLUMN_BY_NAME[col].doc}")
    units["rail.moment_z"] = "N m"
    docs.append(f"rail.moment_z = M03: {COLUMN_BY_NAME['M03'].doc}")
    return _meta(units, "; ".join(docs) + "; world axes; magnitude_xy = |(fx, fy)| (in-plane)")


def _controller_meta() -> dict[str, str]:
    units: dict[str, str] = {}
    docs = []
    for part, fields in (
        ("reference", ("phi_ref", "dphi_ref")),
        ("observer", ("phi_hat", "dphi_hat", "d_hat", "D_hat_torque")),
        ("command", ("u",)),
    ):
        # D_hat is D_hat_torque: d_hat and D_hat would clash in protobuf's camelCase names.
        u, d = _columns_meta({f: f.removesuffix("_torque") for f in fields}, prefix=f"{part}.")
        units.update(u)
        docs.append(d)
    return _meta(units, "; ".join(docs))


# --- /scene: the mechanism's static shapes --------------------------------------------------

_GREY = Color(r=0.6, g=0.6, b=0.6, a=1.0)
_STEEL = Color(r=0.45, g=0.5, b=0.55, a=1.0)
_BLUE = Color(r=0.2, g=0.45, b=0.85, a=1.0)
_ORANGE = Color(r=0.95, g=0.55, b=0.1, a=1.0)


def _cube(cx: float, cy: float, cz: float, sx: float, sy: float, sz: float, color: Color) -> CubePrimitive:
    c = CubePrimitive(color=color)
    c.pose.position.x, c.pose.position.y, c.pose.position.z = cx, cy, cz
    c.pose.orientation.w = 1.0
    c.size.x, c.size.y, c.size.z = sx, sy, sz
    return c


def _sphere(p: Any, d: float, color: Color) -> SpherePrimitive:
    s = SpherePrimitive(color=color)
    s.pose.position.x, s.pose.position.y, s.pose.position.z = (float(v) for v in p)
    s.pose.orientation.w = 1.0
    s.size.x = s.size.y = s.size.z = d
    return s


def _yoke_cubes(g: Mapping[str, Any], hz: float) -> list[CubePrimitive]:
    """The yoke's two bars either side of the slot, and its two ends beyond the slot."""
    bhy = float(g["block_half_size"][1])
    yhx, yhy = (float(v) for v in g["yoke_half_size"])
    slot = float(g["slot_half_length"])
    slot_hw = bhy  # the slot is as wide as the block
    bar_h = max(yhy - slot_hw, 1e-3)
    cubes = [
        _cube(0, +(slot_hw + bar_h / 2), 0, 2 * yhx, bar_h, 2 * hz, _STEEL),
        _cube(0, -(slot_hw + bar_h / 2), 0, 2 * yhx, bar_h, 2 * hz, _STEEL),
    ]
    end = yhx - slot
    if end > 1e-6:
        for sgn in (-1, 1):
            cubes.append(_cube(sgn * (slot + end / 2), 0, 0, end, 2 * slot_hw, 2 * hz, _STEEL))
    return cubes


def scene_update(g: Mapping[str, Any]) -> SceneUpdate:
    """The /scene message (at t = 0): the shapes of the geometry `g` (Plant.geometry()), in the
    frames that /tf moves."""
    l = float(g["crank_length"])
    r = float(g["pin_radius"])
    bhx, bhy = (float(v) for v in g["block_half_size"])
    yhx = float(g["yoke_half_size"][0])
    rail = float(g["rail_half_length"])
    hz = max(r, 0.005)  # drawing thickness along z (the plant is planar)
    return SceneUpdate(entities=[
        SceneEntity(frame_id=WORLD_FRAME, id="frame", frame_locked=True,
                    cubes=[_cube(sgn * yhx, 0, -2 * hz, hz, 2 * rail, hz, _GREY) for sgn in (-1, 1)],
                    spheres=[_sphere((0, 0, 0), 2 * r, _GREY)] + [_sphere(p, r, _GREY) for p in g["spring_frame_anchors"]]),
        SceneEntity(frame_id="crank", id="crank", frame_locked=True,
                    cubes=[_cube(l / 2, 0, 2 * hz, l, 2 * r, hz, _ORANGE)], spheres=[_sphere((l, 0, 0), 2 * r, _ORANGE)]),
        SceneEntity(frame_id="block", id="block", frame_locked=True, cubes=[_cube(0, 0, 0, 2 * bhx, 2 * bhy, 2 * hz, _BLUE)]),
        SceneEntity(frame_id="yoke", id="yoke", frame_locked=True, cubes=_yoke_cubes(g, hz),
                    spheres=[_sphere(p, r, _STEEL) for p in g["spring_yoke_anchors"]]),
    ])


# --- the messages of a row ------------------------------------------------------------------

def row_values(cols: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The value columns LAYOUTS name, from the trace columns of a chunk (each (n,))."""
    v = {k: cols[k] for k in _SCALARS}
    for col in ("F01", "F21", "F23", "F03"):
        a = cols[col]
        v[f"{col}.x"], v[f"{col}.y"], v[f"{col}.z"] = a[:, 0], a[:, 1], a[:, 2]
        v[f"{col}.xy"] = in_plane(a)
    for k in range(len(SPRING_NAMES)):
        v[f"spring_length.{k}"] = cols["spring_length"][:, k]
        v[f"spring_force.{k}"] = cols["spring_force"][:, k]
    # the crank's rotation phi about z as a quaternion (0, 0, sin(phi/2), cos(phi/2)), with
    # math.sin/cos (libm) of each half angle: numpy's vectorised sin may differ in the last bit
    half = (0.5 * cols["phi"]).tolist()
    v["crank.qz"] = np.array([math.sin(a) for a in half])
    v["crank.qw"] = np.array([math.cos(a) for a in half])
    return v


_SCALARS = ("phi", "dphi", "ddphi", "tau", "s", "ds", "block_x", "M03", "fric_O", "fric_A", "fric_total",
            "fric_slot", "fric_rail", "phi_ref", "dphi_ref", "phi_hat", "dphi_hat", "d_hat", "D_hat", "u")


def _reaction(col: str, moment: str | None = None) -> Layout:
    fields = (("fx", f"{col}.x"), ("fy", f"{col}.y"), ("fz", f"{col}.z"), ("magnitude_xy", f"{col}.xy"))
    return fields + ((("moment_z", moment),) if moment else ())


def _transform(child: str, translation: Layout | None, rotation: Layout) -> Layout:
    fields: tuple = (("timestamp", TIME), ("parent_frame_id", WORLD_FRAME), ("child_frame_id", child))
    return fields + ((("translation", translation),) if translation else ()) + (("rotation", rotation),)


# What each channel's message holds, field by field (mcap_messages.Layout): the message set per
# row that the module docstring's table describes. Fields left out are absent (Foxglove's
# optional doubles) or zero (proto3 doubles: x and y of the crank's rotation).
LAYOUTS: dict[str, Layout] = {
    "/joint_states": (
        ("timestamp", TIME),
        ("joints", (("name", "O"), ("position", "phi"), ("velocity", "dphi"), ("acceleration", "ddphi"),
                    ("effort", "tau"))),
        ("joints", (("name", "rail"), ("position", "s"), ("velocity", "ds"))),
        ("joints", (("name", "slot"), ("position", "block_x"))),
    ),
    "/actuator": (("tau", "tau"),),
    "/reactions": (("O", _reaction("F01")), ("A", _reaction("F21")), ("slot", _reaction("F23")),
                   ("rail", _reaction("F03", "M03"))),
    "/springs": tuple((name, (("length", f"spring_length.{k}"), ("force", f"spring_force.{k}")))
                      for k, name in enumerate(SPRING_NAMES)),
    "/friction": tuple((k, k) for k in ("fric_O", "fric_A", "fric_total", "fric_slot", "fric_rail")),
    "/controller": (
        ("reference", (("phi_ref", "phi_ref"), ("dphi_ref", "dphi_ref"))),
        ("observer", (("phi_hat", "phi_hat"), ("dphi_hat", "dphi_hat"), ("d_hat", "d_hat"),
                      ("D_hat_torque", "D_hat"))),
        ("command", (("u", "u"),)),
    ),
    "/tf": (
        ("transforms", _transform("crank", None, (("z", "crank.qz"), ("w", "crank.qw")))),
        ("transforms", _transform("block", (("x", "block_x"), ("y", "s")), (("w", 1.0),))),
        ("transforms", _transform("yoke", (("y", "s"),), (("w", 1.0),))),
    ),
}
ROW_MESSAGES: dict[str, type] = {
    "/joint_states": JointStates,
    "/actuator": PROTO["ActuatorTorque"],
    "/reactions": PROTO["Reactions"],
    "/springs": PROTO["Springs"],
    "/friction": PROTO["Friction"],
    "/controller": PROTO["Controller"],
    "/tf": FrameTransforms,
}
"""The message class of each channel with one message a row, in the order a row's messages
are written."""


def row_messages(topics: Collection[str]) -> RowMessages:
    """The messages of a row on those channels of ROW_MESSAGES that `topics` has (no
    /controller without a controller), in ROW_MESSAGES' order (`row_topics`)."""
    return RowMessages([(ROW_MESSAGES[topic], LAYOUTS[topic]) for topic in row_topics(topics)])


def row_topics(topics: Collection[str]) -> list[str]:
    """The topics of ROW_MESSAGES that `topics` has, in the order a row's messages are made."""
    return [topic for topic in ROW_MESSAGES if topic in topics]


__all__ = ["APPLICATION", "LAYOUTS", "PROTO", "PROTO_PACKAGE", "ROW_MESSAGES", "WORLD_FRAME", "channels",
           "file_descriptor_set", "row_messages", "row_topics", "row_values", "scene_update"]
