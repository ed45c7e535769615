"""Changing a loaded scenario's fields: `--set FIELD=VALUE` parsed as TOML values, applied and
validated again as a whole, errors naming the file and the options as the user wrote them."""

import math

import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st

from scotch_yoke_sim.config.changes import apply_settings, parse_setting, with_changes
from scotch_yoke_sim.config.scenario import ScenarioError, from_dict, load
from scotch_yoke_sim.model import resources

CLOSED = load(resources.shipped_scenarios()["paper_closed_loop"])


@pytest.mark.parametrize("text, expected", [
    ("params.yoke_mass=6", ("params.yoke_mass", 6)),
    ("run.duration = 2.5", ("run.duration", 2.5)),
    ("numerics.timestep=5e-5", ("numerics.timestep", 5e-5)),
    ("params.springs=false", ("params.springs", False)),
    ("controller.mode=paper", ("controller.mode", "paper")),  # a bare word: a string
    ('controller.mode="torque-observer"', ("controller.mode", "torque-observer")),
    ("run.cases=[\"balanced\", \"unbalanced\"]", ("run.cases", ["balanced", "unbalanced"])),
])
def test_values_are_read_as_a_scenario_file_writes_them(text, expected):
    assert parse_setting(text) == expected


@pytest.mark.parametrize("text", ["nodot=1", "params.yoke_mass", "=3", "params.=3", ".x=3", "a.b.c=1",
                                  "params.yoke_mass=", "params.yoke_mass=[1,", 'controller.mode="open'])
def test_a_malformed_setting_is_refused_naming_set(text):
    with pytest.raises(ScenarioError, match=r"^--set "):
        parse_setting(text)


def test_settings_apply_in_order_and_derive_again():
    s = apply_settings(CLOSED, ["params.yoke_mass=6", "run.friction_start=1", "params.yoke_mass=7"], duration=2.0)
    assert s.params.yoke_mass == 7 and s.loop.duration == 2.0 and s.loop.friction_start == 1.0
    assert math.isclose(s.params.k, 7 * (10 * math.pi) ** 2)  # eq. 14 follows the new mass
    assert CLOSED.params.yoke_mass == 5.0  # the loaded scenario is left as it was
    assert apply_settings(CLOSED, []) is CLOSED


def test_an_invalid_result_names_the_shipped_scenario_by_its_name_and_the_options():
    with pytest.raises(ScenarioError) as err:
        apply_settings(CLOSED, ["run.duration=-1"])
    assert str(err.value).startswith("paper_closed_loop with --set run.duration=-1: [run] duration = -1 is not allowed")
    with pytest.raises(ScenarioError, match=r"^paper_closed_loop with --set run.friction_start=3 --duration 2: \[run\] "
                                            r"friction_start = 3.0 is not allowed: must be before the end"):
        apply_settings(CLOSED, ["run.friction_start=3"], duration=2.0)  # stated with the change: refused
    with pytest.raises(ScenarioError, match=r'did you mean "yoke_mass"'):
        apply_settings(CLOSED, ["params.yoke_mas=6"])


def test_a_duration_shortened_past_the_friction_start_runs_without_friction_and_says_so():
    s = apply_settings(CLOSED, [], duration=2.0)
    assert s.loop.duration == 2.0 and s.loop.friction_start is None and s.friction_cut == 4.0
    (note,) = s.notes
    assert "friction_start = 4 s, after the run's end (duration = 2 s): this run has none" in note
    assert "--set run.friction_start=1" in note and s.resolved()["notes"] == [note]
    assert with_changes(s, {"params.yoke_mass": 6.0}).notes == (note,)  # a further change keeps it
    back = apply_settings(s, [], duration=20.0)  # long enough again: the file's friction is back
    assert back.loop.friction_start == 4.0 and back.notes == () and "notes" not in back.resolved()
    assert apply_settings(s, ["run.friction_start=1"]).loop.friction_start == 1.0
    with pytest.raises(ScenarioError, match=r"\[run\] friction_start = 5.0 is not allowed"):  # a file stating both
        from_dict({"scenario": {"name": "x", "kind": "closed-loop"}, "run": {"duration": 2.0, "friction_start": 5.0}})
    unstated = from_dict({"scenario": {"name": "x", "kind": "closed-loop"}, "run": {"duration": 2.0}})
    assert unstated.loop.friction_start is None and unstated.friction_cut == 4.0  # the default 4 s: not a dead end


def test_with_changes_removes_fields_and_tables():
    s = with_changes(CLOSED, {"run.friction_start": None, "sweep": None})
    assert s.loop.friction_start == 4.0 and s.sweep is None  # back to the default


@seed(20)
@settings(max_examples=300, deadline=None)
@given(st.text(max_size=40))
def test_any_text_is_a_setting_or_a_clear_refusal(text):
    """Whatever a user types after --set: a (table.key, value) pair, or ScenarioError; and applied,
    a valid scenario or ScenarioError, never another exception."""
    try:
        target, value = parse_setting(text)
    except ScenarioError as exc:
        assert str(exc).startswith("--set ")
        return
    assert target.count(".") == 1
    try:
        apply_settings(CLOSED, [text])
    except ScenarioError as exc:
        assert str(exc).startswith(CLOSED.source)
