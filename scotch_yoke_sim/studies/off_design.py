"""Off-design speed study: springs tuned for one speed, the crank driven across a range of speeds.

A perfect spring set of pair stiffness k, at constant crank speed w, leaves the residual input
torque amplitude 0.5 l^2 |k - m3 w^2| (eq. 6 and 14, analytic.residual_amplitude); the peak
reactions and the bearing friction follow the reaction ellipses (analytic.constant_speed_loads).
The study drives the mechanism at `points` speeds from `low` to `high` times its design speed
w0 with two spring sets:

    "eq14"  eq. 14's k = m3 w0^2, the paper's springs, tuned for w0;
    "k*"    design.optimal_stiffness for the band [band_low, band_high] x w0, the stiffness that
            minimises the worst residual over that band.

Each (spring set, speed) runs the constant-speed cases "balanced" (residual torque, |F01|,
|F21|) and "balanced_friction" (bearing friction torque) through the batched runner
(design.speed_variants and design.compare: sweep.run_batch, CycleFigures of the last
revolution), and every simulated figure is compared with its closed form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from . import spring_design as design
from .spring_design import Comparison, DesignError
from ..model.params import Params
from ..model.plant import Numerics
from ..reports.sweep_table import Row
from .options import DEFAULT_BAND, DEFAULT_POINTS, DEFAULT_SPEEDS

POINTS_MAX = 1000
CASES = {"eq14": ("balanced", "balanced_friction"), "k*": ("balanced", "balanced_friction")}
"""The constant-speed cases of each spring set: without friction, with bearing friction."""
LABELS = {"eq14": "eq. 14 k (tuned for w0)", "k*": "k* (band)"}
FIGURES = {"torque_amplitude": ("residual input torque amplitude", "N m"),
           "F01_max": ("peak |F01|, joint O", "N"), "F21_max": ("peak |F21|, joint A", "N"),
           "friction_mean": ("bearing friction torque O + A (mean)", "N m")}
"""design.FIGURES' figures: label and unit."""


@dataclass(frozen=True)
class OffDesignStudy:
    """What the study runs: mechanism `params` (tuned at its design_speed w0 [rad/s]), speed
    ratios w / w0 [-], the band [-] of k*, numerics and revolutions per run (the last analysed)."""

    params: Params
    ratios: tuple[float, ...]
    band: tuple[float, float]
    numerics: Numerics = Numerics()
    cycles: int = 2

    @property
    def w0(self) -> float:
        """The design speed the paper's springs are tuned for [rad/s]."""
        return self.params.design_speed

    @property
    def speeds(self) -> list[float]:
        """The crank speeds of the study [rad/s]."""
        return [r * self.w0 for r in self.ratios]

    @property
    def k_eq14(self) -> float:
        """Eq. 14's pair stiffness at w0 [N/m]."""
        return design.eq14_stiffness(self.params, self.w0)

    @property
    def k_band(self) -> float:
        """k* of the band [N/m] (design.optimal_stiffness)."""
        return design.optimal_stiffness(self.params, self.band[0] * self.w0, self.band[1] * self.w0)

    def mechanisms(self) -> dict[str, float]:
        """Pair stiffness [N/m] of each spring set, by name."""
        return {"eq14": self.k_eq14, "k*": self.k_band}


def plan(params: Params, speeds: Sequence[float] = DEFAULT_SPEEDS, points: int = DEFAULT_POINTS,
         band: Sequence[float] = DEFAULT_BAND, numerics: Numerics = Numerics(), cycles: int = 2) -> OffDesignStudy:
    """The study of mechanism `params` at `points` speeds evenly from speeds[0] to speeds[1] times
    its design speed (ends included), k* for `band` (fractions of it). Raises DesignError naming
    what is not allowed (design.check_range bounds every speed; the springs must be a perfect set)."""
    if not (isinstance(points, int) and not isinstance(points, bool) and 2 <= points <= POINTS_MAX):
        raise DesignError(f"points = {points!r} is not allowed: must be a whole number in [2, {POINTS_MAX}]")
    w0 = params.design_speed
    for name, pair in (("speeds", speeds), ("band", band)):
        if len(pair) != 2 or not all(isinstance(x, (int, float)) and math.isfinite(x) and x > 0 for x in pair):
            raise DesignError(f"{name} = {list(pair)!r} is not allowed: must be two fractions > 0 of design_speed")
        if pair[0] >= pair[1]:
            raise DesignError(f"{name} = {list(pair)!r} is not allowed: must be LOW < HIGH (fractions of design_speed)")
        try:
            design.check_range(pair[0] * w0, pair[1] * w0)
        except DesignError as exc:
            raise DesignError(f"{name} = {list(pair)!r} x design_speed {w0:g} rad/s: {exc}") from None
    if not params.perfect_springs:
        raise DesignError("spring_factor_* and seat_gap_* are not allowed here: the off-design study compares a "
                          "perfect spring set with its closed form (study imperfections with tolerance-study)")
    ratios = tuple(float(r) for r in np.linspace(speeds[0], speeds[1], points))
    return OffDesignStudy(params, ratios, (float(band[0]), float(band[1])), numerics, cycles)


def variants(study: OffDesignStudy) -> list:
    """(name, (spring set, w), Scenario) per spring set and speed (design.speed_variants)."""
    return design.speed_variants(study.params, study.mechanisms(), study.speeds, CASES, study.numerics, study.cycles)


def simulate(study: OffDesignStudy, nthread: int = 0,
             progress: Callable[[float], None] | None = None) -> list[Comparison]:
    """Every figure of every run, simulated (batched) against its closed form (design.compare)."""
    return design.compare(variants(study), CASES, nthread, progress)


def planned_seconds(study: OffDesignStudy) -> float:
    """Simulated seconds of the whole study, summed over its runs [s]."""
    per_set = sum(study.cycles * 2 * math.pi / w for w in study.speeds) * 2  # two cases each
    return per_set * len(study.mechanisms())


def failures(comparisons: Sequence[Comparison], rel_tol: float = 1e-3, abs_tol: float = 1e-3) -> list[Comparison]:
    """The figures farther than max(rel_tol |closed form|, abs_tol) from their closed forms."""
    return [c for c in comparisons if not c.within(rel_tol, abs_tol)]


def rows(study: OffDesignStudy, comparisons: Sequence[Comparison], rel_tol: float = 1e-3,
         abs_tol: float = 1e-3) -> list[Row]:
    """One table row per (spring set, speed): speed [rad/s] and ratio, pair stiffness [N/m], and
    per figure <figure>_sim, <figure>_closed_form and <figure>_vs_closed_form (relative error); verdict "ok" when every
    figure is within tolerance, else "off"."""
    by: dict[tuple[str, float], list[Comparison]] = {}
    for c in comparisons:
        by.setdefault((c.mechanism, c.speed), []).append(c)
    k = study.mechanisms()
    ratio = dict(zip(study.speeds, study.ratios))  # as planned, without w / w0's round-off
    out = []
    for (mech, w), cs in by.items():
        figures: dict[str, float] = {}
        for c in cs:
            figures |= {f"{c.figure}_sim": c.simulated, f"{c.figure}_closed_form": c.closed_form,
                        f"{c.figure}_vs_closed_form": c.rel_error}
        good = all(c.within(rel_tol, abs_tol) for c in cs)
        varied = {"springs": mech, "params.design_speed": w, "speed_ratio": ratio.get(w, w / study.w0),
                  "params.spring_stiffness": k[mech]}
        out.append(Row(f"{mech} w={w:.6g}", varied, "ok" if good else "off", True, None, figures))
    return out


def band_worst(study: OffDesignStudy, comparisons: Sequence[Comparison]) -> dict[str, dict[str, float]]:
    """Per spring set: the largest residual amplitude [N m] simulated at the study's speeds
    within the band, and the closed form's worst over the band (design.worst_residual)."""
    lo, hi = study.band[0] * study.w0, study.band[1] * study.w0
    out = {}
    for mech, k in study.mechanisms().items():
        sims = [c.simulated for c in comparisons if c.mechanism == mech and c.figure == "torque_amplitude"
                and lo * (1 - 1e-12) <= c.speed <= hi * (1 + 1e-12)]
        out[mech] = {"simulated": max(sims) if sims else math.nan,
                     "closed_form": design.worst_residual(study.params, k, lo, hi)}
    return out


__all__ = ["CASES", "DEFAULT_BAND", "DEFAULT_POINTS", "DEFAULT_SPEEDS", "FIGURES", "LABELS", "OffDesignStudy",
           "band_worst", "failures", "plan", "planned_seconds", "rows", "simulate", "variants"]
