"""A Foxglove layout for a run's run.mcap: the panels of the Rerun blueprint over the MCAP's channels.

Every recorded run folder holds `foxglove_layout.json` beside `run.mcap` (written by
McapRecorder when the recording opens, so an interrupted or recovered run has it too), made
for that run's channels: with a controller (closed loop) the Fig. 9 panel and the friction
estimate, without one the friction torques in that place. The package ships the closed-loop
one as `scotch_yoke_sim/recording/foxglove_layout.json` (`packaged_layout()`), for an MCAP
whose folder has none. In Foxglove: open run.mcap ("Open local file"), then Layouts > "Import
from file..." and pick the JSON.

The panels follow `rerun_layout.build_blueprint`: left, the 3D view of the mechanism (the
/scene shapes moved by /tf, seen along -z with y up, as an orthographic "2D" camera on the
world frame's x-y plane) over the current /joint_states message (where the blueprint has the
run's events: those are in run.rrd and the MCAP's `run_status` metadata, on no channel); right,
the paper's figures in a 2 x 2 grid (input torque Fig. 2/7, in-plane reactions Fig. 6, crank
speed Fig. 8, control torque and disturbance estimate D_hat [N m] Fig. 9 or the friction torques) over a Tab panel
(spring forces, friction and its estimate, spring lengths, stroke, rail moment, slot and rail
friction). The blueprint's tracking-error tab (phi - phi_ref, phi_hat - phi) has no panel here:
it is a difference across /joint_states and /controller, which a Plot panel cannot take without
a user script. Colours and titles are the blueprint's; each series' unit comes from its channel's
`units` metadata.

Every plotted field is named by (topic, field) as `mcap_schema.channels()` declares them in
the channels' `units` metadata: `build_layout` refuses a field that no channel has (ValueError),
so a field renamed in the schema fails here and in the tests, not silently in Foxglove. The
message paths are Foxglove's message path syntax: `/reactions.O.magnitude_xy`, and for the
repeated joints of foxglove.JointStates a filter on the joint's name,
`/joint_states.joints[:]{name=="O"}.velocity`. Time is each message's log time
(`timestampMethod` "receiveTime": for a file, Foxglove's receive time is the MCAP log time,
here the simulation time).

Format: the layout JSON that Foxglove (Studio, the desktop app and app.foxglove.dev) exports
with "Export layout..." and imports with "Import from file...": top-level `configById` (panel
id `<type>!<id>` -> the panel's config), `globalVariables`, `userNodes`, `playbackConfig` and
`layout`, a react-mosaic tree of panel ids (nodes with `first`, `second`, `direction` "row"
side by side or "column" stacked, and `splitPercentage`); a Tab panel's config holds its tabs'
own trees (`tabs: [{title, layout}]`), whose panels are in `configById` too. Panel types and
config keys are taken from Foxglove's published sources, read for this module (not copied):
foxglove/studio's `packages/studio-base/src/dataSources/SampleNuscenesLayout.json` (an exported
layout shipped with Studio: Plot, 3D, Tab, RawMessages panels), `panels/Plot/config.ts`
(PlotConfig, PlotPath), `panels/ThreeDeeRender/IRenderer.ts` (RendererConfig, FollowMode),
`renderables/CameraStateSettings.ts` (how cameraState becomes the camera: phi 0 and
thetaOffset 0 look down -z with +y up; an orthographic camera of height `distance`), and
foxglove/foxglove-sdk's `python/foxglove/layouts` (the current key names: `axisSize`,
RawMessages' `expansion`, the panel title key `foxglovePanelTitle`). Not checked here: the file
was never loaded into a Foxglove app (none is installed on the machines this was written on);
the tests check its structure against that format and every path against a recorded run.mcap.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Any

from ..model.trace import SPRING_NAMES
from ..rundir.run_folder import atomic_write_bytes
from .mcap_schema import WORLD_FRAME, channels
from . import panels

LAYOUT_NAME = "foxglove_layout.json"
"""The layout's file name, in a run folder beside run.mcap and in this package."""

VIEW_HEIGHT = 0.9
"""Height of the 3D panel's orthographic view [m]: the paper's rails span 0.76 m."""

# Rerun's series colours (rerun_layout), as Foxglove's CSS colour strings.
BLUE, ORANGE, GREEN, RED, PURPLE, GREY = "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#7f7f7f"
SPRING_COLOURS = (RED, ORANGE, BLUE, GREEN)

Series = tuple[str, str, str, str]
"""(topic, field as in the channel's `units` metadata, legend, colour) of one plotted series."""

Plot = tuple[str, str, list[Series]]
"""(panel id, title, series) of one Plot panel."""


def _friction(has_controller: bool) -> Plot:
    series = [("/friction", "fric_O", "friction torque at O", RED), ("/friction", "fric_A", "friction torque at A", BLUE),
              ("/friction", "fric_total", "friction torque MuJoCo applied", GREEN)]
    if not has_controller:
        return "Plot!friction", panels.FRICTION, series
    return "Plot!friction", panels.FRICTION_ESTIMATE, series + [
        ("/controller", "observer.D_hat_torque", "D̂ disturbance estimate", ORANGE)]


def figures(has_controller: bool) -> list[Plot]:
    """The paper's figures, in the grid's order (left to right, then down)."""
    speed = [("/joint_states", "O.velocity", "φ' crank speed", BLUE)]
    if has_controller:
        speed += [("/controller", "reference.dphi_ref", "φ_R' reference speed", GREY),
                  ("/controller", "observer.dphi_hat", "observer φ̂'", ORANGE)]
    fourth = ("Plot!control", panels.CONTROL,
              [("/actuator", "tau", "τ input torque", BLUE),
               ("/controller", "observer.D_hat_torque", "D̂ disturbance estimate", ORANGE)])
    return [
        ("Plot!torque", panels.TORQUE, [("/actuator", "tau", "τ input torque", BLUE)]),
        ("Plot!reactions", panels.REACTIONS,
         [("/reactions", f"{joint}.magnitude_xy", f"|{col}| {where}", colour) for joint, col, where, colour in (
             ("O", "F01", "joint O", RED), ("A", "F21", "joint A", BLUE), ("slot", "F23", "slot", GREEN),
             ("rail", "F03", "rail", PURPLE))]),
        ("Plot!speed", panels.SPEED, speed),
        fourth if has_controller else _friction(False),
    ]


def tabs(has_controller: bool) -> list[Plot]:
    """The Tab panel's plots, in the blueprint's order."""
    out: list[Plot] = [
        ("Plot!springforces", panels.SPRING_FORCES,
         [("/springs", f"{n}.force", f"{n} force", c) for n, c in zip(SPRING_NAMES, SPRING_COLOURS)]),
        ("Plot!springlengths", panels.SPRING_LENGTHS,
         [("/springs", f"{n}.length", f"{n} length", c) for n, c in zip(SPRING_NAMES, SPRING_COLOURS)]),
        ("Plot!stroke", panels.STROKE, [("/joint_states", "rail.position", "s yoke displacement", BLUE),
                                   ("/joint_states", "slot.position", "block position in the slot", GREEN)]),
        ("Plot!railmoment", panels.RAIL_MOMENT, [("/reactions", "rail.moment_z", "M03 rail moment", PURPLE)]),
        ("Plot!prismaticfriction", panels.PRISMATIC_FRICTION,
         [("/friction", "fric_slot", "Coulomb friction in the slot", RED),
          ("/friction", "fric_rail", "Coulomb friction on the rail", BLUE)]),
    ]
    if has_controller:
        out.insert(1, _friction(True))
        out.append(("Plot!controlinternals", panels.CONTROLLER_INTERNALS,
                    [("/controller", "command.u", "u command", BLUE),
                     ("/controller", "observer.d_hat", "d̂ disturbance estimate", ORANGE)]))
    return out


def message_path(topic: str, field: str) -> str:
    """Foxglove's message path of a channel's field (`field` as in the channel's units metadata):
    `/topic.a.b`; a joint of /joint_states (`O.velocity`) is picked from the repeated `joints`
    by its name."""
    if topic == "/joint_states":
        joint, _, rest = field.partition(".")
        return f'{topic}.joints[:]{{name=="{joint}"}}.{rest}'
    return f"{topic}.{field}"


def _units(has_controller: bool) -> dict[str, dict[str, str]]:
    return {topic: json.loads(meta["units"]) for topic, _, meta in channels(has_controller)}


def _plot_config(title: str, series: list[Series], units: dict[str, dict[str, str]]) -> dict[str, Any]:
    paths = []
    for topic, field, legend, colour in series:
        unit = units.get(topic, {}).get(field)
        if unit is None:
            raise ValueError(f"the Foxglove layout plots {topic} field {field!r}, which run.mcap does not have "
                             f"(mcap_schema.channels: {sorted(units.get(topic, {})) or 'no such channel'})")
        paths.append({"value": message_path(topic, field), "enabled": True, "timestampMethod": "receiveTime",
                      "label": f"{legend} [{unit}]", "color": colour})
    return {"paths": paths, "showLegend": True, "legendDisplay": "floating", "showPlotValuesInLegend": False,
            "showXAxisLabels": True, "showYAxisLabels": True, "isSynced": True, "xAxisVal": "timestamp",
            "sidebarDimension": 240, "foxglovePanelTitle": title}


def _three_d_config(view_height: float) -> dict[str, Any]:
    camera = {"distance": view_height, "perspective": False, "phi": 0, "target": [0, 0, 0], "targetOffset": [0, 0, 0],
              "targetOrientation": [0, 0, 0, 1], "thetaOffset": 0, "fovy": 45, "near": 0.01, "far": 100}
    publish = {"type": "point", "poseTopic": "/move_base_simple/goal", "pointTopic": "/clicked_point",
               "poseEstimateTopic": "/initialpose", "poseEstimateXDeviation": 0.5, "poseEstimateYDeviation": 0.5,
               "poseEstimateThetaDeviation": 0.26179939}
    return {"cameraState": camera, "followTf": WORLD_FRAME, "followMode": "follow-pose",
            "scene": {"transforms": {"showLabel": True, "labelSize": 0.02, "axisSize": 0.05}},
            "transforms": {}, "topics": {"/scene": {"visible": True}}, "layers": {}, "publish": publish,
            "imageMode": {}, "foxglovePanelTitle": "Mechanism"}


def split(first: Any, second: Any, direction: str, first_share: float, second_share: float) -> dict[str, Any]:
    """A mosaic node: `first` and `second` side by side ("row") or stacked ("column"), in the
    blueprint's shares."""
    return {"first": first, "second": second, "direction": direction,
            "splitPercentage": round(100 * first_share / (first_share + second_share), 3)}


def build_layout(has_controller: bool = True, *, view_height: float = VIEW_HEIGHT) -> dict[str, Any]:
    """The layout of a run with or without a controller, as Foxglove's layout JSON (a dict)."""
    units = _units(has_controller)
    grid, more = figures(has_controller), tabs(has_controller)
    config: dict[str, Any] = {
        "3D!mechanism": _three_d_config(view_height),
        "RawMessages!jointstates": {"topicPath": "/joint_states", "diffTopicPath": "", "diffMethod": "custom",
                                    "diffEnabled": False, "showFullMessageForDiff": False, "expansion": "all",
                                    "foxglovePanelTitle": "Joint states"},
    }
    for panel_id, title, series in grid + more:
        config[panel_id] = _plot_config(title, series, units)
    config["Tab!more"] = {"activeTabIdx": 0, "tabs": [{"title": title, "layout": panel_id} for panel_id, title, _ in more]}
    ids = [panel_id for panel_id, _, _ in grid]
    figures_node = split(split(ids[0], ids[1], "row", 1, 1), split(ids[2], ids[3], "row", 1, 1), "column", 1, 1)
    layout = split(split("3D!mechanism", "RawMessages!jointstates", "column", 5, 1),
                   split(figures_node, "Tab!more", "column", 2, 1), "row", 2, 3)
    return {"configById": config, "globalVariables": {}, "userNodes": {}, "playbackConfig": {"speed": 1},
            "layout": layout}


def layout_json(has_controller: bool = True) -> str:
    """The layout as the text of foxglove_layout.json (UTF-8, indented, a newline at the end)."""
    return json.dumps(build_layout(has_controller), indent=2, ensure_ascii=False) + "\n"


def write_layout(path: Path | str, has_controller: bool = True) -> Path:
    """Write the layout to `path` atomically (rundir.atomic_write_bytes; RecordingError on failure)."""
    return atomic_write_bytes(Path(path), layout_json(has_controller).encode("utf-8"))


def packaged_layout() -> str:
    """The text of the layout shipped in the package (the closed-loop one: `layout_json(True)`)."""
    return resources.files("scotch_yoke_sim.recording").joinpath(LAYOUT_NAME).read_text(encoding="utf-8")


__all__ = ["LAYOUT_NAME", "VIEW_HEIGHT", "build_layout", "figures", "layout_json", "message_path", "packaged_layout",
           "split", "tabs", "write_layout"]


if __name__ == "__main__":  # regenerate the shipped file: python -m scotch_yoke_sim.recording.foxglove_layout
    write_layout(Path(__file__).with_name(LAYOUT_NAME))
