"""The batched sweep runner: many variants of one sweep stepped together on mujoco.batch.Batch.

`run_batch(variants)` turns every variant into simulations (a closed-loop variant is one, a
constant-speed variant one per case: variant x case), groups the simulations that can step in
lockstep (same kind, timestep, number of steps, chunk length and controller rate; other groups
are batches of their own, a group of more than `max_batch` several), and runs each batch as one
BatchSim through the one StepKernel the single run defines (with a VelocityControllerBank for
closed loop). As run.py does, the raw
rows are decoded every chunk (`chunk_seconds`, 0.5 s by default, on the single run's grid) and
streamed to each simulation's own figures (ClosedLoopFigures, CycleFigures): memory does not
grow with the duration. A diverging simulation is marked diverged with its reason and time, is
parked (its speed and torque zeroed, its samples no longer used) and the others go on. The
result is one tables.Row per variant: name, varied values, verdict, complete, reason, figures
(a constant-speed variant's as "<case>.<figure>", with "reduction.<name>" when all four cases
completed). Closed-loop variants on the ideal plant (no MuJoCo) run one by one.
"""

from __future__ import annotations

import ctypes
import functools
import gc
import math
import os
import threading
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence, cast

import numpy as np

from ..sim.backends import BatchSim
from .closed_loop import FIGURE_WINDOW, build_bank, reference, run_ideal, t_event
from ..config.settings import CASES, Case
from ..metrics.constant_speed import reductions
from ..controllers import check_rate
from ..metrics.closed_loop import ClosedLoopFigures
from ..metrics.drive import DriveFigures
from ..metrics.constant_speed import CycleFigures
from ..metrics.verdict import INCOMPLETE, closed_loop_verdict, constant_speed_verdict
from ..sim.kernel import BankController, Drive, StepKernel, steps_natively
from .bank import GuardedBank
from ..sim.loop import ChunkLoop
from ..model.plant import Plant
from ..model.spec import geometry_key
from ..config.settings import record_every
from ..config.scenario import Scenario
from ..reports.sweep_table import Row
from . import memory

CHUNK_SECONDS = 0.5
MAX_BATCH = 128
"""Simulations per Batch at most: a group larger than this runs as several batches, one after
another. A simulation takes about 2.3 MB while its batch runs (its raw chunk log, 40 float64 a
step for 0.5 s at 10 kHz, and its compiled Plant), so a batch of 128 needs about 0.3 GB whatever
the sweep's size; the step's own work in Python (friction, logging, the controller over the
variants) is then a few per cent of the Batch's, so throughput gains little beyond."""
MAX_SPEED = 1e3
"""|crank speed| [rad/s] beyond which a simulation has diverged (run.RunConfig.max_speed)."""
_RANK = {"diverged": 3, INCOMPLETE: 2, "not held": 1, "held": 0}  # a variant's verdict: its worst case's


@dataclass
class Sim:
    """One simulation of a batch: variant `index`, and for constant speed its case."""

    index: int
    scenario: Scenario
    case: Case | None = None
    figures: Any = None
    complete: bool = True
    reason: str | None = None
    result: dict[str, float] = field(default_factory=dict)
    verdict: str | None = None

    @property
    def params(self):
        s = self.scenario
        return s.params if self.case is None else s.params.replace(springs=self.case.springs)

    @property
    def dt(self) -> float:
        return self.scenario.numerics.timestep

    @property
    def duration(self) -> float:
        s = self.scenario
        return s.loop.duration if self.case is None else s.cycles * 2 * math.pi / abs(s.params.design_speed)

    @property
    def friction_start(self) -> float:
        if self.case is not None:
            return 0.0 if self.case.friction else math.inf
        fs = self.scenario.loop.friction_start
        return math.inf if fs is None else fs

    @property
    def n_steps(self) -> int:
        return int(round(self.duration / self.dt))

    def key(self, chunk_seconds: float) -> tuple:
        """Simulations with equal keys step in lockstep (one batch, to the end of its longest)."""
        dt, s = self.dt, self.scenario
        rate = s.loop.record_rate_hz
        every = 1 if rate is None else record_every(rate, dt)  # run.py's chunk grid, so the figures match
        flush = every * max(1, int(round(chunk_seconds / (every * dt))))
        spc = 1 if self.case is not None else check_rate(s.controller.rate_hz, dt)
        kind = None if self.case is not None else type(s.controller)  # one controller type a bank
        return (self.case is None, dt, flush, spc, kind, s.params.friction_model)


def run_batch(variants: Sequence[Scenario | tuple[str, Scenario]], nthread: int = 0,
              chunk_seconds: float = CHUNK_SECONDS, max_batch: int = MAX_BATCH,
              progress: Callable[[float], None] | None = None,
              on_rows: Callable[[list[Row]], None] | None = None) -> list[Row]:
    """One Row per variant, in order. `variants`: scenarios (named by their `name`) or (name,
    scenario) pairs as Scenario.variants() gives them; `nthread`: threads (0: all CPUs);
    `max_batch`: simulations per Batch at most (MAX_BATCH); `progress(t)` is called after every
    chunk with the simulated seconds done so far, summed over the simulations [s]; `on_rows(rows)`
    as soon as variants have finished (their last simulation's batch ended), with their rows
    (from the batches' threads, one call at a time): what a checkpoint keeps
    (runner.sweep_folder). An exception it raises ends the sweep.

    With several threads the batches run side by side, one thread each (each group split into
    at least as many batches as threads): a batch's step is MuJoCo's, in C without the GIL,
    while the Python between its steps (friction, logging, controller, figures) would leave a
    multi-threaded Batch's threads idle; side by side one batch's Python overlaps the others'
    stepping. The simulations are the same either way (each steps alone), so are the rows."""
    if not (isinstance(max_batch, int) and max_batch >= 1):
        raise ValueError(f"max_batch = {max_batch!r} is not allowed: must be a whole number >= 1")
    named = [v if isinstance(v, tuple) else (v.name, v) for v in variants]
    sims: list[Sim] = []
    ideal: dict[int, Sim] = {}
    done = [0.0]  # simulated seconds so far, over every simulation
    lock = threading.Lock()

    def advance(seconds: float) -> None:
        with lock:  # the batches report from their threads
            done[0] += seconds
            if progress is not None:
                progress(done[0])

    for i, (_, s) in enumerate(named):
        if s.kind == "constant-speed":
            sims += [Sim(i, s, c) for c in CASES if c.name in s.cases]
        elif s.loop.plant != "ideal":
            sims.append(Sim(i, s))
    finished = _Finished(named, sims, ideal, on_rows)
    for i, (_, s) in enumerate(named):
        if s.kind != "constant-speed" and s.loop.plant == "ideal":
            ideal[i] = _run_ideal(Sim(i, s))
            advance(s.loop.duration)
            finished.done([ideal[i]])
    workers = nthread if nthread > 0 else (os.cpu_count() or 1)
    jobs = _jobs(sims, chunk_seconds, max_batch, workers)
    if workers == 1 or len(jobs) == 1:
        for batch, (n_steps, rows, spc) in jobs:
            run_group(batch, n_steps, rows, spc, nthread=nthread, advance=advance)
            finished.done(batch)
            _release_memory()  # the batch's plants, Batch and raw log go before the next batch's come
    else:
        _side_by_side(jobs, workers, advance, finished.done)
    return [finished.row(i) for i in range(len(named))]


def _jobs(sims: list[Sim], chunk_seconds: float, max_batch: int, workers: int) -> list[tuple[list[Sim], tuple]]:
    """The batches to step: the simulations grouped by what lets them step in lockstep (Sim.key),
    each group, in order of length (off-design speeds run whole revolutions of different lengths),
    split into at least `workers` batches of at most `max_batch` that fit the memory budget; with
    each, its (steps of its longest, chunk rows, steps per controller tick). A batch steps to its
    longest simulation's end: sorted, the others' extra steps are few."""
    groups: dict[tuple, list[Sim]] = {}
    for sim in sims:
        groups.setdefault(sim.key(chunk_seconds), []).append(sim)
    jobs = []
    for key, group in groups.items():
        group = sorted(group, key=lambda s: s.n_steps)  # (stable: equal lengths keep their order)
        size = min(max_batch, -(-len(group) // workers), _fits(key[2], workers))  # >= `workers` batches
        for first in range(0, len(group), size):
            batch = group[first:first + size]
            jobs.append((batch, (batch[-1].n_steps, *key[2:4])))
    return jobs


class _Finished:
    """The rows of the variants as their simulations finish: `done(sims)` after a batch, which
    hands the rows of the variants it completed to `on_rows`."""

    def __init__(self, named: list[tuple[str, Scenario]], sims: list[Sim], ideal: dict[int, Sim],
                 on_rows: Callable[[list[Row]], None] | None) -> None:
        self.named, self.ideal, self.on_rows = named, ideal, on_rows
        self.by_variant: dict[int, list[Sim]] = {}
        for sim in sims:
            self.by_variant.setdefault(sim.index, []).append(sim)
        self.left = {i: len(v) for i, v in self.by_variant.items()}
        self.lock = threading.Lock()

    def done(self, sims: list[Sim]) -> None:
        with self.lock:  # the batches end in their threads; rows go out one call at a time
            ready = []
            for sim in sims:
                if sim.index in self.ideal:
                    ready.append(sim.index)
                    continue
                self.left[sim.index] -= 1
                if self.left[sim.index] == 0:
                    ready.append(sim.index)
            if ready and self.on_rows is not None:
                self.on_rows([self.row(i) for i in sorted(ready)])

    def row(self, i: int) -> Row:
        """The Row of variant i from its simulations (a constant-speed variant's cases in one row)."""
        name, s = self.named[i]
        if i in self.ideal:
            sim = self.ideal[i]
            return Row(name, dict(s.varied), sim.verdict, sim.complete, sim.reason, sim.result)
        if s.kind == "closed-loop":
            (sim,) = self.by_variant[i]
            return Row(name, dict(s.varied), sim.verdict, sim.complete, sim.reason, sim.result)
        return _constant_speed_row(name, s, self.by_variant[i])


SWEEP_BYTES = 600e6
"""Memory the batches running at once may take together at most [B]: their simulations' raw
chunk logs (36 float64 a step of a chunk), compiled plants (about 0.7 MB each) and, for a batch
stepped inside MuJoCo (persistent), each simulation's own MjData (0.2 MB). Two batches of 128
simulations of 0.5 s chunks at 10 kHz take it (a 1024-variant sweep on 2 threads peaks at
0.8 GB with the 0.17 GB of the process itself); more threads make each batch smaller, a finer
timestep (a longer chunk) too, so the memory stays bounded whatever the sweep and the machine.
Where less is free (runner.memory: MemAvailable, the cgroup), the batches take half of that."""
VIRTUAL_PER_SIM = 3.2e6
"""Address space a simulation maps beyond its raw log [B]: its plant (model, MjData, 2.1 MB,
the MJCF's 1 MB arena included) and its MjData in the Batch (1.0 MB), measured; what counts
under RLIMIT_AS (`ulimit -v`)."""


def _fits(rows: int, workers: int) -> int:
    """Simulations a batch may hold, with `workers` batches at once, of `rows` steps a chunk:
    within SWEEP_BYTES, within half the resident memory free, and within half the address space
    left under RLIMIT_AS (runner.memory), measured now."""
    log = (rows + 1) * 8 * _row_floats()
    resident = min(SWEEP_BYTES, memory.SHARE * memory.free_resident_bytes()) / workers // (log + 0.9e6)
    left = memory.SHARE * memory.free_address_space_bytes() - workers * memory.THREAD_BYTES  # the batches' threads
    virtual = left / workers // (log + VIRTUAL_PER_SIM)
    return max(1, int(min(resident, virtual)))


@functools.lru_cache(maxsize=1)
def _row_floats() -> int:
    """float64 a raw log row holds (plant.RawLog: state, qacc, sensordata, applied)."""
    m = Plant(Scenario(name="layout", kind="closed-loop").params).model
    return 1 + m.nq + 2 * m.nv + m.nsensordata + 1


def _side_by_side(jobs: list, workers: int, advance: Callable[[float], None],
                  done: Callable[[list[Sim]], None]) -> None:
    """Run the batches `workers` at a time, one Batch thread each, `done(batch)` after each; an
    exception in one (Ctrl-C in this thread included) stops the others at their next controller
    tick or chunk."""
    stop = threading.Event()

    def one(batch: list[Sim], n_steps: int, rows: int, spc: int) -> None:
        run_group(batch, n_steps, rows, spc, nthread=1, advance=advance, stop=stop)
        done(batch)
        _release_memory()

    pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="scotch-yoke-batch")
    try:
        futures = [pool.submit(one, batch, *shape) for batch, shape in jobs]
        for f in as_completed(futures):
            f.result()
    except BaseException:
        stop.set()  # first: whatever raised (Ctrl-C arrives here, between two bytecodes), the batches end
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


class Stopped(Exception):
    """A batch was told to stop because another failed or the sweep was interrupted."""


def _release_memory() -> None:
    """Free what a finished batch held and give it back to the OS. glibc keeps freed heap for
    reuse, and its per-thread arenas (the Batch's threads allocate too) let the resident size
    of a long sweep climb by ~120 MB a batch until it plateaus; malloc_trim returns it (measured:
    back to the 165 MB of an idle process after each batch). Elsewhere a no-op beyond the gc."""
    gc.collect()
    try:
        ctypes.CDLL(None).malloc_trim(0)
    except (AttributeError, OSError):  # not glibc (macOS, musl): nothing to trim
        pass


def run_group(group: list[Sim], n_steps: int, rows: int, steps_per_control: int, nthread: int = 0,
              advance: Callable[[float], None] | None = None, stop: threading.Event | None = None) -> None:
    """Step one lockstep group to its end; fills each Sim's complete, reason, result, verdict.
    `advance(seconds)` is told the simulated seconds of every chunk, summed over the group;
    `stop`, once set, ends it (raising Stopped) at its next divergence check."""
    closed = group[0].case is None
    templates: dict[tuple, Plant] = {}  # one compile per geometry: the others are its fields, set per simulation
    plants = [_plant(s, closed, templates) for s in group]
    native = steps_natively(plants)  # blocks (between controller ticks) stepped inside MuJoCo
    sims = BatchSim(plants, nthread=nthread, persistent=native)
    arr = lambda f: np.array([f(s) for s in group], dtype=float)  # noqa: E731
    drive = Drive(speed=None if closed else arr(lambda s: s.params.design_speed), phi0=np.zeros(len(group)),
                  friction_start=arr(lambda s: s.friction_start), max_speed=np.full(len(group), MAX_SPEED))
    bank = (GuardedBank(build_bank([s.params for s in group], [s.scenario.controller for s in group],
                                [s.scenario.loop for s in group])) if closed else None)
    ends = np.array([s.n_steps for s in group])
    kernel = StepKernel(sims, plants, drive, rows, cast("BankController | None", bank), steps_per_control, native, ends)
    if bank is not None:
        bank.diverged = kernel.diverged  # updated in place by kernel.scan
    dt = group[0].dt
    for s, plant in zip(group, plants):
        s.figures = (ClosedLoopFigures(s.n_steps, dt, t_event(s.scenario.loop), FIGURE_WINDOW, s.scenario.verdict.band,
                                       DriveFigures(s.params, 0, dt, plant.spring_arms), s.scenario.verdict.hold)
                     if s.case is None else CycleFigures(s.params, s.n_steps, dt, s.case.friction, plant.spring_arms))
    reported = [0]  # steps of the group told to `advance`
    total = int(ends.sum())  # the group's simulated steps, each simulation to its own end

    def counted(done: int) -> int:
        return int(np.minimum(ends, done).sum())

    def chunk_done(done: int, new: int) -> None:
        before, reported[0] = reported[0], done
        if advance is not None:
            advance((counted(done) - counted(before)) * dt)

    def stopped() -> None:
        if stop is not None and stop.is_set():
            raise Stopped("the sweep stopped")

    loop = ChunkLoop(kernel, n_steps, rows, rows, [[s.figures] for s in group], check=stopped, progress=chunk_done)
    loop.run()
    if not loop.parked.all():  # the last chunk, shorter than the others
        new = loop.rows
        loop.flush()
        chunk_done(loop.base, new)
    if advance is not None and counted(reported[0]) < total:  # every simulation diverged: what is left counts as done
        advance((total - counted(reported[0])) * dt)
    for k, s in enumerate(group):
        s.complete = not kernel.diverged[k]
        s.reason = None if s.complete else f"diverged: {kernel.why[k]}"
        w = s.params.design_speed
        if closed:
            s.result = s.figures.result(s.scenario.loop.friction_start is not None) if s.complete else {}
            s.verdict = closed_loop_verdict(s.result, s.scenario.verdict, s.complete, s.reason, w)
        else:
            s.result = s.figures.result() if s.complete else {}
            s.verdict = constant_speed_verdict(s.result, s.scenario.verdict, s.complete, s.reason, w)
        s.figures = None  # the accumulators are done with


def _plant(sim: Sim, closed: bool, templates: dict[tuple, Plant] | None = None) -> Plant:
    """The simulation's plant in its initial state, as run.run sets it up; with `templates`, made on
    the compiled plant of its geometry there (the first of each is compiled and kept there)."""
    p = sim.params
    key = (geometry_key(p), sim.scenario.numerics)
    template = None if templates is None else templates.get(key)
    plant = Plant(p, sim.scenario.numerics, template=template)
    if templates is not None and template is None:
        templates[key] = plant
    w = p.design_speed
    dphi0 = reference(p, sim.scenario.loop)[1] if closed else w
    plant.start(0.0, dphi0, None if closed else w)
    return plant


def _run_ideal(sim: Sim) -> Sim:
    s = sim.scenario
    result, sim.result = run_ideal(s.params, s.controller, s.loop, s.numerics, verdict=s.verdict)
    sim.complete, sim.reason, sim.verdict = result.complete, result.reason, result.verdict
    return sim


def _constant_speed_row(name: str, s: Scenario, cases: list[Sim]) -> Row:
    """One row for a constant-speed variant's cases: the worst case's verdict, every case's figures."""
    case = {id(c): c.case.name for c in cases if c.case is not None}  # a constant-speed simulation has its case
    figures = {f"{case[id(c)]}.{k}": v for c in cases for k, v in c.result.items()}
    results = {case[id(c)]: c.result for c in cases if c.complete}
    if {"unbalanced", "balanced", "balanced_friction"} <= set(results):
        figures |= {f"reduction.{k}": v for k, v in reductions(results).items()}
    verdict = max((c.verdict for c in cases), key=lambda v: _RANK.get(v or "", 2))
    bad = [c for c in cases if not c.complete]
    reason = "; ".join(f"{case[id(c)]}: {c.reason}" for c in bad) or None
    return Row(name, dict(s.varied), verdict, not bad, reason, figures)


__all__ = ["CHUNK_SECONDS", "MAX_BATCH", "MAX_SPEED", "Sim", "run_batch", "run_group"]
