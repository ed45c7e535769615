"""Motor and bearing sizing for a speed or a duty cycle (`scotch-yoke size-motor`).

The mechanism runs with four spring sets, each at the duty's quasi-static operating points
(config.duty: a hold is one constant speed, a ramp three Gauss-Legendre speeds), every point a
batched constant-speed run with bearing friction (the case "unbalanced_friction" or
"balanced_friction"), its last revolution analysed (metrics.drive):

    "unbalanced"  no springs;
    "eq14"        eq. 14's k = m3 w0^2 (w0 the mechanism's design speed: the paper's springs);
    "k*"          the band's minimax k* = m3 (w_min^2 + w_max^2) / 2 over the duty's speeds;
    "k_rms"       the duty's RMS-optimal k = m3 E_t[w^2] (rms_optimal_stiffness).

The points' figures are combined over the duty (combine): the RMS torque by time, sqrt(sum t_i
rms_i^2 / T); peaks as the largest; the mean power by time; energies by revolutions n_i = w_i t_i
/ 2 pi; a bearing's equivalent load as its revolution-weighted p-mean (ISO 281), the life then
in hours at the duty's revolutions per hour. The same combination of the points' closed forms
(model.drive_loads) checks the simulated duty figures. The points leave out the ramps'
acceleration torque; the motor's verdict adds its bound, max |phi''| (Delta_max + J_d), to the
peak torque (J_d = the motor's rotor inertia times its gear ratio squared, Delta_max the
mechanism's largest inertia on the crank, eq. 5), so a heavier rotor shows in the peak.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import numpy as np

from ..config.duty import Duty, OperatingPoint
from ..metrics.catalogue import Figure, declare
from ..metrics.drive import BEARING_EXPONENTS
from ..model import analytic
from ..model.params import Params
from ..model.plant import Numerics
from ..runner.sweep import run_batch
from ..sizing.bearings import Bearing
from ..config.catalogue import Catalogue
from ..sizing.motor import Load, Motor, Verdict, verdict
from . import spring_design as design
from .spring_design import DesignError

SPRING_SETS = ("unbalanced", "eq14", "k*", "k_rms")
LABELS = {"unbalanced": "unbalanced (no springs)", "eq14": "eq. 14 (tuned for w0)", "k*": "k* (band minimax)",
          "k_rms": "k_rms (duty RMS-optimal)"}
CASES = {name: ("unbalanced_friction" if name == "unbalanced" else "balanced_friction", None) for name in SPRING_SETS}
JOINTS = {"O": "crank bearing O", "A": "pin bearing A"}
REL_TOL, ABS_TOL = 1e-3, 1e-3
"""Simulated duty figures against their closed forms: within max(REL_TOL |closed|, ABS_TOL)."""

CHECKED = ("input_torque_rms", "input_torque_peak", "power_mean", "energy_per_cycle",
           *(f"bearing_{j}_load_{kind}" for j in JOINTS for kind in BEARING_EXPONENTS))
"""The duty figures compared with their closed forms."""

declare(
    Figure("energy_per_cycle", "J", "input energy over one duty cycle (the points' energy per revolution times "
                                    "their revolutions)"),
    Figure("regenerated_energy_per_cycle", "J", "the negative part of the input energy over one duty cycle"),
    Figure("revolutions_per_cycle", "1", "crank revolutions over one duty cycle"),
    Figure("acceleration_peak", "rad/s^2", "largest |crank acceleration| of the duty (its ramps and steps' "
                                           "ramps; 0 for a hold)"),
    *(Figure(f"{name}_closed_form", unit, f"{name} over the duty from the points' closed forms (model.drive_loads)")
      for name, unit in (("input_torque_rms", "N m"), ("input_torque_peak", "N m"), ("power_mean", "W"),
                         ("energy_per_cycle", "J"),
                         *((f"bearing_{j}_load_{kind}", "N") for j in JOINTS for kind in BEARING_EXPONENTS))),
    Figure("motor_torque_rms", "N m", "RMS torque at the motor shaft, |tau| / (N eta) (sizing.motor)"),
    Figure("motor_torque_peak", "N m", "peak torque at the motor shaft, with the ramps' acceleration torque bound"),
    Figure("motor_speed_peak", "rad/s", "largest motor speed, N |w|"),
    Figure("motor_continuous_limit", "N m", "the motor's continuous torque at its peak speed"),
    Figure("copper_loss_mean", "W", "mean copper loss R (tau_m,rms / k_t)^2"),
    Figure("copper_energy_per_cycle", "J", "copper loss over one duty cycle"),
    Figure("bearing_load", "N", "a bearing's ISO 281 equivalent load over the duty (revolution-weighted p-mean)"),
    Figure("bearing_life_revolutions", "1", "ISO 281 basic rating life L10 [revolutions]"),
    Figure("bearing_life_hours", "h", "ISO 281 basic rating life L10 at the duty's revolutions per hour"),
)


def rms_optimal_stiffness(p: Params, duty: Duty) -> float:
    """The pair stiffness [N/m] that minimises the duty's time-weighted mean square of the residual
    torque 0.5 l^2 (k - m3 w^2) sin(2 phi): d/dk E_t[(k - m3 w^2)^2] = 0 at k = m3 E_t[w^2]."""
    return p.yoke_mass * duty.mean_square_speed()


@dataclass(frozen=True)
class SizingStudy:
    """What size-motor runs: the mechanism `params` (its springs replaced by each spring set, its
    design_speed w0 the one eq. 14 tunes for), the duty, the catalogue, numerics and revolutions
    per run (the last analysed)."""

    params: Params
    duty: Duty
    catalogue: Catalogue
    numerics: Numerics = Numerics()
    cycles: int = 2

    @property
    def points(self) -> tuple[OperatingPoint, ...]:
        return self.duty.operating_points()

    def stiffness(self) -> dict[str, float]:
        """Pair stiffness [N/m] of each spring set (0: unbalanced)."""
        lo, hi = self.duty.speed_range
        return {"unbalanced": 0.0, "eq14": design.eq14_stiffness(self.params, self.params.design_speed),
                "k*": design.optimal_stiffness(self.params, lo, hi),
                "k_rms": rms_optimal_stiffness(self.params, self.duty)}

    @property
    def revolutions_per_hour(self) -> float:
        """The crank's revolutions per hour, the duty repeated [1/h]."""
        return self.duty.revolutions() / self.duty.duration * 3600.0

    @property
    def inertia_peak(self) -> float:
        """Delta_max, the mechanism's largest inertia on the crank without a motor [kg m^2] (eq. 5)."""
        p = self.params.replace(drive_inertia=0.0)
        return float(analytic.inertia(p, 0.0))

    @property
    def acceleration_peak(self) -> float:
        """The duty's largest |phi''| [rad/s^2] over its ramps (a step has none: it is taken as held):
        each segment's slope, read at the point that starts it (config.duty.Duty.acceleration)."""
        return float(np.max(np.abs(self.duty.acceleration(np.array(self.duty.times)))))


def plan(params: Params, duty: Duty, catalogue: Catalogue, numerics: Numerics = Numerics(),
         cycles: int = 2) -> SizingStudy:
    """The study; DesignError when the springs are not a perfect set (each set replaces them)."""
    if not params.perfect_springs:
        raise DesignError("spring_factor_* and seat_gap_* are not allowed here: size-motor replaces the springs "
                          "by perfect sets and compares them with their closed forms")
    return SizingStudy(params, duty, catalogue, numerics, cycles)


def planned_seconds(study: SizingStudy) -> float:
    """Simulated seconds of the whole study [s]."""
    return len(SPRING_SETS) * sum(study.cycles * 2 * math.pi / op.speed for op in study.points)


@dataclass(frozen=True)
class PointFigures:
    """One spring set at one operating point: the point and its simulated and closed-form figures."""

    spring_set: str
    point: OperatingPoint
    simulated: Mapping[str, float]
    closed_form: Mapping[str, float]


def simulate(study: SizingStudy, nthread: int = 0,
             progress: Callable[[float], None] | None = None) -> list[PointFigures]:
    """Every spring set at every operating point, batched (sweep.run_batch)."""
    speeds = sorted({op.speed for op in study.points})
    variants = design.speed_variants(study.params, study.stiffness(), speeds, CASES, study.numerics, study.cycles)
    rows = run_batch([(name, s) for name, _, s in variants], nthread=nthread, progress=progress)
    by: dict[tuple[str, float], tuple[dict[str, float], dict[str, float]]] = {}
    for (_, key, _), row in zip(variants, rows):
        if not row.complete:
            raise DesignError(f"the run {row.name} did not complete: {row.reason}")
        case = CASES[key[0]][0] + "."
        sim = {k[len(case):]: float(v) for k, v in row.figures.items() if k.startswith(case)}
        closed = {k.removesuffix("_analytic"): v for k, v in sim.items() if k.endswith("_analytic")}
        by[key] = (sim, closed)
    return [PointFigures(name, op, *by[(name, op.speed)]) for name in SPRING_SETS for op in study.points]


def combine(points: Sequence[tuple[OperatingPoint, Mapping[str, float]]]) -> dict[str, float]:
    """The duty's figures from its points' (the module docstring): time-weighted RMS and mean,
    largest peaks, revolution-weighted energies and bearing loads."""
    t = np.array([op.seconds for op, _ in points])
    n = np.array([op.revolutions for op, _ in points])
    f = lambda key: np.array([figs[key] for _, figs in points])  # noqa: E731
    out = {"input_torque_rms": float(np.sqrt(np.sum(t * f("input_torque_rms") ** 2) / t.sum())),
           "input_torque_peak": float(f("input_torque_peak").max()),
           "power_mean": float(np.sum(t * f("power_mean")) / t.sum()),
           "power_peak": float(f("power_peak").max()), "power_min": float(f("power_min").min()),
           "energy_per_cycle": float(np.sum(n * f("energy_per_rev"))),
           "regenerated_energy_per_cycle": float(np.sum(n * f("regenerated_energy_per_rev"))),
           "shaking_force_max": float(f("shaking_force_max").max()),
           "shaking_moment_max": float(f("shaking_moment_max").max()),
           "slot_sliding_work_per_rev": float(np.sum(n * f("slot_sliding_work_per_rev")) / n.sum()),
           "rail_sliding_work_per_rev": float(np.sum(n * f("rail_sliding_work_per_rev")) / n.sum()),
           "revolutions_per_cycle": float(n.sum())}
    if all("crank_speed_peak" in figs for _, figs in points):
        out["crank_speed_peak"] = float(f("crank_speed_peak").max())
    for j in JOINTS:
        for kind, p in BEARING_EXPONENTS.items():
            key = f"bearing_{j}_load_{kind}"
            out[key] = float((np.sum(n * f(key) ** p) / n.sum()) ** (1.0 / p))
    return out


@dataclass(frozen=True)
class SpringSetResult:
    """One spring set over the duty: its stiffness [N/m], simulated and closed-form duty figures,
    each motor's verdict and each (joint, bearing)'s life."""

    name: str
    stiffness: float
    simulated: dict[str, float]
    closed_form: dict[str, float]
    verdicts: tuple[Verdict, ...]
    lives: dict[tuple[str, str], tuple[float, float]]  # (joint, bearing) -> (L10 [rev], L10 [h])

    def off(self) -> list[str]:
        """The CHECKED figures farther than max(REL_TOL |closed|, ABS_TOL) from their closed forms."""
        return [k for k in CHECKED
                if not abs(self.simulated[k] - self.closed_form[k]) <= max(REL_TOL * abs(self.closed_form[k]), ABS_TOL)]


def motor_load(study: SizingStudy, figures: Mapping[str, float], motor: Motor) -> Load:
    """What the duty asks of `motor`'s crank side: the simulated RMS torque, the peak torque plus
    the ramps' acceleration torque bound max |phi''| (Delta_max + J_d) [N m], the peak speed."""
    accel = study.acceleration_peak * (study.inertia_peak + motor.drive_inertia)
    speed = figures.get("crank_speed_peak", max(study.duty.speeds))
    return Load(figures["input_torque_rms"], figures["input_torque_peak"] + accel, speed, figures["power_mean"])


def results(study: SizingStudy, points: Sequence[PointFigures]) -> list[SpringSetResult]:
    """Per spring set: the duty's figures, the motors' verdicts and the bearings' lives."""
    out = []
    for name, k in study.stiffness().items():
        mine = [pf for pf in points if pf.spring_set == name]
        sim = combine([(pf.point, pf.simulated) for pf in mine])
        closed = combine([(pf.point, pf.closed_form) for pf in mine])
        sim["acceleration_peak"] = study.acceleration_peak
        verdicts = tuple(verdict(m, motor_load(study, sim, m)) for m in study.catalogue.motors)
        lives = {(j, b.name): _life(b, sim[f"bearing_{j}_load_{b.type}"], study.revolutions_per_hour)
                 for j in JOINTS for b in study.catalogue.bearings}
        out.append(SpringSetResult(name, k, sim, closed, verdicts, lives))
    return out


def _life(b: Bearing, load: float, per_hour: float) -> tuple[float, float]:
    return b.life_revolutions(load), b.life_hours(load, per_hour)


__all__ = ["CASES", "CHECKED", "JOINTS", "LABELS", "PointFigures", "SPRING_SETS", "SizingStudy", "SpringSetResult",
           "combine", "motor_load", "plan", "planned_seconds", "results", "rms_optimal_stiffness", "simulate"]
