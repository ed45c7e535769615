"""Throughput of the batched sweep runner against bare `Batch.step` on the same models.

A closed-loop sweep of N variants (yoke mass varied, so the models differ per simulation;
T_P = T_R = 0.1 s, 1 kHz controller, bearing friction from t = 0.1 s, 0.5 s simulated each) runs
through scotch_yoke_sim.sweep.run_batch; then a BatchSim over the same plants is stepped the same
number of steps with nothing in between (bare `Batch.step`). Both in simulated steps per second
(N x steps / wall second), measured in this one process, with their ratio.

    .venv/bin/python benchmarks/sweep_throughput.py [--variants 64 256] [--threads 2] [--duration 0.5]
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


def measure(n: int, threads: int, duration: float) -> tuple[float, float, int]:
    vs = variants(n, duration)
    steps = int(round(duration / vs[0][1].numerics.timestep))
    t0 = time.perf_counter()
    rows = sweep.run_batch(vs, nthread=threads)
    t_sweep = time.perf_counter() - t0
    assert all(r.complete for r in rows), [r.reason for r in rows if not r.complete]
    plants = [sweep._plant(sweep.Sim(i, v), closed=True) for i, (_, v) in enumerate(vs)]
    sims = BatchSim(plants, nthread=threads)
    t0 = time.perf_counter()
    for _ in range(steps):
        sims.step()
    t_bare = time.perf_counter() - t0
    return n * steps / t_sweep, n * steps / t_bare, steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--variants", type=int, nargs="+", default=[64, 256])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--duration", type=float, default=0.5)
    a = ap.parse_args()
    print(f"| variants | threads | steps each | sweep [steps/s] | bare Batch.step [steps/s] | ratio |")
    print("|---|---|---|---|---|---|")
    for n in a.variants:
        sweep_rate, bare_rate, steps = measure(n, a.threads, a.duration)
        print(f"| {n} | {a.threads} | {steps} | {sweep_rate:,.0f} | {bare_rate:,.0f} | {sweep_rate / bare_rate:.2f} |",
              flush=True)


if __name__ == "__main__":
    main()
