"""What run.rrd shows: the entities, series and blueprint of a run's Rerun recording.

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

The blueprint (sent with the recording) lays out the 3D view and the paper's
figures: input torque (Fig. 2, 7), reactions (Fig. 6), crank speed (Fig. 8),
control torque and disturbance estimate in N m (Fig. 9, with a controller), and tabs for
springs, friction, stroke, rail moment and the controller's own u and d_hat [rad/s^2]. Every
panel names its unit, and its default view starts after the first SETTLE_S (the soft
constraints' start-up).
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from ..model.trace import SPRING_NAMES, in_plane
from . import panels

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


def series_values(cols: Mapping[str, np.ndarray], key: str) -> np.ndarray:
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


SETTLE_S = 0.01  # the plots' default view starts here: the loop equality settles in about 2 ms


def _plot(origin: str, name: str, contents: list[str] | None = None) -> rrb.TimeSeriesView:
    """A time-series panel whose default view leaves out the soft constraints' start-up (the first
    SETTLE_S of the run: a +-1e-3 N m transient that would set the scale of a balanced run's
    4e-5 N m torque ripple); the whole run is a drag or a double-click away."""
    start = rrb.TimeRangeBoundary.absolute(seconds=SETTLE_S)
    return rrb.TimeSeriesView(origin=origin, name=name, contents=contents or "$origin/**",
                              time_ranges=rrb.VisibleTimeRange(TIMELINE, start=start, end=rrb.TimeRangeBoundary.infinite()))


def build_blueprint(has_controller: bool, *, view_distance: float = 0.8) -> rrb.Blueprint:
    """The layout: 3D mechanism and run events left, the paper's figures right, more in tabs;
    every panel names its unit."""
    figures: list[Any] = [
        _plot("plots/torque", panels.TORQUE),
        _plot("plots/reactions", panels.REACTIONS),
        _plot("plots/speed", panels.SPEED),
    ]
    if has_controller:  # Fig. 9 as the paper reads it on its unit inertia: control and disturbance, N m
        figures.append(_plot("plots", panels.CONTROL,
                             ["$origin/torque/tau", "$origin/friction/D_hat"]))
    else:
        figures.append(_plot("plots/friction", panels.FRICTION))
    more: list[Any] = [
        _plot("plots/springs/force", panels.SPRING_FORCES),
        _plot("plots/springs/length", panels.SPRING_LENGTHS),
        _plot("plots/stroke", panels.STROKE),
        _plot("plots/rail_moment", panels.RAIL_MOMENT),
        _plot("plots/prismatic_friction", panels.PRISMATIC_FRICTION),
    ]
    if has_controller:
        more.insert(1, _plot("plots/friction", panels.FRICTION_ESTIMATE))
        more.append(_plot("plots/control", panels.CONTROLLER_INTERNALS))
        more.append(_plot("plots/tracking", panels.TRACKING))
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


def half_thickness(geometry: Mapping[str, Any]) -> float:
    """Half-thickness along z of the drawn parts (the plant is planar) [m]."""
    return max(float(geometry["pin_radius"]), 0.005)


def static_entities(g: Mapping[str, Any], series: list[tuple[str, str, str]]) -> list[tuple[str, Any]]:
    """(entity path, archetype) of everything logged once, as static: the frame, the parts in
    their own frames (moved by the poses), the springs' and arrows' styles, the series' legends."""
    return [("mechanism", rr.ViewCoordinates.RIGHT_HAND_Y_UP), *_frame(g), *_parts(g), *_styles(g),
            *((path, rr.SeriesLines(names=legend, colors=[_colour(key)])) for path, key, legend in series)]


def _frame(g: Mapping[str, Any]) -> list[tuple[str, Any]]:
    r, hz = float(g["pin_radius"]), half_thickness(g)
    yhx, rail = float(g["yoke_half_size"][0]), float(g["rail_half_length"])
    return [
        ("mechanism/frame/rails", rr.Boxes3D(centers=[[-yhx - hz / 2, 0, 0], [yhx + hz / 2, 0, 0]],
                                             half_sizes=[[hz / 2, rail, hz / 2]] * 2, colors=[(120, 120, 120)],
                                             fill_mode="solid")),
        ("mechanism/frame/O", rr.Points3D([[0, 0, 0]], radii=[1.2 * r], colors=[(90, 90, 90)], labels=["O"])),
        ("mechanism/frame/spring_anchors", rr.Points3D(g["spring_frame_anchors"], radii=[0.6 * r], colors=[(90, 90, 90)])),
    ]


def _parts(g: Mapping[str, Any]) -> list[tuple[str, Any]]:
    l, r, hz = float(g["crank_length"]), float(g["pin_radius"]), half_thickness(g)
    bhx, bhy = (float(v) for v in g["block_half_size"])
    yhx, yhy = (float(v) for v in g["yoke_half_size"])
    slot = float(g["slot_half_length"])
    slot_hw = bhy  # the slot is as wide as the block
    bar = max(yhy - slot_hw, 1e-3)
    centers = [[0, slot_hw + bar / 2, 0], [0, -(slot_hw + bar / 2), 0]]
    halves = [[yhx, bar / 2, hz], [yhx, bar / 2, hz]]
    end = yhx - slot
    if end > 1e-6:
        for sgn in (-1, 1):
            centers.append([sgn * (slot + end / 2), 0, 0])
            halves.append([end / 2, slot_hw, hz])
    return [
        ("mechanism/crank/arm", rr.Boxes3D(centers=[[l / 2, 0, 2 * hz]], half_sizes=[[l / 2 + r, r, hz / 2]],
                                           colors=[(245, 140, 25)], fill_mode="solid")),
        ("mechanism/crank/pin", rr.Points3D([[l, 0, 0]], radii=[r], colors=[(245, 140, 25)], labels=["A"])),
        ("mechanism/block/body", rr.Boxes3D(half_sizes=[[bhx, bhy, hz]], colors=[(50, 115, 215)], fill_mode="solid")),
        ("mechanism/yoke/frame", rr.Boxes3D(centers=centers, half_sizes=halves, colors=[(115, 128, 140)], fill_mode="solid")),
        ("mechanism/yoke/spring_anchors", rr.Points3D(g["spring_yoke_anchors"], radii=[0.6 * r], colors=[(115, 128, 140)])),
    ]


def _styles(g: Mapping[str, Any]) -> list[tuple[str, Any]]:
    """The springs' and force arrows' static fields (their positions come with the poses)."""
    r = float(g["pin_radius"])
    out: list[tuple[str, Any]] = [("mechanism/springs", rr.LineStrips3D.from_fields(
        radii=[0.35 * r], labels=list(g.get("spring_names", SPRING_NAMES)), show_labels=False))]
    for key in ("F01", "F21", "F23", "F03"):
        out.append((f"mechanism/forces/{key}", rr.Arrows3D.from_fields(colors=[_C[key]], radii=[0.25 * r], labels=[key],
                                                                       show_labels=False)))
    return out


def series(has_controller: bool) -> list[tuple[str, str, str]]:
    """(entity path, column or derived name, legend) of every time series of a run."""
    return _series() + (_controller_series() if has_controller else [])


__all__ = ["GREY", "RED", "TIMELINE", "build_blueprint", "half_thickness", "series", "series_values", "static_entities"]
