"""The constant-speed study (the paper's Figures 2, 3, 6, 7): four runs and their cycle figures.

The crank is driven at the design speed by prescribed motion; each case runs `cycles` crank
revolutions and the last full revolution is analysed. Cases: unbalanced and balanced, each
without and with bearing friction. Every simulated figure is paired with its closed form.
"""

from __future__ import annotations

import math

from ..model.params import Params
from ..model.plant import Numerics, Plant
from ..config.settings import DEFAULT_RECORD_RATE_HZ, Case
from ..sim.loop import Recorder, RunConfig, LoopResult, run
from ..metrics.constant_speed import CycleFigures
from ..metrics.verdict import VerdictSettings, constant_speed_verdict


def run_case(case: Case, params: Params = Params(), numerics: Numerics = Numerics(), cycles: int = 2,
             recorders: tuple[Recorder, ...] = (), record_rate_hz: float | None = DEFAULT_RECORD_RATE_HZ,
             scenario: dict | None = None, on_step=None,
             verdict: VerdictSettings = VerdictSettings(), progress=None) -> tuple[Params, LoopResult, dict[str, float]]:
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
