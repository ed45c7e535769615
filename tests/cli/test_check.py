"""`scotch-yoke check`: all of the paper's numbers hold; a perturbed reference value fails."""

import json

import pytest

from scotch_yoke_sim.model import paper
from scotch_yoke_sim.cli.main import main
from scotch_yoke_sim.cli.check import checks, measure


def test_check_passes_and_lists_every_paper_number(capsys):
    assert main(["check"]) == 0
    out = capsys.readouterr().out
    for value in ("24.7", "4934.8", "197.39", "49.35", "0.48", "98", "91", "72", "1.732", "1.861", "7.198",
                  "21.408", "26.83"):
        assert f" {value} " in out, value
    assert "FAIL" not in out and "39 of 39 checks hold" in out


def test_check_exits_1_when_a_reference_value_it_compares_against_is_perturbed(monkeypatch, capsys):
    monkeypatch.setitem(paper.CONSTANT_SPEED, "F01_balanced", 197.42)  # 0.03 N off: beyond the +-0.005 rounding
    assert main(["check", "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    failed = [c["label"] for c in data["checks"] if not c["passed"]]
    assert failed == ["|F01| joint O, balanced, min", "|F01| joint O, balanced, max"]
    assert data["passed"] is False


def test_a_perturbed_gain_fails_through_the_paper_values_parameter():
    m = measure()
    values = dict(paper.CONSTANT_SPEED) | dict(paper.CLOSED_LOOP)
    assert all(c.passed for c in checks(m, values))
    values["c3"] = 26.84
    assert [c.label for c in checks(m, values) if not c.passed] == ["observer k3 = c3, T_R = 1 s"]


def test_without_the_plugin_every_simulating_command_says_so_first_and_check_still_holds(tmp_path):
    """SCOTCH_YOKE_PLUGIN=0 (as where the plugin could not be built or loaded): the friction is
    stepped in Python, the command's first line says so, and every check holds as with it."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "SCOTCH_YOKE_PLUGIN": "0"}
    out = subprocess.run([sys.executable, "-m", "scotch_yoke_sim", "check", "--json"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stderr.splitlines()[0].endswith(
        "crank bearing friction: stepped in Python (slower, the same figures): turned off by SCOTCH_YOKE_PLUGIN=0")
    data = json.loads(out.stdout)
    assert data["passed"] and data["friction_plugin"] == {"in_use": False, "why_not": "turned off by SCOTCH_YOKE_PLUGIN=0"}
    assert list(tmp_path.iterdir()) == []


def test_set_changes_the_checked_scenarios_the_closed_forms_follow_and_the_papers_numbers_need_not(capsys):
    assert main(["check", "--json", "--set", "params.yoke_mass=6"]) == 1  # the paper's numbers are for 5 kg
    said = capsys.readouterr()
    doc = json.loads(said.out)
    assert doc["changes"] == ["--set params.yoke_mass=6"] and doc["passed"] is False
    assert all(c["passed"] for c in doc["checks"] if c["against"] == "closed form")
    failed = {c["label"] for c in doc["checks"] if not c["passed"]}
    assert "spring stiffness k of a pair (eq. 14)" in failed and "gain g1, T_P = 1 s" not in failed
    assert "note: --set params.yoke_mass=6 changed the checked scenarios" in said.err


@pytest.mark.parametrize("args, message", [
    (["--set", "run.foo=1"], "--set 'run.foo=1' is not allowed: run.foo is a field of neither scenario check runs"),
    (["--set", "controller.T_P=abc"], "paper_ideal_plant with --set controller.T_P=abc: [controller] T_P = 'abc' is "
                                      "not allowed"),
    (["--set", "run.cycles=0"], "paper_constant_speed with --set run.cycles=0: [run] cycles = 0 is not allowed"),
    (["--duration", "-1"], "paper_ideal_plant with --duration -1: [run] duration = -1.0 is not allowed"),
    (["--set", "yoke_mass=6"], "--set 'yoke_mass=6' is not allowed: must be FIELD=VALUE"),
])
def test_a_bad_set_or_duration_exits_2_naming_the_scenario_option_and_field(args, message, capsys):
    assert main(["check", *args]) == 2
    said = capsys.readouterr()
    assert message in said.err and said.out == "" and len(said.err.splitlines()) == 1, said.err
