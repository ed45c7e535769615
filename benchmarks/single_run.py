"""The single run against a bare `mj_step` loop, and with its default recording, in one process.

The paper's closed loop (scenarios/paper_closed_loop.toml: 20 s, friction from t = 1 s, 1 kHz
controller) runs through the single-run path (closed_loop.run_closed_loop: the step kernel at
N = 1 on one MjData) without recording and with the default recording (MCAP + Rerun at
200 Hz); a bare loop calls `mujoco.mj_step` the same number of times on the same compiled
model with nothing in between. Prints each wall time and the ratios; each the best of
`--repeat` alternating tries (the machine is shared: the best is the least disturbed).

    .venv/bin/python benchmarks/single_run.py [--duration 20] [--repeat 2]
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

import mujoco

from scotch_yoke_sim import scenario
from scotch_yoke_sim.closed_loop import run_closed_loop
from scotch_yoke_sim.plant import Plant
from scotch_yoke_sim.recording import McapRecorder, RerunRecorder, RunFolder


def timed_run(s, record: bool, out: Path, name: str) -> float:
    recorders = ()
    if record:
        folder = RunFolder.create(out, name)
        recorders = (McapRecorder(folder.mcap_path), RerunRecorder(folder.rrd_path))
    t0 = time.perf_counter()
    result, _ = run_closed_loop(s.params, s.controller, s.loop, s.numerics, recorders=recorders, verdict=s.verdict)
    wall = time.perf_counter() - t0
    assert result.complete, result.reason
    return wall


def timed_bare(s) -> float:
    plant = Plant(s.params, s.numerics)
    plant.start(0.0, s.params.design_speed, None)
    m, d = plant.model, plant.data
    n = int(round(s.loop.duration / s.numerics.timestep))
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(m, d)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=2)
    a = ap.parse_args()
    s = scenario.load(Path(__file__).parent.parent / "scenarios" / "paper_closed_loop.toml")
    s = dataclasses.replace(s, loop=dataclasses.replace(s.loop, duration=a.duration))
    bare = plain = recorded = float("inf")
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(a.repeat):
            bare = min(bare, timed_bare(s))
            plain = min(plain, timed_run(s, False, Path(tmp), f"plain{k}"))
            recorded = min(recorded, timed_run(s, True, Path(tmp), f"rec{k}"))
    steps = int(round(a.duration / s.numerics.timestep))
    print(f"| {a.duration:g} s closed loop, {steps} steps | wall [s] | ratio |")
    print("|---|---|---|")
    print(f"| bare mj_step loop | {bare:.2f} | 1.00 |")
    print(f"| single run, no recording | {plain:.2f} | {plain / bare:.2f} (to bare) |")
    print(f"| single run, default recording | {recorded:.2f} | {recorded / plain:.2f} (to no recording) |")


if __name__ == "__main__":
    main()
