"""The constant-speed study (the paper's Figures 2, 3, 6, 7): four runs and their cycle figures.

The crank is driven at the design speed by prescribed motion; each case runs `cycles` crank
revolutions and the last full revolution is analysed. Cases: unbalanced and balanced, each
without and with bearing friction. Every simulated figure is paired with its closed form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..model.params import Params
from ..model.plant import Numerics, Plant
from ..sim.loop import DEFAULT_RECORD_RATE_HZ, Recorder, RunConfig, RunResult, run
from ..metrics.constant_speed import CycleFigures
from ..metrics.verdict import VerdictSettings, constant_speed_verdict


@dataclass(frozen=True)
class Case:
    """One constant-speed run: springs on or off, bearing friction on or off."""

    name: str
    springs: bool
    friction: bool


CASES: tuple[Case, ...] = (
    Case("unbalanced", springs=False, friction=False),
    Case("unbalanced_friction", springs=False, friction=True),
    Case("balanced", springs=True, friction=False),
    Case("balanced_friction", springs=True, friction=True),
)


def last_cycle(trace, speed: float) -> slice:
    """Rows of the last full crank revolution (2 pi / speed seconds) of a trace or window."""
    t = trace["t"]
    n = int(round(2 * math.pi / abs(speed) / (t[1] - t[0])))
    if n > trace.n:
        raise ValueError(f"trace of {trace.n} samples is shorter than one revolution ({n} samples)")
    return slice(trace.n - n, trace.n)


def run_case(case: Case, params: Params = Params(), numerics: Numerics = Numerics(), cycles: int = 2,
             recorders: tuple[Recorder, ...] = (), record_rate_hz: float | None = DEFAULT_RECORD_RATE_HZ,
             scenario: dict | None = None, on_step=None,
             verdict: VerdictSettings = VerdictSettings(), progress=None) -> tuple[Params, RunResult, dict[str, float]]:
    """Run one case at the design speed for `cycles` revolutions; return its figures too (computed
    as the run went, empty if it did not complete). The last revolution stays at full rate in
    `result.trace` (for the figures' plots)."""
    p = params.replace(springs=case.springs)
    plant = Plant(p, numerics)
    period = 2 * math.pi / abs(p.design_speed)
    config = RunConfig(duration=cycles * period, speed=p.design_speed,
                       friction_start=0.0 if case.friction else None, record_rate_hz=record_rate_hz,
                       window_seconds=period)
    dt = numerics.timestep
    stream = CycleFigures(p, int(round(config.duration / dt)), dt, case.friction, plant.spring_arms)

    def judge(complete: bool, reason: str | None) -> str:
        return constant_speed_verdict(stream.result() if complete else {}, verdict, complete, reason, p.design_speed)

    result = run(plant, config, recorders=recorders, scenario=scenario, on_step=on_step, figures=(stream,),
                 judge=judge, progress=progress)
    figures = stream.result() if result.complete else {}
    return p, result, figures


def reductions(figures: dict[str, dict[str, float]]) -> dict[str, float]:
    """Reductions [%] from unbalanced to balanced: peak reactions at A and O, and input torque."""
    u, b, bf = figures["unbalanced"], figures["balanced"], figures["balanced_friction"]
    return {
        "joint_A_sim": 100 * (1 - b["F21_max_sim"] / u["F21_max_sim"]),
        "joint_A_analytic": 100 * (1 - b["F21_max_analytic"] / u["F21_max_analytic"]),
        "joint_O_sim": 100 * (1 - b["F01_max_sim"] / u["F01_max_sim"]),
        "joint_O_analytic": 100 * (1 - b["F01_max_analytic"] / u["F01_max_analytic"]),
        "input_torque_sim": 100 * (1 - bf["torque_peak_sim"] / u["torque_peak_sim"]),
        "input_torque_analytic": 100 * (1 - bf["torque_peak_analytic"] / u["torque_peak_analytic"]),
    }
