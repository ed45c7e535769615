"""Throughput of the batched sweep runner against bare `Batch.step` on the same models.

A closed-loop sweep of N variants (yoke mass varied, so the models differ per simulation;
T_P = T_R = 0.1 s, 1 kHz controller, bearing friction from t = 0.1 s, 0.5 s simulated each) runs
through scotch_yoke_sim.sweep.run_batch; then a BatchSim over the same plants is stepped the same
number of steps with nothing in between (bare `Batch.step`). Both in simulated steps per second
(N x steps / wall second), measured in this one process, with their ratio; the sweep's time
includes compiling the N models and setting up the Batch (also shown on its own, and the ratio
without it).

    .venv/bin/python benchmarks/sweep_throughput.py [--variants 64 256] [--threads 2] [--duration 0.5] [--repeat 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from scotch_yoke_sim import scenario, sweep
from scotch_yoke_sim.backends import BatchSim


def variants(n: int, duration: float) -> list:
    raw = {"scenario": {"name": "throughput", "kind": "closed-loop"},
           "run": {"duration": duration, "friction_start": 0.1},
           "controller": {"T_P": 0.1, "T_R": 0.1, "rate_hz": 1000},
           "sweep": {"product": {"params.yoke_mass": list(np.linspace(4.5, 5.5, n))}}}
    return scenario.from_dict(raw, batched=True).variants()


def measure(n: int, threads: int, duration: float, repeat: int) -> tuple[float, float, float, int]:
    """Sweep and bare rates [steps/s], and the set-up time [s] inside the sweep's (compiling the
    N models and filling the Batch's per-simulation fields: the same work, timed on its own);
    each the best of `repeat` alternating tries (the machine is shared: the best is the least
    disturbed)."""
    vs = variants(n, duration)
    steps = int(round(duration / vs[0][1].numerics.timestep))
    t_sweep = t_setup = t_bare = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        rows = sweep.run_batch(vs, nthread=threads)
        t_sweep = min(t_sweep, time.perf_counter() - t0)
        assert all(r.complete for r in rows), [r.reason for r in rows if not r.complete]
        t0 = time.perf_counter()
        plants = [sweep._plant(sweep.Sim(i, v), closed=True) for i, (_, v) in enumerate(vs)]
        sims = BatchSim(plants, nthread=threads)
        t_setup = min(t_setup, time.perf_counter() - t0)
        t0 = time.perf_counter()
        for _ in range(steps):
            sims.step()
        t_bare = min(t_bare, time.perf_counter() - t0)
    return n * steps / t_sweep, n * steps / t_bare, t_setup, steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--variants", type=int, nargs="+", default=[64, 256])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--duration", type=float, default=0.5)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    print("| variants | threads | steps each | sweep [steps/s] | bare Batch.step [steps/s] | ratio "
          "| set-up [s] | ratio without set-up |")
    print("|---|---|---|---|---|---|---|---|")
    for n in a.variants:
        sweep_rate, bare_rate, setup, steps = measure(n, a.threads, a.duration, a.repeat)
        stepping = n * steps / sweep_rate - setup
        print(f"| {n} | {a.threads} | {steps} | {sweep_rate:,.0f} | {bare_rate:,.0f} | {sweep_rate / bare_rate:.2f} "
              f"| {setup:.2f} | {n * steps / stepping / bare_rate:.2f} |", flush=True)


if __name__ == "__main__":
    main()
