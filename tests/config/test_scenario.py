"""Scenario files: the shipped ones load, bad ones are refused naming file, table and field."""

from pathlib import Path

import pytest

from scotch_yoke_sim.config.as_file import as_tables
from scotch_yoke_sim.config.scenario import ScenarioError, from_dict, load
from scotch_yoke_sim.runner.folders import load_study
from support import CL, CS, write_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def test_every_shipped_scenario_loads_and_the_study_lists_them():
    """Every scenario at the top of scenarios/ is in the paper's study (the bare command runs it);
    the design studies' base scenarios live in scenarios/studies/, load, and are not in it."""
    name, scenarios = load_study(SCENARIOS / "paper_study.toml")
    assert name == "paper_study"
    assert {s.name for s in scenarios} == {p.stem for p in SCENARIOS.glob("*.toml")} - {"paper_study"}
    studies = sorted((SCENARIOS / "studies").glob("*.toml"))
    assert {p.stem for p in studies} >= {"off_design", "tolerance"}
    for p in studies:
        s = load(p)
        assert s.name == p.stem and s.kind == "constant-speed" and not s.sweep
        assert s.name not in {x.name for x in scenarios}
    sweep = next(s for s in scenarios if s.name == "paper_gains_modes")
    assert [v.controller.mode for _, v in sweep.variants()] == ["torque-observer", "acceleration-observer"]
    assert all(v.controller.T_P == 1.0 for _, v in sweep.variants())


def test_resolved_scenario_holds_derived_values():
    s = from_dict({"scenario": {"name": "x", "kind": "constant-speed"}, "params": {"yoke_mass": 7.0}})
    r = s.resolved()
    assert r["params"]["derived"]["k"] == pytest.approx(7.0 * (10 * 3.141592653589793) ** 2)
    assert r["numerics"]["timestep"] == 1e-4 and r["run"]["cases"][0] == "unbalanced"


def write(tmp_path, text):
    return write_scenario(tmp_path, text, "bad.toml")  # (the messages below name bad.toml)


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


# --- names, bounds, compile checks, memory and disk (issue 7) -------------------------------------
import math
from dataclasses import replace

import numpy as np

from scotch_yoke_sim.config import limits
from scotch_yoke_sim.controllers import make_design, observer_poles, regulator_poles
from scotch_yoke_sim.config.limits import estimate_recording_bytes, estimate_run_memory_bytes, safe_name
from scotch_yoke_sim.config.scenario import check_command



@pytest.mark.parametrize("name, problem", [
    ("", "is empty"), (".", "current or parent folder"), ("..", "current or parent folder"),
    ("a/b", "'/'"), ("a\\b", "'\\\\'"), (" ", "only whitespace"), ("\t", "U+0009"), (" a", "leading or trailing"),
    ("a ", "leading or trailing"), ("\u200f", "U+200F"), ("ab\u202ecd", "U+202E"), ("a\x00b", "U+0000"),
    ("x" * 101, "101 characters"), (5, "must be a string"),
])
def test_unsafe_names_are_named_problems(name, problem):
    assert problem in safe_name(name)


@pytest.mark.parametrize("name", ["paper_closed_loop", "x" * 100, "T_P=0.1", "a b", "Größe", "mode=torque-observer"])
def test_safe_names_pass(name):
    assert safe_name(name) is None


@pytest.mark.parametrize("name", ["..", ".", "a\\b", " ", "\u200f"])
def test_unsafe_scenario_names_are_refused(tmp_path, name):
    path = write(tmp_path, f'[scenario]\nname = "{name.encode("unicode_escape").decode()}"\nkind = "closed-loop"\n')
    with pytest.raises(ScenarioError) as err:
        load(path)
    assert str(err.value).startswith(f"{path}: [scenario] name = {name!r} is not allowed") and limits.NAME_RULE in str(err.value)


@pytest.mark.parametrize("values, problem", [
    ('["a\\\\b"]', "'\\\\'"), ('["\\u202e"]', "U+202E"), ('["x "]', "leading or trailing"), (f'["{"y" * 100}"]', "characters long"),
])
def test_sweep_values_that_make_unsafe_folder_names_are_refused(tmp_path, values, problem):
    path = write(tmp_path, CL + f'[sweep]\nfield = "controller.mode"\nvalues = {values}\n')
    with pytest.raises(ScenarioError, match=r"\[sweep\] values .* are not allowed: they name run folders") as err:
        load(path)
    assert problem in str(err.value)


def test_sweep_values_differing_only_in_case_would_share_a_folder(tmp_path):
    with pytest.raises(ScenarioError, match="each value must appear once"):
        load(write(tmp_path, CL + '[sweep]\nfield = "controller.mode"\nvalues = ["paper", "PAPER"]\n'))


def test_an_unsafe_study_name_is_refused(tmp_path):
    (tmp_path / "s.toml").write_text(CL)
    study = tmp_path / "study.toml"
    study.write_text('[study]\nname = ".."\nscenarios = ["s.toml"]\n')
    with pytest.raises(ScenarioError, match=r"study.toml: \[study\] name = '..' is not allowed"):
        load_study(study)


@pytest.mark.parametrize("body, message", [
    (CL + "[run]\nduration = 1e9\n", r"\[run\] duration = 1000000000.0 is not allowed: .* at most 1e\+06 s"),
    (CL + "[run]\nduration = 1e300\n", r"\[run\] duration = 1e\+300 is not allowed: .* at most 1e\+06 s"),
    (CL + "[run]\nduration = 1e-9\n", r"\[run\] duration = 1e-09 is not allowed: must be longer than one \[numerics\] timestep = 0.0001 s"),
    (CL + "[run]\nduration = 0.0005\nfriction_start = false\n", r"\[run\] duration = 0.0005 is not allowed: must last at least one controller period"),
    (CL + "[numerics]\ntimestep = 1e-9\n", r"\[numerics\] timestep = 1e-09 is not allowed: must be in \[1e-06, 0.01\] s"),
    (CL + "[numerics]\ntimestep = 1e999\n", r"\[numerics\] timestep = inf is not allowed: must be a finite number"),
    (CL + "[params]\ncrank_mass = 1e-30\n", r"\[params\]: crank_mass = 1e-30 is not allowed: must be a finite number > 0 within \[1e-06, 1e\+06\] kg"),
    (CL + "[params]\ncrank_length = 1e-9\n", r"\[params\]: crank_length = 1e-09 is not allowed: .* \[1e-06, 1e\+06\] m"),
    (CL + "[params]\nyoke_mass = 1" + "0" * 30 + "\n", r"\[params\]: yoke_mass = 10{30} is not allowed"),
    (CL + "[controller]\nT_P = 1e-6\n", r"\[controller\] T_P = 1e-06 is not allowed: must be in \[0.0001, 10000\] s"),
    (CL + "[controller]\nrate_hz = 1e-300\n", r"\[controller\] rate_hz = 1e-300 is not allowed: must be a number of at least 0.001 Hz"),
    (CL + "[controller]\nnoise_std = -1.0\n", r"\[controller\] noise_std = -1.0 is not allowed: must be a finite number >= 0 \[rad\]"),
    (CL + "[controller]\nseed = -3\n", r"\[controller\] seed = -3 is not allowed: must be a whole number >= 0"),
    (CL + "[run]\nrecord_rate_hz = 1e-300\n", r"\[run\] record_rate_hz = 1e-300 is not allowed: must be a number > 0 \[Hz\], at least 0.001 Hz"),
    (CL + "[run]\nrecord_rate_hz = 20000\n", r"\[run\] record_rate_hz = 20000 is not allowed: must divide the physics rate 10000 Hz"),
    (CS + "[run]\ncycles = 1001\n", r"\[run\] cycles = 1001 is not allowed: must be an integer in \[2, 1000\]"),
    (CS + '[run]\ncases = ["balanced", "balanced"]\n', r"\[run\] cases = \['balanced', 'balanced'\] is not allowed: .* each once"),
    (CL + "[scenario.description]\nx = 1\n", r"\[scenario\] description = \{'x': 1\} is not allowed: must be a string"),
])
def test_values_beyond_the_stated_bounds_are_refused(tmp_path, body, message):
    path = write(tmp_path, body)
    with pytest.raises(ScenarioError, match=message) as err:
        load(path)
    assert str(err.value).startswith(str(path))






def test_variants_built_at_validation_equal_a_fresh_expansion():
    raw = {"scenario": {"name": "x", "kind": "closed-loop"},
           "sweep": {"field": "params.yoke_mass", "values": [4.0, 6.0]}}
    s = from_dict(raw)
    fresh = replace(s, sweep_variants=None)  # a scenario without its built variants expands them again
    assert fresh.variants() == s.variants()
    assert [(n, v.params.yoke_mass) for n, v in s.variants()] == [("yoke_mass=4.0", 4.0), ("yoke_mass=6.0", 6.0)]


@pytest.mark.parametrize("T", np.geomspace(*limits.HORIZON_RANGE_S, 9))
def test_the_design_is_sound_over_the_whole_allowed_horizon_range(T):
    """Validation does not solve the design per value: it relies on this range (limits.HORIZON_RANGE_S)."""
    d = make_design(T, T)
    assert d.g1 * T**2 == pytest.approx(math.sqrt(3), rel=1e-6)
    assert d.K * np.array([T, T**2, T**3]) == pytest.approx([7.1983, 21.4080, 26.8328], rel=1e-4)
    assert max(regulator_poles(d).real) < 0 and max(observer_poles(d).real) < 0


def test_memory_estimate_follows_the_documented_formula():
    row = limits.ROW_FLOATS * 8
    s = from_dict({"scenario": {"name": "x", "kind": "closed-loop"}})  # 20 s, dt 1e-4, 200 Hz, 10 pi rad/s
    assert estimate_run_memory_bytes(s) == int((1.0 / 1e-4 + 0.5 * 200) * row + limits.FIXED_BYTES)
    slow = from_dict({"scenario": {"name": "x", "kind": "closed-loop"}, "params": {"design_speed": 0.5},
                      "run": {"record_rate_hz": False}})  # a revolution of 4 pi s, every step recorded
    assert estimate_run_memory_bytes(slow) == int((4 * math.pi / 1e-4 + 0.5 / 1e-4) * row + limits.FIXED_BYTES)
    ideal = from_dict({"scenario": {"name": "x", "kind": "closed-loop"}, "run": {"plant": "ideal", "duration": 10.0}})
    assert estimate_run_memory_bytes(ideal) == int((10.0 * 1000 + 10.0 * 200) * row + limits.FIXED_BYTES)



def test_a_long_run_is_legitimate_when_its_memory_fits_and_refused_only_for_its_recording(tmp_path):
    s = load(write(tmp_path, CL + "[run]\nduration = 1e5\n"))  # 1e5 s: a window of 1 s is kept, not the run
    assert estimate_run_memory_bytes(s) < 100 * 2**20
    assert estimate_recording_bytes(s) == int(1e5 * 200 * limits.RECORDING_BYTES_PER_SAMPLE)  # 22 GB
    with pytest.raises(ScenarioError) as err:
        check_command([s], record=True)
    msg = str(err.value)
    assert msg.startswith(f"{s.source}: [run] duration = 100000 s at record_rate_hz = 200 Hz records about 22 GB")
    assert "lower record_rate_hz, shorten the run, or run with --no-record" in msg
    check_command([s], record=False)  # nothing recorded: nothing to refuse
    check_command([load(write(tmp_path, CL + "[run]\nduration = 1e5\nrecord_rate_hz = 50\n"))])


def test_a_command_refuses_colliding_folders_and_too_many_runs(tmp_path):
    a = load(write(tmp_path, CL))
    with pytest.raises(ScenarioError, match=r"bad.toml: \[scenario\] name = 'x': the file is given twice"):
        check_command([a, a])
    other = tmp_path / "other.toml"
    other.write_text(CL.replace('"x"', '"X"'))
    with pytest.raises(ScenarioError, match=r"other.toml: \[scenario\] name = 'X': the file has the name of .*bad.toml"):
        check_command([a, load(other)])
    values = ", ".join(str(0.1 + i * 1e-4) for i in range(limits.MAX_RUNS_PER_COMMAND + 1))
    big = write(tmp_path, CL + f'[sweep]\nfield = "controller.T_P"\nvalues = [{values}]\n')
    with pytest.raises(ScenarioError) as err:
        load(big)  # refused while loading, before its variants are built
    msg = str(err.value)
    assert msg.startswith(f"{big}: [sweep] this command would run 1001 runs one by one")
    assert "more than 1000" in msg and "batched sweep path" in msg and "split the sweep" in msg
    cases = write(tmp_path, CS + '[sweep]\nfield = "params.yoke_mass"\nvalues = [' +
                  ", ".join(str(4.0 + i * 0.01) for i in range(251)) + "]\n")  # 251 x 4 cases
    with pytest.raises(ScenarioError, match="would run 1004 runs"):
        load(cases)
    half = [load(write(tmp_path, CL.replace('"x"', f'"x{k}"') + '[sweep]\nfield = "controller.T_P"\nvalues = [' +
                       ", ".join(str(0.1 + i * 1e-4) for i in range(600)) + "]\n")) for k in range(2)]
    with pytest.raises(ScenarioError, match="would run 1200 runs"):
        check_command(half, record=False)  # each file fits, the command does not


# --- the one-field [sweep] beside grids and Monte Carlo (issue 9) ---------------------------------

def test_the_one_field_sweep_keeps_its_names_values_and_resolved_form():
    s = from_dict({"scenario": {"name": "x", "kind": "closed-loop"},
                   "sweep": {"field": "controller.T_P", "values": [0.1, 0.2]}})
    assert [n for n, _ in s.variants()] == ["T_P=0.1", "T_P=0.2"]
    assert (s.sweep_field, s.sweep_values) == ("controller.T_P", (0.1, 0.2))
    assert s.sweep_table() == [{"controller.T_P": 0.1}, {"controller.T_P": 0.2}]
    assert s.resolved()["sweep"] == {"field": "controller.T_P", "values": [0.1, 0.2]}
    assert s.variants()[1][1].varied == {"controller.T_P": 0.2}
    plain = from_dict({"scenario": {"name": "x", "kind": "closed-loop"}})
    assert plain.sweep is None and plain.sweep_table() == [{}] and plain.variants() == [("x", plain)]


def test_a_large_one_field_sweep_validates_in_linear_time_on_the_batched_path():
    import time

    raw = {"scenario": {"name": "x", "kind": "closed-loop"},
           "sweep": {"field": "controller.T_P", "values": [0.1 + i * 1e-5 for i in range(10_000)]}}
    start = time.perf_counter()
    s = from_dict(raw, batched=True)
    assert len(s.variants()) == 10_000
    assert time.perf_counter() - start < 15  # about 1.4 s here; bound loose for slow CI machines
    with pytest.raises(ScenarioError, match="would run 10000 runs one by one"):
        from_dict(raw)


DUTY = "[duty]\npoints = [[0, 25.0], [1, 25.0], [1.5, 37.5], [3, 37.5]]\n"


def test_a_duty_is_a_closed_loops_reference_and_sets_its_default_duration(tmp_path):
    s = load(write_scenario(tmp_path, CL + DUTY))
    assert s.loop.reference == "duty" and s.loop.duration == 3.0
    assert s.loop.duty == ((0.0, 25.0), (1.0, 25.0), (1.5, 37.5), (3.0, 37.5))
    longer = load(write_scenario(tmp_path, CL + DUTY + '[run]\nduration = 5.0\nreference = "duty"\n', "b.toml"))
    assert longer.loop.duration == 5.0 and longer.loop.duty == s.loop.duty
    (tmp_path / "d.csv").write_text("t, w\n0, 20\n2, 30\n")
    from_file = load(write_scenario(tmp_path, CL + '[duty]\nfile = "d.csv"\n', "c.toml"))  # beside the scenario
    assert from_file.loop.duty == ((0.0, 20.0), (2.0, 30.0)) and from_file.loop.duration == 2.0
    again = from_dict(as_tables(s), source="again")  # written out (`show`), read back
    assert again.loop == s.loop and as_tables(s)["duty"] == {"points": [[0.0, 25.0], [1.0, 25.0], [1.5, 37.5], [3.0, 37.5]]}


@pytest.mark.parametrize("text, message", [
    (CL + '[run]\nreference = "duty"\n', "[run] reference = 'duty' needs a [duty] table"),
    (CL + DUTY + '[run]\nreference = "constant"\n', "[run] reference = 'constant' is not allowed with a [duty] table"),
    (CS + DUTY, "[duty] is not allowed in a constant-speed scenario"),
    (CL + "[duty]\npoints = [[0, 25.0]]\n", "[duty] points: 1 point(s) are not allowed"),
    (CL + '[duty]\nfile = "none.csv"\n', "no such duty file"),
    (CL + DUTY + '[run]\nplant = "ideal"\n', "plant = 'ideal' runs the paper's constant reference only"),
])
def test_a_duty_where_it_cannot_be_is_refused_naming_the_table(tmp_path, text, message):
    with pytest.raises(ScenarioError) as err:
        load(write_scenario(tmp_path, text))
    assert message in str(err.value) and "scenario.toml" in str(err.value), str(err.value)
