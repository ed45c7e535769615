"""Motor and bearing sizing for a speed or a duty cycle (`scotch-yoke size-motor`).

The mechanism runs with four spring sets, each at the duty's quasi-static operating points
(config.duty: a hold is one constant speed, a ramp is cut into pieces, each three Gauss-Legendre
speeds, and the duty's extremes run at zero time), every point a batched constant-speed run with
bearing friction (the case "unbalanced_friction" or "balanced_friction"), its last revolution
analysed (metrics.drive):

    "unbalanced"  no springs;
    "eq14"        eq. 14's k = m3 w0^2 (w0 the mechanism's design speed: the paper's springs);
    "k*"          the band's minimax k* = m3 (w_min^2 + w_max^2) / 2 over the duty's speeds;
    "k_rms"       the duty's RMS-optimal k = m3 E_t[w^2] (rms_optimal_stiffness).

A ramp's pieces are each spring set's own: the ramp is cut where a figure is not smooth in the
speed (model.drive_loads.breakpoints: the slot's and rail's kink at w = sqrt(k / m3), where the
friction's reactions pass through 0, the regenerated energy's onsets) and each piece halved until
the 3-point rule of the closed forms is converged (config.duty.pieces), so every duty figure is
its exact duty integral to about 1e-5 (measured on the closed forms: 1e-6 for the shipped
band_duty, 9e-6 for a duty of ramps alone).

The points' figures are combined over the duty (duty_figures.combine): the RMS torque by time,
sqrt(int rms(w)^2 dt / T); peaks as the largest (the zero-time extremes count); the mean power by
time; energies by revolutions dn = w dt / 2 pi; a bearing's equivalent load as its
revolution-weighted p-mean (ISO 281), the life then in hours at the duty's revolutions per hour. The check
(SpringSetResult.off, CHECKED) compares them with the exact duty integrals of the closed forms
(closed_form_duty: scipy's adaptive quad_vec over each ramp, to 1e-6), not with the same nodes.

The points leave out the ramps' acceleration torque; the motor's verdict adds its bound, max
|phi''| (Delta_max + J_d), to the peak torque (J_d = the motor's rotor inertia times its gear
ratio squared, Delta_max the mechanism's largest inertia on the crank, eq. 5), so a heavier rotor
shows in the peak. A step of the speed has no finite acceleration: `plan` refuses a duty with
one (give the step a ramp). The motor's speed is the duty's top speed.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import numpy as np

from ..config import duty as duties
from ..config.duty import Duty, OperatingPoint
from ..metrics.catalogue import Figure, declare
from ..model import analytic, drive_loads
from ..model.params import Params
from ..model.plant import Numerics
from ..runner.sweep import run_batch
from ..sizing.bearings import Bearing
from ..config.catalogue import Catalogue
from ..sizing.motor import Load, Motor, Verdict, verdict
from . import spring_design as design
from .duty_figures import BEARING_KEYS, combine, exact, integrand
from .spring_design import DesignError

SPRING_SETS = ("unbalanced", "eq14", "k*", "k_rms")
LABELS = {"unbalanced": "unbalanced (no springs)", "eq14": "eq. 14 (tuned for w0)", "k*": "k* (band minimax)",
          "k_rms": "k_rms (duty RMS-optimal)"}
CASES = {name: ("unbalanced_friction" if name == "unbalanced" else "balanced_friction", None) for name in SPRING_SETS}
FRICTION = True
"""Every case of CASES runs with bearing friction (the closed forms' `friction`)."""
JOINTS = {"O": "crank bearing O", "A": "pin bearing A"}
REL_TOL, ABS_TOL = 1e-3, 1e-3
"""Simulated duty figures against their closed forms: within max(REL_TOL |closed|, ABS_TOL)."""
CHECKED = ("input_torque_rms", "input_torque_peak", "power_mean", "power_peak", "power_min", "energy_per_cycle",
           "regenerated_energy_per_cycle", "shaking_force_max", "slot_sliding_work_per_rev",
           "rail_sliding_work_per_rev", *BEARING_KEYS)
"""The duty figures compared with their closed forms."""

declare(
    Figure("energy_per_cycle", "J", "input energy over one duty cycle (the points' energy per revolution times "
                                    "their revolutions)"),
    Figure("regenerated_energy_per_cycle", "J", "the negative part of the input energy over one duty cycle"),
    Figure("revolutions_per_cycle", "1", "crank revolutions over one duty cycle"),
    Figure("acceleration_peak", "rad/s^2", "largest |crank acceleration| of the duty (its ramps; 0 for a hold)"),
    *(Figure(f"{name}_closed_form", unit, f"{name}: the exact duty integral (or extreme) of the closed forms "
                                          "(model.drive_loads)")
      for name, unit in (("input_torque_rms", "N m"), ("input_torque_peak", "N m"), ("power_mean", "W"),
                         ("power_peak", "W"), ("power_min", "W"), ("energy_per_cycle", "J"),
                         ("regenerated_energy_per_cycle", "J"), ("shaking_force_max", "N"),
                         ("slot_sliding_work_per_rev", "J"), ("rail_sliding_work_per_rev", "J"),
                         *((key, "N") for key in BEARING_KEYS))),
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


def step_refusal(duty: Duty, source: str = "the duty") -> str | None:
    """Why size-motor refuses `duty` (its first step of the speed, named), None when it has none."""
    if not duty.steps():
        return None
    i = duty.steps()[0]
    t, a, b = duty.times[i], duty.speeds[i], duty.speeds[i + 1]
    return (f"{source}: points[{i}] = [{t:g}, {a:g}] and points[{i + 1}] = [{t:g}, {b:g}] are a step of the speed "
            "(two points at one time), which is not allowed in size-motor: its peak-torque check adds the duty's "
            "largest acceleration times the inertia, and a step's is unbounded. Give the step a ramp (the second "
            f"point a little later, e.g. [{t + 0.1:g}, {b:g}] for a 0.1 s ramp)")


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

    @functools.cached_property
    def points(self) -> dict[str, tuple[OperatingPoint, ...]]:
        """Each spring set's operating points: its ramps cut at its own breakpoints and halved until
        its closed forms' 3-point rule converges (config.duty.pieces), its extremes at zero time."""
        def edges(name: str) -> Callable[[float, float], list[float]]:
            f = self.integrand(name)
            return lambda lo, hi: duties.pieces(lo, hi, self.breakpoints(name, lo, hi), f)
        return {name: self.duty.operating_points(edges(name)) for name in SPRING_SETS}

    @property
    def runs(self) -> int:
        """Constant-speed runs of the study (one per spring set and distinct speed)."""
        return sum(len({op.speed for op in pts}) for pts in self.points.values())

    @functools.cached_property
    def stiffnesses(self) -> dict[str, float]:
        lo, hi = self.duty.speed_range
        return {"unbalanced": 0.0, "eq14": design.eq14_stiffness(self.params, self.params.design_speed),
                "k*": design.optimal_stiffness(self.params, lo, hi),
                "k_rms": rms_optimal_stiffness(self.params, self.duty)}

    def stiffness(self) -> dict[str, float]:
        """Pair stiffness [N/m] of each spring set (0: unbalanced)."""
        return dict(self.stiffnesses)

    def mechanism(self, name: str) -> Params:
        """The mechanism with spring set `name`."""
        return design.mechanism(self.params, self.stiffnesses[name])

    def integrand(self, name: str) -> Callable[[float], np.ndarray]:
        """What a ramp integrates over w for spring set `name` (duty_figures.integrand), memoised."""
        return self._integrands[name]

    def breakpoints(self, name: str, lo: float, hi: float) -> list[float]:
        """Where spring set `name`'s figures are not smooth in w over a ramp lo..hi [rad/s]
        (model.drive_loads.breakpoints), found once for the ramp's pieces and the exact check."""
        key = (name, lo, hi)
        if key not in self._breaks:
            self._breaks[key] = drive_loads.breakpoints(self.mechanism(name), lo, hi, FRICTION)
        return self._breaks[key]

    @functools.cached_property
    def _breaks(self) -> dict[tuple[str, float, float], list[float]]:
        return {}

    @functools.cached_property
    def _integrands(self) -> dict[str, Callable[[float], np.ndarray]]:
        return {name: integrand(self.mechanism(name), FRICTION) for name in SPRING_SETS}

    @property
    def revolutions_per_hour(self) -> float:
        """The crank's revolutions per hour, the duty repeated [1/h]."""
        return self.duty.revolutions() / self.duty.duration * 3600.0

    @property
    def speed_peak(self) -> float:
        """The duty's top crank speed [rad/s]: the motor's speed check is N times it."""
        return self.duty.speed_range[1]

    @property
    def inertia_peak(self) -> float:
        """Delta_max, the mechanism's largest inertia on the crank without a motor [kg m^2] (eq. 5)."""
        p = self.params.replace(drive_inertia=0.0)
        return float(analytic.inertia(p, 0.0))

    @property
    def acceleration_peak(self) -> float:
        """The duty's largest |phi''| [rad/s^2] over its ramps (a step is refused by `plan`): each
        segment's slope, read at the point that starts it (config.duty.Duty.acceleration)."""
        return float(np.max(np.abs(self.duty.acceleration(np.array(self.duty.times)))))


def plan(params: Params, duty: Duty, catalogue: Catalogue, numerics: Numerics = Numerics(),
         cycles: int = 2, duty_source: str = "the duty") -> SizingStudy:
    """The study; DesignError when the springs are not a perfect set (each set replaces them) or
    the duty has a step (step_refusal, naming `duty_source`)."""
    if not params.perfect_springs:
        raise DesignError("spring_factor_* and seat_gap_* are not allowed here: size-motor replaces the springs "
                          "by perfect sets and compares them with their closed forms")
    refusal = step_refusal(duty, duty_source)
    if refusal is not None:
        raise DesignError(refusal)
    return SizingStudy(params, duty, catalogue, numerics, cycles)


def planned_seconds(study: SizingStudy) -> float:
    """Simulated seconds of the whole study [s]."""
    return sum(study.cycles * 2 * math.pi / w for pts in study.points.values() for w in {op.speed for op in pts})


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
    variants = [v for name in SPRING_SETS
                for v in design.speed_variants(study.params, {name: study.stiffnesses[name]},
                                               sorted({op.speed for op in study.points[name]}), CASES,
                                               study.numerics, study.cycles)]
    rows = run_batch([(name, s) for name, _, s in variants], nthread=nthread, progress=progress)
    by: dict[tuple[str, float], tuple[dict[str, float], dict[str, float]]] = {}
    for (_, key, _), row in zip(variants, rows):
        if not row.complete:
            raise DesignError(f"the run {row.name} did not complete: {row.reason}")
        case = CASES[key[0]][0] + "."
        sim = {k[len(case):]: float(v) for k, v in row.figures.items() if k.startswith(case)}
        closed = {k.removesuffix("_analytic"): v for k, v in sim.items() if k.endswith("_analytic")}
        by[key] = (sim, closed)
    return [PointFigures(name, op, *by[(name, op.speed)]) for name in SPRING_SETS for op in study.points[name]]


def closed_form_duty(study: SizingStudy, name: str) -> dict[str, float]:
    """The exact duty figures of spring set `name` from the closed forms (duty_figures.exact).
    Its peaks are the extremes' (every speed of the duty's points): each peak figure grows with
    |k - m3 w^2| and with w^2 (inertial loads and friction) and so, over a ramp, is largest
    (power_min: least) at one of its ends (tests/studies/test_motor_sizing.py checks this against
    the ramps' interior points)."""
    return exact(study.duty, study.mechanism(name), FRICTION, study.integrand(name),
                 lambda lo, hi: study.breakpoints(name, lo, hi))


@dataclass(frozen=True)
class SpringSetResult:
    """One spring set over the duty: its stiffness [N/m], simulated duty figures and their exact
    closed-form duty integrals (closed_form_duty), each motor's verdict and each (joint,
    bearing)'s life."""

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
    the ramps' acceleration torque bound max |phi''| (Delta_max + J_d) [N m], the duty's top speed."""
    accel = study.acceleration_peak * (study.inertia_peak + motor.drive_inertia)
    return Load(figures["input_torque_rms"], figures["input_torque_peak"] + accel, study.speed_peak,
                figures["power_mean"])


def results(study: SizingStudy, points: Sequence[PointFigures]) -> list[SpringSetResult]:
    """Per spring set: the duty's figures, the motors' verdicts and the bearings' lives."""
    out = []
    for name, k in study.stiffness().items():
        sim = combine([(pf.point, pf.simulated) for pf in points if pf.spring_set == name])
        sim["acceleration_peak"] = study.acceleration_peak
        verdicts = tuple(verdict(m, motor_load(study, sim, m)) for m in study.catalogue.motors)
        lives = {(j, b.name): _life(b, sim[f"bearing_{j}_load_{b.type}"], study.revolutions_per_hour)
                 for j in JOINTS for b in study.catalogue.bearings}
        out.append(SpringSetResult(name, k, sim, closed_form_duty(study, name), verdicts, lives))
    return out


def _life(b: Bearing, load: float, per_hour: float) -> tuple[float, float]:
    return b.life_revolutions(load), b.life_hours(load, per_hour)


__all__ = ["CASES", "CHECKED", "JOINTS", "LABELS", "PointFigures", "SPRING_SETS", "SizingStudy", "SpringSetResult",
           "closed_form_duty", "combine", "motor_load", "plan", "planned_seconds", "results", "rms_optimal_stiffness",
           "simulate", "step_refusal"]
