"""`scotch-yoke size-motor` as a process: its tables, plots, summary.json and report.md in --out and
nowhere else, a verdict each way from the shipped example catalogue, and bad input refused with
exit 2, the option or the file's field named, nothing written."""

import json
import math

import pytest
from hypothesis import given, settings, strategies as st
from tiny_study import scotch_yoke

from scotch_yoke_sim.config.tables import ScenarioError
from scotch_yoke_sim.model.resources import DRIVES_DIR, shipped_file
from scotch_yoke_sim.reports import sweep_table as tables
from scotch_yoke_sim.studies.motor_sizing_command import read_duty

W0 = 10 * math.pi


def size(*args, cwd, timeout=300):
    return scotch_yoke("size-motor", *args, cwd=cwd, timeout=timeout)


@pytest.fixture(scope="module")
def band_duty(tmp_path_factory):
    """The shipped example duty (8 pi to 12 pi rad/s, holds and ramps), sized into a fresh folder."""
    root = tmp_path_factory.mktemp("size")
    here, out = root / "here", root / "out"
    here.mkdir()
    proc = size("--duty", str(shipped_file(DRIVES_DIR, "band_duty.csv")), "--out", str(out), cwd=here)
    return here, out, proc


def test_the_example_duty_writes_its_files_into_out_only(band_duty):
    here, out, proc = band_duty
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert list(here.iterdir()) == []
    assert {p.name for p in out.iterdir()} == {
        "size_motor.parquet", "size_motor.csv", "size_motor_motors.parquet", "size_motor_motors.csv",
        "size_motor_bearings.parquet", "size_motor_bearings.csv", "size_motor-torque.png", "size_motor-bearings.png",
        "size_motor-duty.png", "summary.json", "report.md"}
    springs = tables.read_table(out / "size_motor.parquet")
    assert springs["variant"].to_pylist() == ["unbalanced", "eq14", "k*", "k_rms"]
    units = tables.units(springs)
    assert units["input_torque_rms"] == "N m" and units["energy_per_cycle"] == "J" and units["power_min"] == "W"
    assert set(springs["verdict"].to_pylist()) == {"ok"}
    assert tables.units(tables.read_table(out / "size_motor_bearings.parquet"))["bearing_life_hours"] == "h"
    report = (out / "report.md").read_text()
    assert report.startswith("# Motor and bearing sizing") and "so the paper's balancing does not reduce it" in report
    assert "motors that fit" in proc.stdout and "56 of 56 duty figures within" in proc.stdout


def test_the_example_duty_gives_a_verdict_each_way_and_the_rms_optimal_springs_the_least_rms(band_duty):
    _, out, _ = band_duty
    s = json.loads((out / "summary.json").read_text())
    sets = s["spring_sets"]
    m3, duty = 5.0, s["duty"]
    assert sets["k_rms"]["stiffness_N_m"] == pytest.approx(m3 * duty["mean_square_speed_rad2_s2"], rel=1e-14)
    assert sets["k*"]["stiffness_N_m"] == pytest.approx(m3 * ((0.8 * W0) ** 2 + (1.2 * W0) ** 2) / 2, rel=1e-12)
    rms = {name: v["simulated"]["input_torque_rms"] for name, v in sets.items()}
    assert min(rms, key=rms.get) == "k_rms" and rms["unbalanced"] > 2.5 * rms["k_rms"]
    verdicts = [m["verdict"] for v in sets.values() for m in v["motors"].values()]
    for kind in ("fits", "peak torque exceeded", "thermal (RMS) exceeded", "speed exceeded"):
        assert any(kind in v for v in verdicts), kind
    assert not any(m["fits"] for m in sets["unbalanced"]["motors"].values())  # the balancing buys the motor
    life = {name: v["bearings"]["O 6204 ball"]["L10_hours"] for name, v in sets.items()}
    assert life["k_rms"] > 5 * life["unbalanced"]
    assert duty["revolutions_per_hour"] == pytest.approx(
        3600 / 6.0 * (2 * 0.8 * W0 + 0.5 * W0 + 3 * 1.2 * W0 + 0.5 * W0) / (2 * math.pi), rel=1e-12)


def test_one_speed_by_default_is_the_design_speed(tmp_path):
    proc = size("--out", str(tmp_path / "out"), "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["passed"] and "summary.json" in doc["files"]
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["duty"]["points"] == [[0.0, W0], [1.0, W0]]
    assert s["spring_sets"]["eq14"]["simulated"]["bearing_O_load_ball"] == pytest.approx(197.39, rel=1e-3)


CATALOGUE_BAD = '[[motor]]\nname = "M"\nrated_torque = -1.0\n'


@pytest.mark.parametrize("args, files, message", [
    (["--speed", "0"], {}, "--speed 0.0 is not allowed: must be a crank speed within"),
    (["--speed", "nan"], {}, "--speed nan is not allowed"),
    (["--speed", "30", "--duty", "d.csv"], {}, "not allowed with argument"),
    (["--duty", "none.csv"], {}, "none.csv: no such duty file"),
    (["--duty", "d.csv"], {"d.csv": "t, w\n0, 30\n1, abc\n"}, "d.csv: line 3: '1, abc' is not two numbers"),
    (["--duty", "d.csv"], {"d.csv": "0, 30\n2, 30\n1, 30\n"}, "points[2] = [1.0, 30.0] is not allowed: times must"),
    (["--duty", "d.csv"], {"d.csv": "0, 30\n1, -30\n"}, "the speed must be within"),
    (["--duty", "d.csv"], {"d.csv": "0, 30\n1, 30\n1, 36\n2, 36\n"},
     "--duty d.csv: points[1] = [1, 30] and points[2] = [1, 36] are a step of the speed (two points at one time), "
     "which is not allowed in size-motor"),
    (["--duty", "d.toml"], {"d.toml": "[duty]\npoint = []\n"}, "d.toml: [duty] unknown field(s) point"),
    (["--duty", "d.toml"], {"d.toml": "x = 1\n"}, "d.toml: no [duty] table"),
    (["--catalogue", "c.toml"], {"c.toml": CATALOGUE_BAD}, "c.toml: [[motor]] 1 ('M'): missing field(s) peak_torque"),
    (["--catalogue", "c.toml"], {"c.toml": CATALOGUE_BAD.replace("rated_torque = -1.0", "rated_torque = -1.0\n"
                                 "peak_torque = 3.0\nrated_speed = 1.0\nmax_speed = 2.0\nrotor_inertia = 0.0\n"
                                 "torque_constant = 1.0\nwinding_resistance = 1.0")},
     "c.toml: [[motor]] 1 ('M'): rated_torque = -1.0 is not allowed: must be a finite number > 0"),
    (["--catalogue", "missing.toml"], {}, "missing.toml: no such catalogue file"),
    (["--set", "params.spring_factor_upper_left=1.1"], {}, "spring_factor_* and seat_gap_* are not allowed here"),
    (["--param", "yoke_mass=6"], {}, "--param is not an option any more: change a value with --set TABLE.KEY=VALUE"),
    (["paper_closed_loop"], {}, "must be a constant-speed scenario"),
    (["--cycles", "1"], {}, "--cycles 1 is not allowed"),
])
def test_bad_input_exits_2_naming_the_option_and_writes_nothing(tmp_path, args, files, message):
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    out = tmp_path / "out"
    proc = size(*args, "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert message in proc.stderr, proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(files)


lines = st.lists(st.one_of(st.tuples(st.floats(-10, 100), st.floats(-50, 200)).map(lambda p: f"{p[0]!r}, {p[1]!r}"),
                           st.text(alphabet="0123456789.,-e# abnix\t", max_size=12)), max_size=8)


@settings(max_examples=200, deadline=None)
@given(lines=lines, toml=st.booleans())
def test_any_duty_file_is_read_or_refused_naming_it(tmp_path_factory, lines, toml):
    folder = tmp_path_factory.mktemp("duty")
    if toml:
        path = folder / "d.toml"
        path.write_text("[duty]\npoints = [" + ", ".join(f"[{ln}]" for ln in lines) + "]\n")
    else:
        path = folder / "d.csv"
        path.write_text("\n".join(lines) + "\n")
    try:
        duty = read_duty(path)
    except ScenarioError as exc:
        assert str(path) in str(exc)
    else:
        assert duty.duration >= 0 and all(w > 0 for w in duty.speeds)
        assert all(op.seconds >= 0 for op in duty.operating_points())
