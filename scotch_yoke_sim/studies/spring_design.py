"""Spring design for a speed range: the stiffness that minimises the worst residual input torque.

At constant crank speed w a perfect spring set of pair stiffness k leaves the residual input
torque 0.5 l^2 (k - m3 w^2) sin(2 phi) (eq. 6 and 14; x_max = l), of amplitude
    A(k, w) = 0.5 l^2 |k - m3 w^2|.
Over a speed range [w_min, w_max], m3 w^2 runs over [m3 w_min^2, m3 w_max^2] and A is largest at
one of the ends, so the worst residual is 0.5 l^2 max(|k - m3 w_min^2|, |k - m3 w_max^2|). The
two distances add up to m3 (w_max^2 - w_min^2) for any k between the ends, so their maximum is
smallest when they are equal:
    k* = m3 (w_min^2 + w_max^2) / 2          (eq. 14 generalised; w_min = w_max: eq. 14)
    worst residual A* = 0.25 l^2 m3 (w_max^2 - w_min^2),
reached at both ends at once. k* tunes the springs to sqrt(k*/m3), the root mean square of the
ends, not to the middle speed. Eq. 14 at the middle speed w_mid = (w_min + w_max) / 2 leaves
0.5 l^2 m3 (w_max^2 - w_mid^2) at the fast end, more than A* whenever w_min < w_max.

`design()` gives k*, eq. 14's k at w_mid, the pair (stroke, peak force, stored energy, free
length at the model's seats) and the closed-form loads at the range's ends against the
unbalanced mechanism; `verification_variants()` the constant-speed runs that check it
(scotch_yoke_sim.runner.sweep.run_batch), `compare()` their figures against the closed forms.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..model import analytic
from ..model.params import DESIGN_SPEED_RANGE_RAD_S, Params
from ..metrics.catalogue import Figure, declare
from ..model.plant import Numerics, Plant
from ..config.scenario import from_dict
from ..runner.sweep import run_batch
from ..errors import Error


class DesignError(Error, ValueError):
    """A speed range or a mechanism the design cannot take; the message says what is allowed."""


def check_range(w_min: float, w_max: float) -> None:
    """Raise DesignError unless 0 < w_min <= w_max lie within DESIGN_SPEED_RANGE_RAD_S [rad/s]."""
    lo, hi = DESIGN_SPEED_RANGE_RAD_S
    for name, w in (("w_min", w_min), ("w_max", w_max)):
        if not (isinstance(w, (int, float)) and math.isfinite(w) and lo <= w <= hi):
            raise DesignError(f"{name} = {w!r} is not allowed: must be a speed within [{lo:g}, {hi:g}] rad/s")
    if w_min > w_max:
        raise DesignError(f"w_min = {w_min!r} > w_max = {w_max!r} is not allowed: must be w_min <= w_max [rad/s]")


def optimal_stiffness(p: Params, w_min: float, w_max: float) -> float:
    """k* = m3 (w_min^2 + w_max^2) / 2 [N/m] (l^2 / x_max^2 = 1): the pair stiffness with the
    smallest worst residual torque over [w_min, w_max] [rad/s] (module docstring)."""
    return p.yoke_mass * p.crank_length**2 * (w_min**2 + w_max**2) / 2 / p.x_max**2


def eq14_stiffness(p: Params, w: float) -> float:
    """k = m3 l^2 w^2 / x_max^2 [N/m], eq. 14 at one speed w [rad/s]."""
    return p.yoke_mass * p.crank_length**2 * w**2 / p.x_max**2


def worst_residual(p: Params, k: float, w_min: float, w_max: float) -> float:
    """max over [w_min, w_max] of 0.5 l^2 |k - m3 w^2| [N m]: at one of the ends."""
    return max(0.5 * p.crank_length**2 * abs(k - p.yoke_mass * w**2) for w in (w_min, w_max))


@dataclass(frozen=True)
class SpringPair:
    """One pair of the design, SI units: total stiffness k [N/m], each of its two springs k/2,
    stroke x_max [m] (eq. 15), peak force k x_max [N], stored energy 0.5 k x_max^2 [J], free
    length at the model's seats [m] and the length at full stroke [m]."""

    stiffness: float
    spring_stiffness: float
    stroke: float
    peak_force: float
    stored_energy: float
    free_length: float
    length_at_full_stroke: float


def spring_pair(p: Params, k: float) -> SpringPair:
    """The pair of stiffness k [N/m] for mechanism p, its free length from the compiled model."""
    plant = Plant(p.replace(spring_stiffness=k, springs=True))
    free = float(plant.spring_free_lengths[0])
    x = p.x_max
    return SpringPair(k, k / 2, x, k * x, 0.5 * k * x**2, free, free - x)


@dataclass(frozen=True)
class SpringDesign:
    """A design for the speed range [w_min, w_max] [rad/s]: k* and eq. 14's k at w_mid [N/m],
    their pairs and worst residual torques [N m], and the closed-form loads
    (analytic.constant_speed_loads) at each end: {"unbalanced" | "k*" | "eq14": {w: loads}}."""

    params: Params
    w_min: float
    w_max: float
    k_opt: float
    k_eq14: float
    pair_opt: SpringPair
    pair_eq14: SpringPair
    worst_opt: float
    worst_eq14: float
    worst_unbalanced: float
    loads: dict[str, dict[float, dict[str, float]]]

    @property
    def w_mid(self) -> float:
        """The middle of the range [rad/s], where eq. 14's k is taken."""
        return (self.w_min + self.w_max) / 2

    @property
    def single_speed(self) -> bool:
        return self.w_min == self.w_max

    def mechanisms(self) -> dict[str, float]:
        """Pair stiffness [N/m] of each mechanism compared: unbalanced, k*, eq. 14."""
        return {"unbalanced": 0.0, "k*": self.k_opt, "eq14": self.k_eq14}

    def as_data(self) -> dict[str, Any]:
        """Everything as plain data (the --json document's design part)."""
        return {"w_min": self.w_min, "w_max": self.w_max, "w_mid": self.w_mid, "k_opt": self.k_opt,
                "k_eq14": self.k_eq14, "tuned_speed_opt": math.sqrt(self.k_opt / self.params.yoke_mass),
                "pair_opt": asdict(self.pair_opt), "pair_eq14": asdict(self.pair_eq14),
                "worst_residual_opt": self.worst_opt, "worst_residual_eq14": self.worst_eq14,
                "worst_residual_unbalanced": self.worst_unbalanced,
                "loads": {m: [{"speed": w, **v} for w, v in by.items()] for m, by in self.loads.items()}}


def mechanism(p: Params, k: float) -> Params:
    """The mechanism p with a spring pair of stiffness k [N/m] (k = 0: unbalanced)."""
    return p.replace(springs=False) if k == 0 else p.replace(springs=True, spring_stiffness=k)


def design(p: Params, w_min: float, w_max: float) -> SpringDesign:
    """The spring design of mechanism p (a perfect spring set) for [w_min, w_max] [rad/s]."""
    check_range(w_min, w_max)
    if not p.perfect_springs:
        given = [f"{n} = {getattr(p, n)!r}" for n in p.__dataclass_fields__
                 if n.startswith(("spring_factor_", "seat_gap_")) and getattr(p, n) != Params.__dataclass_fields__[n].default]
        raise DesignError(f"{', '.join(given)} is not allowed: design sizes a perfect spring set, spring_factor_* = 1 "
                          "and seat_gap_* = 0 (study imperfections with `scotch-yoke run`)")
    k_opt, k_14 = optimal_stiffness(p, w_min, w_max), eq14_stiffness(p, (w_min + w_max) / 2)
    ends = sorted({w_min, w_max})
    loads = {name: {w: analytic.constant_speed_loads(mechanism(p, k), w) for w in ends}
             for name, k in {"unbalanced": 0.0, "k*": k_opt, "eq14": k_14}.items()}
    return SpringDesign(p, w_min, w_max, k_opt, k_14, spring_pair(p, k_opt), spring_pair(p, k_14),
                  worst_residual(p, k_opt, w_min, w_max), worst_residual(p, k_14, w_min, w_max),
                  worst_residual(p, 0.0, w_min, w_max), loads)


def speed_grid(w_min: float, w_max: float, points: int) -> list[float]:
    """`points` speeds evenly across [w_min, w_max] [rad/s], both ends included (one if equal)."""
    if w_min == w_max:
        return [float(w_min)]
    if not (isinstance(points, int) and points >= 2):
        raise DesignError(f"points = {points!r} is not allowed: must be a whole number >= 2 for a range")
    return [float(w) for w in np.linspace(w_min, w_max, points)]


# Verification by simulation ------------------------------------------------------------------
VERIFY_CASES = {"unbalanced": ("unbalanced", "unbalanced_friction"), "k*": ("balanced", "balanced_friction"),
                "eq14": ("balanced", None)}
"""The constant-speed cases run for each mechanism: without friction (residual torque, reactions)
and with bearing friction (its torque; eq. 14's k is compared by its residual and reactions)."""
FIGURES = (("torque_amplitude", "torque_amplitude_sim", "N m", False),
           ("F01_max", "F01_max_sim", "N", False), ("F21_max", "F21_max_sim", "N", False),
           ("friction_mean", "friction_mean_sim", "N m", True))
"""(closed-form key of analytic.constant_speed_loads, simulated CycleFigures key, unit, from the
friction case). <key>_sim is the constant-speed figure (metrics.catalogue); the comparison's
own are declared here."""

declare(*(Figure(f"{key}_{kind}", "1" if kind == "vs_closed_form" else unit, f"{key.replace('_', ' ')}{text}")
          for key, _, unit, _ in FIGURES
          for kind, text in (("closed_form", ", closed form (analytic.constant_speed_loads)"),
                             ("vs_closed_form", ", simulated against closed form, relative error"))))


def verification_variants(d: SpringDesign, speeds: Sequence[float], numerics: Numerics = Numerics(),
                          cycles: int = 2) -> list[tuple[str, tuple[str, float], Any]]:
    """(name, (mechanism, w), constant-speed Scenario) per mechanism and speed, for
    sweep.run_batch: the crank driven at w (Params.design_speed = w) with the mechanism's
    springs. Each is validated as a scenario file's would be (scenario.from_dict)."""
    mechanisms = d.mechanisms() if not d.single_speed else {"unbalanced": 0.0, "k*": d.k_opt}
    return speed_variants(d.params, mechanisms, speeds, VERIFY_CASES, numerics, cycles)


def speed_variants(p: Params, mechanisms: Mapping[str, float], speeds: Sequence[float],
                   cases: Mapping[str, tuple[str, str | None]] = VERIFY_CASES, numerics: Numerics = Numerics(),
                   cycles: int = 2) -> list[tuple[str, tuple[str, float], Any]]:
    """(name, (mechanism, w), constant-speed Scenario) per mechanism {name: pair stiffness k
    [N/m], 0: unbalanced} and crank speed w [rad/s] of mechanism p, for sweep.run_batch; each
    runs the constant-speed cases cases[name] (without friction, with friction or None) for
    `cycles` revolutions, validated as a scenario file's would be (scenario.from_dict)."""

    out = []
    for name, k in mechanisms.items():
        for w in speeds:
            params = asdict(mechanism(p, k).replace(design_speed=w))
            raw = {"scenario": {"name": f"{name} w={w:.6g}", "kind": "constant-speed"},
                   "params": {key: v for key, v in params.items() if v is not None},
                   "numerics": asdict(numerics), "run": {"cycles": cycles, "cases": [c for c in cases[name] if c],
                                                         "record_rate_hz": False}}
            out.append((f"{name} w={w:.6g}", (name, w), from_dict(raw, source="design")))
    return out


@dataclass(frozen=True)
class Comparison:
    """One simulated figure against its closed form: mechanism, speed [rad/s], figure, unit."""

    mechanism: str
    speed: float
    figure: str
    unit: str
    simulated: float
    closed_form: float

    @property
    def abs_error(self) -> float:
        return abs(self.simulated - self.closed_form)

    @property
    def rel_error(self) -> float:
        """|simulated - closed form| / |closed form| (NaN when the closed form is 0)."""
        return self.abs_error / abs(self.closed_form) if self.closed_form else math.nan

    def within(self, rel_tol: float = 1e-3, abs_tol: float = 1e-3) -> bool:
        """|simulated - closed form| <= max(rel_tol |closed form|, abs_tol) (abs_tol in the
        figure's unit: the floor where the closed form is near zero, e.g. at the tuned speed)."""
        return self.abs_error <= max(rel_tol * abs(self.closed_form), abs_tol)


def simulate(d: SpringDesign, speeds: Sequence[float], numerics: Numerics = Numerics(), cycles: int = 2,
             nthread: int = 0) -> list[Comparison]:
    """Run the verification variants batched (sweep.run_batch) and compare each figure of the
    last revolution (figures.constant_speed.CycleFigures) with analytic.constant_speed_loads."""
    return compare(verification_variants(d, speeds, numerics, cycles), VERIFY_CASES, nthread)


def compare(variants: Sequence[tuple[str, tuple[str, float], Any]],
            cases: Mapping[str, tuple[str, str | None]] = VERIFY_CASES, nthread: int = 0,
            progress: Callable[[float], None] | None = None) -> list[Comparison]:
    """Run `speed_variants` batched (sweep.run_batch; `progress` as its) and compare each
    FIGURES entry of the last revolution with analytic.constant_speed_loads at that speed, the
    friction figure only for mechanisms with a friction case in `cases`."""

    rows = run_batch([(name, s) for name, _, s in variants], nthread=nthread, progress=progress)
    out = []
    for (_, (mech, w), s), row in zip(variants, rows):
        if not row.complete:
            raise DesignError(f"the verification run {row.name} did not complete: {row.reason}")
        plain, fric = cases[mech]
        closed = analytic.constant_speed_loads(s.params, w)
        for key, sim_key, unit, with_friction in FIGURES:
            if with_friction and fric is None:
                continue
            value = row.figures[f"{fric if with_friction else plain}.{sim_key}"]
            out.append(Comparison(mech, w, key, unit, float(value), float(closed[key])))
    return out


__all__ = ["Comparison", "DesignError", "SpringDesign", "SpringPair", "check_range", "compare", "design", "eq14_stiffness",
           "mechanism", "optimal_stiffness", "simulate", "speed_grid", "speed_variants", "spring_pair",
           "verification_variants", "worst_residual"]
