"""`scotch-yoke optimize` as a process: the shipped band study (its xtol loosened to stay short)
writes the table of every evaluation, the convergence plot, summary.json, report.md and the best
design's recorded runs into --out and nowhere else; bad input exits 2 naming the file, table and
field, with nothing written."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest
from tiny_study import ROOT

from scotch_yoke_sim.cli.main import main
from scotch_yoke_sim.recording.mcap_reader import read_columns
from scotch_yoke_sim.reports import sweep_table as tables

K_STAR = 5 * ((8 * math.pi) ** 2 + (12 * math.pi) ** 2) / 2  # m3 (w_min^2 + w_max^2) / 2 [N/m]


def optimize(*args, cwd):
    return subprocess.run([sys.executable, "-m", "scotch_yoke_sim", "optimize", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=600, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})


@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    """(cwd, out, process) of the shipped band_k_star with xtol = 0.01, as --json."""
    here = tmp_path_factory.mktemp("here")
    out = here.parent / f"{here.name}-out"
    proc = optimize("band_k_star", "--set", "optimizer.xtol=0.01", "--threads", "2", "--out", str(out), "--json", cwd=here)
    return here, out, proc


def test_it_converges_and_writes_its_files_into_out_only(shipped):
    here, out, proc = shipped
    assert proc.returncode == 0, proc.stderr
    assert list(here.iterdir()) == []
    names = {p.name for p in out.iterdir()}
    assert names == {"evaluations.parquet", "evaluations.csv", "summary.json", "convergence.png", "report.md", "best"}
    doc = json.loads(proc.stdout)  # the one document on stdout; progress lines on stderr
    assert doc["converged"] and doc["best_runs"] == ["best/w_min", "best/w_max"]
    assert "generation 0: best" in proc.stderr and "converged: every decision field's spread" in doc["why"]
    k = doc["best"]["design"]["params.spring_stiffness"]
    assert abs(k - K_STAR) / K_STAR < 0.01  # xtol 0.01 of the range: within 100 N/m (test_optimize: 1e-3)


def test_the_table_holds_every_evaluation_with_units(shipped):
    _, out, _ = shipped
    summary = json.loads((out / "summary.json").read_text())
    table = tables.read_table(out / "evaluations.parquet")
    assert table.num_rows == summary["evaluations"] == 8 * (summary["generations"] + 1)
    units = tables.units(table)
    assert units["params.spring_stiffness"] == "N/m" and units["max.balanced.torque_peak_sim"] == "N m"
    assert units["w_min.balanced.torque_peak_sim"] == "N m"
    rows = table.to_pylist()
    assert [r["variant"] for r in rows] == [f"e{i:06d}" for i in range(1, len(rows) + 1)]
    assert {r["stage"] for r in rows} == {"initial", "evolve"} and all(r["feasible"] for r in rows)
    best = min(rows, key=lambda r: r["max.balanced.torque_peak_sim"])
    assert best["variant"] == summary["best"]["evaluation"]
    assert best["max.balanced.torque_peak_sim"] == max(best["w_min.balanced.torque_peak_sim"],
                                                       best["w_max.balanced.torque_peak_sim"])
    csv = tables.read_table(out / "evaluations.csv")
    assert csv.column("variant").to_pylist() == table.column("variant").to_pylist()
    assert [g["generation"] for g in summary["history"]] == list(range(summary["generations"] + 1))
    assert summary["study"]["optimizer"]["xtol"] == 0.01 and summary["command"].endswith("--set optimizer.xtol=0.01")


def test_the_best_design_is_recorded_at_each_operating_point(shipped):
    _, out, _ = shipped
    k = json.loads((out / "summary.json").read_text())["best"]["design"]["params.spring_stiffness"]
    for point, speed in (("w_min", 8 * math.pi), ("w_max", 12 * math.pi)):
        run = out / "best" / point / "balanced"
        scenario = json.loads((run / "scenario.json").read_text())
        assert scenario["params"]["spring_stiffness"] == k and scenario["params"]["design_speed"] == pytest.approx(speed)
        assert json.loads((run / "summary.json").read_text())["verdict"] == "held"
        recorded = read_columns(run / "run.mcap")  # the recording, read back: driven at the point's speed
        assert recorded["t"].size > 100 and recorded["dphi"].mean() == pytest.approx(speed, rel=1e-3)
        assert (run / "run.rrd").stat().st_size > 0
    report = (out / "report.md").read_text()
    assert report.startswith("# Optimisation band_k_star") and "[best/w_min](best/w_min/report.md)" in report
    assert "![convergence](convergence.png)" in report


def study_file(tmp_path, decision='"params.spring_stiffness" = [2000.0, 12000.0]'):
    path = tmp_path / "opt.toml"
    path.write_text(f'[optimize]\nname = "o"\nbase = "band_springs"\n[decision]\n{decision}\n'
                    '[objective]\nfigure = "balanced.torque_peak_sim"\n[optimizer]\nmaxiter = 2\npopsize = 5\n')
    return path


@pytest.mark.parametrize("args, message", [
    (["no_such_study"], "no_such_study: no such optimisation study file, and no shipped optimisation study"),
    (["band_springs"], "band_springs: no such optimisation study file"),
    (["band_k_star", "--set", "optimizer.popsize=1"], "band_k_star.toml: [optimizer] popsize = 1 is not allowed"),
    (["band_k_star", "--set", "optimizer.seed=x"], "[optimizer] seed = 'x' is not allowed"),
    (["band_k_star", "--set", "decision.controller.T_P=[0.1, 0.2]"], "[decision] 'controller.T_P' is not allowed: "
                                                                       "not a field of a constant-speed scenario"),
    (["band_k_star", "--set", "optimizer.seed"], "--set 'optimizer.seed' is not allowed: must be TABLE.KEY=VALUE"),
    (["band_k_star", "--set", "optimizer.seed=[1"], "--set 'optimizer.seed=[1': '[1' is not a value"),
    (["band_k_star", "--set", "objective.figure=balanced.F01_mx_sim"], "[objective] figure = 'balanced.F01_mx_sim'"),
    (["band_k_star", "--threads", "-1"], "--threads -1 is not allowed"),
    (["FILE"], 'opt.toml: [decision] "params.spring_stiffness" = [12000.0, 2000.0] is not allowed: must be [low, high]'),
])
def test_bad_input_exits_2_naming_the_field_and_writes_nothing(tmp_path, capsys, args, message):
    given = tmp_path / "given"
    given.mkdir()
    path = study_file(given, '"params.spring_stiffness" = [12000.0, 2000.0]')
    out = tmp_path / "out"
    assert main(["optimize", *[str(path) if a == "FILE" else a for a in args], "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["given"] and [p.name for p in given.iterdir()] == ["opt.toml"]


def test_a_scenario_file_is_sent_to_run_and_a_used_folder_refused(tmp_path, capsys):
    scenario = tmp_path / "s.toml"
    scenario.write_text('[scenario]\nname = "s"\nkind = "constant-speed"\n')
    assert main(["optimize", str(scenario), "--out", str(tmp_path / "out")]) == 2
    assert "is a scenario file, not an optimisation study" in capsys.readouterr().err
    used = tmp_path / "used"
    used.mkdir()
    (used / "mine.txt").write_text("keep")
    assert main(["optimize", str(study_file(tmp_path)), "--out", str(used)]) == 2
    assert str(used) in capsys.readouterr().err and [p.name for p in used.iterdir()] == ["mine.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["opt.toml", "s.toml", "used"]


def test_it_is_listed_and_documented(capsys):
    assert main(["list"]) == 0
    said = capsys.readouterr().out
    assert "band_k_star" in said and "two_speed_rms" in said and "2 optimisation studies shipped" in said
    with pytest.raises(SystemExit) as done:
        main(["optimize", "--help"])
    assert done.value.code == 0
    text = capsys.readouterr().out
    assert "usage: scotch-yoke optimize" in text and "evaluations.parquet" in text and "convergence.png" in text


def test_an_interrupt_keeps_the_evaluations_so_far_and_says_so(tmp_path):
    import os
    import signal
    import time

    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "scotch_yoke_sim", "optimize", "band_k_star", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=tmp_path,
                            env={k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")},
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 300
    while not (out / "evaluations.parquet").exists():  # the first generation's checkpoint
        assert proc.poll() is None and time.monotonic() < deadline, proc.stdout.read() if proc.stdout else ""
        time.sleep(0.02)  # polling for the file the command writes
    proc.send_signal(signal.SIGINT)
    said, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "Traceback" not in said, said
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] and not summary["complete"] and "interrupted" in said
    kept = tables.read_table(out / "evaluations.parquet")
    assert kept.num_rows == summary["evaluations"] >= 8 and not (out / "best").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
