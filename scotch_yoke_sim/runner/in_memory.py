"""A scenario's runs with nothing written: the run functions of a folder run (runner.folders),
without recorders, folders or reports; each run's figures, verdict and full-rate window kept in
memory (the Python API's `out=None`)."""

from __future__ import annotations

from ..config.scenario import Scenario
from ..config.settings import CASES
from ..sim import interrupts
from .closed_loop import run_closed_loop
from .constant_speed import run_case
from ..sim.loop import LoopResult
from .folders import RunOutcome


def run_in_memory(scenario: Scenario) -> list[RunOutcome]:
    """Every run of `scenario` (its sweep's variants, a constant-speed variant's cases), in the
    order and with the names a folder run gives them; `dir` is None. A run ended by Ctrl-C,
    SIGTERM or SIGHUP stops the scenario (its KeyboardInterrupt is raised after it)."""
    runs: list[RunOutcome] = []
    variants = scenario.variants()
    swept = len(variants) > 1 or scenario.sweep_field is not None
    for name, v in variants:
        interrupts.check()
        if scenario.kind == "closed-loop":
            result, figures = run_closed_loop(v.params, v.controller, v.loop, v.numerics, verdict=v.verdict)
            labelled: list[tuple[str, str | None, str | None, LoopResult, dict[str, float]]] = [
                (name, name, None, result, figures)]
        else:
            labelled = []
            for case in (c for c in CASES if c.name in v.cases):
                _, result, figures = run_case(case, v.params, v.numerics, v.cycles, (), v.loop.record_rate_hz,
                                              verdict=v.verdict)
                labelled.append((f"{name}/{case.name}" if swept else case.name, name if swept else None, case.name,
                                 result, figures))
                if result.interrupted:
                    break
        for label, variant, case_name, result, figures in labelled:
            runs.append(RunOutcome(label, None, result.complete, result.reason, figures, result.wall_seconds,
                                   result.verdict == v.expected, result.verdict, variant, case_name, result.trace))
            if result.interrupted:
                raise result.interrupted
    return runs


__all__ = ["run_in_memory"]
