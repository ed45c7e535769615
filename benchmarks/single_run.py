"""The single run against a bare `mj_step` loop, and with its default recording, in one process.

The paper's closed loop (scenarios/paper_closed_loop.toml: 20 s, friction from t = 4 s, 1 kHz
controller) runs through the single-run path (closed_loop.run_closed_loop: the step kernel at
N = 1, each controller period stepped inside MuJoCo with the bearing friction as the model's
engine plugin, scotch_yoke_sim.model.plugin) without recording and with the default recording (MCAP + Rerun at
200 Hz); a bare loop calls `mujoco.mj_step` the same number of times on the same compiled
model with nothing in between; a floor loop does per step only what any per-step loop in Python
must (the bearing friction from the previous step's sensors, inlined, and the raw rows copied
into preallocated arrays), with no controller, chunks or figures: the least a loop that keeps
the friction per step in Python can cost (what the single run would be without the callback,
at best). A C-side loop, `mj_step(nstep=...)` on the same compiled model, is the engine alone:
the closed loop and a constant-speed run of the same length (balanced, friction from t = 0,
stepped in blocks inside MuJoCo) are given against it. Prints each wall time and the ratios; each the best
of `--repeat` alternating tries (the machine is shared: the best is the least disturbed).

    .venv/bin/python benchmarks/single_run.py [--duration 20] [--repeat 2]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import tempfile
import time
from pathlib import Path

import mujoco

from scotch_yoke_sim.model import analytic
from scotch_yoke_sim.config import scenario
from scotch_yoke_sim.runner.closed_loop import run_closed_loop
from scotch_yoke_sim.model.plant import Plant
from scotch_yoke_sim.sim.loop import RunConfig, run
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


def timed_c_loop(s, speed: float | None) -> float:
    """MuJoCo's own loop in C, `mj_step(m, d, nstep=n)`, on the same compiled model (the crank
    released for the closed loop, held by the drive for `speed`): the engine alone."""
    plant = Plant(s.params, s.numerics)
    plant.start(0.0, s.params.design_speed, speed)
    n = int(round(s.loop.duration / s.numerics.timestep))
    t0 = time.perf_counter()
    mujoco.mj_step(plant.model, plant.data, nstep=n)
    return time.perf_counter() - t0


def timed_constant_speed(s) -> float:
    """A constant-speed run of the same length (the balanced mechanism at the design speed,
    bearing friction from t = 0), no recording, through the single-run path."""
    p = s.params
    plant = Plant(p, s.numerics)
    config = RunConfig(duration=s.loop.duration, speed=p.design_speed, friction_start=0.0, record_rate_hz=None)
    t0 = time.perf_counter()
    result = run(plant, config)
    wall = time.perf_counter() - t0
    assert result.complete, result.reason
    return wall


def timed_floor(s) -> float:
    plant = Plant(s.params, s.numerics)
    plant.start(0.0, s.params.design_speed, None)
    m, d = plant.model, plant.data
    n = int(round(s.loop.duration / s.numerics.timestep))
    raw = plant.raw_log(n + 1)
    o, sl, _, _, a_slot, a_rail = plant._load_index
    m2, dof_O = s.params.block_mass, plant.dof_O
    c_O = s.params.bearing_radius_O * analytic.friction_torque_factor(s.params.friction_O)
    c_A = s.params.bearing_radius_A * analytic.friction_torque_factor(s.params.friction_A)
    sd, qacc, qvel, qfrc = d.sensordata, d.qacc, d.qvel, d.qfrc_applied
    state, sdata, acc = raw.state, raw.sensordata, raw.qacc
    spec, sqrt, copysign = int(mujoco.mjtState.mjSTATE_TIME | mujoco.mjtState.mjSTATE_QPOS
                               | mujoco.mjtState.mjSTATE_QVEL), math.sqrt, math.copysign
    t0 = time.perf_counter()
    for j in range(1, n + 1):
        F01 = sqrt(sd[o] * sd[o] + sd[o + 1] * sd[o + 1])
        fx, fy = sd[sl] - m2 * qacc[a_slot], sd[sl + 1] - m2 * qacc[a_rail]
        qfrc[dof_O] = -copysign(c_O * F01 + c_A * sqrt(fx * fx + fy * fy), qvel[dof_O])
        mujoco.mj_getState(m, d, state[j], spec)
        mujoco.mj_step(m, d)
        sdata[j] = sd
        acc[j] = qacc
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=2)
    a = ap.parse_args()
    s = scenario.load(Path(__file__).parent.parent / "scenarios" / "paper_closed_loop.toml")
    s = dataclasses.replace(s, loop=dataclasses.replace(s.loop, duration=a.duration))
    bare = floor = plain = recorded = c_loop = c_drive = constant = float("inf")
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(a.repeat):
            c_loop = min(c_loop, timed_c_loop(s, None))
            c_drive = min(c_drive, timed_c_loop(s, s.params.design_speed))
            constant = min(constant, timed_constant_speed(s))
            bare = min(bare, timed_bare(s))
            floor = min(floor, timed_floor(s))
            plain = min(plain, timed_run(s, False, Path(tmp), f"plain{k}"))
            recorded = min(recorded, timed_run(s, True, Path(tmp), f"rec{k}"))
    steps = int(round(a.duration / s.numerics.timestep))
    print(f"| {a.duration:g} s closed loop, {steps} steps | wall [s] | ratio |")
    print("|---|---|---|")
    print(f"| bare mj_step loop | {bare:.2f} | 1.00 |")
    print(f"| floor: per-step friction and raw logging only | {floor:.2f} | {floor / bare:.2f} (to bare) |")
    print(f"| single run, no recording | {plain:.2f} | {plain / bare:.2f} (to bare) |")
    print(f"| single run, default recording | {recorded:.2f} | {recorded / plain:.2f} (to no recording) |")
    print(f"| C-side mj_step(nstep) loop, crank released | {c_loop:.2f} | single run / C loop: {plain / c_loop:.2f} |")
    print(f"| constant-speed run ({a.duration:g} s, balanced, friction), no recording | {constant:.2f} "
          f"| to its C-side loop (drive held) {c_drive:.2f} s: {constant / c_drive:.2f} |")


if __name__ == "__main__":
    main()
