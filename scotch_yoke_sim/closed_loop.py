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
from dataclasses import asdict, dataclass

import numpy as np

from .controllers import (ConstantSpeed, SmoothStart, VelocityController, check_rate, make_design,
                         simulate_paper, speed_loop_metrics)
from .controllers.metrics import settling_time

from . import analytic
from .params import Params
from .plant import Numerics, Plant
from .run import DEFAULT_RECORD_RATE_HZ, Recorder, RunConfig, RunResult, run
from .trace import Trace, in_plane

REFERENCES = ("constant", "smooth-start")
PLANTS = ("mujoco", "ideal")


@dataclass(frozen=True)
class ControllerSettings:
    """The controller's settings; see controllers.velocity for their meaning (SI units)."""

    mode: str = "torque-observer"
    T_P: float = 0.1
    T_R: float = 0.1
    rate_hz: float = 1000.0
    compensate_residual: bool = False
    encoder_counts: int | None = None
    noise_std: float = 0.0
    torque_limit: float | None = None
    seed: int = 0


@dataclass(frozen=True)
class LoopSettings:
    """The closed-loop run: its length, disturbance and reference.

    Attributes:
        duration: simulated time [s].
        friction_start: time the bearing friction switches on [s] (the paper's disturbance
            at t = 4 s); None: never.
        reference: "constant" (phi_R = w t from phi' = w) or "smooth-start" (from rest).
        ramp_time: speed ramp of the smooth start [s].
        record_rate_hz: recorders' sample rate [Hz]; None: every physics step.
        plant: "mujoco", or "ideal" for the paper's unit-inertia double integrator
            phi'' = u + d (no MuJoCo), with d the friction torque the balanced MuJoCo plant
            would have, as a number (eq. 21).
    """

    duration: float = 20.0
    friction_start: float | None = 4.0
    reference: str = "constant"
    ramp_time: float = 2.0
    record_rate_hz: float | None = DEFAULT_RECORD_RATE_HZ
    plant: str = "mujoco"


def build_controller(params: Params, physics_dt: float, c: ControllerSettings, loop: LoopSettings) -> VelocityController:
    """The controller for this mechanism, reference and physics timestep (rate checked)."""
    check_rate(c.rate_hz, physics_dt)
    w = params.design_speed
    if loop.reference == "constant":
        reference, dphi0 = ConstantSpeed(w), w
    else:
        reference, dphi0 = SmoothStart(w, loop.ramp_time), 0.0
    return VelocityController(
        make_design(c.T_P, c.T_R), reference, mode=c.mode, rate_hz=c.rate_hz,
        inertia=lambda phi: float(analytic.inertia(params, phi)),
        residual=lambda phi, dphi: float(analytic.residual_torque(params, phi, dphi)),
        compensate_residual=c.compensate_residual, encoder_counts=c.encoder_counts,
        noise_std=c.noise_std, torque_limit=c.torque_limit, seed=c.seed, phi0=0.0, dphi0=dphi0)


def run_closed_loop(params: Params, controller: ControllerSettings = ControllerSettings(),
                    loop: LoopSettings = LoopSettings(), numerics: Numerics = Numerics(),
                    recorders: tuple[Recorder, ...] = (), scenario: dict | None = None,
                    on_step=None) -> tuple[RunResult, dict[str, float]]:
    """Run the closed loop and return the result with its figures (empty if incomplete)."""
    if loop.reference not in REFERENCES:
        raise ValueError(f"reference = {loop.reference!r} is not allowed: must be one of {', '.join(REFERENCES)}")
    if loop.plant == "ideal":
        return run_ideal(params, controller, loop, numerics, recorders, scenario)
    plant = Plant(params, numerics)
    ctrl = build_controller(params, numerics.timestep, controller, loop)
    dphi0 = params.design_speed if loop.reference == "constant" else 0.0
    config = RunConfig(duration=loop.duration, dphi0=dphi0, friction_start=loop.friction_start,
                       record_rate_hz=loop.record_rate_hz)
    result = run(plant, config, controller=ctrl, recorders=recorders, scenario=scenario, on_step=on_step)
    figures = closed_loop_figures(params, result.trace, loop) if result.complete else {}
    return result, figures


def closed_loop_figures(params: Params, trace: Trace, loop: LoopSettings, window: float = 1.0) -> dict[str, float]:
    """Speed-loop and load figures of a closed-loop run (rad/s, s, N m, N).

    The disturbance instant is `friction_start` (the start of the ramp's end for a smooth start
    without friction). Steady-state figures are means over the last `window` seconds.
    """
    t, dphi, ref = trace["t"], trace["dphi"], trace["dphi_ref"]
    if loop.friction_start is not None:
        t_event = loop.friction_start
    else:
        t_event = loop.ramp_time if loop.reference == "smooth-start" else 0.0
    m = speed_loop_metrics(t, dphi, ref, t_event, window=window)
    last = t >= t[-1] - window
    friction = trace["fric_total"][last]  # friction torque on the crank [N m], opposing rotation
    tau = trace["tau"]
    before = (t < t_event) & (t >= max(0.0, t_event - window)) if t_event > 0 else last
    out = {
        **{f"speed_{k}": float(v) for k, v in asdict(m).items()},
        "speed_settle_0.01pct": float(settling_time(t, dphi, ref, t_event, 1e-4)),
        "speed_mean_last_s": float(dphi[last].mean()),
        "speed_error_mean_last_s": float((dphi - ref)[last].mean()),
        "speed_ripple_peak_last_s": float(np.abs(dphi - ref)[last].max()),
        "speed_ripple_rms_before_event": float(np.sqrt(np.mean((dphi - ref)[before] ** 2))),
        "torque_mean_last_s": float(tau[last].mean()),
        "torque_rms_last_s": float(np.sqrt(np.mean(tau[last] ** 2))),
        "torque_peak_abs": float(np.abs(tau).max()),
        "torque_peak_abs_last_s": float(np.abs(tau[last]).max()),
        "friction_mean_last_s": float(friction.mean()),
        "D_hat_mean_last_s": float(trace["D_hat"][last].mean()),
        "d_hat_mean_last_s": float(trace["d_hat"][last].mean()),
        "u_mean_last_s": float(trace["u"][last].mean()),
        "F01_min_last_s": float(in_plane(trace["F01"][last]).min()),
        "F01_max_last_s": float(in_plane(trace["F01"][last]).max()),
        "F21_min_last_s": float(in_plane(trace["F21"][last]).min()),
        "F21_max_last_s": float(in_plane(trace["F21"][last]).max()),
        "t_event": float(t_event),
    }
    if loop.friction_start is not None and out["friction_mean_last_s"] != 0:
        # the observer's disturbance is the friction torque itself; the drive cancels it
        out["D_hat_vs_friction"] = out["D_hat_mean_last_s"] / out["friction_mean_last_s"] - 1
        out["torque_vs_friction"] = -out["torque_mean_last_s"] / out["friction_mean_last_s"] - 1
    return out


def run_ideal(params: Params, controller: ControllerSettings, loop: LoopSettings, numerics: Numerics,
              recorders: tuple[Recorder, ...] = (), scenario: dict | None = None) -> tuple[RunResult, dict[str, float]]:
    """The paper's own closed loop (Figures 8-9): phi'' = u + d on a unit inertia, no MuJoCo.

    d is the balanced mechanism's friction torque from eq. 21 (-0.4839 N m at the paper's
    values), acting from `friction_start`. The result is laid out as a Trace sampled at the
    controller rate, with the yoke and block following the crank kinematically (eq. 2) and
    the reaction columns left NaN.
    """
    if loop.reference != "constant":
        raise ValueError("the ideal plant runs the paper's constant-speed reference only")
    import time

    F01, F21 = analytic.balanced_reactions(params)
    d = -float(sum(analytic.bearing_friction(params, F01, F21)))
    t_dist = loop.friction_start if loop.friction_start is not None else math.inf
    t0 = time.perf_counter()
    ideal = simulate_paper(make_design(controller.T_P, controller.T_R), t_end=loop.duration, d=d,
                           t_disturbance=t_dist, omega=params.design_speed, rate_hz=controller.rate_hz,
                           mode=controller.mode, encoder_counts=controller.encoder_counts,
                           noise_std=controller.noise_std, torque_limit=controller.torque_limit,
                           seed=controller.seed)
    trace = Trace(len(ideal.t))
    trace.n = len(ideal.t)
    b, l = trace.buffers, params.crank_length
    for name in ("t", "phi", "dphi", "tau", "phi_hat", "dphi_hat", "d_hat", "D_hat", "phi_ref", "dphi_ref", "u"):
        b[name][:] = getattr(ideal, name)
    b["ddphi"][:] = ideal.tau + ideal.d
    b["fric_total"][:] = ideal.d
    b["s"][:], b["block_x"][:] = l * np.sin(ideal.phi), l * np.cos(ideal.phi)
    b["ds"][:] = l * np.cos(ideal.phi) * ideal.dphi
    b["spring_length"][:] = np.nan
    result = RunResult(trace, True, None, time.perf_counter() - t0)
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
            rec.close(complete=True)
    figures = closed_loop_figures(params, trace, loop)
    figures["u_final"] = float(ideal.u[-1])
    figures["d_hat_final"] = float(ideal.d_hat[-1])
    figures["disturbance"] = d
    return result, figures
