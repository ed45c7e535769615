"""Reports from a folder's files: figures restored as computed, the same bytes every time."""

import json
import math

from scotch_yoke_sim.reports.folder import figures_of, load_scenario, write_scenario_report
from scotch_yoke_sim.config.scenario import from_dict
from scotch_yoke_sim.runner.folders import run_into_folders


def test_figures_stored_as_null_come_back_as_inf_and_nan():
    summary = {"figures": {"a": 1.5, "b": None, "c": None}, "not_finite": {"b": "inf", "c": "nan"}}
    f = figures_of(summary)
    assert f["a"] == 1.5 and f["b"] == math.inf and math.isnan(f["c"])


def test_a_scenario_report_is_rewritten_byte_for_byte_and_says_not_settled(tmp_path):
    raw = {"scenario": {"name": "cl", "kind": "closed-loop", "expected": "not settled"},
           "run": {"duration": 0.5, "friction_start": 0.2}, "verdict": {"band": 1e-5, "hold": 0.1}}
    outcome = run_into_folders(from_dict(raw), tmp_path, record=False, log=lambda *a: None)
    sc = tmp_path / "cl"
    first = (sc / "report.md").read_bytes()
    summary = json.loads((sc / "cl" / "summary.json").read_text())
    assert summary["not_finite"]["speed_settle_0.01pct"] == "inf"
    write_scenario_report(sc)
    assert (sc / "report.md").read_bytes() == first
    assert "| back within 0.01 % at t | s | not settled |" in first.decode()
    assert load_scenario(sc).rows() == outcome.table
