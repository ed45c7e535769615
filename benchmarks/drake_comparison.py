"""Constant crank speed at equal reaction accuracy: this package against Drake's MultibodyPlant.

    drake-venv/bin/python benchmarks/drake_comparison.py [--duration 2] [--repeat 3]
        [--package-timesteps 1e-4 5e-5 2.5e-5] [--drake-timesteps 2e-4 1e-4 5e-5]

Drake is not a dependency of the package: install it next to the package in a virtualenv of its
own (python3 -m venv drake-venv && drake-venv/bin/pip install drake && drake-venv/bin/pip install
-e .); without pydrake the script stops with a one-line message saying so.

What runs, in one process: the balanced Scotch yoke (the paper's parameters, scotch_yoke_sim's
`Params()`, springs on, no friction) at the constant design speed w = 10 pi rad/s for
`--duration` seconds (a whole number of revolutions), from phi = 0,
  (a) through the package's public run path (runner.constant_speed.run_case: the crank angle
      prescribed as phi_R = w t, MuJoCo's step set by Numerics(timestep=...), no recording), and
  (b) in Drake: a discrete MultibodyPlant with the SAP solver. The crank turns on a revolute
      joint O at the world, the yoke slides on a prismatic rail joint in the world (along y),
      the block slides in the yoke's slot on a prismatic joint (along x) and a ball constraint
      joins it to the crank pin A, closing the loop (SAP is the Drake solver that takes
      constraints; the block does not rotate, so the ball is revolute A). Masses, crank centre
      of mass and inertia are the package's (crank: I_S1 about z, 1e-3 I_S1 about its axis, like
      model/plant.py; the block and yoke translate only, so their inertia does not matter). The
      springs are one linear PrismaticSpring on the rail of stiffness k (eq. 14) and free length
      at s = 0: the package's four compression-only tendon springs (two pairs of k each, one
      pair per half-stroke) give the same force -k s as long as the springs seated at s = 0
      stay in contact, which they do with the balanced set and this motion. The crank is held at
      phi_R = w t by a joint actuator with PD gains, which SAP treats implicitly (stiff gains
      are stable at any step), its desired state from a first-order-hold trajectory source.
Before any timing, Drake's model is checked against the closed forms: the balanced mechanism
and the unbalanced one (no springs, |F01| varying 197-691 N over the revolution) must give
|F01| within CHECK_REL_ERROR of analytic at a step of 1e-4 s.

What is measured, for each engine and time step: the wall time of the whole run (building the
model, stepping, reading the reaction; the best of `--repeat` tries, the configurations taken
in turn so that a disturbance of the shared machine hits them alike), the steps simulated, the
largest speed deviation |phi' - w| and the reaction error: the largest | |F01| - closed form |
[N] over the last full revolution, the closed form being analytic.constant_speed_reaction_
magnitudes at the simulated crank angles (for Drake the angle at the start of the step whose
reaction it is; for the balanced set a constant anyway, analytic.balanced_reactions). The
package's F01 is its trace column (the run's full-rate window); Drake's is the revolute joint O's
reaction from MultibodyPlant.get_reaction_forces_output_port (the world's force on the crank
at O, expressed in the crank's frame, rotated to world axes). Drake runs to the last revolution
in one AdvanceTo, then one step per AdvanceTo to read the reaction after each (about 30 us per
step of that revolution, a few percent of Drake's time at the default 2 s).

Then each Drake step is paired with the package's largest step whose error is equal or smaller
(the package at equal-or-better accuracy), and, the other way round, each package step with
Drake's largest step of equal-or-smaller error; the speed ratio package/Drake of a pair is
Drake's wall time over the package's. The headline is the first kind of pair for the middle
Drake step given.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass
from importlib import metadata

import numpy as np

from scotch_yoke_sim.config.settings import Case
from scotch_yoke_sim.metrics.constant_speed import last_cycle
from scotch_yoke_sim.model import analytic
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.model.plant import Numerics
from scotch_yoke_sim.model.trace import in_plane
from scotch_yoke_sim.runner.constant_speed import run_case

INSTALL = ("python3 -m venv drake-venv && drake-venv/bin/pip install drake && "
           "drake-venv/bin/pip install -e .")
DRAKE_KP_N_M_PER_RAD = 1e6
"""Drake's crank drive: proportional gain of SAP's implicit PD controller [N m / rad]."""
DRAKE_KD_N_M_S_PER_RAD = 1e4
"""Drake's crank drive: derivative gain [N m s / rad] (a time constant kd / kp of 10 ms)."""
CHECK_TIMESTEP_S = 1e-4
"""Time step of the check of Drake's model [s]."""
CHECK_REL_ERROR = 5e-4
"""Largest | |F01| - closed form | / max closed form allowed in the check of Drake's model [-]."""
BLOCK_SIDE_M, YOKE_SIDE_M = 0.02, 0.05
"""Sides of the cubes whose unit inertia the block and the yoke get in Drake [m] (they only
translate: any valid inertia gives the same motion and reactions)."""


def import_drake():
    """pydrake's modules this benchmark uses, or exit with a one-line message."""
    try:
        from pydrake.math import RotationMatrix  # noqa: F401  (pydrake itself importable)
        from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
        from pydrake.multibody.tree import (PdControllerGains, PrismaticJoint, PrismaticSpring, RevoluteJoint,
                                            RotationalInertia, SpatialInertia, UnitInertia, default_model_instance)
        from pydrake.systems.analysis import Simulator
        from pydrake.systems.framework import DiagramBuilder
        from pydrake.systems.primitives import TrajectorySource
        from pydrake.trajectories import PiecewisePolynomial
    except ImportError as exc:
        sys.exit(f"drake_comparison: pydrake is not importable ({exc}); install Drake in a separate virtualenv "
                 f"({INSTALL}) and run this script with drake-venv/bin/python")
    return dict(AddMultibodyPlant=AddMultibodyPlant, MultibodyPlantConfig=MultibodyPlantConfig,
                PdControllerGains=PdControllerGains, PrismaticJoint=PrismaticJoint, PrismaticSpring=PrismaticSpring,
                RevoluteJoint=RevoluteJoint, RotationalInertia=RotationalInertia, SpatialInertia=SpatialInertia,
                UnitInertia=UnitInertia, default_model_instance=default_model_instance, Simulator=Simulator,
                DiagramBuilder=DiagramBuilder, TrajectorySource=TrajectorySource,
                PiecewisePolynomial=PiecewisePolynomial)


@dataclass
class Row:
    """One engine at one time step."""

    engine: str
    timestep_s: float
    steps: int
    wall_s: float
    F01_error_N: float
    speed_deviation_rad_s: float


def revolutions(params: Params, duration_s: float) -> int:
    """The whole number of crank revolutions in `duration_s` at the design speed (else exit)."""
    period_s = 2 * math.pi / abs(params.design_speed)
    n = round(duration_s / period_s)
    if n < 2 or abs(n * period_s - duration_s) > 1e-9 * duration_s:
        sys.exit(f"drake_comparison: --duration {duration_s:g} s must be a whole number (>= 2) of revolutions "
                 f"of {period_s:g} s")
    return n


def run_package(params: Params, timestep_s: float, duration_s: float) -> Row:
    """The balanced case through run_case at constant design speed, no friction, no recording."""
    t0 = time.perf_counter()
    p, result, _ = run_case(Case("balanced", True, False), params, Numerics(timestep=timestep_s),
                            cycles=revolutions(params, duration_s), record_rate_hz=None)
    wall_s = time.perf_counter() - t0
    if not result.complete:
        raise RuntimeError(f"package run at dt {timestep_s:g} s did not complete: {result.reason}")
    trace = result.trace
    sl = last_cycle(trace, p.design_speed)
    phi, dphi = trace["phi"][sl], trace["dphi"][sl]
    F01 = in_plane(trace["F01"][sl])
    closed = analytic.constant_speed_reaction_magnitudes(p, phi)["F01"]
    return Row("package", timestep_s, result.steps, wall_s, float(np.abs(F01 - closed).max()),
               float(np.abs(dphi - p.design_speed).max()))


class DrakeYoke:
    """The Scotch yoke as a discrete (SAP) MultibodyPlant with its crank drive, ready to simulate."""

    def __init__(self, dk: dict, params: Params, timestep_s: float, duration_s: float) -> None:
        p, l, w = params, params.crank_length, params.design_speed
        builder = dk["DiagramBuilder"]()
        config = dk["MultibodyPlantConfig"](time_step=timestep_s, discrete_contact_approximation="sap")
        plant, _ = dk["AddMultibodyPlant"](config, builder)
        SpatialInertia, UnitInertia = dk["SpatialInertia"], dk["UnitInertia"]
        crank = plant.AddRigidBody("crank", SpatialInertia.MakeFromCentralInertia(
            p.crank_mass, [p.r_S1, 0.0, 0.0], dk["RotationalInertia"](1e-3 * p.I_S1, p.I_S1, p.I_S1)))
        block = plant.AddRigidBody("block", SpatialInertia(
            p.block_mass, [0.0, 0.0, 0.0], UnitInertia.SolidBox(BLOCK_SIDE_M, BLOCK_SIDE_M, BLOCK_SIDE_M)))
        yoke = plant.AddRigidBody("yoke", SpatialInertia(
            p.yoke_mass, [0.0, 0.0, 0.0], UnitInertia.SolidBox(YOKE_SIDE_M, YOKE_SIDE_M, YOKE_SIDE_M)))
        world = plant.world_frame()
        self.O = plant.AddJoint(dk["RevoluteJoint"]("O", world, crank.body_frame(), [0.0, 0.0, 1.0], 0.0))
        self.rail = plant.AddJoint(dk["PrismaticJoint"]("rail", world, yoke.body_frame(), [0.0, 1.0, 0.0], damping=0.0))
        self.slot = plant.AddJoint(dk["PrismaticJoint"]("slot", yoke.body_frame(), block.body_frame(),
                                                        [1.0, 0.0, 0.0], damping=0.0))
        if p.k_active > 0:  # the springs' total force -k s on the yoke, along the rail
            plant.AddForceElement(dk["PrismaticSpring"](self.rail, 0.0, p.k_active))
        drive = plant.AddJointActuator("drive", self.O)
        drive.set_controller_gains(dk["PdControllerGains"](p=DRAKE_KP_N_M_PER_RAD, d=DRAKE_KD_N_M_S_PER_RAD))
        plant.AddBallConstraint(crank, [l, 0.0, 0.0], block, [0.0, 0.0, 0.0])  # joint A closes the loop
        plant.Finalize()
        end_s = duration_s + 1.0  # the desired state phi_R = w t, phi_R' = w, past the run's end
        phi_R = dk["PiecewisePolynomial"].FirstOrderHold([0.0, end_s], np.array([[0.0, w * end_s]]))
        source = builder.AddSystem(dk["TrajectorySource"](phi_R, output_derivative_order=1))
        builder.Connect(source.get_output_port(), plant.get_desired_state_input_port(dk["default_model_instance"]()))
        self.plant, self.params, self.timestep_s = plant, p, timestep_s
        self.simulator = dk["Simulator"](builder.Build())
        self.context = plant.GetMyMutableContextFromRoot(self.simulator.get_mutable_context())
        # a consistent start: phi = 0 at speed w, so s = l sin phi = 0, s' = l w; the block at x = l, x' = 0
        self.O.set_angle(self.context, 0.0)
        self.O.set_angular_rate(self.context, w)
        self.rail.set_translation(self.context, 0.0)
        self.rail.set_translation_rate(self.context, l * w)
        self.slot.set_translation(self.context, l)
        self.slot.set_translation_rate(self.context, 0.0)

    def run(self, duration_s: float) -> dict[str, np.ndarray | int]:
        """Simulate; return, for each step of the last revolution, the crank angle at its start
        [rad], the crank speed at its end [rad/s] and the step's |F01| in the plane [N], and the
        steps simulated."""
        h, w = self.timestep_s, self.params.design_speed
        n = int(round(duration_s / h))
        n_rev = int(round(2 * math.pi / abs(w) / h))
        port, joint, ctx = self.plant.get_reaction_forces_output_port(), int(self.O.index()), self.context
        child = self.O.frame_on_child()
        phi, dphi, F01 = (np.empty(n_rev) for _ in range(3))
        self.simulator.Initialize()
        self.simulator.AdvanceTo((n - n_rev) * h)
        for i in range(n_rev):
            phi[i] = self.O.get_angle(ctx)
            self.simulator.AdvanceTo((n - n_rev + i + 1) * h)
            # the reaction of the step just taken (MultibodyPlant's sampled output ports), on the
            # crank at O in the crank's frame; rotated to world axes
            f_W = child.CalcRotationMatrixInWorld(ctx).multiply(port.Eval(ctx)[joint].translational())
            F01[i] = math.hypot(f_W[0], f_W[1])
            dphi[i] = self.O.get_angular_rate(ctx)
        return {"phi": phi, "dphi": dphi, "F01": F01, "steps": n}


def run_drake(dk: dict, params: Params, timestep_s: float, duration_s: float) -> Row:
    """The balanced case in Drake at constant design speed: the whole run timed."""
    t0 = time.perf_counter()
    out = DrakeYoke(dk, params, timestep_s, duration_s).run(duration_s)
    wall_s = time.perf_counter() - t0
    closed = analytic.constant_speed_reaction_magnitudes(params, out["phi"])["F01"]
    return Row("Drake", timestep_s, int(out["steps"]), wall_s, float(np.abs(out["F01"] - closed).max()),
               float(np.abs(out["dphi"] - params.design_speed).max()))


def check_drake(dk: dict, params: Params) -> None:
    """Drake's |F01| against the closed form, balanced and unbalanced, over two revolutions at
    CHECK_TIMESTEP_S; exits if either is off by more than CHECK_REL_ERROR."""
    duration_s = 2 * 2 * math.pi / abs(params.design_speed)
    for springs in (True, False):
        p = params.replace(springs=springs)
        out = DrakeYoke(dk, p, CHECK_TIMESTEP_S, duration_s).run(duration_s)
        # a step's reaction goes with the crank angle at the step's start (SAP linearises
        # about the start; against the end or the mid-angle the unbalanced error is 10-20 times larger)
        closed = analytic.constant_speed_reaction_magnitudes(p, out["phi"])["F01"]
        rel = float(np.abs(out["F01"] - closed).max() / closed.max())
        name = "balanced" if springs else "unbalanced"
        print(f"check of Drake's model, {name}, h {CHECK_TIMESTEP_S:g} s: |F01| {out['F01'].min():.3f}-"
              f"{out['F01'].max():.3f} N, closed form {closed.min():.3f}-{closed.max():.3f} N, "
              f"largest error {rel:.1e} of the peak")
        if not rel <= CHECK_REL_ERROR:
            sys.exit(f"drake_comparison: Drake's {name} |F01| is off the closed form by {rel:.1e} of its peak "
                     f"(> {CHECK_REL_ERROR:g}): the Drake model is wrong, nothing timed")


def pairs(finer: list[Row], coarser: list[Row]) -> list[tuple[Row, Row]]:
    """Each row of `coarser` with the row of `finer` of the largest step whose error is equal or
    smaller (rows without such a partner are left out)."""
    out = []
    for c in coarser:
        ok = [f for f in finer if f.F01_error_N <= c.F01_error_N]
        if ok:
            out.append((max(ok, key=lambda r: r.timestep_s), c))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=2.0, help="simulated time [s], whole revolutions (2)")
    ap.add_argument("--repeat", type=int, default=3, help="tries per configuration; the best counts (3)")
    ap.add_argument("--package-timesteps", type=float, nargs="+", default=[1e-4, 5e-5, 2.5e-5])
    ap.add_argument("--drake-timesteps", type=float, nargs="+", default=[2e-4, 1e-4, 5e-5])
    args = ap.parse_args()
    dk = import_drake()
    params = Params()
    revolutions(params, args.duration)
    F01_closed_N = analytic.balanced_reactions(params)[0]
    print(f"mujoco {metadata.version('mujoco')}, drake {metadata.version('drake')}; balanced yoke at "
          f"w = {params.design_speed:.4f} rad/s for {args.duration:g} s, no friction; closed-form "
          f"|F01| = {F01_closed_N:.3f} N (constant)")
    check_drake(dk, params)

    configs = [("package", h) for h in args.package_timesteps] + [("Drake", h) for h in args.drake_timesteps]
    best: dict[tuple[str, float], Row] = {}
    for _ in range(args.repeat):
        for engine, h in configs:  # in turn, so that the machine's load falls on all alike
            row = (run_package(params, h, args.duration) if engine == "package"
                   else run_drake(dk, params, h, args.duration))
            key = (engine, h)
            if key not in best or row.wall_s < best[key].wall_s:
                best[key] = row
    rows = [best[k] for k in configs]

    print(f"\nengine   time step [s]   steps   wall [s] (best of {args.repeat})   us/step   "
          "|F01| error [N]   speed dev. [rad/s]")
    for r in rows:
        print(f"{r.engine:8s} {r.timestep_s:13.2e} {r.steps:7d} {r.wall_s:20.3f} {1e6 * r.wall_s / r.steps:9.1f}"
              f" {r.F01_error_N:17.2e} {r.speed_deviation_rad_s:20.1e}")

    package = [r for r in rows if r.engine == "package"]
    drake = [r for r in rows if r.engine == "Drake"]

    def show(title: str, found: list[tuple[Row, Row]], package_first: bool) -> None:
        print(f"\n{title}")
        if not found:
            print("  (no pair: widen the time steps)")
        for a, b in found:
            pk, dr = (a, b) if package_first else (b, a)
            print(f"  package dt {pk.timestep_s:.2e} s (error {pk.F01_error_N:.2e} N, {pk.wall_s:.3f} s) vs "
                  f"Drake h {dr.timestep_s:.2e} s (error {dr.F01_error_N:.2e} N, {dr.wall_s:.3f} s): "
                  f"package {dr.wall_s / pk.wall_s:.2f}x Drake's speed")

    conservative = pairs(package, drake)
    show("pairs with the package at equal or better accuracy (speed ratio package/Drake = Drake wall / package wall):",
         conservative, True)
    show("pairs with Drake at equal or better accuracy:", pairs(drake, package), False)

    middle = sorted(args.drake_timesteps)[len(args.drake_timesteps) // 2]
    headline = [(pk, dr) for pk, dr in conservative if dr.timestep_s == middle]
    if headline:
        pk, dr = headline[0]
        print(f"\nspeed ratio package/Drake at equal reaction accuracy: {dr.wall_s / pk.wall_s:.1f}x, for the package "
              f"at dt {pk.timestep_s:.2e} s (|F01| error {pk.F01_error_N:.1e} N) against Drake at h "
              f"{dr.timestep_s:.2e} s ({dr.F01_error_N:.1e} N), {args.duration:g} s simulated")
    else:
        print(f"\nno package time step matches Drake's h {middle:.2e} s at equal or better accuracy: add a smaller one")


if __name__ == "__main__":
    main()
