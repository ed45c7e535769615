"""`scotch-yoke controller-study`: bad input refused before anything is written; --quick end to end."""

import subprocess
import sys

import pyarrow.parquet as pq
import pytest

from scotch_yoke_sim.cli.main import main


@pytest.mark.parametrize("argv, says", [
    (["--rates", "300"], "--rates: 300.0 Hz is not allowed"),
    (["--rates", "abc"], "--rates 'abc': give comma-separated numbers"),
    (["--tmin", "0.5", "--tmax", "0.1"], "--tmin 0.5 must be below --tmax 0.1"),
    (["--tmin", "0"], "--tmin 0.0 is not allowed"),
    (["--points", "1"], "--points 1 is not allowed"),
    (["--encoders", "0"], "--encoders '0'"),
    (["--threads", "-1"], "--threads must be at least 0"),
    (["--workers", "0"], "--workers at least 1"),
])
def test_bad_input_exits_2_naming_the_option_and_writes_nothing(tmp_path, capsys, argv, says):
    out = tmp_path / "out"
    assert main(["controller-study", "--out", str(out), *argv]) == 2
    assert says in capsys.readouterr().err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_an_output_folder_with_a_study_in_it_is_refused(tmp_path, capsys):
    (tmp_path / "report.md").write_text("earlier")
    assert main(["controller-study", "--quick", "--out", str(tmp_path)]) == 2
    assert "already holds report.md" in capsys.readouterr().err
    assert [p.name for p in tmp_path.iterdir()] == ["report.md"]


def test_the_bare_command_still_runs_only_the_papers_study():
    from scotch_yoke_sim.cli.main import DEFAULT_STUDY, _parser

    args = _parser().parse_args([])
    assert args.command is None and DEFAULT_STUDY.name == "paper_study.toml"


@pytest.mark.slow
def test_quick_study_writes_its_table_plots_and_report_into_out_only(tmp_path):
    out, cwd = tmp_path / "out", tmp_path / "cwd"
    cwd.mkdir()
    proc = subprocess.run([sys.executable, "-m", "scotch_yoke_sim", "controller-study", "--quick", "--out", str(out)],
                          capture_output=True, text=True, cwd=cwd, timeout=900)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert sorted(p.name for p in out.iterdir()) == sorted(
        ["controller_study.parquet", "controller_study.csv", "controller_study-vs-T.png",
         "controller_study-stability.png", "report.md"])
    assert list(cwd.iterdir()) == []  # nothing outside --out
    table = pq.read_table(out / "controller_study.parquet")
    assert table.num_rows == 16 and {"pole_radius", "sim_stability", "pole_stability", "speed_dip_rule"} <= set(table.column_names)
    report = (out / "report.md").read_text()
    assert "## Controller study" in report and "![controller_study-stability.png]" in report
    assert "pass: torque-observer: simulation and poles agree" in proc.stdout
