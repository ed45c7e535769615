"""Changing a loaded scenario's fields: `--set FIELD=VALUE` parsed as TOML values, applied and
validated again as a whole, errors naming the file and the options as the user wrote them."""

import math

import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st

from scotch_yoke_sim.config.changes import apply_settings, parse_setting, with_changes
from scotch_yoke_sim.config.scenario import ScenarioError, load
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


def test_an_invalid_result_names_the_file_and_the_options():
    with pytest.raises(ScenarioError) as err:
        apply_settings(CLOSED, ["run.duration=-1"])
    assert str(err.value).startswith(f"{CLOSED.source} with --set run.duration=-1: [run] duration = -1 is not allowed")
    with pytest.raises(ScenarioError, match=r"with --duration 2: \[run\] friction_start = 4.0 is not allowed"):
        apply_settings(CLOSED, [], duration=2.0)
    with pytest.raises(ScenarioError, match=r'did you mean "yoke_mass"'):
        apply_settings(CLOSED, ["params.yoke_mas=6"])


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
