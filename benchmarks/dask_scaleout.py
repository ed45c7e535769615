"""Scale-out of a sweep on Dask: the same 1024-variant closed-loop sweep with bearing friction on
a LocalCluster of 1 worker process and of 2, what one chunk costs beyond its variants' compute,
and the chunk size that follows.

The sweep is benchmarks/sweep_throughput.py's: yoke mass varied over 4.5 to 5.5 kg (so every
variant's model differs), T_P = T_R = 0.1 s, 1 kHz controller, friction from t = 0.1 s,
`--duration` simulated seconds each (default 0.5 s: 5,000 steps of 0.1 ms, so that the script
takes about 3 minutes; 1 s takes twice as long), run as `scotch-yoke run --workers N` runs it:
`runner.distributed.run_distributed`, chunks of `--chunk-size` variants, each chunk one task of
`batch_task` (the batched runner, mujoco.batch on 1 thread). Each cluster is
`dask.distributed.LocalCluster(n_workers=N, processes=True, threads_per_worker=1)` on
127.0.0.1, started and warmed (every worker imports the runner and runs one tiny chunk) before
anything is timed; its start is timed and printed on its own. In one run of this script:

1. On the 1-worker cluster, the first `--fit-variants` variants in chunks of each size in
   `--fit-sizes`, through run_distributed with `batch_task` timed inside the worker (the wall and
   CPU time of each task's body go back in its rows: `timed_batch`, used in step 2 too). From the worker's times, the fit chunk wall = a + b *
   size: `a` the batched runner's own cost per chunk (controller designs, its per-step Python
   work shared by the chunk's variants, a garbage collection), `b` the compute of one variant.
   From the client's wall, the fit wall = A + B * chunks: B is all one more chunk costs. Dask's
   share is the client's wall minus the tasks' own time, fitted as C + d * chunks (C once a call:
   the version check; d a chunk: scheduling, the chunk and its rows pickled and sent), and
   measured again on `--tiny` one-variant chunks of 0.01 s runs.
2. The whole sweep on the 1-worker cluster, then on the 2-worker cluster, `--rounds` times
   alternating (both clusters up, the idle one waiting), the fastest of each kept: wall times, their
   ratio (issue 19's target: 2 workers at least 1.7 times as fast as 1), and the tasks' CPU time
   as a share of their wall (below 100 %: the worker waited for a core another process held).

The advice: the smallest chunk whose overhead (a + d) is at most `--budget` (5 %) of
its compute b * size; and at least 2 chunks per worker, so that no worker idles at the end.

The machine is shared: the load average is printed before and after; 2 workers can only be
twice as fast with two cores free, and another process's load shows as a lower ratio.

    .venv/bin/python benchmarks/dask_scaleout.py [--variants 1024] [--duration 0.5] [--chunk-size 64]
"""

from __future__ import annotations

import argparse
import math
import os
import time
from dataclasses import replace

import numpy as np
from dask.distributed import Client, LocalCluster

from scotch_yoke_sim.config import scenario
from scotch_yoke_sim.runner.distributed import batch_task, chunks, run_distributed


def variants(n: int, duration: float) -> list:
    """benchmarks/sweep_throughput.py's sweep: n yoke masses, friction from 0.1 s (or from half
    the run when it is shorter than 0.2 s)."""
    raw = {"scenario": {"name": "scaleout", "kind": "closed-loop"},
           "run": {"duration": duration, "friction_start": min(0.1, duration / 2)},
           "controller": {"T_P": 0.1, "T_R": 0.1, "rate_hz": 1000},
           "sweep": {"product": {"params.yoke_mass": list(np.linspace(4.5, 5.5, n))}}}
    return scenario.from_dict(raw, batched=True).variants()


def _warm(tiny: list) -> int:
    """On a worker: import the runner and run one tiny chunk (MuJoCo, the plugin, the batch path)."""
    batch_task(tiny)
    return os.getpid()


def cluster(workers: int, tiny: list) -> tuple[LocalCluster, Client, float]:
    """A warm LocalCluster of `workers` processes of one thread, its client, its start [s]."""
    t0 = time.perf_counter()
    lc = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0")  # a free port: two clusters at once
    client = Client(lc)
    client.wait_for_workers(workers)
    pids = client.run(_warm, tiny)
    assert len(pids) == workers, pids
    return lc, client, time.perf_counter() - t0


def timed_batch(chunk: list) -> list:
    """The task body `batch_task`, its own wall and CPU time [s] in each row (`extra["task_s"]`,
    `extra["task_cpu_s"]`: the CPU time of the worker's thread, which on a busy machine falls
    below the wall)."""
    t0, c0 = time.perf_counter(), time.thread_time()
    rows = batch_task(chunk)
    wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
    return [replace(r, extra={**r.extra, "task_s": wall, "task_cpu_s": cpu}) for r in rows]


def on_dask(client: Client, vs: list, size: int) -> tuple[float, float, float]:
    """(the client's wall, the tasks' own wall summed, their CPU time summed) [s] of `vs` in
    chunks of `size` on the cluster, each chunk a task of batch_task (timed_batch); every row checked."""
    t0 = time.perf_counter()
    rows = run_distributed(vs, timed_batch, client=client, chunk_size=size)
    wall = time.perf_counter() - t0
    assert len(rows) == len(vs) and all(r.complete for r in rows), [r.reason for r in rows if not r.complete][:3]
    own = {r.extra["chunk"]: (r.extra["task_s"], r.extra["task_cpu_s"]) for r in rows}
    return wall, sum(w for w, _ in own.values()), sum(c for _, c in own.values())


def fit(x: list[float], y: list[float]) -> tuple[float, float]:
    """(intercept, slope) of the least-squares line through (x, y)."""
    slope, intercept = np.polyfit(np.asarray(x, float), np.asarray(y, float), 1)
    return float(intercept), float(slope)


def load() -> str:
    return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())


def chunk_costs(client: Client, vs: list, sizes: list[int], tiny: list, repeat: int) -> dict:
    """Step 1's measurements and fits (see the module docstring); each try the fastest of `repeat`."""
    n = [len(chunks(vs, s)) for s in sizes]
    tries = [min((on_dask(client, vs, s) for _ in range(repeat)), key=lambda x: x[0]) for s in sizes]
    a, b = fit(sizes, [own / k for (_, own, _), k in zip(tries, n)])
    A, B = fit(n, [wall for wall, _, _ in tries])
    C, d = fit(n, [wall - own for wall, own, _ in tries])
    wall, own, _ = min((on_dask(client, tiny, 1) for _ in range(repeat)), key=lambda x: x[0])
    return {"n": n, "tries": tries, "a": a, "b": b, "A": A, "B": B, "C": C, "d": d, "tiny": (wall, own),
            "d_tiny": (wall - own - C) / len(tiny)}


def report_costs(c: dict, sizes: list[int], fit_variants: int, tiny: int) -> None:
    print(f"1. 1 worker, {fit_variants} variants; chunk size (chunks): client wall, tasks' own time, the difference")
    for s, k, (w, o, _) in zip(sizes, c["n"], c["tries"]):
        print(f"   {s:4d} ({k:3d}): {w:6.2f} s, {o:6.2f} s, {(w - o) * 1e3:6.0f} ms")
    print(f"   fit chunk's own time = a + b * size: a = {c['a'] * 1e3:.0f} ms (the runner's per-chunk cost), "
          f"b = {c['b'] * 1e3:.1f} ms per variant")
    print(f"   fit client wall = A + B * chunks: A = {c['A']:.2f} s, B = {c['B'] * 1e3:.0f} ms per chunk "
          f"(B - a = {(c['B'] - c['a']) * 1e3:.0f} ms)")
    print(f"   fit difference = C + d * chunks: C = {c['C'] * 1e3:.0f} ms per call (version check, client), "
          f"d = {c['d'] * 1e3:.1f} ms per chunk: Dask's")
    print(f"   {tiny} one-variant chunks of 0.01 s: client wall {c['tiny'][0]:.2f} s, tasks' own {c['tiny'][1]:.2f} s: "
          f"Dask's (less C) {c['d_tiny'] * 1e3:.1f} ms per chunk", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--variants", type=int, default=1024)
    ap.add_argument("--duration", type=float, default=0.5, help="simulated seconds of each variant")
    ap.add_argument("--chunk-size", type=int, default=64, help="variants per task of the whole sweep (step 2)")
    ap.add_argument("--fit-variants", type=int, default=32, help="variants of step 1")
    ap.add_argument("--fit-sizes", type=int, nargs="+", default=[2, 4, 8, 16, 32], help="chunk sizes of step 1")
    ap.add_argument("--tiny", type=int, default=32, help="one-variant chunks of 0.01 s runs, for Dask's own cost")
    ap.add_argument("--repeat", type=int, default=2, help="tries of each step-1 measurement (the fastest kept)")
    ap.add_argument("--rounds", type=int, default=2, help="whole sweeps on each cluster, alternating (the fastest kept)")
    ap.add_argument("--budget", type=float, default=0.05, help="overhead allowed, as a share of a chunk's compute")
    a = ap.parse_args()

    vs = variants(a.variants, a.duration)
    tiny = variants(a.tiny, 0.01)
    steps = int(round(a.duration / vs[0][1].numerics.timestep))
    print(f"sweep: {a.variants} closed-loop variants with friction, {a.duration:g} s simulated each ({steps} steps); "
          f"{os.cpu_count()} CPUs, {load()}", flush=True)
    lc1, client1, start1 = cluster(1, tiny[:1])
    lc2, client2, start2 = cluster(2, tiny[:1])  # idle while the other runs: the two alternate
    try:
        c = chunk_costs(client1, vs[:a.fit_variants], a.fit_sizes, tiny, a.repeat)
        report_costs(c, a.fit_sizes, a.fit_variants, a.tiny)
        rounds = [(on_dask(client1, vs, a.chunk_size), on_dask(client2, vs, a.chunk_size)) for _ in range(a.rounds)]
    finally:
        for closing in (client2, lc2, client1, lc1):  # last started first (each cluster resets Dask's log level)
            closing.close()
    one = min((r[0] for r in rounds), key=lambda x: x[0])
    two = min((r[1] for r in rounds), key=lambda x: x[0])

    print(f"2. the sweep, {a.variants} variants in {len(chunks(vs, a.chunk_size))} chunks of {a.chunk_size}:")
    for w, (wall, own, cpu), start in ((1, one, start1), (2, two, start2)):
        print(f"   {w} worker{'s' if w > 1 else ' '}: {wall:6.1f} s  ({a.variants * steps / wall:,.0f} steps/s; cluster "
              f"start {start:.1f} s; the tasks' CPU time {cpu / own:.0%} of their wall)")
    print(f"   2 workers / 1 worker: {one[0] / two[0]:.2f}x as fast (target >= 1.7x); counting the cluster starts "
          f"{(one[0] + start1) / (two[0] + start2):.2f}x")
    share1, share2 = one[2] / one[1], two[2] / two[1]
    if share2 < 0.95 * share1:  # the workers waited for cores: what the same CPU shares would have given
        print(f"   (the 2 workers got {share2:.0%} of a core against {share1:.0%} for 1: at 1 worker's share the ratio "
              f"would be {one[0] / two[0] * share1 / share2:.2f}x, an estimate, not a measurement)")
    print(load())
    dask = max(c["d"], c["d_tiny"], 0.0)  # the larger estimate: advice on the safe side
    overhead = max(c["a"], 0.0) + dask
    if c["b"] <= 0:  # too few or too short runs for the fit, on a busy machine
        print(f"advice: none: the fit's compute per variant b = {c['b'] * 1e3:.1f} ms is not positive; "
              "give more --fit-variants or a longer --duration")
        return
    size = max(1, math.ceil(overhead / (a.budget * c["b"])))
    print(f"advice: per-chunk overhead {overhead * 1e3:.0f} ms (runner {c['a'] * 1e3:.0f} ms + Dask {dask * 1e3:.0f} ms) "
          f"against {c['b'] * 1e3:.1f} ms of compute per variant (at {a.duration:g} s each): chunks of at least "
          f"{size} variants keep it within {a.budget:.0%}; and at least 2 chunks per worker "
          f"(chunk size <= variants / (2 x workers))")


if __name__ == "__main__":
    main()
