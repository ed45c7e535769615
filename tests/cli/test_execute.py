"""Running scenarios as a user does: shipped names, --json, the output folder, the tables."""

import json
import math

import pytest

from scotch_yoke_sim.cli.main import main

SHORT = '[scenario]\nname = "short"\nkind = "constant-speed"\n[run]\ncases = ["balanced"]\n'


def test_run_name_runs_the_shipped_scenario_and_json_holds_the_summaries_figures(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a bare name, with no scenarios/ folder here
    out = tmp_path / "out"
    assert main(["run", "paper_constant_speed", "--no-record", "--json", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    doc = json.loads(captured.out)  # stdout is the document only; status lines went to stderr
    assert "writing to" in captured.err
    (sc,) = doc["scenarios"]
    assert sc["name"] == "paper_constant_speed" and set(sc["runs"]) == {"unbalanced", "unbalanced_friction", "balanced",
                                                                          "balanced_friction"}
    for name, run in sc["runs"].items():
        on_disk = json.loads((out / name / "summary.json").read_text())  # one scenario: its cases in --out
        assert run["figures"] == on_disk["figures"] and run["verdict"] == on_disk["verdict"] == "held"
    assert sc["runs"]["unbalanced"]["figures"]["torque_amplitude_sim"] == pytest.approx(24.674, rel=1e-4)


def test_an_output_folder_that_is_not_empty_is_refused_before_anything_is_printed(tmp_path, capsys):
    (tmp_path / "s.toml").write_text(SHORT)
    out = tmp_path / "out"
    (out / "short").mkdir(parents=True)
    assert main(["run", str(tmp_path / "s.toml"), "--out", str(out)]) == 2
    captured = capsys.readouterr()
    assert f"output folder {out} is not empty (it holds short): one scenario writes its files into --out itself; " \
           "choose a new or empty folder" in captured.err and "writing to" not in captured.out
    assert [p.name for p in out.iterdir()] == ["short"] and list((out / "short").iterdir()) == []
    (tmp_path / "t.toml").write_text(SHORT.replace('"short"', '"other"'))
    assert main(["run", str(tmp_path / "s.toml"), str(tmp_path / "t.toml"), "--out", str(out)]) == 2
    assert f"output folder {out} already holds short/ (from an earlier run): choose another --out" \
        in capsys.readouterr().err  # several scenarios: a folder each, which must not be there yet


def test_a_study_prints_one_headline_table_under_100_columns(tiny_study):
    out, proc = tiny_study
    lines = proc.stdout.splitlines()
    assert max(len(line) for line in lines if str(out) not in line) <= 100  # paths may be long
    head = next(i for i, line in enumerate(lines) if line.startswith("quantity"))
    assert lines[head].split() == ["quantity", "unit", "paper", "closed", "form", "simulated", "note"]
    table = lines[head:lines.index("", head)]
    assert any(line.startswith("unbalanced: input torque amplitude") and " 24.7 " in line for line in table)  # as the paper writes it
    assert any(line.startswith("loop: torque, last s") for line in table)
    assert sum("design T_P = 0.1 s, T_R = 0.1 s" in line for line in lines) == 1
    assert f"full report: {out / 'report.md'}" in proc.stdout


def test_a_sweep_one_by_one_prints_one_table_with_a_column_per_value(tmp_path, capsys):
    (tmp_path / "s.toml").write_text('[scenario]\nname = "cl"\nkind = "closed-loop"\n[run]\nduration = 0.6\n'
                                     'friction_start = 0.2\n[verdict]\nhold = 0.1\n'
                                     '[sweep]\nfield = "controller.T_P"\nvalues = [0.1, 0.2]\n')
    assert main(["run", str(tmp_path / "s.toml"), "--one-by-one", "--no-record", "--out", str(tmp_path / "o")]) in (0, 1)
    text = capsys.readouterr().out
    header = next(line for line in text.splitlines() if line.startswith("quantity (simulated)"))
    assert header.split()[-2:] == ["T_P=0.1", "T_P=0.2"]
    assert text.count("design T_P = 0.1 s") == 1 and text.count("design T_P = 0.2 s") == 1
    assert "inf" not in text.replace("info", "")
    summary = json.loads((tmp_path / "o" / "T_P=0.1" / "summary.json").read_text())  # a folder per variant in --out
    if not math.isfinite(float(summary["not_finite"].get("speed_settle_0.01pct", "0"))):
        assert "not settled" in text


def test_quiet_prints_nothing_but_errors_and_the_final_line(tmp_path, capsys):
    (tmp_path / "s.toml").write_text(SHORT)
    assert main(["run", str(tmp_path / "s.toml"), "--quiet", "--no-record", "--out", str(tmp_path / "o")]) == 0
    captured = capsys.readouterr()
    assert captured.out == f"1 of 1 run as expected; full report: {tmp_path / 'o' / 'report.md'} (and " \
                           f"report.html beside it); results in {tmp_path / 'o'}\n" and captured.err == ""
