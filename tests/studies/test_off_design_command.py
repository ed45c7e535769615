"""`scotch-yoke off-design-study` as a process: its table, plots and report.md in --out and nowhere
else, exit 1 when a figure misses its closed form, exit 2 on bad input with nothing written."""


import pytest
from tiny_study import scotch_yoke

from scotch_yoke_sim.reports import sweep_table as tables

SOFT = """[scenario]
name = "soft"
kind = "constant-speed"
[numerics]
constraint_timeconst_steps = 200  # a very soft loop closure: the reactions lag their closed forms
"""


def study(*args, cwd, timeout=300):
    return scotch_yoke("off-design-study", *args, cwd=cwd, timeout=timeout)


def test_three_speeds_write_table_plots_and_report_into_out_only(tmp_path):
    here, out = tmp_path / "here", tmp_path / "out"
    here.mkdir()
    proc = study("--points", "3", "--out", str(out), cwd=here)
    assert proc.returncode == 0, proc.stderr
    assert list(here.iterdir()) == []  # nothing written where it ran
    names = sorted(p.name for p in out.iterdir())
    assert names == ["off_design-F01_max.png", "off_design-F21_max.png", "off_design-friction_mean.png",
                     "off_design-torque_amplitude.png", "off_design.csv", "off_design.parquet", "report.md"]
    table = tables.read_table(out / "off_design.parquet")
    assert table.num_rows == 6 and set(table["springs"].to_pylist()) == {"eq14", "k*"}
    units = tables.units(table)
    assert units["params.design_speed"] == "rad/s" and units["torque_amplitude_sim"] == "N m" and units["F01_max_sim"] == "N"
    report = (out / "report.md").read_text()
    assert report.startswith("# Off-design speed study") and "24 of 24 figures within" in report
    assert "--points 3 --band 0.8 1.2" in report and "![off_design-torque_amplitude](off_design-torque_amplitude.png)" in report
    assert "24 of 24 figures within" in proc.stdout


def test_a_figure_off_its_closed_form_exits_1(tmp_path):
    scenario = tmp_path / "soft.toml"
    scenario.write_text(SOFT)
    proc = study(str(scenario), "--points", "2", "--speeds", "0.9", "1.1", "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "off-design-study:" in proc.stderr and "closed form" in proc.stderr
    report = (tmp_path / "out" / "report.md").read_text()  # written, saying what failed
    assert "; outside: " in report and "figures within" in report


@pytest.mark.parametrize("args, message", [
    (["--points", "1"], "--points: points = 1 is not allowed: must be a whole number in [2, 1000]"),
    (["--speeds", "1.5", "0.5"], "--speeds: speeds = [1.5, 0.5] is not allowed: must be LOW < HIGH"),
    (["--band", "0.8", "30"], "--band: band = [0.8, 30.0] x design_speed"),
    (["--cycles", "1"], "--cycles 1 is not allowed: must be a whole number in [2, 1000]"),
    (["--threads", "-1"], "--threads -1 is not allowed"),
    (["--set", "params.seat_gap_upper=0.001"], "spring_factor_* and seat_gap_* are not allowed here"),
    (["--set", "params.yoke_mass=-1"], "with --set params.yoke_mass=-1: [params]: yoke_mass = -1 is not allowed"),
    (["--set", "numerics.timestep=-1"], "with --set numerics.timestep=-1: "),
    (["--param", "yoke_mass=6"], "--param is not an option any more: change a value with --set TABLE.KEY=VALUE"),
    (["paper_closed_loop"], "kind = 'closed-loop' is not allowed here: must be a constant-speed scenario"),
    (["paper_gains_modes"], "[sweep] is not allowed here: the study makes its own variants"),
    (["no_such_scenario"], "no such scenario file"),
])
def test_bad_input_exits_2_naming_the_option_and_writes_nothing(tmp_path, args, message):
    out = tmp_path / "out"
    proc = study(*args, "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert message in proc.stderr
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == []


def test_an_out_folder_holding_files_is_refused(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    proc = study("--points", "2", "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 2 and "holds files already" in proc.stderr
    assert [p.name for p in out.iterdir()] == ["keep.txt"]
