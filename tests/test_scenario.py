"""Scenario files: the shipped ones load, bad ones are refused naming file, table and field."""

from pathlib import Path

import pytest

from scotch_yoke_sim.scenario import ScenarioError, from_dict, load
from scotch_yoke_sim.study import load_study

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def test_every_shipped_scenario_loads_and_the_study_lists_them():
    name, scenarios = load_study(SCENARIOS / "paper_study.toml")
    assert name == "paper_study"
    assert {s.name for s in scenarios} == {p.stem for p in SCENARIOS.glob("*.toml")} - {"paper_study"}
    sweep = next(s for s in scenarios if s.name == "paper_gains_modes")
    assert [v.controller.mode for _, v in sweep.variants()] == ["torque-observer", "acceleration-observer"]
    assert all(v.controller.T_P == 1.0 for _, v in sweep.variants())


def test_resolved_scenario_holds_derived_values():
    s = from_dict({"scenario": {"name": "x", "kind": "constant-speed"}, "params": {"yoke_mass": 7.0}})
    r = s.resolved()
    assert r["params"]["derived"]["k"] == pytest.approx(7.0 * (10 * 3.141592653589793) ** 2)
    assert r["numerics"]["timestep"] == 1e-4 and r["run"]["cases"][0] == "unbalanced"


def write(tmp_path, text):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("body, message", [
    ('[scenario]\nname = "x"\nkind = "sideways"\n', r"\[scenario\] kind = 'sideways' is not allowed: must be one of constant-speed, closed-loop"),
    ('[scenario]\nname = "x"\nkind = "constant-speed"\n[params]\nyoke_mass = -5\n', r"\[params\]: yoke_mass = -5 is not allowed: must be a finite number > 0"),
    ('[scenario]\nname = "x"\nkind = "constant-speed"\n[params]\nfriction_O = 1.2\n', r"friction_O = 1.2 is not allowed: must be a friction coefficient in \[0, 1\)"),
    ('[scenario]\nname = "x"\nkind = "constant-speed"\n[params]\ncrank_length = 0\n', r"crank_length = 0 is not allowed"),
    ('[scenario]\nname = "x"\nkind = "constant-speed"\n[params]\nmass = 3\n', r"unknown parameter\(s\) mass"),
    ('[scenario]\nname = "x"\nkind = "constant-speed"\n[run]\ncases = ["sideways"]\n', r"\[run\] cases"),
    ('[scenario]\nname = "x"\nkind = "constant-speed"\n[numerics]\nconstraint_timeconst_steps = 1\n', r"\[numerics\] constraint_timeconst_steps = 1"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[controller]\nT_P = 0\n', r"\[controller\] T_P"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[controller]\nT_R = -1\n', r"\[controller\] T_R"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[controller]\nmode = "magic"\n', r"\[controller\] mode='magic': must be one of paper, torque-observer, acceleration-observer"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[controller]\nrate_hz = 3000\n', r"\[controller\] rate_hz=3000"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[controller]\nrate_hz = 0\n', r"\[controller\] rate_hz"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[controller]\ngain = 3\n', r"\[controller\] unknown field\(s\) gain"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[run]\nduration = -1\n', r"\[run\] duration = -1 is not allowed"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[run]\nplant = "ideal"\nreference = "smooth-start"\n', r"\[run\] plant = 'ideal' runs the paper's constant reference only"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[sweep]\nfield = "controller.mode"\nvalues = ["paper", "nope"]\n', r"\[controller\] mode='nope'"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[sweep]\nfield = "mode"\nvalues = [1]\n', r"\[sweep\] field = 'mode' is not allowed"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[extra]\n', r"unknown table\(s\) extra"),
    ('[scenario]\nkind = "closed-loop"\n', r"\[scenario\] name = None is not allowed"),
    ('[scenario\nname = "x"', r"not valid TOML"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[controller]\ncompensate_residual = "no"\n', r"\[controller\] compensate_residual = 'no' is not allowed: must be true or false"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[controller]\nT_P = true\n', r"\[controller\] T_P = True is not allowed: must be a number"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[controller]\nencoder_counts = 4096.5\n', r"\[controller\] encoder_counts = 4096.5 is not allowed: must be a whole number"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[run]\nduration = 1.0\nfriction_start = 5.0\n', r"\[run\] friction_start = 5.0 is not allowed: must be before the end of the run"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[run]\nrecord_rate_hz = 300\n', r"\[run\] record_rate_hz = 300 is not allowed: must divide the physics rate 10000 Hz"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[sweep]\nfield = "controller.T_P"\nvalues = [0.1, 0.1]\n', r"\[sweep\] values = \[0.1, 0.1\] is not allowed: each value must appear once"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[sweep]\nfield = "controller.mode"\nvalues = ["a/b"]\n', r"\[sweep\] values \['a/b'\] are not allowed"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\nexpected = "explodes"\n', r"\[scenario\] expected = 'explodes' is not allowed: must be one of settled, not settled, oscillating, diverged"),
    ('[scenario]\nname = "x"\nkind = "constant-speed"\nexpected = "settled"\n', r"must be one of held, not held, diverged"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[verdict]\nband = 0\n', r"\[verdict\] band = 0 is not allowed"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[verdict]\nbend = 0.1\n', r"\[verdict\] unknown field\(s\) bend"),
])
def test_bad_scenarios_are_refused_naming_file_table_and_field(tmp_path, body, message):
    path = write(tmp_path, body)
    with pytest.raises(ScenarioError, match=message) as err:
        load(path)
    assert str(err.value).startswith(str(path))


def test_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load(tmp_path / "nope.toml")
