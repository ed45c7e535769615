"""did_you_mean: close names suggested, far ones not; and where scenario errors use it."""

from scotch_yoke_sim.config.scenario import ScenarioError, from_dict
from scotch_yoke_sim.errors import did_you_mean

import pytest


def test_a_close_name_is_suggested_and_a_far_one_is_not():
    assert did_you_mean("duraton", ["duration", "friction_start"]) == ' (did you mean "duration"?)'
    assert did_you_mean("zzz", ["duration", "friction_start"]) == ""


def test_scenario_errors_suggest_the_field_and_the_table():
    with pytest.raises(ScenarioError, match='did you mean "duration"'):
        from_dict({"scenario": {"name": "x", "kind": "closed-loop"}, "run": {"duraton": 1.0}})
    with pytest.raises(ScenarioError, match='did you mean "controller"'):
        from_dict({"scenario": {"name": "x", "kind": "closed-loop"}, "controler": {}})
