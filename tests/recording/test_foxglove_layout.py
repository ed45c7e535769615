"""The Foxglove layout beside every recorded run: Foxglove's layout JSON (the structure that its
"Export layout" writes), every panel placed and configured, and every plotted message path
resolving to a number in the messages of a real run's run.mcap (decoded with mcap's reader and
mcap-protobuf-support's decoder, from the schemas stored in the file)."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest
from support import read_mcap

import scotch_yoke_sim as sy
from scotch_yoke_sim.recording import foxglove_layout as fl
from scotch_yoke_sim.recording.mcap_schema import WORLD_FRAME

TOP_KEYS = {"configById", "globalVariables", "userNodes", "playbackConfig", "layout"}
# PlotConfig's required keys (foxglove/studio panels/Plot/config.ts) and a PlotPath's
PLOT_KEYS = {"paths", "showLegend", "legendDisplay", "showPlotValuesInLegend", "showXAxisLabels", "showYAxisLabels",
             "isSynced", "xAxisVal", "sidebarDimension"}
PATH_KEYS = {"value", "enabled", "timestampMethod"}
# RendererConfig's keys (panels/ThreeDeeRender/IRenderer.ts) and CameraState's
THREE_D_KEYS = {"cameraState", "followTf", "followMode", "scene", "publish", "transforms", "topics", "layers", "imageMode"}
CAMERA_KEYS = {"distance", "perspective", "phi", "target", "targetOffset", "targetOrientation", "thetaOffset", "fovy",
               "near", "far"}
SHORT = {"run.duration": 0.3, "run.friction_start": 0.1}
PRISMATIC_FRICTION = {"/friction.fric_slot", "/friction.fric_rail"}
PANEL_ID = re.compile(r"^(3D|Plot|Tab|RawMessages)![a-z0-9]+$")


@pytest.fixture(scope="module")
def closed_loop(tmp_path_factory) -> Path:
    """The run folder of a short recorded closed-loop run (with the friction step)."""
    out = tmp_path_factory.mktemp("fox") / "o"
    return sy.run_scenario(sy.with_values("paper_closed_loop", SHORT), out=out).runs[0].folder


@pytest.fixture(scope="module")
def constant_speed(tmp_path_factory) -> Path:
    """The run folder of a short recorded constant-speed run (no controller)."""
    out = tmp_path_factory.mktemp("fox") / "o"
    scenario = sy.with_values("paper_constant_speed", {"run.cases": ["balanced_friction"], "run.cycles": 2})
    return sy.run_scenario(scenario, out=out).runs[0].folder


def mosaic_ids(node) -> list[str]:
    """The panel ids of a mosaic tree, checking each split node's shape."""
    if isinstance(node, str):
        return [node]
    assert set(node) == {"first", "second", "direction", "splitPercentage"}, node
    assert node["direction"] in ("row", "column") and 0 < node["splitPercentage"] < 100
    return mosaic_ids(node["first"]) + mosaic_ids(node["second"])


def placed_ids(layout: dict) -> list[str]:
    """Every panel the layout shows: those of its tree and, inside Tab panels, of each tab's tree."""
    ids, todo = [], mosaic_ids(layout["layout"])
    while todo:
        panel = todo.pop(0)
        ids.append(panel)
        if panel.startswith("Tab!"):
            for tab in layout["configById"][panel]["tabs"]:
                assert set(tab) == {"title", "layout"} and tab["title"]
                todo += mosaic_ids(tab["layout"])
    return ids


def plot_paths(layout: dict) -> list[str]:
    return [p["value"] for pid, c in layout["configById"].items() if pid.startswith("Plot!") for p in c["paths"]]


def resolve(message, path: str):
    """The value at a Foxglove message path (after the topic) in a decoded protobuf message: `.field`
    steps, and `[:]{name=="x"}` picking the one element of a repeated field whose `name` is x."""
    value = message
    for field, key, wanted in re.findall(r'\.(\w+)|\[:\]\{(\w+)=="([^"]*)"\}', path):
        if field:
            assert field in value.DESCRIPTOR.fields_by_name, f"{path}: no field {field} in {value.DESCRIPTOR.full_name}"
            value = getattr(value, field)
        else:
            matches = [item for item in value if getattr(item, key) == wanted]
            assert len(matches) == 1, f"{path}: {len(matches)} elements with {key} == {wanted!r}"
            value = matches[0]
    return value


def zero_paths_in(mcap_path: Path, layout: dict) -> set[str]:
    """Checks that every plotted path is a number in every message of its topic; returns those
    that are 0 throughout (proto3 leaves an unset double at 0, so a path that only ever reads 0
    may name nothing the run wrote)."""
    messages = read_mcap(mcap_path)["messages"]
    zero = set()
    for value in plot_paths(layout):
        topic, rest = re.match(r"^(/\w+)(\..*)$", value).groups()
        assert messages.get(topic), f"{value}: run.mcap has no messages on {topic}"
        numbers = [resolve(decoded, rest) for _, _, decoded in messages[topic]]
        assert all(isinstance(v, float) for v in numbers), f"{value} is not a number in every message"
        if not any(math.isfinite(v) and v != 0 for v in numbers):
            zero.add(value)
    return zero


@pytest.mark.parametrize("controller", [True, False])
def test_the_layout_is_foxglove_layout_json_with_every_panel_placed_and_configured(controller):
    layout = json.loads(fl.layout_json(controller))
    assert set(layout) == TOP_KEYS
    assert layout["globalVariables"] == {} and layout["userNodes"] == {} and layout["playbackConfig"] == {"speed": 1}
    placed = placed_ids(layout)
    assert len(placed) == len(set(placed)) and set(placed) == set(layout["configById"])
    assert all(PANEL_ID.match(p) for p in placed), placed
    for pid, config in layout["configById"].items():
        if pid.startswith("Plot!"):
            assert PLOT_KEYS <= set(config) and config["xAxisVal"] == "timestamp" and config["foxglovePanelTitle"]
            assert config["paths"] and all(PATH_KEYS <= set(p) and p["timestampMethod"] == "receiveTime"
                                           and p["enabled"] is True for p in config["paths"])
    three_d = layout["configById"]["3D!mechanism"]
    assert THREE_D_KEYS <= set(three_d) and set(three_d["cameraState"]) == CAMERA_KEYS
    assert three_d["followTf"] == WORLD_FRAME and three_d["followMode"] in ("follow-pose", "follow-position", "follow-none")
    assert three_d["topics"] == {"/scene": {"visible": True}}
    assert any("/controller" in p for p in plot_paths(layout)) == controller


def test_the_panels_are_the_blueprints_figures_and_tabs():
    titles = {c.get("foxglovePanelTitle") for c in fl.build_layout(True)["configById"].values()}
    assert {"Input torque τ [N m] (Fig. 2, 7)", "Reactions, in-plane |F| [N] (Fig. 6)", "Crank speed φ' [rad/s] (Fig. 8)",
            "Control torque τ and disturbance estimate D̂ [N m] (Fig. 9)", "Spring forces [N]", "Spring lengths [m]",
            "Stroke [m]", "Rail moment [N m]", "Friction and its estimate [N m]",
            "Controller's u and d̂ [rad/s²] (on the unit inertia)", "Mechanism"} <= titles
    tabs = [t["title"] for t in fl.build_layout(False)["configById"]["Tab!more"]["tabs"]]
    assert tabs == ["Spring forces [N]", "Spring lengths [m]", "Stroke [m]", "Rail moment [N m]", "Slot and rail friction [N]"]
    assert fl.message_path("/joint_states", "O.velocity") == '/joint_states.joints[:]{name=="O"}.velocity'


def test_a_field_the_mcap_schema_does_not_have_is_refused(monkeypatch):
    """A field renamed in mcap_schema cannot leave the layout plotting the old name."""
    real = fl.channels

    def renamed(has_controller):
        out = []
        for topic, cls, meta in real(has_controller):
            units = {("O.magnitude_planar" if k == "O.magnitude_xy" else k): u for k, u in json.loads(meta["units"]).items()}
            out.append((topic, cls, {**meta, "units": json.dumps(units)}))
        return out

    monkeypatch.setattr(fl, "channels", renamed)
    with pytest.raises(ValueError, match=r"/reactions field 'O.magnitude_xy'"):
        fl.build_layout(True)


def test_the_packaged_layout_is_the_closed_loop_one():
    assert fl.packaged_layout() == fl.layout_json(True)
    text = (Path(fl.__file__).with_name(fl.LAYOUT_NAME)).read_text(encoding="utf-8")
    assert text == fl.layout_json(True)


def test_every_plotted_path_is_a_number_in_a_closed_loop_runs_mcap(closed_loop):
    layout = json.loads((closed_loop / fl.LAYOUT_NAME).read_text(encoding="utf-8"))
    assert layout == fl.build_layout(True)
    # the paper's plant has no slot or rail friction (fric_slot, fric_rail are 0 in the trace too)
    assert zero_paths_in(closed_loop / "run.mcap", layout) == PRISMATIC_FRICTION


def test_every_plotted_path_is_a_number_in_a_constant_speed_runs_mcap(constant_speed):
    layout = json.loads((constant_speed / fl.LAYOUT_NAME).read_text(encoding="utf-8"))
    assert layout == fl.build_layout(False)
    assert zero_paths_in(constant_speed / "run.mcap", layout) == PRISMATIC_FRICTION


def test_an_unrecorded_run_has_no_layout(tmp_path):
    folder = sy.run_scenario(sy.with_values("paper_closed_loop", SHORT), out=tmp_path / "o", record=False).runs[0].folder
    names = {p.name for p in folder.iterdir()}
    assert "summary.json" in names and not names & {fl.LAYOUT_NAME, "run.mcap", "run.rrd"}
