"""Run folders end to end: real runs, recorded, read back with mcap's and Rerun's own readers."""

import json
import math

import numpy as np
import pytest
from support import Rrd, read_mcap

from scotch_yoke_sim.runner.constant_speed import run_case
from scotch_yoke_sim.config.settings import CASES
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.recording import McapRecorder, RerunRecorder, RunFolder
from scotch_yoke_sim.config.scenario import from_dict
from scotch_yoke_sim.runner.folders import run_into_folders
from scotch_yoke_sim.model.trace import in_plane


@pytest.fixture(scope="module")
def balanced_run(tmp_path_factory):
    """The paper's balanced case, recorded at 1 kHz (every 10th step) into a real run folder."""
    folder = RunFolder.create(tmp_path_factory.mktemp("runs"), "balanced")
    case = next(c for c in CASES if c.name == "balanced")
    recs = (McapRecorder(folder.mcap_path), RerunRecorder(folder.rrd_path))
    params, result, figures = run_case(case, Params(), recorders=recs, record_rate_hz=1000.0)
    return result, figures, read_mcap(folder.mcap_path), Rrd(folder.rrd_path)


def test_mcap_holds_the_run_at_the_recording_rate(balanced_run):
    result, figures, mcap, _ = balanced_run
    assert result.history.stride == 1  # a short run: the history holds every step
    rows = result.history.columns(0, None, 10)
    n = len(rows["t"])
    assert n == math.ceil(result.steps / 10)
    for topic in ("/joint_states", "/reactions", "/springs", "/friction", "/actuator"):
        msgs = mcap["messages"][topic]
        assert len(msgs) == n, topic
        stamps = np.array([m[0] for m in msgs])
        assert np.all(np.diff(stamps) > 0)
        assert np.array_equal(stamps, np.round(rows["t"] * 1e9).astype(np.int64))
    reactions = [m[2] for m in mcap["messages"]["/reactions"]]
    F01 = np.array([r.O.magnitude_xy for r in reactions])
    assert np.array_equal(F01, in_plane(rows["F01"]))  # the in-memory results, sample for sample
    assert F01.max() == pytest.approx(figures["F01_max_sim"], rel=1e-6)  # the summary's figure
    assert F01.max() == pytest.approx(197.39, rel=5e-4)  # the paper's
    assert "/controller" not in mcap["messages"]
    assert mcap["metadata"]["run_status"]["complete"] == "true"
    assert "<mujoco" in mcap["attachments"]["model.xml"].data.decode()


def test_rrd_holds_the_same_values_on_the_simulation_timeline(balanced_run):
    result, _, _, rrd = balanced_run
    rows = result.history.columns(0, None, 10)
    t_ns = rrd.times("/plots/reactions/F21")
    assert np.array_equal(t_ns, np.round(rows["t"] * 1e9).astype(np.int64))
    assert np.allclose(rrd.scalars("/plots/reactions/F21"), in_plane(rows["F21"]), rtol=1e-12)
    assert np.allclose(rrd.scalars("/plots/torque/tau"), rows["tau"], atol=1e-12)
    assert any(e.startswith("/mechanism/") for e in rrd.rows)


def closed_loop_raw(duration=1.0):
    return {"scenario": {"name": "cl", "kind": "closed-loop"},
            "run": {"duration": duration, "friction_start": 0.2},
            "controller": {"T_P": 0.1, "T_R": 0.1}}


def test_interrupted_run_leaves_readable_files_and_an_incomplete_summary(tmp_path):
    def fault(i):
        if i == 4321:
            raise RuntimeError("controller board reset")

    outcome = run_into_folders(from_dict(closed_loop_raw()), tmp_path, log=lambda *a: None, on_step=fault)
    run = outcome.runs[0]
    assert not run.complete and not outcome.complete
    summary = json.loads((run.dir / "summary.json").read_text())
    assert summary["complete"] is False and "controller board reset" in summary["reason"]
    assert summary["samples_full_rate"] == 4322
    mcap = read_mcap(run.dir / "run.mcap")
    stamps = [m[0] for m in mcap["messages"]["/controller"]]
    assert len(stamps) == math.ceil(4322 / 50)  # 200 Hz: every 50th of the 4322 steps taken
    assert stamps[-1] <= 0.4321e9
    assert mcap["metadata"]["run_status"]["complete"] == "false"
    assert "controller board reset" in mcap["metadata"]["run_status"]["reason"]
    rrd = Rrd(run.dir / "run.rrd")
    assert rrd.times("/plots/speed/dphi")[-1] == stamps[-1]
    assert not list(run.dir.glob("*.part"))


def test_closed_loop_run_folder_is_complete(tmp_path):
    outcome = run_into_folders(from_dict(closed_loop_raw(0.5)), tmp_path, log=lambda *a: None)
    run = outcome.runs[0]
    assert run.complete
    names = {p.name for p in run.dir.iterdir()}
    assert {"scenario.json", "model.xml", "summary.json", "run.mcap", "run.rrd", "fig8_speed.png", "fig9_control.png"} <= names
    resolved = json.loads((run.dir / "scenario.json").read_text())
    assert resolved["params"]["derived"]["k"] == pytest.approx(Params().k)
    assert resolved["controller"]["T_P"] == 0.1
    summary = json.loads((run.dir / "summary.json").read_text())
    assert summary["complete"] is True and summary["figures"]["speed_mean_last_s"] == pytest.approx(10 * math.pi, rel=1e-2)


def test_a_scenario_expected_to_diverge_is_as_expected_only_when_it_does(tmp_path):
    raw = {"scenario": {"name": "literal", "kind": "closed-loop", "expected": "diverges"},
           "run": {"duration": 8.0, "friction_start": 4.0}, "controller": {"mode": "paper", "T_P": 1.0, "T_R": 1.0}}
    outcome = run_into_folders(from_dict(raw), tmp_path, log=lambda *a: None)
    run = outcome.runs[0]
    assert not run.complete and run.reason.startswith("diverged") and run.as_expected
    summary = json.loads((run.dir / "summary.json").read_text())
    assert summary["expected"] == "diverged" and summary["verdict"] == "diverged" and summary["as_expected"] is True
    assert any("ended early" in row[0] for row in outcome.table)
    stable = {**raw, "controller": {"mode": "torque-observer", "T_P": 1.0, "T_R": 1.0}}
    outcome = run_into_folders(from_dict(stable), tmp_path / "stable", log=lambda *a: None)
    assert outcome.runs[0].complete and not outcome.as_expected


def test_a_constant_speed_sweep_runs_every_value_against_its_own_closed_form(tmp_path):
    raw = {"scenario": {"name": "yokes", "kind": "constant-speed"}, "run": {"cases": list(c.name for c in CASES)},
           "sweep": {"field": "params.yoke_mass", "values": [3.0, 7.0]}}
    outcome = run_into_folders(from_dict(raw), tmp_path, record=False, log=lambda *a: None)
    assert outcome.as_expected and len(outcome.runs) == 8
    for m3 in (3.0, 7.0):
        summary = json.loads((tmp_path / "yokes" / f"yoke_mass={m3}" / "unbalanced" / "summary.json").read_text())
        amplitude = 0.5 * m3 * 0.1**2 * (10 * math.pi) ** 2  # eq. 6
        assert summary["figures"]["torque_amplitude_sim"] == pytest.approx(amplitude, rel=2e-4)
    rows = {r[0]: r for r in outcome.table}
    assert rows["yoke_mass=7.0: unbalanced: input torque amplitude (Fig. 2)"][4] is None  # not the paper's mechanism
    assert (tmp_path / "yokes" / "report.md").is_file()


def test_a_study_file_nested_too_deeply_is_refused_naming_it(tmp_path):
    """The study's reader is the scenario's (config.tables.read_toml): no RecursionError escapes."""
    from scotch_yoke_sim.config.scenario import ScenarioError
    from scotch_yoke_sim.runner.folders import load_study

    path = tmp_path / "deep.toml"
    path.write_text("[study]\nscenarios = " + "[" * 100_000 + "]" * 100_000 + "\n")
    with pytest.raises(ScenarioError, match="deep.toml: not valid TOML here: arrays or tables nested too deeply"):
        load_study(path)
    with pytest.raises(ScenarioError, match="no such study file"):
        load_study(tmp_path / "missing.toml")
