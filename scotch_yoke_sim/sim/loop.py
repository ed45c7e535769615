"""The run loop: plant, drive or controller, friction and sampling, with no step reaching back.

Blocks of physics steps (up to the next controller tick, or SCAN_EVERY steps at constant speed)
through the step kernel (scotch_yoke_sim.sim.kernel), the N = 1 case of a batched sweep, the same
lines of physics and control: on one MjData (backends.SingleSim) step by step, or, for a closed
loop whose only friction is the crank's bearings, on a persistent batch of one whose blocks
MuJoCo steps in one call with the friction applied by the compiled callback (scotch_yoke_sim.sim.native).
Per step:
  1. the input for this step: the prescribed crank angle phi_R(t) (constant-speed runs), or the
     controller's torque, updated at the controller's own rate and held in between;
  2. the dry-friction levels from the reactions measured in the previous step (eq. 20);
  3. record the start-of-step state, step, then record the step's forces (MuJoCo reports the
     forces of a step after it, for the state at its start).
Samples are logged into a preallocated chunk buffer (`chunk_seconds` long); every full chunk
is decoded and streamed to the run's figures (computed as it goes), a full-rate window of the
run's end, a coarsening history for plots and, decimated, the recorders. Memory therefore
stays the same whatever the duration, and an interrupted or diverging run still leaves what it
did on disk. Any exception
(Ctrl-C included) ends the run early: `RunResult.complete` is False and `reason` says why.
"""

from __future__ import annotations

import math
import traceback
from dataclasses import dataclass
from typing import Callable, Mapping, Protocol, Sequence

import numpy as np

from . import interrupts as signals
from ..errors import RecordingError
from .backends import BatchSim, SingleSim
from .kernel import Drive, StepKernel, steps_natively
from ..model.plant import Plant
from ..model.trace import History, Trace, Window
from ..config.settings import DEFAULT_RECORD_RATE_HZ, RunConfigError, record_every


SCAN_EVERY = 10
"""Steps between divergence checks of a constant-speed run (a closed loop checks before every
controller update, so no update sees a diverged state): the run loop's blocks."""


class Recorder(Protocol):
    """Receives the run's samples (see scotch_yoke_sim.recording). `close` is always called,
    also after an exception, and must be idempotent."""

    def open(self, *, mjcf_xml: str, scenario: dict, geometry: dict, has_controller: bool) -> None: ...
    def write(self, chunk: dict[str, np.ndarray]) -> None: ...
    def close(self, *, complete: bool, reason: str | None = None, verdict: str | None = None) -> None: ...


class Controller(Protocol):
    """A discrete-time crank controller (see controllers.velocity.VelocityController)."""

    period: float
    estimates: dict[str, float]

    def update(self, t: float, phi_measured: float) -> float: ...


class Diverged(RuntimeError):
    """The simulation left the physically meaningful range (non-finite or runaway state)."""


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
        window_seconds: how much of the run's end is kept at full rate in `RunResult.trace` [s].
    """

    duration: float
    speed: float | None = None
    phi0: float = 0.0
    dphi0: float | None = None
    friction_start: float | None = None
    record_rate_hz: float | None = DEFAULT_RECORD_RATE_HZ
    chunk_seconds: float = 0.5
    max_speed: float = 1e3
    window_seconds: float = 1.0

    def __post_init__(self) -> None:
        checks = [
            ("duration", self.duration, self.duration > 0, "> 0 s"),
            ("chunk_seconds", self.chunk_seconds, self.chunk_seconds > 0, "> 0 s"),
            ("max_speed", self.max_speed, self.max_speed > 0, "> 0 rad/s"),
            ("window_seconds", self.window_seconds, self.window_seconds > 0, "> 0 s"),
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
    """How a run ended, with its samples in bounded memory.

    `trace` is the last `RunConfig.window_seconds` at full rate (a `Window`), `history` the whole
    run at a coarser, evenly spaced rate (for plots), `steps` the physics steps completed."""

    trace: Window
    history: History
    steps: int
    complete: bool
    reason: str | None = None
    wall_seconds: float = 0.0
    mjcf_xml: str = ""  # the compiled model the run used ("" for the ideal plant)
    interrupted: KeyboardInterrupt | None = None  # Ctrl-C, SIGTERM, SIGHUP: callers write the files, then raise it
    t_end: float = 0.0  # simulated time reached [s]
    verdict: str | None = None  # what the run's figures say (scotch_yoke_sim.metrics.verdict)


class Figures(Protocol):
    """Figures computed as the run goes (see scotch_yoke_sim.metrics): `update` gets every
    chunk of full-rate samples with the index of its first row in the run."""

    def update(self, chunk: Mapping[str, np.ndarray], start: int) -> None: ...


def run(plant: Plant, config: RunConfig, controller: Controller | None = None,
        recorders: Sequence[Recorder] = (), scenario: dict | None = None,
        on_step: Callable[[int], None] | None = None, figures: Sequence[Figures] = (),
        judge: Callable[[bool, str | None], str] | None = None,
        progress: Callable[[float, float], None] | None = None, native: bool | None = None) -> RunResult:
    """Simulate `config.duration` seconds; stream the samples to figures and recorders.

    With `controller` None the crank follows phi0 + speed t exactly (prescribed motion);
    otherwise the controller's torque drives it. `on_step(i)` is called after step i (tests use
    it to interrupt a run midway). MuJoCo's raw outputs are logged per step into a chunk buffer
    of `chunk_seconds`; each full chunk is decoded into trace columns in vectorised form and
    handed to `figures`, the window, the history and (decimated) the recorders, so memory does
    not grow with the duration. `judge(complete, reason)` gives the run's verdict once the
    figures are final; the recorders get it when they are closed. `progress(t, duration)` is
    called after every chunk with the simulated time reached [s] (for progress bars). `native`:
    None (or True): step blocks inside MuJoCo with the compiled friction where it can
    (kernel.steps_natively); False: step by step in Python, the same physics bit for bit.
    """
    import time

    if (controller is None) == (config.speed is None):
        raise RunConfigError("give either a constant speed (prescribed motion) or a controller, not both")
    dt = plant.model.opt.timestep
    n_steps = int(round(config.duration / dt))
    every = 1 if config.record_rate_hz is None else record_every(config.record_rate_hz, dt)
    flush_every = every * max(1, int(round(config.chunk_seconds / (every * dt))))
    steps_per_control = 1
    if controller is not None:
        from ..controllers import check_rate

        steps_per_control = check_rate(1.0 / controller.period, dt)

    window = Window(min(n_steps, int(math.ceil(config.window_seconds / dt)) + 1))
    history = History()
    chunk = Trace(flush_every + 1)  # row 0 unused: the kernel's raw row 0 is the step before the chunk
    buf = chunk.buffers

    dphi0 = config.dphi0 if config.dphi0 is not None else (config.speed or 0.0)
    plant.start(config.phi0, dphi0, config.speed if controller is None else None)
    one = lambda x: np.array([x], dtype=float)  # noqa: E731  (the kernel's variant axis, N = 1)
    drive = Drive(speed=one(config.speed) if controller is None else None, phi0=one(config.phi0),
                  friction_start=one(math.inf if config.friction_start is None else config.friction_start),
                  max_speed=one(config.max_speed))
    if native is None or native:
        native = steps_natively([plant], controller is not None)  # a batch of one: MuJoCo steps each block
    sims = BatchSim([plant], nthread=1, persistent=True) if native else SingleSim(plant)
    kernel = StepKernel(sims, [plant], drive, flush_every, controller, steps_per_control, native)

    has_controller = controller is not None
    geometry = plant.geometry()
    opened: list[Recorder] = []
    complete, reason, interrupted = False, None, None
    base = 0  # run index of the chunk's first step (raw row 1)
    rows = 0  # steps logged in the chunk
    scanned = 0  # of them, checked for divergence
    t_wall = time.perf_counter()

    def scan() -> str | None:
        """Check the chunk's unchecked rows for divergence; a diverged step and the ones after
        it are dropped from the chunk. Returns why, or None."""
        nonlocal rows, scanned
        if rows > scanned:
            kernel.scan(base + scanned, scanned + 1, rows)
            scanned = rows
        if not kernel.diverged[0]:
            return None
        rows = scanned = int(kernel.kept_steps(base + rows)[0]) - base
        return kernel.why[0]

    def flush(final: bool = False) -> None:
        nonlocal base, rows, scanned, complete, reason
        scan()
        if rows == 0:
            return
        kernel.decode(0, buf, rows, base)
        cols = {name: arr[1:rows + 1] for name, arr in buf.items()}
        window.append(cols, rows)
        history.append(cols, rows)
        for f in figures:
            f.update(cols, base)
        first = (-base) % every  # keep the decimation grid global across chunks
        part = {name: arr[first::every] for name, arr in cols.items()} if first < rows else None
        kernel.end_chunk(rows)  # the chunk is accounted for before any recorder can fail
        base, rows, scanned = base + rows, 0, 0
        for rec in opened if part is not None else ():
            if not final:
                rec.write(part)  # a failure ends the run (caught below)
                continue
            try:  # the last rows: each recorder on its own, so one failure does not starve the others
                rec.write(part)
            except Exception as exc:
                complete, reason = False, reason or f"recording failed: {type(exc).__name__}: {exc}"

    try:
        for rec in recorders:
            rec.open(mjcf_xml=plant.xml, scenario=scenario or {}, geometry=geometry, has_controller=has_controller)
            opened.append(rec)
        advance, check, i = kernel.advance, signals.check, 0
        while i < n_steps:  # blocks that end before each controller tick (or scan) and at the chunk's end
            k = kernel.block(i, rows + 1, flush_every, n_steps, n_steps if has_controller else SCAN_EVERY)
            advance(i, rows + 1, k)
            rows, i = rows + k, i + k
            if (why := scan()) is not None:
                raise Diverged(why)
            if on_step is None:
                check()  # a signal held by the caller's signals.deferred_interrupts() ends the run here
            else:  # (tests): on_step and the check after each step; the run ends after the step that raised
                for q in range(i - k, i):
                    try:
                        on_step(q)
                        check()
                    except BaseException:  # the block's later steps are not kept
                        rows = scanned = rows - (i - 1 - q)
                        raise
            if rows == flush_every:
                flush()
                if progress is not None:
                    progress(base * dt, config.duration)
        if (why := scan()) is not None:
            raise Diverged(why)
        complete = True
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM / SIGHUP as signals.Interrupted
        reason, interrupted = f"{signals.describe(exc)} at t = {(base + rows) * dt:.4f} s", exc
    except Diverged as exc:
        reason = f"diverged: {exc}"
    except RecordingError as exc:  # a full disk, a folder made read-only: its message says it all
        reason = f"recording failed at t = {(base + rows) * dt:.4f} s: {exc}"
    except Exception as exc:  # a controller or recorder fault ends the run, recorded as such
        reason = f"{type(exc).__name__} at t = {(base + rows) * dt:.4f} s: {exc}\n{traceback.format_exc()}"
    flush(final=True)  # the last rows reach the window, the figures and every recorder that still works
    verdict = _judge(judge, complete, reason)
    for rec in opened:  # every recorder is closed, whatever the others do
        try:
            rec.close(complete=complete, reason=reason, verdict=verdict)
        except Exception as exc:
            complete, reason = False, reason or f"recording failed: {type(exc).__name__}: {exc}"
            verdict = _judge(judge, complete, reason)
    return RunResult(window, history, base, complete, reason, time.perf_counter() - t_wall, plant.xml,
                     interrupted, base * dt, verdict)


def _judge(judge: Callable[[bool, str | None], str] | None, complete: bool, reason: str | None) -> str | None:
    return None if judge is None else judge(complete, reason)
