"""The run loop: plant, drive or controller, friction and sampling, with no step reaching back.

Blocks of physics steps (up to the next controller tick, or SCAN_EVERY steps at constant speed)
through the step kernel (scotch_yoke_sim.sim.kernel), the N = 1 case of a batched sweep, the same
lines of physics and control: on one MjData (backends.SingleSim) step by step, or, for a closed
loop whose only friction is the crank's bearings, on a persistent batch of one whose blocks
MuJoCo steps in one call with the friction applied by the model's plugin (scotch_yoke_sim.model.plugin).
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
(Ctrl-C included) ends the run early: `LoopResult.complete` is False and `reason` says why.
"""

from __future__ import annotations

import math
import time
import traceback
from dataclasses import dataclass
from typing import Callable, Mapping, Protocol, Sequence, cast

import numpy as np

from . import interrupts
from ..errors import RecordingError
from ..controllers import check_rate
from .backends import BatchSim, SingleSim
from .kernel import BankController, Drive, StepKernel, steps_natively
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
        window_seconds: how much of the run's end is kept at full rate in `LoopResult.trace` [s].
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
class LoopResult:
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


class Listener(Protocol):
    """Gets every chunk of one simulation's full-rate samples (trace columns), with the index of
    its first row in the run: streamed figures (scotch_yoke_sim.metrics), the run's Window and
    History, a recorder behind `Decimated`."""

    def update(self, chunk: Mapping[str, np.ndarray], start: int) -> None: ...


class ChunkLoop:
    """The one loop over the step kernel: a single run (N = 1) and a batch of N variants in
    lockstep (runner.sweep) both step through it.

    Blocks of steps (StepKernel.block: at most one controller tick, at its start; stepped
    step by step in Python at constant speed, at most `scan_every` steps) are followed by a divergence check (a diverged variant is
    parked and keeps its steps up to the last good one), then `check()` (an interruption raises
    there) and `on_step(i)` for each step of the block (tests). Every `rows` steps, and at the
    end (`flush(final=True)`), each variant's rows are decoded into trace columns and handed to
    its `listeners[k]`; with one simulation, then to `writers` (recorders), after the chunk is
    accounted for, so a writer that fails loses none of the figures. The loop's state (`base`,
    `rows`, `parked`) stays readable after an exception, for the final flush."""

    def __init__(self, kernel: StepKernel, n_steps: int, rows: int, scan_every: int,
                 listeners: Sequence[Sequence[Listener]], writers: list[Listener] | None = None,
                 check: Callable[[], None] | None = None, on_step: Callable[[int], None] | None = None,
                 progress: Callable[[int, int], None] | None = None) -> None:
        if writers and kernel.n != 1:
            raise ValueError("writers (recorders) are for a single simulation: a batch records nothing")
        self.kernel, self.n_steps, self.chunk_rows, self.scan_every = kernel, n_steps, rows, scan_every
        self.listeners, self.writers = listeners, writers if writers is not None else []
        self.check, self.on_step, self.progress = check, on_step, progress
        self.buffers = Trace(rows + 1).buffers  # row 0 unused: the kernel's raw row 0 is the step before the chunk
        self.base = 0  # run index of the chunk's first step (raw row 1)
        self.rows = 0  # steps logged in the chunk
        self.scanned = 0  # of them, checked for divergence
        self.parked = np.zeros(kernel.n, dtype=bool)
        self.errors: list[str] = []  # writers that failed in the final flush

    def run(self) -> None:
        """Step to the end, or until every simulation diverged; exceptions (an interruption, a
        failing writer) propagate with the loop's state kept."""
        kernel, n_steps, check = self.kernel, self.n_steps, self.check
        most = n_steps if kernel.controller is not None or kernel.native else self.scan_every
        i = self.base + self.rows
        while i < n_steps:
            k = kernel.block(i, self.rows + 1, self.chunk_rows, n_steps, most)
            kernel.advance(i, self.rows + 1, k)
            self.rows, i = self.rows + k, i + k
            if self._scan():
                return
            if self.on_step is not None:
                self._after_block(i - k, k)
            elif check is not None:
                check()
            if self.rows == self.chunk_rows:
                new = self.rows
                self.flush()
                if self.progress is not None:
                    self.progress(self.base, new)

    def _after_block(self, i: int, k: int) -> None:
        """`on_step(q)` and `check()` after each of the block's steps (tests); the block's steps
        after the one that raised are not kept. (Without on_step, `run` calls `check()` once.)"""
        assert self.on_step is not None
        for q in range(i, i + k):
            try:
                self.on_step(q)
                if self.check is not None:
                    self.check()
            except BaseException:
                self.rows = self.scanned = self.rows - (i + k - 1 - q)
                raise

    def _scan(self) -> bool:
        """Check the chunk's unchecked rows; newly diverged simulations are parked. True when
        every one has diverged: the chunk then ends at the last step any of them kept."""
        kernel = self.kernel
        if self.rows > self.scanned:
            kernel.scan(self.base + self.scanned, self.scanned + 1, self.rows)
            self.scanned = self.rows
        diverged = kernel.diverged
        if not (diverged[0] if kernel.n == 1 else diverged.any()):  # the common case, checked cheaply
            return False
        new = diverged & ~self.parked
        if not new.any():
            return False
        kernel.park(new)
        self.parked |= new
        if not self.parked.all():
            return False
        self.rows = self.scanned = int(kernel.kept_steps(self.base + self.rows).max()) - self.base
        return True

    def flush(self, final: bool = False) -> None:
        """Decode the chunk's rows of every simulation (each up to the steps it kept) for its
        listeners, start the next chunk, then give the rows to the writers. In the final flush
        each writer is on its own: one that fails is noted in `errors`, the others still write."""
        if final:
            self._scan()  # rows an exception left unchecked
        kernel, rows, base, buf = self.kernel, self.rows, self.base, self.buffers
        if rows == 0:
            return
        kept = kernel.kept_steps(base + rows) - base
        cols: dict[str, np.ndarray] | None = None
        for k, listeners in enumerate(self.listeners):
            r = min(rows, int(kept[k]))
            if r <= 0:  # diverged before this chunk
                continue
            kernel.decode(k, buf, r, base)
            cols = {name: arr[1:r + 1] for name, arr in buf.items()}
            for listener in listeners:
                listener.update(cols, base)
        kernel.end_chunk(rows)  # the chunk is accounted for before any writer can fail
        self.base, self.rows, self.scanned = base + rows, 0, 0
        if cols is None:  # every simulation diverged before this chunk: nothing to write
            return
        for writer in self.writers:
            if not final:
                writer.update(cols, base)  # a failure ends the run
                continue
            try:
                writer.update(cols, base)
            except Exception as exc:
                self.errors.append(f"recording failed: {type(exc).__name__}: {exc}")


class Decimated:
    """A recorder as a listener of the loop: every `every`-th sample of the run (the grid kept
    across chunks: run rows 0, every, 2 every, ...)."""

    def __init__(self, recorder: Recorder, every: int) -> None:
        self.recorder, self.every = recorder, every

    def update(self, chunk: Mapping[str, np.ndarray], start: int) -> None:
        first = (-start) % self.every
        if first < len(chunk["t"]):
            self.recorder.write({name: arr[first::self.every] for name, arr in chunk.items()})


def run(plant: Plant, config: RunConfig, controller: Controller | None = None,
        recorders: Sequence[Recorder] = (), scenario: dict | None = None,
        on_step: Callable[[int], None] | None = None, figures: Sequence[Listener] = (),
        judge: Callable[[bool, str | None], str] | None = None,
        progress: Callable[[float, float], None] | None = None, native: bool | None = None) -> LoopResult:
    """Simulate `config.duration` seconds; stream the samples to figures and recorders.

    With `controller` None the crank follows phi0 + speed t exactly (prescribed motion);
    otherwise the controller's torque drives it. `on_step(i)` is called after step i (tests use
    it to interrupt a run midway). The samples go through the one loop (ChunkLoop) in chunks of
    `chunk_seconds` to `figures`, the window, the history and (decimated) the recorders, so
    memory does not grow with the duration. `judge(complete, reason)` gives the run's verdict
    once the figures are final; the recorders get it when they are closed. `progress(t,
    duration)` is called after every chunk with the simulated time reached [s] (for progress
    bars). `native`: None (or True): step blocks inside MuJoCo with the compiled friction where
    it can (kernel.steps_natively); False: step by step in Python, the same physics bit for bit.
    """
    t_wall = time.perf_counter()
    kernel, n_steps, every, flush_every = _kernel(plant, config, controller, native)
    dt = plant.model.opt.timestep
    window = Window(min(n_steps, int(math.ceil(config.window_seconds / dt)) + 1))
    history = History()
    writers: list[Listener] = []
    loop = ChunkLoop(kernel, n_steps, flush_every, SCAN_EVERY, [[window, history, *figures]], writers,
                     check=interrupts.check, on_step=on_step,  # a signal held by interrupts.deferred_interrupts()
                     progress=None if progress is None else (lambda done, _: progress(done * dt, config.duration)))
    opened: list[Recorder] = []
    complete, reason, interrupted = False, None, None
    try:
        for rec in recorders:
            rec.open(mjcf_xml=plant.xml, scenario=scenario or {}, geometry=plant.geometry(),
                     has_controller=controller is not None)
            opened.append(rec)
            writers.append(Decimated(rec, every))
        loop.run()
        complete = not kernel.diverged[0]
        reason = None if complete else f"diverged: {kernel.why[0]}"
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM / SIGHUP as interrupts.Interrupted
        reason, interrupted = f"{interrupts.describe(exc)} at t = {(loop.base + loop.rows) * dt:.4f} s", exc
    except RecordingError as exc:  # a full disk, a folder made read-only: its message says it all
        reason = f"recording failed at t = {(loop.base + loop.rows) * dt:.4f} s: {exc}"
    except Exception as exc:  # a controller or recorder fault ends the run, recorded as such
        reason = f"{type(exc).__name__} at t = {(loop.base + loop.rows) * dt:.4f} s: {exc}\n{traceback.format_exc()}"
    loop.flush(final=True)  # the last rows reach the window, the figures and every recorder that still works
    if loop.errors:
        complete, reason = False, reason or loop.errors[0]
    verdict = _judge(judge, complete, reason)
    for rec in opened:  # every recorder is closed, whatever the others do
        try:
            rec.close(complete=complete, reason=reason, verdict=verdict)
        except Exception as exc:
            complete, reason = False, reason or f"recording failed: {type(exc).__name__}: {exc}"
            verdict = _judge(judge, complete, reason)
    return LoopResult(window, history, loop.base, complete, reason, time.perf_counter() - t_wall, plant.xml,
                     interrupted, loop.base * dt, verdict)


def _kernel(plant: Plant, config: RunConfig, controller: Controller | None,
            native: bool | None) -> tuple[StepKernel, int, int, int]:
    """The run's step kernel over its plant (started), its steps, the recorders' decimation and
    the chunk length in steps."""
    if (controller is None) == (config.speed is None):
        raise RunConfigError("give either a constant speed (prescribed motion) or a controller, not both")
    dt = plant.model.opt.timestep
    n_steps = int(round(config.duration / dt))
    every = 1 if config.record_rate_hz is None else record_every(config.record_rate_hz, dt)
    flush_every = every * max(1, int(round(config.chunk_seconds / (every * dt))))
    steps_per_control = 1 if controller is None else check_rate(1.0 / controller.period, dt)
    dphi0 = config.dphi0 if config.dphi0 is not None else (config.speed or 0.0)
    plant.start(config.phi0, dphi0, config.speed if controller is None else None)
    one = lambda x: np.array([x], dtype=float)  # noqa: E731  (the kernel's variant axis, N = 1)
    drive = Drive(speed=one(config.speed) if controller is None else None, phi0=one(config.phi0),
                  friction_start=one(math.inf if config.friction_start is None else config.friction_start),
                  max_speed=one(config.max_speed))
    if native is None or native:
        native = steps_natively([plant])  # a batch of one: MuJoCo steps each block
    sims = BatchSim([plant], nthread=1, persistent=True) if native else SingleSim(plant)
    bank = cast("BankController | None", controller)  # one controller: the bank of one (floats)
    return StepKernel(sims, [plant], drive, flush_every, bank, steps_per_control, native), n_steps, every, flush_every


def _judge(judge: Callable[[bool, str | None], str] | None, complete: bool, reason: str | None) -> str | None:
    return None if judge is None else judge(complete, reason)
