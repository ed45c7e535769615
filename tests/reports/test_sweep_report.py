"""A sweep's report.md and report.html from its folder's files (real batched runs): the answer,
a plot per main figure of its kind and only those, the same bytes when written again."""

import json
import re

import pytest

from scotch_yoke_sim.config.scenario import from_dict
from scotch_yoke_sim.metrics.catalogue import MAIN
from scotch_yoke_sim.reports.folder import ReportError
from scotch_yoke_sim.reports.sweep_report import SWEEP_INDEX, is_sweep_folder, load_sweep, write_sweep, write_sweep_report
from scotch_yoke_sim.reports.sweep_summary import verdict_line
from scotch_yoke_sim.runner.sweep import run_batch


def _sweep(tmp_path, raw):
    sc = from_dict(raw)
    rows = run_batch(sc.variants(), nthread=1)
    folder = tmp_path / sc.name
    write_sweep(rows, folder, sc)
    return folder, rows


def _images(md: str) -> list[str]:
    return re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)


def test_a_closed_loop_sweeps_report_says_it_has_no_rail_moment_and_draws_no_empty_plot(tmp_path):
    folder, rows = _sweep(tmp_path, {
        "scenario": {"name": "loop", "kind": "closed-loop", "description": "two yokes"},
        "run": {"duration": 0.4, "friction_start": 0.1}, "controller": {"T_P": 0.1, "T_R": 0.1},
        "sweep": {"field": "params.yoke_mass", "values": [4.5, 5.5]}})
    md = (folder / "report.md").read_text()
    assert md.startswith("# loop\n\ntwo yokes\n") and f"## Answer\n\n{verdict_line(rows, 'settled')}.\n" in md
    assert _images(md) == [f"loop-{f}.png" for f in MAIN["closed-loop"]]
    assert all((folder / p).is_file() for p in _images(md)) and not list(folder.glob("*M03*"))
    plots = md[md.index("## Plots"):md.index("### speed_dip")]
    assert "A closed-loop run does not measure" in plots and "balanced.M03_max_sim [N m]" in plots
    assert "those are constant-speed figures, and no plot is drawn for them" in plots
    assert is_sweep_folder(folder) and json.loads((folder / SWEEP_INDEX).read_text())["form"] == "values"
    before = {p: p.read_bytes() for p in (folder / "report.md", folder / "report.html")}
    write_sweep_report(folder)  # from the files alone: the same bytes
    assert {p: p.read_bytes() for p in before} == before
    assert [r.name for r in load_sweep(folder).rows] == [r.name for r in rows]


def test_a_main_figure_whose_case_did_not_run_is_named_not_plotted(tmp_path):
    folder, _ = _sweep(tmp_path, {
        "scenario": {"name": "bare", "kind": "constant-speed"}, "run": {"cases": ["unbalanced"], "cycles": 2},
        "sweep": {"field": "params.yoke_mass", "values": [4.0, 5.0]}})
    md = (folder / "report.md").read_text()
    assert _images(md) == ["bare-unbalanced.torque_amplitude_sim.png"]
    assert "Not in this sweep's table (their case did not run, or no variant completed): balanced.torque_peak_sim" in md
    assert "balanced.M03_max_sim [N m]" in md and "| unbalanced.torque_amplitude_sim | N m |" in md


@pytest.mark.parametrize("index, message", [
    ("[]", "not a sweep index"),
    ('{"scenario": {"name": "x", "kind": "open-loop"}, "table": "x.parquet", "extra": []}', "scenario = "),
    ('{"scenario": {"name": "x", "kind": "closed-loop"}, "table": "../x.parquet", "extra": []}', "table and extra"),
    ('{"scenario": {"name": "x", "kind": "closed-loop"}, "table": "gone.parquet", "extra": []}', "is missing")])
def test_a_sweep_folder_that_is_not_one_is_refused_naming_what(tmp_path, index, message):
    (tmp_path / SWEEP_INDEX).write_text(index)
    with pytest.raises(ReportError, match=re.escape(message)):
        write_sweep_report(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == [SWEEP_INDEX]  # nothing written
