"""config.catalogue: the shipped example reads, every bad entry is refused naming the file, the entry
and the field, and no text a careless or hostile user writes raises anything but ScenarioError."""

import tomllib

import pytest
from hypothesis import given, settings, strategies as st

from scotch_yoke_sim.model.resources import CATALOGUES_DIR, shipped_file
from scotch_yoke_sim.config import catalogue
from scotch_yoke_sim.config.tables import ScenarioError

MOTOR = {"name": "M", "rated_torque": 2.0, "peak_torque": 6.0, "rated_speed": 300.0, "max_speed": 500.0,
         "rotor_inertia": 1e-4, "torque_constant": 0.5, "winding_resistance": 1.0}


def test_the_shipped_example_is_marked_and_reads():
    path = shipped_file(CATALOGUES_DIR, "example_catalogue.toml")
    assert "EXAMPLE" in path.read_text().splitlines()[0]
    cat = catalogue.read(path)
    assert len(cat.motors) >= 3 and len(cat.bearings) >= 3
    assert {b.type for b in cat.bearings} == {"ball", "roller"}
    assert any(m.gear_ratio == 1.0 for m in cat.motors) and any(m.gear_ratio > 1.0 for m in cat.motors)


@pytest.mark.parametrize("raw, message", [
    ({}, "holds no [[motor]] and no [[bearing]]"),
    ({"motors": []}, "unknown table(s) motors; allowed: [[motor]], [[bearing]]"),
    ({"motor": {"name": "M"}}, "motor must be an array of tables [[motor]]"),
    ({"motor": [MOTOR | {"rated_torq": 1.0}]}, "[[motor]] 1 ('M'): unknown field(s) rated_torq (did you mean"),
    ({"motor": [{k: v for k, v in MOTOR.items() if k != "peak_torque"}]},
     "[[motor]] 1 ('M'): missing field(s) peak_torque (peak_torque: largest short-time torque"),
    ({"motor": [MOTOR | {"max_speed": -1.0}]}, "[[motor]] 1 ('M'): max_speed = -1.0 is not allowed"),
    ({"motor": [MOTOR, MOTOR]}, "[[motor]] name(s) 'M' given twice"),
    ({"motor": [MOTOR | {"name": ""}]}, "[[motor]] 1: name = '' is not allowed"),
    ({"bearing": [{"name": "B", "type": "ball"}]}, "[[bearing]] 1 ('B'): missing field(s) dynamic_load_rating"),
    ({"bearing": [{"name": "B", "type": "plain", "dynamic_load_rating": 1.0}]}, "type = 'plain' is not allowed"),
])
def test_bad_entries_name_the_file_the_entry_and_the_field(raw, message):
    with pytest.raises(ScenarioError) as err:
        catalogue.from_dict(raw, "cat.toml")
    assert str(err.value).startswith("cat.toml: ") and message in str(err.value), str(err.value)


def test_a_missing_or_broken_file_is_named(tmp_path):
    with pytest.raises(ScenarioError, match="no such catalogue file"):
        catalogue.read(tmp_path / "none.toml")
    (tmp_path / "bad.toml").write_text("[[motor]\n")
    with pytest.raises(ScenarioError, match="bad.toml: not valid TOML"):
        catalogue.read(tmp_path / "bad.toml")


values = st.recursive(st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=8),
                      lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner, max_size=3),
                      max_leaves=8)


@settings(max_examples=300, deadline=None)
@given(st.dictionaries(st.sampled_from(["motor", "bearing", "x"]),
                       st.lists(st.dictionaries(st.sampled_from([*MOTOR, "type", "dynamic_load_rating", "gear_ratio"]),
                                                values, max_size=10), max_size=3) | values, max_size=2))
def test_any_tables_are_read_or_refused_with_a_scenario_error(raw):
    try:
        cat = catalogue.from_dict(raw, "fuzz.toml")
    except ScenarioError as exc:
        assert str(exc).startswith("fuzz.toml")
    else:
        assert cat.motors or cat.bearings


def test_a_written_catalogue_round_trips(tmp_path):
    text = "[[motor]]\n" + "".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in MOTOR.items())
    (tmp_path / "c.toml").write_text(text)
    assert tomllib.loads(text)["motor"][0]["name"] == "M"
    assert catalogue.read(tmp_path / "c.toml").motors[0].peak_torque == 6.0
