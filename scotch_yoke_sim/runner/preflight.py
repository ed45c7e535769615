"""Before a run: the checks that need the model, for every run a scenario would make.

The loader (config.scenario) checks what the settings alone say; what needs the model is checked
here, before anything is simulated or written: MuJoCo compiles the model with each variant's
parameters (the constant-speed cases switch the springs on and off, so both where they run), and
one run's memory fits within `limits.MEMORY_LIMIT_BYTES` (`limits.estimate_run_memory_bytes`).
Errors name the scenario file, the table and the values, as the loader's do (ScenarioError).
"""

from __future__ import annotations

from typing import Iterable

from ..config import limits
from ..config.scenario import Scenario
from ..config.tables import ScenarioError, fail
from ..model.numerics import Numerics
from ..model.params import Params
from ..model.spec import build_spec

_COMPILED: dict[tuple, str | None] = {}
_COMPILED_MAX = 1 << 16


def check_runnable(scenarios: Iterable[Scenario]) -> None:
    """Raise ScenarioError for the first run of `scenarios` (each sweep variant) whose model does
    not compile or whose memory does not fit; return None when every run can start."""
    for scenario in scenarios:
        for name, variant in scenario.variants():
            try:
                _check(variant)
            except ScenarioError as exc:
                if not variant.varied:
                    raise
                given = ", ".join(f"{k} = {v!r}" for k, v in variant.varied.items())
                hint = (" (a drawn value can leave the values for which the model compiles: narrow the normal's std, "
                        "or the uniform's low and high)" if scenario.sweep and scenario.sweep.form == "monte-carlo" else "")
                raise ScenarioError(f"{exc}; in sweep variant {name}: {given}{hint}") from None


def compile_key(params: Params) -> tuple[float, ...]:
    """What decides whether the model compiles: model_key less the springs' stiffnesses (k_active
    and each spring's), which MuJoCo's compiler takes whatever they are, negative, inf or NaN
    (tests/runner/test_preflight.py checks it). So a sweep of the design speed (eq. 14's k), of
    spring_stiffness or of the spring factors, and the springs on and off, compile once."""
    return (params.crank_length, params.crank_mass, params.r_S1, params.I_S1, params.block_mass, params.yoke_mass,
            *params.spring_gaps)


def compile_problem(params: Params, numerics: Numerics) -> str | None:
    """MuJoCo's error compiling the model with these parameters, or None when it compiles.

    Cached by (compile_key(params), numerics): a sweep over a field the model does not hold (a
    friction coefficient, the controller, the run) or over the springs' stiffness compiles once."""
    key = (compile_key(params), numerics)
    if key not in _COMPILED:
        if len(_COMPILED) >= _COMPILED_MAX:
            _COMPILED.clear()
        _COMPILED[key] = _compile(params, numerics)
    return _COMPILED[key]


def _compile(params: Params, numerics: Numerics) -> str | None:
    try:
        build_spec(params, numerics).compile()
    except Exception as exc:  # MuJoCo raises ValueError (compile) or mujoco.FatalError
        return " ".join(str(exc).split())
    return None


def _check(s: Scenario) -> None:
    # every kind compiles the model (the ideal plant too, for the recorders' geometry); the
    # constant-speed cases switch the springs on and off, which only changes their stiffness
    problem = compile_problem(s.params, s.numerics)
    if problem:
        tables = s.given or {}
        given = [f"{k} = {v!r}" for k, v in tables.get("params", {}).items()]
        given += [f"[numerics] {k} = {v!r}" for k, v in tables.get("numerics", {}).items()]
        what = ", ".join(given) or ("the paper values" if s.given is not None else "its parameters")
        raise fail(s.source, "params", f"the MuJoCo model does not compile with {what}: "
                                        f"{problem}; allowed: values for which MuJoCo compiles the model")
    need = limits.estimate_run_memory_bytes(s)
    if need > limits.MEMORY_LIMIT_BYTES:
        raise fail(s.source, "run", limits.memory_message(s, need, limits.run_duration_s(s)))


__all__ = ["check_runnable", "compile_key", "compile_problem"]
