"""Throughput of the batched sweep runner against bare `Batch.step` on the same models, and
against the one-by-one single-run path; the sweep's peak resident memory.

A closed-loop sweep of N variants (yoke mass varied, so the models differ per simulation;
T_P = T_R = 0.1 s, 1 kHz controller, bearing friction from t = 0.1 s, 0.5 s simulated each) runs
through scotch_yoke_sim.runner.sweep.run_batch; then a BatchSim over the same plants is stepped the same
number of steps with nothing in between (bare `Batch.step`); then `--one-by-one` of the variants
run through the single-run path (closed_loop.run_closed_loop, no recording: what `run
--one-by-one --no-record` does per variant). All in simulated steps per second (N x steps / wall
second), measured in this one process, with their ratios; the sweep's time includes compiling
the N models and setting up the Batch (also shown on its own, and the ratio without it). With
`--memory`, each sweep runs once more alone in a fresh process, whose peak resident memory
(VmHWM) is printed.

    .venv/bin/python benchmarks/sweep_throughput.py [--variants 64 256 1024] [--threads 1 2] [--duration 0.5]
        [--kind closed-loop constant-speed] [--repeat 3] [--one-by-one 8] [--memory]

With `--kind constant-speed`, N off-design speeds (0.8-1.2 of the design speed) of the balanced
case with friction, prescribed motion, whole revolutions.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

import numpy as np

from scotch_yoke_sim.config import scenario
from scotch_yoke_sim.runner import sweep
from scotch_yoke_sim.sim.backends import BatchSim
from scotch_yoke_sim.config.settings import CASES
from scotch_yoke_sim.runner.closed_loop import run_closed_loop

CASE = next(c for c in CASES if c.name == "balanced_friction")


def variants(n: int, duration: float, kind: str = "closed-loop") -> list:
    """n closed-loop variants (yoke mass varied) of `duration` [s], or n constant-speed ones
    (off-design speeds, balanced case with friction, `duration` rounded to whole revolutions, at
    least 2)."""
    if kind == "constant-speed":
        speeds = list(np.linspace(0.8, 1.2, n) * 10 * np.pi)
        cycles = max(2, int(round(duration * 5)))  # (revolutions at about 5 per second)
        raw = {"scenario": {"name": "throughput", "kind": "constant-speed"},
               "run": {"cycles": cycles, "cases": ["balanced_friction"]},
               "sweep": {"product": {"params.design_speed": speeds}}}
        return scenario.from_dict(raw, batched=True).variants()
    raw = {"scenario": {"name": "throughput", "kind": "closed-loop"},
           "run": {"duration": duration, "friction_start": 0.1},
           "controller": {"T_P": 0.1, "T_R": 0.1, "rate_hz": 1000},
           "sweep": {"product": {"params.yoke_mass": list(np.linspace(4.5, 5.5, n))}}}
    return scenario.from_dict(raw, batched=True).variants()


def measure(n: int, threads: int, duration: float, repeat: int, kind: str) -> tuple[float, float, float, int]:
    """Sweep and bare rates [steps/s], and the set-up time [s] inside the sweep's (the N plants on
    one compiled template, their initial states and the Batch with its per-simulation fields, as
    runner.sweep.run_group makes them: the same work, timed on its own); each the best of
    `repeat` alternating tries (the machine is shared: the best is the least disturbed)."""
    vs = variants(n, duration, kind)
    sims0 = [sweep.Sim(i, v, None if kind == "closed-loop" else CASE) for i, (_, v) in enumerate(vs)]
    steps = int(round(sims0[0].duration / vs[0][1].numerics.timestep))
    t_sweep = t_setup = t_bare = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        rows = sweep.run_batch(vs, nthread=threads)
        t_sweep = min(t_sweep, time.perf_counter() - t0)
        assert all(r.complete for r in rows), [r.reason for r in rows if not r.complete]
        t0 = time.perf_counter()
        templates: dict = {}
        plants = [sweep._plant(s, kind == "closed-loop", templates) for s in sims0]
        BatchSim(plants, nthread=threads, persistent=True)
        t_setup = min(t_setup, time.perf_counter() - t0)
        sims = BatchSim(plants, nthread=threads)
        t0 = time.perf_counter()
        for _ in range(steps):
            sims.step()
        t_bare = min(t_bare, time.perf_counter() - t0)
    return n * steps / t_sweep, n * steps / t_bare, t_setup, steps


def one_by_one(n: int, duration: float, count: int) -> float:
    """Rate [steps/s] of the single-run path over the first `count` of the n variants."""
    vs = variants(n, duration)[:count]
    steps = int(round(duration / vs[0][1].numerics.timestep))
    t0 = time.perf_counter()
    for _, v in vs:
        result, _ = run_closed_loop(v.params, v.controller, v.loop, v.numerics, verdict=v.verdict)
        assert result.complete, result.reason
    return len(vs) * steps / (time.perf_counter() - t0)


def peak_memory(n: int, threads: int, duration: float) -> float:
    """Peak resident memory [MiB] of a fresh process that runs the n-variant sweep once: its
    VmHWM, which (unlike getrusage's maxrss) does not count the pages a forked child shares
    with this large parent before it executes Python anew."""
    code = (f"from sweep_throughput import variants, sweep; "
            f"rows = sweep.run_batch(variants({n}, {duration}), nthread={threads}); "
            f"assert all(r.complete for r in rows); "
            f"print([l for l in open('/proc/self/status') if l.startswith('VmHWM')][0].split()[1])")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True,
                         cwd=__file__.rsplit("/", 1)[0])
    return int(out.stdout.split()[-1]) / 1024  # kB -> MiB


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--variants", type=int, nargs="+", default=[64, 256])
    ap.add_argument("--threads", type=int, nargs="+", default=[2])
    ap.add_argument("--duration", type=float, default=0.5)
    ap.add_argument("--kind", choices=("closed-loop", "constant-speed"), nargs="+", default=["closed-loop"])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--one-by-one", type=int, default=8, metavar="K", help="variants run through the single-run path")
    ap.add_argument("--memory", action="store_true", help="also the sweep's peak resident memory, in a fresh process")
    a = ap.parse_args()
    one = one_by_one(max(a.variants), a.duration, a.one_by_one)
    print(f"one-by-one single-run path ({a.one_by_one} closed-loop variants, no recording): {one:,.0f} steps/s")
    print("| sweep | variants | threads | steps each | sweep [steps/s] | bare Batch.step [steps/s] | sweep / bare "
          "| set-up [s] | sweep / bare without set-up | sweep / one-by-one |" + (" peak RSS [MiB] |" if a.memory else ""))
    print("|---|---|---|---|---|---|---|---|---|---|---|" + ("---|" if a.memory else ""))
    for kind in a.kind:
        for n in a.variants:
            for threads in a.threads:
                sweep_rate, bare_rate, setup, steps = measure(n, threads, a.duration, a.repeat, kind)
                wall = n * steps / sweep_rate
                mem = f" {peak_memory(n, threads, a.duration):.0f} |" if a.memory and kind == "closed-loop" else ""
                print(f"| {kind} | {n} | {threads} | {steps} | {sweep_rate:,.0f} | {bare_rate:,.0f} "
                      f"| {sweep_rate / bare_rate:.2f} | {setup:.2f} ({100 * setup / wall:.1f} % of the sweep) "
                      f"| {n * steps / (wall - setup) / bare_rate:.2f} | {sweep_rate / one:.2f} |{mem}", flush=True)


if __name__ == "__main__":
    main()
