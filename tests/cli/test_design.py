"""`scotch-yoke design` as a process: the paper's k, a band's design verified by simulation,
bad input refused with exit 2 before anything runs."""

import json
import math
import subprocess
import sys

import pytest
from tiny_study import ROOT


def design(*args, cwd=ROOT, timeout=300):
    return subprocess.run([sys.executable, "-m", "scotch_yoke_sim", "design", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout)


def test_the_papers_mechanism_at_10_pi_gets_eq14s_k_verified_as_json():
    proc = design("paper_constant_speed", "--json")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)  # the document alone on stdout; status lines on stderr
    d = doc["design"]
    assert d["w_min"] == d["w_max"] == pytest.approx(10 * math.pi)
    assert round(d["k_opt"], 1) == round(d["k_eq14"], 1) == 4934.8
    assert d["pair_opt"]["peak_force"] == pytest.approx(493.48, abs=0.01)
    v = doc["verification"]
    assert v["passed"] and v["speeds"] == [pytest.approx(10 * math.pi)]
    mechanisms = {(f["mechanism"], f["figure"]) for f in v["figures"]}
    assert ("k*", "friction_mean") in mechanisms and ("unbalanced", "torque_amplitude") in mechanisms
    residual = next(f for f in v["figures"] if f["mechanism"] == "k*" and f["figure"] == "torque_amplitude")
    assert residual["closed_form"] == 0.0 and residual["simulated"] < 1e-4
    friction = next(f for f in v["figures"] if f["mechanism"] == "k*" and f["figure"] == "friction_mean")
    assert friction["simulated"] == pytest.approx(0.4839, abs=1e-4) and friction["rel_error"] < 1e-3
    assert "verifying" in proc.stderr


def test_a_band_prints_the_design_and_its_verification():
    proc = design("--band", "0.8", "1.2", "--points", "2")
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "pair stiffness k" in out and "5132.2" in out and "4934.8" in out  # k* and eq. 14 at the middle
    assert "9.8696" in out and "10.857" in out  # worst residuals: 0.40 and 0.44 of 24.674 N m
    assert "free length at the model's seats" in out and "0.195" in out
    assert "verification (batched MuJoCo runs" in out and "FAIL" not in out
    assert "22 of 22 figures within" in out


def test_set_changes_the_mechanism_of_a_scenario():
    proc = design("paper_constant_speed", "--set", "params.yoke_mass=6.0", "--no-verify", "--json")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["design"]["k_opt"] == pytest.approx(6.0 * (10 * math.pi) ** 2) and "verification" not in doc
    assert "with --set params.yoke_mass=6.0" in doc["mechanism"]


@pytest.mark.parametrize("args, message", [
    (["--range", "40", "30"], "--range: w_min = 40.0 > w_max = 30.0 is not allowed"),
    (["--speed", "600"], "must be a speed within [0.001, 500] rad/s"),
    (["--set", "params.yoke_mass=-1"], "--set: yoke_mass = -1 is not allowed: must be a finite number > 0"),
    (["--set", "params.seat_gap_upper=0.002"], "seat_gap_upper = 0.002 is not allowed: design sizes a perfect spring set"),
    (["--set", "run.duration=2"], "--set 'run.duration=2' is not allowed here: design takes the mechanism only"),
    (["--param", "yoke_mass=6"], "--param is not an option any more: change a value with --set TABLE.KEY=VALUE"),
    (["--band", "0.9", "1.1", "--points", "1"], "--points: points = 1 is not allowed"),
    (["--cycles", "1"], "--cycles 1 is not allowed: must be a whole number in [2, 1000]"),
])
def test_bad_flags_exit_2_naming_the_flag_and_what_is_allowed(args, message, tmp_path):
    proc = design(*args, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr and "Traceback" not in proc.stderr
    assert proc.stdout == "" and list(tmp_path.iterdir()) == []  # nothing run, nothing written


def test_a_bad_scenario_file_exits_2_naming_file_and_field(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[scenario]\nname = "b"\nkind = "constant-speed"\n[params]\nyoke_mass = -5.0\n')
    sweep = tmp_path / "sweep.toml"
    sweep.write_text('[scenario]\nname = "s"\nkind = "constant-speed"\n[sweep]\nfield = "params.yoke_mass"\n'
                     'values = [4.0, 5.0]\n')
    for path, message in ((bad, "[params]: yoke_mass = -5.0 is not allowed"),
                          (sweep, "[sweep] is not allowed here: design takes one mechanism")):
        proc = design(str(path), "--no-verify", cwd=tmp_path)
        assert proc.returncode == 2, proc.stderr
        assert str(path) in proc.stderr and message in proc.stderr and proc.stdout == ""
