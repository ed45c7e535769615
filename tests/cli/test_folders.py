"""Folders that explain themselves (issue 20): one scenario's files are in the folder the command
prints, a study keeps a folder per scenario holding a folder per run, and `view`, `report` and
`recover` take any of these folders, or one above them (then saying which runs are inside).

The first test is the issue's newcomer's first hour, as processes in a fresh folder without a
display: the paper's closed loop shortened to 2 s (its friction would start at 4 s: the run
has none, and says so), the printed folder opened with `view` and `report`."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from support import Rrd

from scotch_yoke_sim.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
HEADLESS = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
SHORT_LOOP = '[scenario]\nname = "loop"\nkind = "closed-loop"\nexpected = "not settled"\n[run]\nduration = 0.3\n' \
             'friction_start = 0.1\n[controller]\nT_P = 0.1\nT_R = 0.1\n'
CASES = '[scenario]\nname = "cases"\nkind = "constant-speed"\n[run]\ncases = ["balanced", "unbalanced"]\n'
SWEEP = SHORT_LOOP.replace('"loop"', '"swept"') + '[sweep]\nfield = "controller.T_P"\nvalues = [0.1, 0.2]\n'


def scotch_yoke(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "scotch_yoke_sim", *args], cwd=cwd, env=HEADLESS,
                          capture_output=True, text=True, timeout=600)


def test_a_newcomers_first_hour_a_short_paper_run_opened_in_view_and_report(tmp_path):
    res = scotch_yoke("run", "paper_closed_loop", "--set", "run.duration=2", cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-3000:]
    assert "Traceback" not in res.stderr
    # said before it runs, and how to have the friction
    assert "warning: paper_closed_loop: the bearing friction would start at friction_start = 4 s, after the run's " \
           "end (duration = 2 s): this run has none" in res.stderr and "--set run.friction_start=1" in res.stderr
    printed = re.search(r"results in (\S+)$", res.stdout.strip().splitlines()[-1])
    assert printed, res.stdout
    folder = tmp_path / printed.group(1)
    assert folder.parent == tmp_path / "logs" and folder.name.endswith("-paper_closed_loop")
    names = {p.name for p in folder.iterdir()}  # the run's files in the folder printed, no folder below it
    assert {"run.mcap", "run.rrd", "summary.json", "scenario.json", "model.xml", "report.md", "report.html",
            "fig8_speed.png", "fig9_control.png"} <= names and not [p for p in folder.iterdir() if p.is_dir()]
    assert [p for p in tmp_path.rglob("*") if p.is_file() and folder not in p.parents] == []  # nothing elsewhere

    summary = json.loads((folder / "summary.json").read_text())
    assert summary["verdict"] == "settled" and summary["complete"] and summary["as_expected"]
    (note,) = summary["notes"]
    assert "friction_start = 4 s, after the run's end (duration = 2 s): this run has none" in note
    figures = summary["figures"]
    assert figures["t_event"] == 0.0 and figures["friction_mean_last_s"] == 0.0  # measured: no friction at all
    assert "D_hat_vs_friction" not in figures and "why_null" not in summary  # nothing made up, no empty window
    assert all(v is not None for v in figures.values()), summary["not_finite"]
    assert abs(figures["t_end"] - 2.0) < 1e-3 and summary["runs"]["paper_closed_loop"]["dir"] == "."
    assert Rrd(folder / "run.rrd").static["/__properties"]["RecordingInfo:name"] == [["paper_closed_loop"]]  # the run's
    resolved = json.loads((folder / "scenario.json").read_text())
    assert resolved["run"]["duration"] == 2.0 and resolved["run"]["friction_start"] is None
    assert resolved["notes"] == [note] and f"Note: {note}" in (folder / "report.md").read_text()

    view = scotch_yoke("view", str(folder), cwd=tmp_path)  # no display: how to look at it elsewhere
    assert view.returncode == 1 and "No display" in view.stderr and str(folder / "run.rrd") in view.stderr
    found = scotch_yoke("view", str(folder), "--no-spawn", "--json", cwd=tmp_path)
    assert found.returncode == 0, found.stderr
    assert json.loads(found.stdout)["recording"] == str(folder / "run.rrd")
    report_md = (folder / "report.md").read_bytes()
    again = scotch_yoke("report", str(folder), cwd=tmp_path)
    assert again.returncode == 0 and again.stdout.strip().endswith("1 report rewritten, 3 figures redrawn"), again
    assert (folder / "report.md").read_bytes() == report_md  # made from the folder's files alone


@pytest.fixture(scope="module")
def layouts(tmp_path_factory) -> Path:
    """The folders of one closed loop, one constant-speed scenario (two cases), a sweep run one
    by one, and a study of the first two; each recorded (short runs)."""
    d = tmp_path_factory.mktemp("layouts")
    for name, text in (("loop", SHORT_LOOP), ("cases", CASES), ("swept", SWEEP)):
        (d / f"{name}.toml").write_text(text)
    (d / "both.toml").write_text('[study]\nname = "both"\nscenarios = ["loop.toml", "cases.toml"]\n')
    logs = d / "logs"
    for args, out in ((["run", "loop.toml"], "loop"), (["run", "cases.toml"], "cases"),
                      (["run", "swept.toml", "--one-by-one"], "swept"), (["study", "both.toml"], "study")):
        assert main([*[str(d / a) if a.endswith(".toml") else a for a in args], "--out", str(logs / out), "-q"]) == 0
    return logs


def test_one_scenario_is_in_the_folder_printed_and_a_study_has_a_folder_per_scenario_and_run(layouts):
    tree = {p.relative_to(layouts).as_posix() for p in layouts.rglob("summary.json")}
    assert tree == {"loop/summary.json",  # one run: the scenario's folder is the run's
                    "cases/summary.json", "cases/balanced/summary.json", "cases/unbalanced/summary.json",
                    "swept/summary.json", "swept/T_P=0.1/summary.json", "swept/T_P=0.2/summary.json",
                    "study/loop/summary.json", "study/loop/loop/summary.json", "study/cases/summary.json",
                    "study/cases/balanced/summary.json", "study/cases/unbalanced/summary.json"}
    loop, in_study = (json.loads((layouts / p).read_text()) for p in ("loop/summary.json", "study/loop/loop/summary.json"))
    assert {k: v for k, v in loop.items() if k not in ("kind", "runs", "wall_seconds")} == \
        {k: v for k, v in in_study.items() if k != "wall_seconds"}  # the same run, the same summary
    assert loop["runs"]["loop"]["dir"] == "." and loop["kind"] == "closed-loop"


@pytest.mark.parametrize("where", ["loop", "cases", "cases/balanced", "swept", "swept/T_P=0.2", "study",
                                   "study/cases", "study/loop/loop"])
def test_report_and_view_take_any_folder_of_a_run_or_a_study(layouts, where, capsys):
    folder = layouts / where
    assert main(["report", str(folder), "--no-figures", "-q"]) == 0
    assert capsys.readouterr().out.startswith(f"{folder}: ")
    one_run = where in ("loop", "cases/balanced", "swept/T_P=0.2", "study/loop/loop")
    assert main(["view", str(folder), "--no-spawn", "--json"]) == (0 if one_run else 2)
    said = capsys.readouterr()
    if one_run:
        assert Path(json.loads(said.out)["recording"]).parent == folder
    else:  # a folder above several runs: their list to choose from
        assert "recorded runs: give one of them:" in said.err and said.out == ""


def test_a_folder_above_them_all_says_which_runs_are_inside(layouts, capsys):
    assert main(["report", str(layouts), "--no-figures"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"{layouts} holds 4 finished folders: cases, loop, study, swept\n")
    assert out.strip().endswith("6 reports rewritten, figures kept (--no-figures)")  # the study's own and its two
    assert main(["view", str(layouts)]) == 2
    err = capsys.readouterr().err
    assert f"{layouts} holds 8 recorded runs: give one of them:" in err and str(layouts / "loop") in err
    assert main(["recover", str(layouts)]) == 1
    err = capsys.readouterr().err
    assert f"{layouts} holds no killed run: the 8 runs inside ended" in err


def test_a_figure_whose_window_holds_no_sample_is_null_with_the_reason(tmp_path):
    """A smooth start whose ramp lasts past the run's end: nothing comes after t_event, so the
    figures of the samples after it are null (not zero), each with why."""
    (tmp_path / "ramp.toml").write_text('[scenario]\nname = "ramp"\nkind = "closed-loop"\nexpected = "not settled"\n'
                                        '[run]\nduration = 0.5\nfriction_start = false\nreference = "smooth-start"\n'
                                        'ramp_time = 2.0\n')
    assert main(["run", str(tmp_path / "ramp.toml"), "--no-record", "--out", str(tmp_path / "o"), "-q"]) == 0
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    for name in ("speed_dip", "speed_settle_1pct", "speed_t_dip", "speed_ripple_rms_before_event"):
        assert summary["figures"][name] is None and summary["not_finite"][name] == "nan"
        assert summary["why_null"][name].endswith("the run ends at t = 0.4999 s"), summary["why_null"]
    assert summary["figures"]["speed_mean_last_s"] is not None and "speed_mean_last_s" not in summary["why_null"]


def test_a_scenario_run_beside_a_sweep_gets_a_folder_of_its_own(tmp_path):
    """`run LOOP SWEEP`: two scenarios share --out, so each has its folder (the single one is not
    spread over the sweep's)."""
    (tmp_path / "loop.toml").write_text(SHORT_LOOP)
    (tmp_path / "swept.toml").write_text(SWEEP)
    out = tmp_path / "out"
    assert main(["run", str(tmp_path / "loop.toml"), str(tmp_path / "swept.toml"), "--no-record", "--threads", "1",
                 "--out", str(out), "-q"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["loop", "swept"]
    assert (out / "loop" / "loop" / "summary.json").is_file() and (out / "swept" / "swept.parquet").is_file()
