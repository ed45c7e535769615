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


CONTROL_FLOW = {"Interrupted", "Stopped", "PipeClosed", "_ProbeError"}
"""Exceptions that carry a signal or a stop through the code, not an error (errors.Error's docstring)."""
OUTSIDE = {"ControllerConfigError"}
"""scotch_yoke_sim.controllers stays free of the rest of the package; the loader re-raises its error
as a ScenarioError (test below)."""


def _package_exceptions() -> dict[str, type]:
    import importlib
    import inspect
    import pkgutil

    import scotch_yoke_sim
    import scotch_yoke_sim.controllers as controllers

    found: dict[str, type] = {}
    infos = [*pkgutil.walk_packages(scotch_yoke_sim.__path__, "scotch_yoke_sim."),
             *pkgutil.walk_packages(controllers.__path__, "scotch_yoke_sim.controllers.")]  # (installed from controllers/)
    for info in infos:
        if info.name.endswith("__main__"):  # (importing it runs the command)
            continue
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if inspect.isclass(obj) and issubclass(obj, BaseException) and obj.__module__ == info.name:
                found[f"{info.name}.{name}"] = obj
    return found


def test_every_error_the_package_defines_is_a_scotch_yoke_sim_error():
    import scotch_yoke_sim as sy

    found = _package_exceptions()
    assert len(found) >= 20  # the walk found the package's errors
    named = {qual.rsplit(".", 1)[1] for qual in found}
    assert CONTROL_FLOW | OUTSIDE <= named  # the exceptions left out still exist under those names
    stray = [qual for qual, cls in found.items() if qual.rsplit(".", 1)[1] not in CONTROL_FLOW | OUTSIDE
             and not issubclass(cls, sy.Error)]
    assert not stray, f"errors not under scotch_yoke_sim.Error: {stray}"
    with pytest.raises(sy.Error):  # one `except` catches bad input from any layer
        sy.with_values("paper_closed_loop", {"params.yoke_mass": -1.0})
    with pytest.raises(ValueError):  # and each keeps the built-in base it had
        sy.with_values("paper_closed_loop", {"params.yoke_mass": -1.0})


def test_a_controller_design_error_reaches_the_user_as_a_scenario_error():
    import scotch_yoke_sim as sy

    with pytest.raises(sy.ScenarioError, match="T_P"):
        sy.with_values("paper_closed_loop", {"controller.T_P": -0.1})
