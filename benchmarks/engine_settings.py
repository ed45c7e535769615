"""MuJoCo's engine settings for this model, each measured: the engine's time and the reactions' accuracy.

For the shipped settings (models/scotch_yoke.xml: semi-implicit Euler, Newton to 1e-12, dense
Jacobian, collision detection off) and each alternative, in one process:
- the engine's time: a C-side `mj_step(m, d, nstep=40000)` loop (4 s at the design speed, drive
  held), the best of `--repeat`, and its ratio to the shipped settings;
- the accuracy: the largest relative error of |F01| (balanced) and |F21| (unbalanced) against
  the closed forms over the last of 4 revolutions at the design speed, through the package's own
  constant-speed run with the settings applied to its model;
- Newton's iterations in the last step, and whether the balanced run's trace is bit for bit the
  shipped one's.

    .venv/bin/python benchmarks/engine_settings.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import math
import time

import mujoco
import numpy as np

from scotch_yoke_sim.metrics.constant_speed import CycleFigures
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.model.plant import Plant
from scotch_yoke_sim.sim.loop import RunConfig, run

D = mujoco.mjtDisableBit
SETTINGS: dict[str, dict] = {
    "shipped (Euler, Newton 1e-12, dense, no collision)": {},
    "implicitfast": {"integrator": mujoco.mjtIntegrator.mjINT_IMPLICITFAST},
    "collision detection on": {"enable_contact": True},
    "tolerance 1e-8": {"tolerance": 1e-8},
    "CG solver": {"solver": mujoco.mjtSolver.mjSOL_CG},
    "PGS solver": {"solver": mujoco.mjtSolver.mjSOL_PGS},
    "sparse Jacobian": {"jacobian": mujoco.mjtJacobian.mjJAC_SPARSE},
    "no warm start": {"disable": D.mjDSBL_WARMSTART},
    "RK4": {"integrator": mujoco.mjtIntegrator.mjINT_RK4},
}


def apply(m: mujoco.MjModel, s: dict) -> None:
    """The setting `s` on model `m` (its options)."""
    if s.get("enable_contact"):
        m.opt.disableflags &= ~int(D.mjDSBL_CONTACT)
    if "disable" in s:
        m.opt.disableflags |= int(s["disable"])
    for key in ("solver", "integrator", "jacobian"):
        if key in s:
            setattr(m.opt, key, int(s[key]))
    if "tolerance" in s:
        m.opt.tolerance = s["tolerance"]


def accuracy(s: dict, springs: bool) -> tuple[dict, dict]:
    """The constant-speed run's figures and trace window (the last of 4 revolutions) with `s`."""
    p = Params(springs=springs)
    plant = Plant(p)
    apply(plant.model, s)
    period = 2 * math.pi / p.design_speed
    config = RunConfig(duration=4 * period, speed=p.design_speed, friction_start=0.0, record_rate_hz=None,
                       window_seconds=period)
    figures = CycleFigures(p, int(round(config.duration / plant.model.opt.timestep)), plant.model.opt.timestep,
                           True, plant.spring_arms)
    result = run(plant, config, figures=(figures,))
    assert result.complete, result.reason
    return figures.result(), result.trace.columns()


def engine_time(s: dict, repeat: int) -> tuple[float, int]:
    """The best wall time [s] of the C-side loop with `s`, and Newton's iterations in its last step."""
    best, niter = math.inf, 0
    for _ in range(repeat):
        p = Params()
        plant = Plant(p)
        apply(plant.model, s)
        plant.start(0.0, p.design_speed, p.design_speed)
        t0 = time.perf_counter()
        mujoco.mj_step(plant.model, plant.data, nstep=40000)
        best = min(best, time.perf_counter() - t0)
        niter = int(plant.data.solver_niter[0])
    return best, niter


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    repeat = ap.parse_args().repeat
    print("| setting | engine [s] | ratio | |F01| rel. error, balanced | |F21| rel. error, unbalanced "
          "| Newton iterations | trace bit for bit |")
    print("|---|---|---|---|---|---|---|")
    shipped_time, shipped_trace = None, None
    for name, s in SETTINGS.items():
        wall, niter = engine_time(s, repeat)
        balanced, trace = accuracy(s, True)
        unbalanced, _ = accuracy(s, False)
        if shipped_time is None:
            shipped_time, shipped_trace = wall, trace
        assert shipped_trace is not None
        same = all(np.array_equal(trace[k], shipped_trace[k], equal_nan=True) for k in trace)
        print(f"| {name} | {wall:.3f} | {wall / shipped_time:.2f} | {balanced['F01_max_rel_error']:.6e} "
              f"| {unbalanced['F21_max_rel_error']:.6e} | {niter} | {'yes' if same else 'no'} |", flush=True)


if __name__ == "__main__":
    main()
