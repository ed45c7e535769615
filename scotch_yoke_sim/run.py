"""The run loop: plant, drive or controller, friction and sampling, with no step reaching back.

One physics step per iteration:
  1. the input for this step: the prescribed crank angle phi_R(t) (constant-speed runs), or the
     controller's torque, updated at the controller's own rate and held in between;
  2. the dry-friction levels from the reactions measured in the previous step (eq. 20);
  3. record the start-of-step state, step, then record the step's forces (MuJoCo reports the
     forces of a step after it, for the state at its start).
Every sample lands in a preallocated `Trace` at full rate; recorders get decimated chunks as
the run goes, so an interrupted or diverging run still leaves what it did on disk. Any exception
(Ctrl-C included) ends the run early: `RunResult.complete` is False and `reason` says why.
"""

from __future__ import annotations

import math
import traceback
from dataclasses import dataclass
from typing import Callable, Protocol, Sequence

import mujoco
import numpy as np

from . import signals
from .friction import Friction, signed
from .plant import Plant
from .trace import Trace


DEFAULT_RECORD_RATE_HZ = 200.0
"""Recorders' default sample rate [Hz]: 40 samples a crank turn at the design speed (5 rev/s),
20 per period of the sin(2 phi) torque (peaks within 1.2 %). A 20 s closed-loop run takes
about 4.5 MB (MCAP + RRD); every step (10 kHz) would take about 200 MB."""

ESTIMATES = ("phi_ref", "dphi_ref", "phi_hat", "dphi_hat", "d_hat", "D_hat", "u")
"""Controller signals recorded at every update and held between updates."""
_BADQACC = mujoco.mjtWarning.mjWARN_BADQACC


class Recorder(Protocol):
    """Receives the run's samples (see scotch_yoke_sim.recording). `close` is always called,
    also after an exception, and must be idempotent."""

    def open(self, *, mjcf_xml: str, scenario: dict, geometry: dict, has_controller: bool) -> None: ...
    def write(self, chunk: dict[str, np.ndarray]) -> None: ...
    def close(self, *, complete: bool, reason: str | None = None) -> None: ...


class Controller(Protocol):
    """A discrete-time crank controller (see controllers.velocity.VelocityController)."""

    period: float
    estimates: dict[str, float]

    def update(self, t: float, phi_measured: float) -> float: ...


class Diverged(RuntimeError):
    """The simulation left the physically meaningful range (non-finite or runaway state)."""


class RunConfigError(ValueError):
    """A run setting is out of range."""


@dataclass(frozen=True)
class RunConfig:
    """How to run.

    Attributes:
        duration: simulated time [s].
        speed: constant crank speed [rad/s] of the prescribed motion; None with a controller.
        phi0, dphi0: initial crank angle [rad] and speed [rad/s]; dphi0 None: `speed` (or 0).
        friction_start: time [s] from which bearing (and prismatic) friction acts; None: never.
        record_rate_hz: rate of the samples handed to recorders [Hz]; None: every step.
        chunk_seconds: simulated time between recorder writes [s].
        max_speed: |crank speed| [rad/s] beyond which the run is declared diverged.
    """

    duration: float
    speed: float | None = None
    phi0: float = 0.0
    dphi0: float | None = None
    friction_start: float | None = None
    record_rate_hz: float | None = DEFAULT_RECORD_RATE_HZ
    chunk_seconds: float = 0.5
    max_speed: float = 1e3

    def __post_init__(self) -> None:
        checks = [
            ("duration", self.duration, self.duration > 0, "> 0 s"),
            ("chunk_seconds", self.chunk_seconds, self.chunk_seconds > 0, "> 0 s"),
            ("max_speed", self.max_speed, self.max_speed > 0, "> 0 rad/s"),
        ]
        if self.record_rate_hz is not None:
            checks.append(("record_rate_hz", self.record_rate_hz, self.record_rate_hz > 0, "> 0 Hz or omitted"))
        if self.friction_start is not None:
            checks.append(("friction_start", self.friction_start, self.friction_start >= 0, ">= 0 s or omitted"))
        for name, value, ok, allowed in checks:
            if not (isinstance(value, (int, float)) and math.isfinite(value) and ok):
                raise RunConfigError(f"{name} = {value!r} is not allowed: must be {allowed}")


@dataclass
class RunResult:
    """A run's full-rate samples and how it ended."""

    trace: Trace
    complete: bool
    reason: str | None = None
    wall_seconds: float = 0.0
    mjcf_xml: str = ""  # the compiled model the run used ("" for the ideal plant)
    interrupted: KeyboardInterrupt | None = None  # Ctrl-C, SIGTERM, SIGHUP: callers write the files, then raise it


def run(plant: Plant, config: RunConfig, controller: Controller | None = None,
        recorders: Sequence[Recorder] = (), scenario: dict | None = None,
        on_step: Callable[[int], None] | None = None) -> RunResult:
    """Simulate `config.duration` seconds and return the samples.

    With `controller` None the crank follows phi0 + speed t exactly (prescribed motion);
    otherwise the controller's torque drives it. `on_step(i)` is called after step i (tests use
    it to interrupt a run midway). Trace columns are filled from MuJoCo's raw outputs at every
    recorder chunk and at the end, in vectorised form.
    """
    import time

    if (controller is None) == (config.speed is None):
        raise RunConfigError("give either a constant speed (prescribed motion) or a controller, not both")
    dt = plant.model.opt.timestep
    n_steps = int(round(config.duration / dt))
    trace = Trace(n_steps)
    buf = trace.buffers
    every = 1 if config.record_rate_hz is None else record_every(config.record_rate_hz, dt)
    flush_every = every * max(1, int(round(config.chunk_seconds / (every * dt))))
    steps_per_control = 1
    if controller is not None:
        from .controllers import check_rate

        steps_per_control = check_rate(1.0 / controller.period, dt)

    dphi0 = config.dphi0 if config.dphi0 is not None else (config.speed or 0.0)
    plant.set_state(config.phi0, dphi0)
    plant.prescribe(config.phi0 if controller is None else None, config.speed or 0.0)
    plant.set_dry_friction(0.0)
    mujoco.mj_forward(plant.model, plant.data)
    plant.check_constraint_rows()
    friction = Friction(plant.params)
    raw = plant.raw_log(n_steps)
    seed = plant.raw_log(1)  # reactions at t = 0 set the first step's friction levels
    plant.log_before(seed, 0)
    plant.log_after(seed, 0)
    n_updates = -(-n_steps // steps_per_control)
    estimates = np.full((n_updates, len(ESTIMATES)), np.nan)

    has_controller = controller is not None
    geometry = plant.geometry()
    opened: list[Recorder] = []
    complete, reason, interrupted = False, None, None
    decoded = 0  # rows turned into trace columns
    written = [0] * len(recorders)  # rows handed to each recorder
    t_wall = time.perf_counter()

    def decode(start: int, stop: int) -> None:
        if stop <= start:
            return
        plant.decode(raw, buf, start, stop)
        if has_controller:
            rows = np.arange(start, stop) // steps_per_control
            for j, name in enumerate(ESTIMATES):
                buf[name][start:stop] = estimates[rows, j]

    try:
        for rec in recorders:
            rec.open(mjcf_xml=plant.xml, scenario=scenario or {}, geometry=geometry, has_controller=has_controller)
            opened.append(rec)
        d = plant.data
        friction_on = False
        for i in range(n_steps):
            t = d.time
            if controller is None:
                plant.prescribe(config.phi0 + config.speed * t, config.speed)
            friction_on = friction_on or (config.friction_start is not None and t >= config.friction_start - 0.5 * dt)
            if friction_on:
                lv = friction.levels(*plant.reaction_magnitudes(raw if i else seed, i - 1 if i else 0))
                plant.set_dry_friction(lv.O + lv.A, lv.slot, lv.rail)
                dphi = float(d.qvel[plant.dof_O])
                buf["fric_O"][i] = signed(lv.O, dphi)
                buf["fric_A"][i] = signed(lv.A, dphi)
                buf["fric_slot"][i] = signed(lv.slot, float(d.qvel[plant.dof_slot]))
                buf["fric_rail"][i] = signed(lv.rail, float(d.qvel[plant.dof_rail]))
            else:
                buf["fric_O"][i] = buf["fric_A"][i] = buf["fric_slot"][i] = buf["fric_rail"][i] = 0.0
            plant.log_before(raw, i)
            phi_measured = plant.sense()  # mj_step1: the crank_angle sensor at time t
            if controller is not None and i % steps_per_control == 0:
                plant.set_motor_torque(float(controller.update(t, phi_measured)))
                est = controller.estimates
                estimates[i // steps_per_control] = [est[name] for name in ESTIMATES]
            plant.finish()  # mj_step2
            plant.log_after(raw, i)
            _check_divergence(plant, config, t)  # a diverged step is not kept
            trace.n = i + 1
            if on_step is not None:
                on_step(i)
            signals.check()  # a signal held by the caller's signals.deferred_interrupts() ends the run here
            if trace.n - decoded >= flush_every:
                decode(decoded, trace.n)
                decoded = trace.n
                for k, rec in enumerate(opened):
                    _write(rec, trace, written[k], decoded, every)
                    written[k] = decoded
        complete = True
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM / SIGHUP as signals.Interrupted
        reason, interrupted = f"{signals.describe(exc)} at t = {trace.n * dt:.4f} s", exc
    except Diverged as exc:
        reason = f"diverged: {exc}"
    except Exception as exc:  # a controller or recorder fault ends the run, recorded as such
        reason = f"{type(exc).__name__} at t = {trace.n * dt:.4f} s: {exc}\n{traceback.format_exc()}"
    decode(decoded, trace.n)
    for k, rec in enumerate(opened):  # every recorder gets its last rows and is closed, whatever the others do
        try:
            _write(rec, trace, written[k], trace.n, every)
        except Exception as exc:
            complete, reason = False, reason or f"recording failed: {type(exc).__name__}: {exc}"
        try:
            rec.close(complete=complete, reason=reason)
        except Exception as exc:
            complete, reason = False, reason or f"recording failed: {type(exc).__name__}: {exc}"
    return RunResult(trace, complete, reason, time.perf_counter() - t_wall, plant.xml, interrupted)


def record_every(rate_hz: float, dt: float) -> int:
    """Physics steps between recorded samples; the rate must divide the physics rate 1/dt."""
    ratio = 1.0 / (rate_hz * dt)
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * ratio:
        raise RunConfigError(f"record_rate_hz = {rate_hz!r} is not allowed: must divide the physics rate "
                             f"{1 / dt:g} Hz into a whole number of steps (e.g. {1 / (dt * max(1, n)):g} Hz)")
    return int(n)


def _write(recorder: Recorder, trace: Trace, start: int, stop: int, every: int) -> None:
    first = start + (-start) % every  # keep the decimation grid global across chunks
    chunk = trace.columns(first, stop, every)
    if len(chunk["t"]):
        recorder.write(chunk)


def _check_divergence(plant: Plant, config: RunConfig, t: float) -> None:
    d = plant.data
    bad_qacc = d.warning[_BADQACC].number > 0
    speed = float(d.qvel[plant.dof_O])
    if bad_qacc or not abs(speed) <= config.max_speed:  # also catches NaN
        raise Diverged(f"at t = {t:.4f} s the crank speed is {speed:.4g} rad/s"
                       f"{' (MuJoCo reported a bad acceleration and reset the state)' if bad_qacc else ''}")
