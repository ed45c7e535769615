"""The public Python API (scotch_yoke_sim's top level): its names, loading and changing
scenarios, runs and sweeps against the files they write, and notebook-style use."""

from __future__ import annotations

import gc
import json
import math
import os
import threading
import types
from pathlib import Path

import numpy as np
import pytest

import scotch_yoke_sim as sy

PUBLIC = {"ControllerDesign", "LiveError", "OutputError", "Params", "Result", "RunResult", "Scenario",
          "ScenarioError", "SweepResult", "__version__", "Error", "analytic", "compile_model", "design_controller", "load_scenario",
          "run_scenario", "run_sweep", "with_values"}

SHORT = {"run.duration": 0.5, "run.friction_start": 0.2}


def test_public_names_are_pinned() -> None:
    assert set(sy.__all__) == PUBLIC
    for name in PUBLIC:  # each resolves (fails when one disappears)
        assert getattr(sy, name) is not None, name
    sy.load_scenario("paper_closed_loop")  # imports the internals, which become attributes as modules
    leaked = {n for n in dir(sy) if not n.startswith("_") and n not in PUBLIC
              and not isinstance(getattr(sy, n), types.ModuleType)}
    assert not leaked, f"names at scotch_yoke_sim's top level that are not public API: {leaked}"
    with pytest.raises(AttributeError):
        sy.run_closed_loop  # an internal, not re-exported


def test_public_callables_have_docstrings_and_types() -> None:
    for name in ("load_scenario", "with_values", "run_scenario", "run_sweep"):
        fn = getattr(sy, name)
        assert fn.__doc__ and fn.__annotations__.get("return"), name
    for cls in (sy.Result, sy.RunResult, sy.SweepResult):
        assert cls.__doc__ and "Attributes" in cls.__doc__


def test_load_by_name_path_and_dict_are_the_same_scenario(tmp_path: Path) -> None:
    by_name = sy.load_scenario("paper_closed_loop")
    by_path = sy.load_scenario(Path(by_name.source))
    raw = {"scenario": {"name": "paper_closed_loop", "kind": "closed-loop",
                        "description": by_name.description},
           "run": {"duration": 20.0, "friction_start": 4.0},
           "controller": {"mode": "torque-observer", "T_P": 0.1, "T_R": 0.1, "rate_hz": 1000}}
    by_dict = sy.load_scenario(raw)
    assert by_name == by_path
    assert by_dict.resolved() | {"source": ""} == by_name.resolved() | {"source": ""}
    assert raw["run"] == {"duration": 20.0, "friction_start": 4.0}  # the caller's dict is not changed


def test_with_values_validates_and_derives_again() -> None:
    base = sy.load_scenario("paper_closed_loop")
    heavier = sy.with_values(base, {"params.yoke_mass": 7.0})
    assert heavier.params.yoke_mass == 7.0 and base.params.yoke_mass == 5.0
    assert math.isclose(heavier.params.k, 7.0 * (10 * math.pi) ** 2)  # eq. 14 follows the new mass
    with pytest.raises(sy.ScenarioError, match=r"\[run\] duration = -1 is not allowed"):
        sy.with_values(base, {"run.duration": -1})
    with pytest.raises(sy.ScenarioError, match=r"\[params\]: unknown parameter\(s\) yoke_mas \(did you mean \"yoke_mass\""):
        sy.with_values(base, {"params.yoke_mas": 7.0})
    with pytest.raises(sy.ScenarioError, match="no such scenario file"):
        sy.load_scenario("no_such_scenario")


def test_errors_name_the_api_call_and_its_arguments_not_the_shipped_file_or_the_commands_options(tmp_path: Path) -> None:
    with pytest.raises(sy.ScenarioError) as exc:
        sy.with_values("paper_closed_loop", {"run.duration": -1})
    said = str(exc.value)
    assert said.startswith("with_values('paper_closed_loop', {'run.duration': -1}): [run] duration = -1 is not allowed")
    assert ".toml" not in said
    with pytest.raises(sy.ScenarioError, match=r"^paper_constant_speed: case = 'x' is not allowed"):
        sy.compile_model("paper_constant_speed", "x")
    (tmp_path / "out" / "paper_closed_loop").mkdir(parents=True)
    with pytest.raises(sy.OutputError) as exc:
        sy.run_scenario(sy.with_values("paper_closed_loop", SHORT), out=tmp_path / "out", record=False)
    assert str(exc.value).endswith("choose another out=") and "--out" not in str(exc.value)


def test_run_result_equals_the_files_it_wrote(tmp_path: Path) -> None:
    result = sy.run_scenario(sy.with_values("paper_closed_loop", SHORT), out=tmp_path / "out")
    run = result.run
    summary = json.loads((run.folder / "summary.json").read_text(encoding="utf-8"))
    assert result.verdict == run.verdict == summary["verdict"]
    assert run.complete and run.expected == summary["expected"] == "settled"
    assert summary["figures"] == {k: (v if math.isfinite(v) else None) for k, v in result.figures.items()}
    assert {"summary.json", "scenario.json", "model.xml", "run.mcap", "run.rrd"} <= set(run.paths)
    assert result.paths["paper_closed_loop/summary.json"] == run.folder / "summary.json"
    window = result.signals()
    dt = 1e-4
    assert len(window["t"]) == 5000 and np.allclose(np.diff(window["t"]), dt)  # the whole 0.5 s at full rate
    assert window["F01"].shape == (5000, 3)
    recorded = result.signals("recording")
    assert np.allclose(np.diff(recorded["t"]), 1 / 200)  # the recording rate
    # the recording's samples are the full-rate samples at its times
    idx = np.rint(recorded["t"] / dt).astype(int)
    np.testing.assert_allclose(recorded["dphi"], window["dphi"][idx], rtol=0, atol=1e-12)
    with pytest.raises(sy.OutputError, match="already holds paper_closed_loop"):
        sy.run_scenario(sy.with_values("paper_closed_loop", SHORT), out=tmp_path / "out")


def test_constant_speed_without_recording(tmp_path: Path) -> None:
    result = sy.run_scenario(sy.with_values("paper_constant_speed", {"run.cases": ["balanced", "unbalanced"]}),
                             out=tmp_path, record=False)
    assert [r.name for r in result.runs] == ["unbalanced", "balanced"]
    assert result.verdicts == {"unbalanced": "held", "balanced": "held"} and result.verdict == "held"
    assert math.isclose(result.figures["balanced.F01_max_sim"], 197.392, rel_tol=1e-4)
    assert not any(name.endswith((".mcap", ".rrd")) for name in result.paths)
    with pytest.raises(FileNotFoundError, match="no recording"):
        result.runs[0].signals("recording")
    with pytest.raises(ValueError, match="2 runs"):
        result.signals()


def test_sweep_batched_and_recorded_give_the_same_table(tmp_path: Path) -> None:
    sweep = sy.with_values("paper_closed_loop", {"run.duration": 0.3, "run.friction_start": 0.1,
                                                 "sweep": {"field": "controller.T_P", "values": [0.1, 0.2]}})
    with pytest.raises(sy.ScenarioError, match="run_sweep"):
        sy.run_scenario(sweep, out=tmp_path / "x")
    batched = sy.run_sweep(sweep, out=tmp_path / "b", threads=1)
    recorded = sy.run_sweep(sweep, out=tmp_path / "r", record_variants=True)
    assert batched.table.num_rows == recorded.table.num_rows == 2
    assert list(batched.verdicts) == list(recorded.verdicts) == ["T_P=0.1", "T_P=0.2"]
    assert batched.verdicts == recorded.verdicts
    for name, figures in batched.figures.items():
        for k, v in figures.items():
            w = recorded.figures[name][k]
            assert (math.isnan(v) and math.isnan(w)) or math.isclose(v, w, rel_tol=1e-9, abs_tol=1e-12), (name, k)
    assert {"paper_closed_loop.parquet", "paper_closed_loop.csv"} <= set(batched.paths)
    assert "T_P=0.1/run.rrd" in recorded.paths and not any(p.endswith(".rrd") for p in batched.paths)
    for result, ran in ((batched, "run batched;"), (recorded, "run one by one, each variant recorded;")):
        assert {"report.md", "report.html", "sweep.json", "paper_closed_loop-speed_dip.png"} <= set(result.paths)
        md = (result.folder / "report.md").read_text()  # reports.sweep_report, either way
        assert ran in md and md.index("## Answer") < md.index("## Plots")
    assert "## Recorded variants" in (recorded.folder / "report.md").read_text()
    with pytest.raises(ValueError, match="record_variants"):
        sy.run_sweep(sweep, out=tmp_path / "l", live="127.0.0.1:9")


def _open_fds() -> set[str]:
    return {os.readlink(f"/proc/self/fd/{fd}") for fd in os.listdir("/proc/self/fd")
            if os.path.exists(f"/proc/self/fd/{fd}")}


def test_notebook_use_leaves_no_global_state(tmp_path: Path) -> None:
    import rerun as rr

    threads = set(threading.enumerate())
    first = sy.run_scenario(sy.with_values("paper_closed_loop", SHORT), out=tmp_path / "a")
    gc.collect()
    fds = _open_fds()
    second = sy.run_scenario(sy.with_values("paper_closed_loop", SHORT | {"controller.T_P": 0.2}), out=tmp_path / "b")
    gc.collect()
    assert set(threading.enumerate()) == threads, "threads left behind"
    assert rr.get_global_data_recording() is None and rr.get_thread_local_data_recording() is None
    assert not {f for f in _open_fds() - fds if str(tmp_path) in f}, "files of the runs left open"
    assert _open_fds() - fds == set(), "descriptors left open"
    assert first.figures != second.figures  # the second run's parameters, not the first's
    assert not list(tmp_path.rglob("*.part")), "unfinished files"


def test_compile_model_stepped_by_plain_mj_step_reproduces_a_runs_trace(tmp_path) -> None:
    """The model of a closed-loop run, reset to its "start" keyframe and stepped by plain
    mujoco.mj_step with the run's recorded motor torque (tau) as its only input, follows the run
    to round-off: the bearing friction is in the model (the engine plugin), from the run's
    friction start. (Not bit for bit: the keyframe leaves the solver's warm start at zero, where
    the run's start left the initial state's solution.)"""
    import mujoco

    from scotch_yoke_sim.model import plugin

    assert plugin.available(), plugin.why_not()
    sc = sy.with_values("paper_closed_loop", {"run.duration": 0.3, "run.friction_start": 0.1,
                                              "run.record_rate_hz": None})
    w = sy.run_scenario(sc, out=tmp_path / "out", record=False).runs[0].signals("window")
    model = sy.compile_model(sc)
    assert isinstance(model, mujoco.MjModel) and model.nkey == 1 and model.nplugin == 1
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    O = model.joint("O")
    phi, dphi, friction = (np.empty(len(w["t"])) for _ in range(3))
    for i in range(len(w["t"])):
        phi[i], dphi[i] = data.qpos[O.qposadr[0]], data.qvel[O.dofadr[0]]
        data.ctrl[0] = w["tau"][i]
        mujoco.mj_step(model, data)
        friction[i] = data.plugin_state[0]  # the torque the plugin applied at O in the step [N m]
    assert np.all(w["fric_O"][w["t"] > 0.11] != 0)  # the friction did act, from the model itself
    assert not friction[w["t"] < 0.1 - 1e-9].any()
    np.testing.assert_allclose(friction, w["fric_O"] + w["fric_A"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(phi, w["phi"], rtol=0, atol=1e-11)
    np.testing.assert_allclose(dphi, w["dphi"], rtol=0, atol=1e-9)


def test_compile_model_carries_the_friction_so_adding_the_runs_friction_applies_it_twice() -> None:
    """The plain loop with the run's tau retraces the run; the same loop that also puts the run's
    fric_O + fric_A into qfrc_applied (friction the model already applies) does not: the plugin
    still applies the run's friction at O, and the crank runs slower by far more than round-off."""
    import mujoco

    from scotch_yoke_sim.model import plugin

    assert plugin.available(), plugin.why_not()
    sc = sy.with_values("paper_closed_loop", {"run.duration": 0.3, "run.friction_start": 0.1,
                                              "run.record_rate_hz": None})
    w = sy.run_scenario(sc, out=None, record=False).runs[0].signals("window")
    model = sy.compile_model(sc)
    O = model.joint("O").dofadr[0]
    speeds = {}
    for again in (False, True):
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, 0)
        dphi = np.empty(len(w["t"]))
        for i in range(len(w["t"])):
            dphi[i] = data.qvel[O]
            data.ctrl[0] = w["tau"][i]
            data.qfrc_applied[O] = w["fric_O"][i] + w["fric_A"][i] if again else 0.0
            mujoco.mj_step(model, data)
        speeds[again] = dphi
    assert np.abs(speeds[False] - w["dphi"]).max() < 1e-9
    late = w["t"] > 0.2
    assert (speeds[True][late] < w["dphi"][late] - 0.1).all()  # friction (negative) counted twice: slower


def test_compile_model_of_a_constant_speed_case_runs_the_case_under_plain_mj_step(tmp_path) -> None:
    """The balanced case with friction, from its keyframe, stepped by plain mujoco.mj_step with no
    input at all: the plugin moves the drive's target and applies the friction, so the crank turns
    at the design speed and the motion and torque follow the run's to round-off."""
    import mujoco

    sc = sy.with_values("paper_constant_speed", {"run.cycles": 2, "run.cases": ["balanced_friction"], "run.record_rate_hz": None})
    run = sy.run_scenario(sc, out=None, record=False).runs
    w = next(r for r in run if r.name.endswith("balanced_friction")).signals("window")
    model = sy.compile_model(sc, "balanced_friction")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    O = model.joint("O")
    n = int(round(w["t"][-1] / model.opt.timestep)) + 1
    phi, friction = np.empty(n), np.empty(n)
    for i in range(n):
        phi[i] = data.qpos[O.qposadr[0]]
        mujoco.mj_step(model, data)
        friction[i] = data.plugin_state[0]
    last = slice(n - len(w["t"]), n)  # the run's window: its last revolution
    np.testing.assert_allclose(phi[last], w["phi"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(friction[last], w["fric_O"] + w["fric_A"], rtol=1e-6, atol=1e-9)
    assert (friction[last] < 0).all()


def test_compile_model_of_each_constant_speed_case_and_bad_cases() -> None:
    import mujoco

    sc = sy.load_scenario("paper_constant_speed")
    k = {c: sy.compile_model(sc, c).tendon_stiffness.sum() for c in ("unbalanced", "balanced")}
    assert k["unbalanced"] == 0 and k["balanced"] > 0  # the springs are what the case says
    m = sy.compile_model(sc, "balanced")
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    assert d.qvel[m.joint("O").dofadr[0]] == pytest.approx(sc.params.design_speed)
    assert m.eq_active0[m.equality("drive").id] == 1
    with pytest.raises(sy.ScenarioError, match="case = 'nope' is not allowed"):
        sy.compile_model(sc, "nope")
    with pytest.raises(sy.ScenarioError, match="has no cases"):
        sy.compile_model("paper_closed_loop", "balanced")


def test_out_none_runs_in_memory_with_the_figures_of_a_folder_run(tmp_path, monkeypatch) -> None:
    """out=None writes nothing (not in the working folder, not in logs/) and gives the same
    verdicts, figures and full-rate windows, bit for bit, as the run into a folder."""
    sc = sy.with_values("paper_constant_speed", {"run.cases": ["balanced", "unbalanced"]})
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    memory = sy.run_scenario(sc)
    assert list(cwd.iterdir()) == [] and memory.folder is None and memory.paths == {}
    on_disk = sy.run_scenario(sc, out=tmp_path / "out", record=False)
    assert [r.name for r in memory.runs] == [r.name for r in on_disk.runs] == ["unbalanced", "balanced"]
    for a, b in zip(memory.runs, on_disk.runs):
        assert (a.verdict, a.complete, a.case) == (b.verdict, b.complete, b.case) and a.folder is None
        assert dict(a.figures) == dict(b.figures)
        for name, column in b.signals().items():
            np.testing.assert_array_equal(a.signals()[name], column)
    with pytest.raises(FileNotFoundError, match="no recording"):
        memory.runs[0].signals("recording")
    with pytest.raises(ValueError, match="out=None does not write"):
        sy.run_scenario(sc, live=True)


def test_a_sweep_with_out_none_returns_its_table_and_writes_nothing(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    sweep = sy.with_values("paper_closed_loop", {"run.duration": 0.2, "run.friction_start": 0.1,
                                                 "sweep": {"field": "controller.T_P", "values": [0.1, 0.2]}})
    result = sy.run_sweep(sweep, threads=1)
    assert result.folder is None and list(tmp_path.iterdir()) == []
    assert result.table.column("variant").to_pylist() == ["T_P=0.1", "T_P=0.2"]
    with pytest.raises(ValueError, match="give out="):
        sy.run_sweep(sweep, record_variants=True)


def test_run_sweep_on_a_dask_client_of_ones_own_gives_the_batched_table() -> None:
    """client=: the caller's own dask.distributed.Client, left open after the call."""
    from dask.distributed import Client, LocalCluster

    sc = sy.with_values("paper_closed_loop", {"run.duration": 0.3, "run.friction_start": 0.1,
                                              "sweep": {"field": "params.yoke_mass", "values": [4.0, 6.0]}})
    here = sy.run_sweep(sc)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        there = sy.run_sweep(sc, client=client, chunk_size=1)
        assert client.status == "running"
    columns = [c for c in here.table.column_names if c not in ("chunk", "worker", "wall_seconds")]
    assert there.table.select(columns).equals(here.table.select(columns))
    with pytest.raises(ValueError, match="one of workers, scheduler and client"):
        sy.run_sweep(sc, workers=1, client=object())
