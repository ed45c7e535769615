"""Shared test support: a closed-form synthetic trace, a chunked recording driver, and readers
that open MCAP and RRD files with the formats' own libraries (mcap + protobuf, rerun.chunk)."""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from scotch_yoke_sim.model.trace import SPRING_NAMES, Trace

L, W = 0.1, 10 * math.pi
M1, M2, M3 = 3.0, 0.5, 5.0
K = M3 * W**2
F01_ABS = (M1 * L / 2 + M2 * L) * W**2
F21_ABS = M2 * L * W**2
GEOMETRY = {
    "crank_length": L,
    "pin_radius": 0.01,
    "block_half_size": [0.02, 0.015],
    "yoke_half_size": [0.16, 0.05],
    "slot_half_length": 0.12,
    "rail_half_length": 0.2,
    "spring_frame_anchors": [[-0.1, 0.25, 0.0], [0.1, 0.25, 0.0], [-0.1, -0.25, 0.0], [0.1, -0.25, 0.0]],
    "spring_yoke_anchors": [[-0.1, 0.05, 0.0], [0.1, 0.05, 0.0], [-0.1, -0.05, 0.0], [0.1, -0.05, 0.0]],
    "spring_names": list(SPRING_NAMES),
    "spring_free_length": 0.2,
}
MJCF = '<mujoco model="scotch_yoke"><worldbody/></mujoco>'
SCENARIO = {"name": "synthetic", "duration": 2.0, "omega": W, "params": {"l": L, "m3": M3}}

EXPECTED_TOPICS = {"/joint_states", "/actuator", "/reactions", "/springs", "/friction", "/tf", "/scene"}


def constant_speed_trace(duration: float, rate: float, *, controller: bool) -> Trace:
    """Closed-form balanced motion at constant speed, sampled at `rate`."""
    n = int(round(duration * rate)) + 1
    tr = Trace(n)
    b = tr.buffers
    t = np.arange(n) / rate
    phi = W * t
    c, s, z = np.cos(phi), np.sin(phi), np.zeros(n)
    b["t"][:] = t
    b["phi"][:] = phi
    b["dphi"][:] = W
    b["ddphi"][:] = 0.0
    b["s"][:] = L * s
    b["ds"][:] = L * W * c
    b["block_x"][:] = L * c
    b["tau"][:] = 0.4839
    b["F01"][:] = F01_ABS * np.stack([c, s, z], axis=1)
    b["F21"][:] = -F21_ABS * np.stack([c, s, z], axis=1)
    b["F23"][:] = 0.0
    b["F03"][:] = np.stack([z, z, np.full(n, M3 * 9.81)], axis=1)
    b["M03"][:] = 0.0
    y = L * s
    b["spring_length"][:] = np.stack([0.2 - y, 0.2 - y, 0.2 + y, 0.2 + y], axis=1)
    up, down = K / 2 * np.maximum(y, 0), K / 2 * np.maximum(-y, 0)
    b["spring_force"][:] = np.stack([up, up, down, down], axis=1)
    b["fric_O"][:] = 0.3871
    b["fric_A"][:] = 0.0968
    b["fric_total"][:] = -0.4839
    b["fric_slot"][:] = 0.0
    b["fric_rail"][:] = 0.0
    if controller:
        e = np.exp(-t)
        b["phi_ref"][:] = phi
        b["dphi_ref"][:] = W
        b["phi_hat"][:] = phi + 1e-3 * e
        b["dphi_hat"][:] = W - 0.1 * e
        b["d_hat"][:] = -0.48 * (1 - e)
        b["D_hat"][:] = -0.4839 * (1 - e)
        b["u"][:] = 0.48 * (1 - e)
    tr.n = n
    return tr


def record(rec, tr: Trace, *, chunk: int, controller: bool, stop_after: int | None = None,
           reason: str | None = None) -> int:
    """Record `tr` with recorder `rec` in chunks of `chunk` rows; stop after `stop_after` chunks
    (interrupted, closed with complete=False). Returns the rows written."""
    rec.open(mjcf_xml=MJCF, scenario=SCENARIO, geometry=GEOMETRY, has_controller=controller)
    rows = 0
    try:
        for k, start in enumerate(range(0, tr.n, chunk)):
            if stop_after is not None and k == stop_after:
                raise KeyboardInterrupt
            cols = tr.columns(start, start + chunk)
            rec.write(cols)
            rows += len(cols["t"])
    except KeyboardInterrupt:
        rec.close(complete=False, reason=reason)
    else:
        rec.close(complete=True)
    return rows


def read_mcap(path: Path) -> dict:
    """Everything in the file, decoded with mcap's reader and the protobuf DecoderFactory."""
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        messages: dict[str, list] = defaultdict(list)
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            messages[channel.topic].append((message.log_time, message.publish_time, decoded))
        attachments = {a.name: a for a in reader.iter_attachments()}
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    return {"summary": summary, "messages": messages, "attachments": attachments, "metadata": metadata}


class Rrd:
    """What Rerun's reader finds in an .rrd: per entity, the rows on `sim_time` and the static data."""

    def __init__(self, path: Path) -> None:
        reader = rr.chunk.RrdReader(path)
        self.recordings = reader.recordings()
        self.blueprints = reader.blueprints()
        try:  # a finished Rerun file: its footer's manifest is there (a streamed .part has none)
            reader.store()
            self.finished = True
        except RuntimeError:
            self.finished = False
        self.static: dict[str, dict[str, list]] = defaultdict(dict)
        rows: dict[str, list[tuple[int, dict]]] = defaultdict(list)
        for chunk in reader.stream():
            rb = chunk.to_record_batch()
            comps = [n for n in rb.schema.names if ":" in n]
            if chunk.is_static:
                for n in comps:
                    self.static[chunk.entity_path][n] = rb.column(n).to_pylist()
            elif "sim_time" in chunk.timeline_names:
                t = rb.column("sim_time").cast(pa.int64()).to_numpy()
                cols = {n: rb.column(n).to_pylist() for n in comps}
                for i, ti in enumerate(t):
                    rows[chunk.entity_path].append((int(ti), {n: v[i] for n, v in cols.items() if v[i] is not None}))
        self.rows = {e: sorted(r, key=lambda x: x[0]) for e, r in rows.items()}
        self.view_names: set[str] = set()
        for bp in self.blueprints:
            for chunk in reader.stream(store=bp):
                rb = chunk.to_record_batch()
                if "ViewBlueprint:display_name" in rb.schema.names:
                    self.view_names.update(v[0] for v in rb.column("ViewBlueprint:display_name").to_pylist() if v)

    def times(self, entity: str) -> np.ndarray:
        return np.array([t for t, _ in self.rows[entity]], dtype=np.int64)

    def component(self, entity: str, name: str) -> list:
        return [c[name] for _, c in self.rows[entity] if name in c]

    def scalars(self, entity: str) -> np.ndarray:
        return np.array([v[0] for v in self.component(entity, "Scalars:scalars")])


def segment_rows(folder: Path, entity: str = "/plots/torque/tau") -> int:
    """Rows of `entity` in the RRD segments in `folder` (an unfinished recording's run.rrd.part/),
    each opened with Rerun's reader as a finished file (`store()` needs its footer); the test fails
    if one is not. A segment still under its temporary name (`000007.rrd.part`, a kill while it
    was written) is not counted."""
    assert folder.is_dir(), folder
    names = sorted(p.name for p in folder.iterdir() if not p.name.endswith(".rrd.part"))
    assert all(n.endswith(".rrd") for n in names), names
    rows = 0
    for name in names:
        reader = rr.chunk.RrdReader(folder / name)
        reader.store()
        rows += sum(c.num_rows for c in reader.stream() if c.entity_path == entity and not c.is_static)
    return rows


def closed_loop_toml(name: str, description: str) -> str:
    """A closed-loop scenario file of 8 s (friction from 4 s, T_P = T_R = 0.1 s) for tests that
    stop, kill or starve a real run of the command."""
    return f"""
[scenario]
name = "{name}"
kind = "closed-loop"
description = "{description}"
[run]
duration = 8.0
friction_start = 4.0
[controller]
mode = "torque-observer"
T_P = 0.1
T_R = 0.1
rate_hz = 1000
"""


CL = '[scenario]\nname = "x"\nkind = "closed-loop"\n'
"""The head of a closed-loop scenario file (the scenario tests add tables to it)."""
CS = '[scenario]\nname = "x"\nkind = "constant-speed"\n'
"""The head of a constant-speed scenario file."""


def write_scenario(tmp_path: Path, text: str, name: str = "scenario.toml") -> Path:
    """`text` as the scenario file tmp_path/name; its path."""
    path = tmp_path / name
    path.write_text(text)
    return path


MOTOR_TOML = ('[[motor]]\nname = "M"\nrated_torque = 5.0\npeak_torque = 100.0\nrated_speed = 1000.0\nmax_speed = 1000.0\n'
              'rotor_inertia = 0.0\ntorque_constant = 1.0\nwinding_resistance = 1.0\n')
"""A catalogue of one direct drive "M" rated 5 N m (peak, speeds far out of reach)."""
