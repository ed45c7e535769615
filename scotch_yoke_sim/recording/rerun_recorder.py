"""Rerun recorder: a `.rrd` with the animated mechanism, the time series and a blueprint.

Everything sits on one timeline, `sim_time` (a duration: simulation time,
exactly round(t * 1e9) ns, the same stamps as the MCAP). Entities:

- `mechanism/...` (3D; x-y is the plane of motion, y up, z out of the plane):
  static `frame/rails`, `frame/O`, `frame/spring_anchors`; `crank` (Transform3D:
  rotation phi about z) with static `crank/arm` and `crank/pin` (A);
  `block` (translation (block_x, s, 0)) with `block/body`; `yoke` (translation
  (0, s, 0)) with `yoke/frame` (the outer frame around the slot) and
  `yoke/spring_anchors`; `springs` (4 line strips, frame anchor to yoke anchor,
  grey at no force to red at the largest force, see `spring_force_scale`);
  `forces/F01|F21|F23|F03` (arrows at O, A, the block and the yoke, in-plane
  part, `force_arrow_scale` m per N, by default a crank length per 400 N,
  drawn in front of the parts). Poses are decimated to at most
  `pose_rate_hz` (default 100 Hz; the first row of each 1/pose_rate_hz bin of
  simulation time, so the choice does not depend on chunk boundaries).
- `plots/...` (Scalars, every recorded row): `torque/tau`; `speed/dphi`;
  `reactions/F01|F21|F23|F03` (in-plane magnitudes); `rail_moment/M03`;
  `springs/force/<name>`, `springs/length/<name>`; `friction/fric_O|fric_A`;
  `stroke/s|block_x`, `stroke_speed/ds`, `acceleration/ddphi`; with a
  controller also `speed/dphi_ref|dphi_hat`, `control/u|d_hat`,
  `friction/D_hat`, `tracking/phi_error` (phi - phi_ref) and
  `tracking/observer_error` (phi_hat - phi). The unwrapped angles themselves
  (phi, phi_ref, phi_hat: straight ramps) are left to the MCAP.
- `events`: a TextLog at close (INFO "run complete", or WARN with the reason).
- `run/scenario` (JSON) and `run/model` (MJCF) as static TextDocuments.

Which series exist is fixed at `open()` by `has_controller`. Time series go
out with `send_columns`, batched to at least `batch_rows` rows per call
(default 400: 2 s at the default 200 Hz; sending every 0.5 s write on its own
makes the file 1.6 times larger). Queued rows are the recorder's only
growing memory, so it stays bounded; the file on disk lags the MCAP by at
most that batch (`recover` rebuilds a killed run's RRD from the MCAP).

The blueprint (sent with the recording) lays out the 3D view and the paper's
figures: input torque (Fig. 2, 7), reactions (Fig. 6), crank speed (Fig. 8),
control and disturbance estimate (Fig. 9, with a controller), and tabs for
springs, friction, stroke and rail moment.

How the file is written: the SDK encodes into a binary stream in memory, and
every batch sent (as well as `open()` and `close()`) drains what it has
encoded so far and appends it to `run.rrd.part` with ordinary file writes
(`rrd_stream.RrdAppender`: one stream header, the messages, no per-read
footer), flushed to the OS. Memory stays at about one batch whatever the
run's length, a run killed outright leaves a `.part` readable up to its last
batch, and a write error (full disk, EACCES, file size limit) is an
OSError in this process, raised as RecordingError at once. `close()` syncs the
file and renames it to `run.rrd` (also for an interrupted run, whose `events`
log says so). Not Rerun's own file sink: in rerun-sdk 0.41 a write error there
is only printed by its writer thread, after which `flush()` and `disconnect()`
block forever (seen with a 64 kB tmpfs). The file has no RRD footer (see
`rrd_stream`); `rerun.chunk.RrdReader` and the viewer read it by scanning.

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
import rerun.blueprint as rrb

from ..model.trace import SPRING_NAMES, in_plane
from .rrd_stream import RrdAppender, RrdFormatError
from ..rundir.run_folder import PartFileRecorder, RecordingError, recording_error, seal_part, to_json

TIMELINE = "sim_time"

GREY = np.array([150, 150, 150], dtype=np.float64)
RED = np.array([225, 30, 30], dtype=np.float64)

# Series colours (RGB).
_C = {
    "tau": (31, 119, 180),
    "dphi": (31, 119, 180), "dphi_ref": (127, 127, 127), "dphi_hat": (255, 127, 14),
    "F01": (214, 39, 40), "F21": (31, 119, 180), "F23": (44, 160, 44), "F03": (148, 103, 189),
    "M03": (148, 103, 189),
    "fric_O": (214, 39, 40), "fric_A": (31, 119, 180), "D_hat": (255, 127, 14), "fric_total": (44, 160, 44),
    "fric_slot": (214, 39, 40), "fric_rail": (31, 119, 180),
    "u": (31, 119, 180), "d_hat": (255, 127, 14),
    "s": (31, 119, 180), "block_x": (44, 160, 44), "ds": (31, 119, 180),
    "phi": (31, 119, 180), "phi_ref": (127, 127, 127), "phi_hat": (255, 127, 14), "ddphi": (31, 119, 180),
    "phi_error": (31, 119, 180), "observer_error": (255, 127, 14),
}
_SPRING_COLOURS = ((214, 39, 40), (255, 127, 14), (31, 119, 180), (44, 160, 44))


def _series() -> list[tuple[str, str, str]]:
    """(entity path, column or derived name, legend) of the series logged without a controller."""
    out = [
        ("plots/torque/tau", "tau", "τ input torque [N m]"),
        ("plots/speed/dphi", "dphi", "φ' crank speed [rad/s]"),
        ("plots/reactions/F01", "F01", "|F01| joint O [N]"),
        ("plots/reactions/F21", "F21", "|F21| joint A [N]"),
        ("plots/reactions/F23", "F23", "|F23| slot [N]"),
        ("plots/reactions/F03", "F03", "|F03| rail [N]"),
        ("plots/rail_moment/M03", "M03", "M03 rail moment [N m]"),
        ("plots/friction/fric_O", "fric_O", "friction torque at O [N m]"),
        ("plots/friction/fric_A", "fric_A", "friction torque at A [N m]"),
        ("plots/friction/fric_total", "fric_total", "friction torque MuJoCo applied [N m]"),
        ("plots/prismatic_friction/fric_slot", "fric_slot", "Coulomb friction in the slot [N]"),
        ("plots/prismatic_friction/fric_rail", "fric_rail", "Coulomb friction on the rail [N]"),
        ("plots/stroke/s", "s", "s yoke displacement [m]"),
        ("plots/stroke/block_x", "block_x", "block position in the slot [m]"),
        ("plots/stroke_speed/ds", "ds", "s' yoke speed [m/s]"),
        ("plots/acceleration/ddphi", "ddphi", "φ'' crank acceleration [rad/s²]"),
    ]
    for name in SPRING_NAMES:
        out.append((f"plots/springs/force/{name}", f"spring_force:{name}", f"{name} force [N]"))
        out.append((f"plots/springs/length/{name}", f"spring_length:{name}", f"{name} length [m]"))
    return out


def _controller_series() -> list[tuple[str, str, str]]:
    return [
        ("plots/speed/dphi_ref", "dphi_ref", "φ_R' reference speed [rad/s]"),
        ("plots/speed/dphi_hat", "dphi_hat", "observer φ̂' [rad/s]"),
        ("plots/control/u", "u", "u command [rad/s²]"),
        ("plots/control/d_hat", "d_hat", "d̂ disturbance estimate [rad/s²]"),
        ("plots/friction/D_hat", "D_hat", "D̂ disturbance estimate [N m]"),
        ("plots/tracking/phi_error", "phi_error", "φ − φ_R tracking error [rad]"),
        ("plots/tracking/observer_error", "observer_error", "φ̂ − φ observer error [rad]"),
    ]


def _series_values(cols: Mapping[str, np.ndarray], key: str) -> np.ndarray:
    """Values of a series key: a scalar column, an in-plane magnitude, a spring, or derived."""
    if key in ("F01", "F21", "F23", "F03"):
        return in_plane(cols[key])
    if key.startswith("spring_force:") or key.startswith("spring_length:"):
        col, name = key.split(":")
        return cols[col][:, SPRING_NAMES.index(name)]
    if key == "phi_error":
        return cols["phi"] - cols["phi_ref"]
    if key == "observer_error":
        return cols["phi_hat"] - cols["phi"]
    return cols[key]


def _colour(key: str) -> tuple[int, int, int]:
    if ":" in key:
        return _SPRING_COLOURS[SPRING_NAMES.index(key.split(":")[1])]
    return _C.get(key, (31, 119, 180))


def build_blueprint(has_controller: bool, *, view_distance: float = 0.8) -> rrb.Blueprint:
    """The layout: 3D mechanism and run events left, the paper's figures right, more in tabs."""
    figures: list[Any] = [
        rrb.TimeSeriesView(origin="plots/torque", name="Input torque τ (Fig. 2, 7)"),
        rrb.TimeSeriesView(origin="plots/reactions", name="Reactions, in-plane |F| (Fig. 6)"),
        rrb.TimeSeriesView(origin="plots/speed", name="Crank speed φ' (Fig. 8)"),
    ]
    if has_controller:
        figures.append(
            rrb.TimeSeriesView(origin="plots/control", name="Control u and disturbance d̂ (Fig. 9)")
        )
    else:
        figures.append(rrb.TimeSeriesView(origin="plots/friction", name="Friction torques"))
    more: list[Any] = [
        rrb.TimeSeriesView(origin="plots/springs/force", name="Spring forces"),
        rrb.TimeSeriesView(origin="plots/springs/length", name="Spring lengths"),
        rrb.TimeSeriesView(origin="plots/stroke", name="Stroke"),
        rrb.TimeSeriesView(origin="plots/rail_moment", name="Rail moment"),
        rrb.TimeSeriesView(origin="plots/prismatic_friction", name="Slot and rail friction"),
    ]
    if has_controller:
        more.insert(1, rrb.TimeSeriesView(origin="plots/friction", name="Friction and its estimate"))
        more.append(rrb.TimeSeriesView(origin="plots/tracking", name="Tracking and observer errors"))
    view3d = rrb.Spatial3DView(
        origin="mechanism",
        name="Mechanism",
        eye_controls=rrb.EyeControls3D(
            position=[0.0, 0.0, view_distance], look_target=[0.0, 0.0, 0.0], eye_up=[0.0, 1.0, 0.0]
        ),
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(view3d, rrb.TextLogView(origin="events", name="Run events"), row_shares=[5, 1]),
            rrb.Vertical(rrb.Grid(*figures, grid_columns=2), rrb.Tabs(*more), row_shares=[2, 1]),
            column_shares=[2, 3],
        ),
        rrb.TimePanel(timeline=TIMELINE),
    )


def _half_thickness(geometry: Mapping[str, Any]) -> float:
    """Half-thickness along z of the drawn parts (the plant is planar) [m]."""
    return max(float(geometry["pin_radius"]), 0.005)


class RerunRecorder(PartFileRecorder):
    """Records a run to a Rerun `.rrd` at `path` (own RecordingStream, not the global one).

    Implements the Recorder protocol: open(...), write(chunk) many times, close(...).
    `live_url`: a Rerun gRPC proxy URL (recording.live) that gets the same stream as the file,
    as it is written (every batch), for watching the run while it goes; the file is unchanged.
    A live viewer that goes away does not stop or slow the run.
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
    ) -> None:
        super().__init__(path)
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
        self._appender: RrdAppender | None = None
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
        """Create the stream, the `.part` file, the blueprint and the static entities."""
        self._mark_opened()
        self._has_controller = bool(has_controller)
        self._geometry = dict(geometry)
        scenario_json = to_json(scenario)  # a scenario that is not JSON fails before any file exists
        self._create_part()
        assert self._file is not None
        self._appender = RrdAppender(self._file)
        # the properties (start time, name) are sent once the sinks are set, so a live sink gets them too
        rec = rr.RecordingStream(self.application_id, recording_id=self.recording_id, send_properties=False)
        self._rec = rec
        self._stream = rec.binary_stream()  # type: ignore[misc]  # rerun-sdk 0.41 declares it a function attribute
        if self.live_url:  # the live sink beside the file's: everything below goes to both
            rec.set_sinks(self._stream, rr.GrpcSink(self.live_url))
        rec.send_recording_start_time_nanos(time.time_ns())
        rec.send_recording_name(self.path.parent.name or self.path.stem)
        rec.send_blueprint(build_blueprint(self._has_controller), make_active=True, make_default=True)
        self._series = _series() + (_controller_series() if self._has_controller else [])
        self._log_static(mjcf_xml, scenario_json)
        try:
            self._drain()
        except RecordingError:  # the run loop does not close a recorder whose open() failed
            self._disconnect()
            self._release_file()
            raise

    def write(self, chunk: Mapping[str, np.ndarray]) -> None:
        """Queue the rows of `chunk`; once `batch_rows` are queued, send them with send_columns
        and append the encoded bytes to the `.part` file. RecordingError if that write fails."""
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
        """Send what is queued, log the run status (with the verdict), append the rest, sync the
        file and rename
        it. Idempotent.

        Raises RecordingError when the file cannot be written; the `.part` then
        stays (it holds what was written before, readable). After an earlier
        write error it only releases the file and does not raise again.
        """
        if self._closed:
            return
        self._closed = True
        rec = self._rec
        if rec is None or self._failed is not None:
            self._disconnect()
            self._release_file()
            return
        try:
            self._send_pending()
            self._log_status(complete, reason, verdict)
            self._drain()
        except BaseException:
            self._disconnect()
            self._release_file()
            raise
        self._disconnect()
        f, self._file = self._file, None
        assert f is not None
        try:
            seal_part(f, self.part_path, self.path)
        except RecordingError as exc:
            self._failed = exc
            raise

    # --- internals -----------------------------------------------------------------------

    def _drain(self) -> None:
        """Append everything the SDK has encoded so far to the `.part` file, flushed to the OS.

        The SDK's flush waits at most `flush_timeout_s`; an OSError of the file (or a timeout)
        becomes this recorder's RecordingError, remembered."""
        stream, appender = self._stream, self._appender
        assert stream is not None and appender is not None
        try:
            data = stream.read(flush=True, flush_timeout_sec=self._flush_timeout_s)
        except Exception as exc:  # the SDK's flush timed out or failed
            self._failed = RecordingError(f"could not encode the Rerun recording for {self.part_path}: {exc}",
                                          self.part_path)
            raise self._failed from exc
        try:
            appender.append(data)
        except OSError as exc:
            self._failed = recording_error("could not write", self.part_path, exc)
            raise self._failed from exc
        except RrdFormatError as exc:
            self._failed = RecordingError(f"could not write {self.part_path}: {exc}", self.part_path)
            raise self._failed from exc

    def _disconnect(self) -> None:
        """Detach the SDK stream (whatever it still holds is dropped)."""
        if self._rec is not None:
            self._rec.disconnect()
        self._rec = None
        self._stream = None

    def _log_static(self, mjcf_xml: str, scenario_json: str) -> None:
        rec = self._rec
        assert rec is not None
        g = self._geometry
        l = float(g["crank_length"])
        r = float(g["pin_radius"])
        bhx, bhy = (float(v) for v in g["block_half_size"])
        yhx, yhy = (float(v) for v in g["yoke_half_size"])
        slot = float(g["slot_half_length"])
        rail = float(g["rail_half_length"])
        hz = _half_thickness(g)

        rec.log("mechanism", rr.ViewCoordinates.RIGHT_HAND_Y_UP, static=True)
        rec.log(
            "mechanism/frame/rails",
            rr.Boxes3D(
                centers=[[-yhx - hz / 2, 0, 0], [yhx + hz / 2, 0, 0]],
                half_sizes=[[hz / 2, rail, hz / 2]] * 2,
                colors=[(120, 120, 120)],
                fill_mode="solid",
            ),
            static=True,
        )
        rec.log(
            "mechanism/frame/O",
            rr.Points3D([[0, 0, 0]], radii=[1.2 * r], colors=[(90, 90, 90)], labels=["O"]),
            static=True,
        )
        rec.log(
            "mechanism/frame/spring_anchors",
            rr.Points3D(g["spring_frame_anchors"], radii=[0.6 * r], colors=[(90, 90, 90)]),
            static=True,
        )
        rec.log(
            "mechanism/crank/arm",
            rr.Boxes3D(
                centers=[[l / 2, 0, 2 * hz]],
                half_sizes=[[l / 2 + r, r, hz / 2]],
                colors=[(245, 140, 25)],
                fill_mode="solid",
            ),
            static=True,
        )
        rec.log(
            "mechanism/crank/pin",
            rr.Points3D([[l, 0, 0]], radii=[r], colors=[(245, 140, 25)], labels=["A"]),
            static=True,
        )
        rec.log(
            "mechanism/block/body",
            rr.Boxes3D(half_sizes=[[bhx, bhy, hz]], colors=[(50, 115, 215)], fill_mode="solid"),
            static=True,
        )
        slot_hw = bhy  # the slot is as wide as the block
        bar = max(yhy - slot_hw, 1e-3)
        centers = [[0, slot_hw + bar / 2, 0], [0, -(slot_hw + bar / 2), 0]]
        halves = [[yhx, bar / 2, hz], [yhx, bar / 2, hz]]
        end = yhx - slot
        if end > 1e-6:
            for sgn in (-1, 1):
                centers.append([sgn * (slot + end / 2), 0, 0])
                halves.append([end / 2, slot_hw, hz])
        rec.log(
            "mechanism/yoke/frame",
            rr.Boxes3D(centers=centers, half_sizes=halves, colors=[(115, 128, 140)], fill_mode="solid"),
            static=True,
        )
        rec.log(
            "mechanism/yoke/spring_anchors",
            rr.Points3D(g["spring_yoke_anchors"], radii=[0.6 * r], colors=[(115, 128, 140)]),
            static=True,
        )
        rec.log(
            "mechanism/springs",
            rr.LineStrips3D.from_fields(
                radii=[0.35 * r], labels=list(g.get("spring_names", SPRING_NAMES)), show_labels=False
            ),
            static=True,
        )
        arrow_colours = {"F01": _C["F01"], "F21": _C["F21"], "F23": _C["F23"], "F03": _C["F03"]}
        for key, colour in arrow_colours.items():
            rec.log(
                f"mechanism/forces/{key}",
                rr.Arrows3D.from_fields(colors=[colour], radii=[0.25 * r], labels=[key], show_labels=False),
                static=True,
            )
        for path, key, legend in self._series:
            rec.log(path, rr.SeriesLines(names=legend, colors=[_colour(key)]), static=True)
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
            rec.send_columns(path, indexes=times, columns=rr.Scalars.columns(scalars=_series_values(cols, key)))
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
        strips = np.stack([starts, ends], axis=2).reshape(n * len(frame_a), 2, 3)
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
        front = np.full(n, 4.0 * _half_thickness(g))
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
