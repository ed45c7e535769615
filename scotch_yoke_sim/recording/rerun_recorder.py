"""Rerun recorder: a `.rrd` with the animated mechanism, the time series and a blueprint
(what it holds: `recording.rerun_layout`).

Which series exist is fixed at `open()` by `has_controller`. Time series go
out with `send_columns`, batched to at least `batch_rows` rows per call
(default 400: 2 s at the default 200 Hz; sending every 0.5 s write on its own
makes the file 1.6 times larger). Queued rows are the recorder's only
growing memory, so it stays bounded; the file on disk lags the MCAP by at
most that batch (`recover` rebuilds a killed run's RRD from the MCAP).

How the file is written (`recording.rrd_segments`): the SDK encodes into a binary stream in
memory; every batch sent (as well as `open()` and `close()`) drains it, and each read, a whole
RRD, is written as it is to the next numbered segment, `run.rrd.part/000001.rrd`, ... (under a
temporary name, renamed once written, handed to the OS; no byte of Rerun's framing is read).
Memory stays at about one batch whatever the run's length; a run killed outright leaves whole
segments up to its last batch (each one `RrdReader(...).store()` and `rerun rrd verify` accept;
the viewer opens the folder); a write error (full disk, EACCES, file size limit) is an OSError
in this process, raised as RecordingError at once with its reason. `close()` (also for an
interrupted run, whose `events` log says so) joins the segments with Rerun's own tool,
`rerun rrd optimize` (its chunks compacted, the footer with the manifest that
`rerun.chunk.RrdReader(...).store()` and `rerun rrd verify` want), into `run.rrd.finished.part`,
synced and renamed to `run.rrd`; the segments then go. About 0.16 s for the paper's 20 s run at
200 Hz (12 segments), about 1 ms more per segment. If that fails, the segments stay and close
raises.

Not Rerun's own `FileSink`, not even `FileSink(path, write_footer=True)`, which would give the
finished file directly: on a write error (ENOSPC on a 64 kB tmpfs, EFBIG under a file size
limit; rerun-sdk 0.41 and 0.46.1) its writer thread only logs the errno, the next `flush()`
raises either "shut down prematurely" or "Flush timed out", and after a timeout `disconnect()`
blocks and even the interpreter's exit hangs (10 of 25 trials).

Live viewing (`live_url`): the stream gets a second sink, a `rerun.GrpcSink` to a viewer or
server (`recording.live`), beside the binary stream that feeds the file; both get every message
(recording name, blueprint, static entities, each batch, the status). The viewer therefore sees
a batch as it is drained, every `batch_rows` rows (2 s of simulated time by default).
"""
from __future__ import annotations

import time
import uuid
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import rerun as rr

from ..rundir.run_folder import PartFileRecorder, RecordingError, to_json
from .rerun_layout import GREY, RED, TIMELINE, build_blueprint, half_thickness, series, series_values, static_entities
from .rrd_segments import SegmentWriter, join_segments, segments_folder

class RerunRecorder(PartFileRecorder):
    """Records a run to a Rerun `.rrd` at `path` (own RecordingStream, not the global one).

    Implements the Recorder protocol: open(...), write(chunk) many times, close(...).
    `live_url`: a Rerun gRPC proxy URL (recording.live) that gets the same stream as the file,
    as it is written (every batch), for watching the run while it goes; the file is unchanged.
    A live viewer that goes away does not stop or slow the run. `recording_name`: the name the
    viewer shows, the run's (default: the name of the folder the file is in).
    `spring_force_scale` [N]: the force drawn fully red; by default the springs'
    force at full stroke, estimated from the data (force / compression times
    the crank length), or the largest force seen so far when that fails.
    """

    def __init__(
        self,
        path: Path | str,
        application_id: str = "scotch_yoke_sim",
        *,
        pose_rate_hz: float | None = 100.0,
        batch_rows: int = 400,
        spring_force_scale: float | None = None,
        force_arrow_scale: float | None = None,
        recording_id: str | None = None,
        flush_timeout_s: float = 120.0,
        live_url: str | None = None,
        recording_name: str | None = None,
    ) -> None:
        super().__init__(path)
        self.recording_name = recording_name  # the run's name (default: its folder's)
        self.application_id = application_id
        self.recording_id = recording_id or str(uuid.uuid4())
        self.pose_rate_hz = pose_rate_hz
        self.batch_rows = max(1, int(batch_rows))
        self._spring_scale_fixed = spring_force_scale
        self._force_arrow_scale = force_arrow_scale
        self._flush_timeout_s = flush_timeout_s
        self.live_url = live_url
        self._rec: rr.RecordingStream | None = None
        self._stream: rr.BinaryStream | None = None
        self._segments = SegmentWriter(segments_folder(self.path))  # run.rrd.part/: one whole RRD per batch
        self._pending: list[dict[str, np.ndarray]] = []
        self._pending_rows = 0
        self._series: list[tuple[str, str, str]] = []
        self._geometry: dict[str, Any] = {}
        self._has_controller = False
        self._last_bin: int | None = None
        self._rows = 0
        self._spring_k: float | None = None
        self._spring_seen_max = 0.0

    # --- Recorder protocol ---------------------------------------------------------------

    def open(self, *, mjcf_xml: str, scenario: dict, geometry: dict, has_controller: bool) -> None:
        """Create the stream, the segments folder, the blueprint and the static entities."""
        self._mark_opened()
        self._has_controller = bool(has_controller)
        self._geometry = dict(geometry)
        scenario_json = to_json(scenario)  # a scenario that is not JSON fails before any file exists
        try:
            self._segments.create()
        except RecordingError as exc:
            self._failed = exc
            raise
        # the properties (start time, name) are sent once the sinks are set, so a live sink gets them too
        rec = rr.RecordingStream(self.application_id, recording_id=self.recording_id, send_properties=False)
        self._rec = rec
        self._stream = rec.binary_stream()  # type: ignore[misc]  # rerun-sdk declares it a function attribute
        if self.live_url:  # the live sink beside the file's: everything below goes to both
            rec.set_sinks(self._stream, rr.GrpcSink(self.live_url))
        rec.send_recording_start_time_nanos(time.time_ns())
        rec.send_recording_name(self.recording_name or self.path.parent.name or self.path.stem)
        rec.send_blueprint(build_blueprint(self._has_controller), make_active=True, make_default=True)
        self._series = series(self._has_controller)
        self._log_static(mjcf_xml, scenario_json)
        try:
            self._drain()
        except RecordingError:  # the run loop does not close a recorder whose open() failed
            self._disconnect()
            raise

    def write(self, chunk: Mapping[str, np.ndarray]) -> None:
        """Queue the rows of `chunk`; once `batch_rows` are queued, send them with send_columns
        and write the encoded bytes as the next segment. RecordingError if that write fails."""
        accepted = self._accept(chunk, ready=self._rec is not None)
        if accepted is None:
            return
        cols, ns = accepted
        n = len(ns)
        self._last_ns = int(ns[-1])
        cols["_ns"] = ns
        # Copy: the run loop may hand views of buffers it goes on filling.
        self._pending.append({k: np.array(v) for k, v in cols.items()})
        self._pending_rows += n
        self._rows += n
        if self._pending_rows >= self.batch_rows:
            self._send_pending()
            self._drain()

    def close(self, *, complete: bool, reason: str | None = None, verdict: str | None = None) -> None:
        """Send what is queued, log the run status (with the verdict), write the last segment
        and join the segments into the finished `run.rrd`. Idempotent.

        Raises RecordingError when a file cannot be written; the segments then stay (each
        readable). After an earlier write error it only detaches the stream and does not
        raise again.
        """
        if self._closed:
            return
        self._closed = True
        if self._rec is None or self._failed is not None:
            self._disconnect()
            return
        try:
            self._send_pending()
            self._log_status(complete, reason, verdict)
            self._drain()
        finally:
            self._disconnect()
        try:
            join_segments(self._segments.folder, self.path, self._flush_timeout_s)
        except RecordingError as exc:
            self._failed = exc
            raise

    # --- internals -----------------------------------------------------------------------

    def _drain(self) -> None:
        """Write everything the SDK has encoded so far (one `BinaryStream.read()`, a whole RRD)
        as the next segment file.

        The SDK's flush waits at most `flush_timeout_s`; an OSError of the file (or a timeout)
        becomes this recorder's RecordingError, remembered."""
        stream = self._stream
        assert stream is not None
        try:
            data = stream.read(flush=True, flush_timeout_sec=self._flush_timeout_s)
        except Exception as exc:  # the SDK's flush timed out or failed
            self._failed = RecordingError(f"could not encode the Rerun recording for {self.part_path}: {exc}",
                                          self.part_path)
            raise self._failed from exc
        if not data:
            return
        try:
            self._segments.write(data)
        except RecordingError as exc:
            self._failed = exc
            raise

    def _disconnect(self) -> None:
        """Detach the SDK stream (whatever it still holds is dropped)."""
        if self._rec is not None:
            self._rec.disconnect()
        self._rec = None
        self._stream = None

    def _log_static(self, mjcf_xml: str, scenario_json: str) -> None:
        rec = self._rec
        assert rec is not None
        for path, archetype in static_entities(self._geometry, self._series):
            rec.log(path, archetype, static=True)
        rec.log("run/scenario", rr.TextDocument(scenario_json, media_type="text/plain"), static=True)
        rec.log("run/model", rr.TextDocument(mjcf_xml, media_type="text/plain"), static=True)

    def _send_pending(self) -> None:
        if not self._pending:
            return
        cols = {k: np.concatenate([c[k] for c in self._pending]) for k in self._pending[0]}
        self._pending, self._pending_rows = [], 0
        rec = self._rec
        assert rec is not None
        ns = cols["_ns"]
        times = [rr.TimeColumn(TIMELINE, duration=ns.astype("timedelta64[ns]"))]
        for path, key, _legend in self._series:
            rec.send_columns(path, indexes=times, columns=rr.Scalars.columns(scalars=series_values(cols, key)))
        self._send_poses(cols)

    def _pose_mask(self, t: np.ndarray) -> np.ndarray:
        """Rows kept for the 3D view: the first of each 1/pose_rate_hz bin of simulation time."""
        if not self.pose_rate_hz or self.pose_rate_hz <= 0:
            return np.ones(len(t), dtype=bool)
        bins = np.floor(t * self.pose_rate_hz + 1e-6).astype(np.int64)
        keep = np.empty(len(t), dtype=bool)
        keep[0] = self._last_bin is None or bins[0] != self._last_bin
        keep[1:] = bins[1:] != bins[:-1]
        self._last_bin = int(bins[-1])
        return keep

    def _send_poses(self, cols: dict[str, np.ndarray]) -> None:
        keep = self._pose_mask(cols["t"])
        if not keep.any():
            return
        rec = self._rec
        assert rec is not None
        g = self._geometry
        ns = cols["_ns"][keep]
        n = len(ns)
        times = [rr.TimeColumn(TIMELINE, duration=ns.astype("timedelta64[ns]"))]
        phi, s, bx = cols["phi"][keep], cols["s"][keep], cols["block_x"][keep]
        zeros = np.zeros(n)
        quat = np.stack([zeros, zeros, np.sin(0.5 * phi), np.cos(0.5 * phi)], axis=1)
        rec.send_columns("mechanism/crank", indexes=times, columns=rr.Transform3D.columns(quaternion=quat))
        rec.send_columns(
            "mechanism/block",
            indexes=times,
            columns=rr.Transform3D.columns(translation=np.stack([bx, s, zeros], axis=1)),
        )
        yoke_pos = np.stack([zeros, s, zeros], axis=1)
        rec.send_columns("mechanism/yoke", indexes=times, columns=rr.Transform3D.columns(translation=yoke_pos))

        # Springs: world line from the frame anchor to the yoke anchor, coloured by force.
        frame_a = np.asarray(g["spring_frame_anchors"], dtype=np.float64)  # (4, 3)
        yoke_a = np.asarray(g["spring_yoke_anchors"], dtype=np.float64)  # (4, 3)
        ends = yoke_a[None, :, :] + yoke_pos[:, None, :]  # (n, 4, 3)
        starts = np.broadcast_to(frame_a, ends.shape)
        strips = np.stack([starts, ends], axis=2).reshape(n * len(frame_a), 2, 3).astype(np.float32)  # (Rerun keeps f32)
        forces = cols["spring_force"][keep]
        frac = np.clip(np.nan_to_num(forces / self._spring_scale(cols), nan=0.0), 0.0, 1.0)
        rgb = GREY + frac.reshape(-1, 1) * (RED - GREY)
        colours = np.concatenate([rgb, np.full((len(rgb), 1), 255.0)], axis=1).round().astype(np.uint8)
        rec.send_columns(
            "mechanism/springs",
            indexes=times,
            columns=rr.LineStrips3D.columns(strips=strips, colors=colours).partition([len(frame_a)] * n),
        )

        # Reaction arrows (in-plane part), at the point where each acts, drawn in front of the parts.
        scale = self._arrow_scale()
        l = float(g["crank_length"])
        front = np.full(n, 4.0 * half_thickness(g))
        origins = {
            "F01": np.stack([zeros, zeros, front], axis=1),
            "F21": np.stack([l * np.cos(phi), l * np.sin(phi), front], axis=1),
            "F23": np.stack([bx, s, front], axis=1),
            "F03": np.stack([zeros, s, front], axis=1),
        }
        for key, origin in origins.items():
            v = cols[key][keep].copy()
            v[:, 2] = 0.0
            rec.send_columns(
                f"mechanism/forces/{key}",
                indexes=times,
                columns=rr.Arrows3D.columns(origins=origin, vectors=np.nan_to_num(v * scale)),
            )

    def _spring_scale(self, cols: dict[str, np.ndarray]) -> float:
        if self._spring_scale_fixed:
            return float(self._spring_scale_fixed)
        forces = cols["spring_force"]
        finite = forces[np.isfinite(forces)]
        if finite.size:
            self._spring_seen_max = max(self._spring_seen_max, float(finite.max()))
        if self._spring_k is None:
            free = float(self._geometry.get("spring_free_length", np.nan))
            compression = free - cols["spring_length"]
            ok = np.isfinite(forces) & np.isfinite(compression) & (compression > 0.01 * free) & (forces > 0)
            if ok.any():
                self._spring_k = float(np.max(forces[ok] / compression[ok]))
        if self._spring_k is not None:
            return max(self._spring_k * float(self._geometry["crank_length"]), 1e-9)
        return max(self._spring_seen_max, 1e-9)

    def _arrow_scale(self) -> float:
        if self._force_arrow_scale:
            return float(self._force_arrow_scale)
        return float(self._geometry["crank_length"]) / 400.0  # one crank length per 400 N

    def _log_status(self, complete: bool, reason: str | None, verdict: str | None = None) -> None:
        rec = self._rec
        assert rec is not None
        t_end = 0.0 if self._last_ns is None else self._last_ns / 1e9
        if self._last_ns is not None:
            rec.set_time(TIMELINE, duration=np.timedelta64(self._last_ns, "ns"))
        if complete:
            text = f"run complete: {self._rows} rows, t_end = {t_end:.6g} s"
            level = rr.TextLogLevel.INFO
        else:
            text = f"run interrupted at t = {t_end:.6g} s after {self._rows} rows: {reason or 'no reason given'}"
            level = rr.TextLogLevel.WARN
        if verdict:
            text += f"; verdict: {verdict}"
            if verdict not in ("settled", "held"):
                level = rr.TextLogLevel.WARN
        rec.log("events", rr.TextLog(text, level=level))
