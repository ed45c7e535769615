"""Closed-loop runs: the paper's observer-based speed controller driving the MuJoCo plant.

The controller (controllers/, free of MuJoCo) gets the crank angle from the joint-O sensor at
its own rate and returns a motor torque, held between samples. It knows the mechanism only
through two callables built here from the same `Params` as the plant: the inertia Delta(phi)
[kg m^2] and the residual spring/yoke-inertia torque r(phi, phi') [N m] (see analytic).
The friction is not given to it: the plant's load-dependent bearing friction switches on at
`friction_start` and the observer has to find it.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from ..model import analytic
from ..controllers import (ConstantSpeed, SmoothStart, SpeedProfile, SpeedReferences, VelocityControllerBank, YokeModel, check_rate,
                           make_design, make_designs, simulate_paper)
from ..metrics.closed_loop import ClosedLoopFigures
from ..metrics.drive import DriveFigures
from ..metrics.verdict import VerdictSettings, closed_loop_verdict
from ..model.params import Params
from ..model.plant import Numerics, Plant
from ..config.controllers import controller_type
from ..config.settings import REFERENCES, ControllerSettings, LoopSettings
from ..sim.loop import Recorder, RunConfig, LoopResult, run
from ..model.trace import History, Trace, Window
import time

FIGURE_WINDOW = 1.0
"""Steady-state window of the closed-loop figures: the last second of a run [s]."""
def reference(params: Params, loop: LoopSettings) -> tuple[ConstantSpeed | SmoothStart | SpeedProfile, float]:
    """The speed reference of a closed-loop run and the crank speed it starts from [rad/s]: the
    design speed (constant reference), rest (smooth start) or the duty's first speed."""
    w = params.design_speed
    if loop.reference == "duty":
        times, speeds = zip(*loop.duty)
        return SpeedProfile(times, speeds), speeds[0]
    if loop.reference == "constant":
        return ConstantSpeed(w), w
    return SmoothStart(w, loop.ramp_time), 0.0


def build_controller(params: Params, physics_dt: float, c: Any, loop: LoopSettings) -> Any:
    """The controller for this mechanism, reference and physics timestep (rate checked): the
    bank of one, in Python floats (build_bank)."""
    check_rate(c.rate_hz, physics_dt)
    return build_bank([params], [c], [loop], floats=True)


def build_bank(params: Sequence[Params], settings: Sequence[Any], loops: Sequence[LoopSettings],
               floats: bool = False) -> Any:
    """The controllers of N mechanisms as one bank, built by their registered type's builder
    (config.controllers: the settings' type; the paper's controller: build_controllers)."""
    return controller_type(settings[0]).builder()(params, settings, loops, floats)


def build_controllers(params: Sequence[Params], settings: Sequence[ControllerSettings],
                      loops: Sequence[LoopSettings], floats: bool = False) -> VelocityControllerBank:
    """The controllers of N mechanisms as one bank (eq. 29, 33-34), variant k with its own
    reference, design (T_P, T_R), mode, encoder, noise, torque limit and initial estimate, and
    its own mechanism's inertia Delta(phi) and residual torque. `floats` (one variant): numbers
    in and out, analytic's closed forms on numbers (the single run); otherwise (N,) arrays and
    YokeModel's vectorised forms of the same closed forms (a sweep; bit for bit the same)."""
    refs, dphi0 = zip(*(reference(p, lp) for p, lp in zip(params, loops)))
    if floats:
        p = params[0]
        ref, inertia = refs[0], (lambda phi: float(analytic.inertia(p, phi)))
        residual = lambda phi, dphi: float(analytic.residual_torque(p, phi, dphi))  # noqa: E731
    else:
        model = YokeModel.from_params(params)
        ref, inertia, residual = SpeedReferences.of(refs), model.inertia, model.residual
    c = list(settings)
    return VelocityControllerBank(
        make_designs([x.T_P for x in c], [x.T_R for x in c]), ref, mode=[x.mode for x in c],
        rate_hz=c[0].rate_hz, inertia=inertia, residual=residual,
        compensate_residual=[x.compensate_residual for x in c], encoder_counts=[x.encoder_counts for x in c],
        noise_std=[x.noise_std for x in c], torque_limit=[x.torque_limit for x in c], seed=[x.seed for x in c],
        phi0=0.0, dphi0=list(dphi0), n=len(c), floats=floats)


def t_event(loop: LoopSettings) -> float:
    """The disturbance instant [s]: friction_start, else the end of a smooth start's ramp, else 0."""
    if loop.friction_start is not None:
        return loop.friction_start
    return loop.ramp_time if loop.reference == "smooth-start" else 0.0


def run_closed_loop(params: Params, controller: ControllerSettings = ControllerSettings(),
                    loop: LoopSettings = LoopSettings(), numerics: Numerics = Numerics(),
                    recorders: tuple[Recorder, ...] = (), scenario: dict | None = None,
                    on_step=None, verdict: VerdictSettings = VerdictSettings(),
                    window_seconds: float = FIGURE_WINDOW, progress=None) -> tuple[LoopResult, dict[str, float]]:
    """Run the closed loop; return the result and its figures (computed as the run went;
    empty if it did not complete). `window_seconds` of the run's end stay at full rate in
    `result.trace` (at least the figures' window)."""
    if loop.reference not in REFERENCES:
        raise ValueError(f"reference = {loop.reference!r} is not allowed: must be one of {', '.join(REFERENCES)}")
    if loop.plant == "ideal":
        return run_ideal(params, controller, loop, numerics, recorders, scenario, verdict)
    plant = Plant(params, numerics)
    ctrl = build_controller(params, numerics.timestep, controller, loop)
    dphi0 = reference(params, loop)[1]
    config = RunConfig(duration=loop.duration, dphi0=dphi0, friction_start=loop.friction_start,
                       record_rate_hz=loop.record_rate_hz, window_seconds=max(window_seconds, FIGURE_WINDOW))
    dt = numerics.timestep
    stream = ClosedLoopFigures(int(round(loop.duration / dt)), dt, t_event(loop), FIGURE_WINDOW, verdict.band,
                               DriveFigures(params, 0, dt, plant.spring_arms), verdict.hold)
    friction_on = loop.friction_start is not None

    def judge(complete: bool, reason: str | None) -> str:
        figures = stream.result(friction_on) if complete else {}
        return closed_loop_verdict(figures, verdict, complete, reason, params.design_speed)

    result = run(plant, config, controller=ctrl, recorders=recorders, scenario=scenario, on_step=on_step,
                 figures=(stream,), judge=judge, progress=progress)
    figures = stream.result(friction_on) if result.complete else {}
    return result, figures


def run_ideal(params: Params, controller: ControllerSettings, loop: LoopSettings, numerics: Numerics,
              recorders: tuple[Recorder, ...] = (), scenario: dict | None = None,
              verdict: VerdictSettings = VerdictSettings()) -> tuple[LoopResult, dict[str, float]]:
    """The paper's own closed loop (Figures 8-9): phi'' = u + d on a unit inertia, no MuJoCo.

    d is the balanced mechanism's friction torque from eq. 21 (-0.4839 N m at the paper's
    values), acting from `friction_start`. The samples come at the controller rate, with the yoke
    and block following the crank kinematically (eq. 2) and the reaction columns left NaN; they
    go through the same figures as a MuJoCo run.
    """
    if loop.reference != "constant":
        raise ValueError("the ideal plant runs the paper's constant-speed reference only")

    F01, F21 = analytic.balanced_reactions(params)
    d = -float(sum(analytic.bearing_friction(params, F01, F21)))
    t_dist = loop.friction_start if loop.friction_start is not None else math.inf
    t0 = time.perf_counter()
    ideal = simulate_paper(make_design(controller.T_P, controller.T_R), t_end=loop.duration, d=d,
                           t_disturbance=t_dist, omega=params.design_speed, rate_hz=controller.rate_hz,
                           mode=controller.mode, encoder_counts=controller.encoder_counts,
                           noise_std=controller.noise_std, torque_limit=controller.torque_limit,
                           seed=controller.seed)
    n = len(ideal.t)
    trace = Trace(n)
    trace.n = n
    b, l = trace.buffers, params.crank_length
    for name in ("t", "phi", "dphi", "tau", "phi_hat", "dphi_hat", "d_hat", "D_hat", "phi_ref", "dphi_ref", "u"):
        b[name][:] = getattr(ideal, name)
    b["ddphi"][:] = ideal.tau + ideal.d
    b["fric_total"][:] = ideal.d
    b["s"][:], b["block_x"][:] = l * np.sin(ideal.phi), l * np.cos(ideal.phi)
    b["ds"][:] = l * np.cos(ideal.phi) * ideal.dphi
    b["spring_length"][:] = np.nan
    stream = ClosedLoopFigures(n, 1.0 / controller.rate_hz, t_event(loop), FIGURE_WINDOW, verdict.band, hold=verdict.hold)
    stream.update(trace.columns(), 0)
    window, history = Window(n), History()
    window.append(trace.buffers, n)
    history.append(trace.buffers, n)
    figures = stream.result(loop.friction_start is not None)
    result = LoopResult(window, history, n, True, None, time.perf_counter() - t0, t_end=float(ideal.t[-1]),
                       verdict=closed_loop_verdict(figures, verdict, True, None, params.design_speed))
    rate = loop.record_rate_hz if loop.record_rate_hz is not None else controller.rate_hz
    every = max(1, int(round(controller.rate_hz / rate)))
    geometry = Plant(params, numerics).geometry()
    opened = []
    try:
        for rec in recorders:
            rec.open(mjcf_xml="", scenario=scenario or {}, geometry=geometry, has_controller=True)
            opened.append(rec)
            rec.write(trace.columns(0, None, every))
    finally:
        for rec in opened:
            rec.close(complete=True, verdict=result.verdict)
    figures["u_final"] = float(ideal.u[-1])
    figures["d_hat_final"] = float(ideal.d_hat[-1])
    figures["disturbance"] = d
    return result, figures
