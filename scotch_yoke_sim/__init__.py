"""scotch-yoke-sim: spring-balanced Scotch yoke drives simulated in MuJoCo.

Reproduces Arakelian, Le Baron, Mkrtchyan (2016), "Design of Scotch yoke
mechanisms with improved driving dynamics". SI units throughout.

The public Python API (docs/python.md), importable from here:

    load_scenario, with_values          a scenario by name, path or dict; fields changed
    compile_model                       the mujoco.MjModel a scenario's run steps (keyframe "start")
    run_scenario, run_sweep             a scenario's runs, a sweep's table (as the command)
    Result, RunResult, SweepResult      verdicts, figures, signals, paths written
    Scenario, Params                    a validated scenario; the paper's parameter set (eq. 23)
    analytic                            the closed forms (eq. 2-21)
    design_controller, ControllerDesign the controller design for T_P, T_R (eq. 27-35)
    Error                               the base of every error the package raises (bad input, a file
                                        or folder that cannot be written)
    ScenarioError, OutputError, LiveError   bad input; nothing run or written

Names load on first use, so `import scotch_yoke_sim` (and the command's start) stays light.
(`run_scenario`, not `run`: `scotch_yoke_sim.sim.loop` is the run loop's module.)
"""

import importlib as _importlib
import typing as _typing

from ._version import __version__

_EXPORTS = {
    "compile_model": "api", "load_scenario": "api", "with_values": "api", "run_scenario": "api", "run_sweep": "api", "OutputError": "api",
    "Result": "results", "RunResult": "results", "SweepResult": "results",
    "Scenario": "config.scenario", "ScenarioError": "config.scenario", "Params": "model.params",
    "LiveError": "recording.live", "Error": "errors",
    "design_controller": ("controllers", "make_design"), "ControllerDesign": ("controllers", "Design"),
}

__all__ = [
    "ControllerDesign", "Error", "LiveError", "OutputError", "Params", "Result", "RunResult", "Scenario", "ScenarioError",
    "SweepResult", "__version__", "analytic", "compile_model", "design_controller", "load_scenario", "run_scenario",
    "run_sweep", "with_values",
]

if _typing.TYPE_CHECKING:  # for type checkers and editors; at run time __getattr__ below imports on use
    from .model import analytic
    from .errors import Error
    from .api import OutputError, compile_model, load_scenario, run_scenario, run_sweep, with_values
    from .controllers import Design as ControllerDesign
    from .controllers import make_design as design_controller
    from .model.params import Params
    from .recording.live import LiveError
    from .results import Result, RunResult, SweepResult
    from .config.scenario import Scenario, ScenarioError


def __getattr__(name: str) -> _typing.Any:
    if name == "analytic":
        return _importlib.import_module(".model.analytic", __name__)
    where = _EXPORTS.get(name)
    if where is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    module, attr = where if isinstance(where, tuple) else (where, name)
    value = getattr(_importlib.import_module(f".{module}", __name__), attr)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
