"""Reading a run's `run.mcap` back: the one MCAP reader (`scotch-yoke report`, `recover`,
`Result.signals("recording")`): trace columns, and the file's attachments and metadata.
(`recover` also salvages a killed run's records with mcap's StreamReader, to rewrite them.)

The recorder writes every column of `trace.COLUMNS` at the recording rate (see mcap_recorder's
channel table); this decodes the messages with the protobuf classes of the schemas stored in
the file itself, so no schema compiler or `mcap-protobuf-support` is needed. Columns without a
channel in the file (the controller's, in a constant-speed run) stay NaN.
"""

from __future__ import annotations

import errno
from array import array
from collections import defaultdict
from pathlib import Path
from typing import Any, Callable

import numpy as np
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader
from mcap.records import Schema

from ..model.trace import COLUMNS, SPRING_NAMES, Trace
from ..errors import RecordingError
from ..rundir.run_folder import recording_error


def _message_classes(schema: Schema) -> Any:
    """The protobuf class of a schema stored in the file (a FileDescriptorSet)."""
    fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    pool = descriptor_pool.DescriptorPool()
    for fd in fds.file:
        pool.Add(fd)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))


def _joint_states(m: Any) -> dict[str, float]:
    j = {joint.name: joint for joint in m.joints}
    return {"phi": j["O"].position, "dphi": j["O"].velocity, "ddphi": j["O"].acceleration,
            "s": j["rail"].position, "ds": j["rail"].velocity, "block_x": j["slot"].position}


def _reactions(m: Any) -> dict[str, Any]:
    out: dict[str, Any] = {col: (r.fx, r.fy, r.fz) for col, r in
                           (("F01", m.O), ("F21", m.A), ("F23", m.slot), ("F03", m.rail))}
    out["M03"] = m.rail.moment_z
    return out


def _springs(m: Any) -> dict[str, Any]:
    springs = [getattr(m, name) for name in SPRING_NAMES]
    return {"spring_length": tuple(s.length for s in springs), "spring_force": tuple(s.force for s in springs)}


def _friction(m: Any) -> dict[str, float]:
    return {k: getattr(m, k) for k in ("fric_O", "fric_A", "fric_total", "fric_slot", "fric_rail")}


def _controller(m: Any) -> dict[str, float]:
    r, o, c = m.reference, m.observer, m.command
    return {"phi_ref": r.phi_ref, "dphi_ref": r.dphi_ref, "phi_hat": o.phi_hat, "dphi_hat": o.dphi_hat,
            "d_hat": o.d_hat, "D_hat": o.D_hat_torque, "u": c.u}


_TOPICS: dict[str, Callable[[Any], dict[str, Any]]] = {
    "/joint_states": _joint_states,
    "/actuator": lambda m: {"tau": m.tau},
    "/reactions": _reactions,
    "/springs": _springs,
    "/friction": _friction,
    "/controller": _controller,
}


def read_columns(mcap_path: Path | str) -> dict[str, np.ndarray]:
    """The trace columns (`trace.COLUMNS` names and shapes, SI units) held by a valid MCAP
    written by McapRecorder, one row per recorded time stamp; `t` [s] is log_time / 1e9.

    A row is kept only if every data channel of the file has a message at its time (so a row
    cut in two by a truncation is dropped). Columns of a channel the file lacks (the
    controller's, for a run without one) are NaN, as in a Trace."""
    mcap_path = Path(mcap_path)
    times: dict[str, array] = defaultdict(lambda: array("q"))  # topic -> log times [ns]
    data: dict[str, dict[str, array]] = defaultdict(lambda: defaultdict(lambda: array("d")))  # topic -> key -> flat
    try:
        with open(mcap_path, "rb") as f:
            reader = make_reader(f)
            classes: dict[int, Any] = {}
            for schema, channel, message in reader.iter_messages(topics=list(_TOPICS)):
                if schema is None:
                    continue
                cls = classes.get(schema.id) or classes.setdefault(schema.id, _message_classes(schema))
                topic = channel.topic
                times[topic].append(message.log_time)
                for key, v in _TOPICS[topic](cls.FromString(message.data)).items():
                    if isinstance(v, tuple):
                        data[topic][key].extend(v)
                    else:
                        data[topic][key].append(v)
    except OSError as exc:
        if exc.errno != errno.EINVAL:  # EINVAL: the reader sought before the start of a file too short for its footer
            raise recording_error("cannot read", mcap_path, exc) from exc
        raise RecordingError(f"cannot read {mcap_path}: truncated or corrupt (shorter than an MCAP footer)",
                             mcap_path) from exc
    except Exception as exc:  # cut short (mcap's EndOfFile, RecordLengthLimitExceeded) or bytes altered (zstd,
        # protobuf, descriptor errors, of many types): the file's fault, named with the error raised
        why = " ".join(f"{type(exc).__name__}: {exc}".split())
        raise RecordingError(f"cannot read {mcap_path}: truncated or corrupt ({why})", mcap_path) from exc
    present = [t for t in _TOPICS if t in times]
    common = None
    for topic in present:
        ts = np.unique(np.frombuffer(times[topic], dtype=np.int64))
        common = ts if common is None else np.intersect1d(common, ts, assume_unique=True)
    common = np.zeros(0, dtype=np.int64) if common is None else common
    n = len(common)
    cols = {c.name: np.full((n, *c.shape), np.nan) for c in COLUMNS}
    cols["t"] = common.astype(np.float64) / 1e9
    for topic in present:
        ts = np.frombuffer(times[topic], dtype=np.int64)
        uniq, first = np.unique(ts, return_index=True)  # the first message at each time
        rows = first[np.searchsorted(uniq, common)]
        for key, flat in data[topic].items():
            per_row = np.frombuffer(flat, dtype=np.float64).reshape(len(ts), -1)
            cols[key][:] = per_row[rows].reshape(cols[key].shape)
    return cols


def read_file_records(path: Path | str) -> tuple[dict[str, bytes], dict[str, dict[str, str]]]:
    """The attachments (name -> data) and metadata (name -> key -> value) of a finished MCAP."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        attachments = {a.name: a.data for a in reader.iter_attachments()}
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    return attachments, metadata


def read_trace(path: Path | str) -> Trace:
    """Every complete recorded row of `path` as a `Trace` (rows in time order, at the recording
    rate): `read_columns` in a Trace's buffers."""
    columns = read_columns(path)
    n = len(columns["t"])
    tr = Trace(max(1, n))
    tr.n = n
    for name, values in columns.items():
        tr.buffers[name][:n] = values
    return tr


__all__ = ["read_columns", "read_file_records", "read_trace"]
