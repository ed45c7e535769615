"""The controller study: horizons, controller rate and encoder on the MuJoCo plant.

Three parts, every variant a closed-loop scenario (the paper's balanced mechanism at 10 pi rad/s,
its load-dependent bearing friction switched on at `friction_start`) run through the batched
sweep path (`sweep.run_batch`, or `distributed.run_distributed` on Dask):

- "performance": T = T_P = T_R swept (log-spaced), one line per (mode, controller rate, encoder
  counts): speed dip, time back within 1 % and 0.1 %, RMS ripple over the last second and peak
  torque, next to the rule of thumb (docs/controller.md), dip = c T D / Delta_min, with c from the paper's
  continuous loop (linear_loop.dip_coefficient), D the friction torque of eq. 20-21 at the
  closed-form reactions and Delta_min = Delta(pi/2) (the bracket c T D / Delta_max beside it);
- "rate": the computed-torque modes over a grid of T and controller rate;
- "paper": mode "paper" (tau = u) over a grid of T_P and T_R.

Each variant also gets the linearised sampled loop's verdict (linear_loop.worst_radius over frozen
inertias Delta_min..Delta_max, MuJoCo's integrator included); the simulation's verdict maps to
stable (settled), unstable (diverged, oscillating) or undecided (not settled: too slow to tell in
the run). Run lengths come in a few buckets so that variants of one length step in one batch.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Any, Callable, Sequence

import numpy as np

from ..model import analytic
from ..model.params import Params
from ..config.scenario import Scenario, from_dict
from ..metrics.catalogue import Figure, declare
from ..reports.sweep_table import Row
from . import linear_loop
from .controller_checks import checks
from ..runner.sweep import run_batch
from ..runner.distributed import run_distributed

NAME = "controller_study"
PARTS = ("performance", "rate", "paper")
COMPUTED_TORQUE = ("torque-observer", "acceleration-observer")
SIM_STABILITY = {"settled": "stable", "diverged": "unstable", "oscillating": "unstable"}
"""The simulation's verdict as a stability verdict; anything else is "undecided"."""


declare(Figure("pole_radius", "1", "largest pole radius of the linearised sampled loop (< 1: stable)"),
        Figure("speed_dip_rule", "rad/s", "the rule of thumb (docs/controller.md) for the speed dip, c T D / Delta_min"),
        Figure("speed_dip_bracket", "rad/s", "the rule of thumb on the largest inertia, c T D / Delta_max"),
        Figure("speed_dip_vs_rule_rel_error", "1", "speed_dip over speed_dip_rule, minus 1"))


@dataclass(frozen=True)
class Line:
    """One curve of the performance part: mode, controller rate [Hz], encoder counts per rev (None: exact)."""

    mode: str
    rate_hz: float
    encoder_counts: int | None = None

    @property
    def label(self) -> str:
        enc = "exact angle" if self.encoder_counts is None else f"{self.encoder_counts} counts/rev"
        return f"{self.mode}, {self.rate_hz:g} Hz, {enc}"


@dataclass(frozen=True)
class StudySettings:
    """What the study runs (SI units). T: performance horizons T_P = T_R [s]; lines: its curves;
    rate_T [s] x rates [Hz]: the computed-torque stability grid; paper_T_P x paper_T_R [s] at
    paper_rate_hz [Hz]: the paper-mode grid; friction_start [s]; after_buckets [s]: run lengths
    after the friction starts, the shortest >= settle_factor T is taken (the last one at most);
    stability_after [s]: run length after the friction starts on the stability grids; inertias:
    how many frozen inertias the linearised loop takes. The mechanism is the paper's (Params())."""

    T: tuple[float, ...]
    lines: tuple[Line, ...]
    rate_T: tuple[float, ...]
    rates: tuple[float, ...]
    paper_T_P: tuple[float, ...]
    paper_T_R: tuple[float, ...]
    paper_rate_hz: float = 1000.0
    friction_start: float = 1.0
    settle_factor: float = 22.0
    after_buckets: tuple[float, ...] = (4.0, 8.0, 24.0)
    stability_after: float = 2.5
    inertias: int = 9

    def after(self, T: float) -> float:
        """Run length after the friction starts for horizon T [s]."""
        need = self.settle_factor * T
        return next((b for b in self.after_buckets if b >= need), self.after_buckets[-1])


def log_grid(lo: float, hi: float, n: int) -> tuple[float, ...]:
    """n log-spaced values from lo to hi, rounded to 4 significant digits (readable names)."""
    return tuple(float(f"{v:.4g}") for v in np.geomspace(lo, hi, n))


def full_settings() -> StudySettings:
    """The study as docs/studies/controller-study.md shows it."""
    return StudySettings(
        T=log_grid(0.02, 1.0, 9),
        lines=(Line("torque-observer", 1000.0), Line("acceleration-observer", 1000.0),
               Line("torque-observer", 1000.0, 4096), Line("torque-observer", 1000.0, 1024),
               Line("torque-observer", 100.0)),
        rate_T=log_grid(0.002, 0.2, 9), rates=(1000.0, 500.0, 250.0, 100.0, 50.0, 25.0),
        paper_T_P=log_grid(0.002, 0.1, 6), paper_T_R=log_grid(0.1, 100.0, 7))


def quick_settings() -> StudySettings:
    """A small version (about a minute here): fewer points, shorter runs."""
    return StudySettings(
        T=(0.03, 0.1), lines=(Line("torque-observer", 1000.0), Line("torque-observer", 1000.0, 4096)),
        rate_T=(0.005, 0.02), rates=(1000.0, 100.0), paper_T_P=(0.001, 0.01), paper_T_R=(0.3, 30.0),
        after_buckets=(3.0,), stability_after=1.5, inertias=5)


@dataclass(frozen=True)
class Variant:
    """One run of the study: its name, part, settings and the validated scenario."""

    name: str
    part: str
    mode: str
    T_P: float
    T_R: float
    rate_hz: float
    encoder_counts: int | None
    scenario: Scenario

    @property
    def varied(self) -> dict[str, Any]:
        """The table's varied columns (sweep_spec field names, so they carry their units)."""
        return {"controller.mode": self.mode, "controller.T_P": self.T_P, "controller.T_R": self.T_R,
                "controller.rate_hz": self.rate_hz, "controller.encoder_counts": self.encoder_counts,
                "run.duration": self.scenario.loop.duration}


def make_variant(name: str, part: str, mode: str, T_P: float, T_R: float, rate_hz: float,
                 encoder_counts: int | None, duration: float, s: StudySettings) -> Variant:
    """A variant as a scenario, validated like any scenario file (ScenarioError if not allowed)."""
    controller: dict[str, Any] = {"mode": mode, "T_P": T_P, "T_R": T_R, "rate_hz": rate_hz}
    if encoder_counts is not None:
        controller["encoder_counts"] = encoder_counts
    raw = {"scenario": {"name": name, "kind": "closed-loop",
                        "description": f"controller study, {part}: {mode}, T_P = {T_P:g} s, T_R = {T_R:g} s"},
           "run": {"duration": duration, "friction_start": s.friction_start},
           "controller": controller}
    return Variant(name, part, mode, T_P, T_R, rate_hz, encoder_counts, from_dict(raw, source=f"{NAME}: {name}"))


def build_variants(s: StudySettings) -> list[Variant]:
    """Every variant of the three parts, in order (all validated before anything runs)."""
    out: list[Variant] = []

    def add(part: str, *args) -> None:
        out.append(make_variant(f"{part}-{sum(v.part == part for v in out):04d}", part, *args, s=s))  # type: ignore[misc]

    for line in s.lines:
        for T in s.T:
            add("performance", line.mode, T, T, line.rate_hz, line.encoder_counts, s.friction_start + s.after(T))
    stab = s.friction_start + s.stability_after
    for mode in COMPUTED_TORQUE:
        for rate in s.rates:
            for T in s.rate_T:
                add("rate", mode, T, T, rate, None, stab)
    for T_P in s.paper_T_P:
        for T_R in s.paper_T_R:
            add("paper", "paper", T_P, T_R, s.paper_rate_hz, None, stab)
    return out


@dataclass(frozen=True)
class FirstPrinciples:
    """The closed forms the study compares with: c (dip coefficient, 1), D [N m], Delta_min,
    Delta_max [kg m^2], the frozen inertias [kg m^2] and h / T at the computed-torque boundary."""

    c: float
    D: float
    delta_min: float
    delta_max: float
    inertias: tuple[float, ...]
    critical_h_over_T: float

    def dip_rule(self, T: float) -> float:
        """the rule of thumb (docs/controller.md), c T D / Delta_min [rad/s] (the worst case: smallest inertia)."""
        return self.c * T * self.D / self.delta_min

    def dip_bracket(self, T: float) -> float:
        """The same on the largest inertia, c T D / Delta_max [rad/s]."""
        return self.c * T * self.D / self.delta_max


def first_principles(p: Params, inertias: int = 9) -> FirstPrinciples:
    """c from the paper's loop, D from eq. 20-21 with the closed-form reactions at the design
    speed, Delta(phi)'s range and `inertias` frozen inertias across it, for the mechanism p."""
    F01, F21 = analytic.balanced_reactions(p)
    D = float(sum(analytic.bearing_friction(p, F01, F21)))
    lo, hi = float(analytic.inertia(p, math.pi / 2)), float(analytic.inertia(p, 0.0))
    return FirstPrinciples(linear_loop.dip_coefficient(), D, lo, hi,
                           tuple(linear_loop.inertia_range(lo, hi, inertias)), linear_loop.critical_ratio())


@dataclass
class StudyResult:
    """The study's rows (tables.Row, one per variant), its first principles, checks and timing."""

    settings: StudySettings
    rows: list[Row]
    principles: FirstPrinciples
    checks: list[tuple[str, bool, str]]
    wall_seconds: float
    simulated_seconds: float

    @property
    def ok(self) -> bool:
        return all(ok for _, ok, _ in self.checks)


def simulated_seconds(variants: Sequence[Variant]) -> float:
    """The planned simulated time of the variants [s]."""
    return sum(v.scenario.loop.duration for v in variants)


def run(s: StudySettings, variants: Sequence[Variant] | None = None, threads: int = 0, workers: int | None = None,
        progress: Callable[[float], None] | None = None) -> StudyResult:
    """Run the study: every variant through the batched path (here on `threads` threads, or on a
    Dask LocalCluster of `workers` processes), then the linearised loop per variant and the checks."""
    variants = list(variants) if variants is not None else build_variants(s)
    start = time.perf_counter()
    pairs = [(v.name, v.scenario) for v in variants]
    if workers is None:

        rows = run_batch(pairs, nthread=threads, progress=progress)
    else:

        total = simulated_seconds(variants)
        rows = run_distributed(pairs, workers=workers, chunk_size=16,
                               on_chunk=None if progress is None else lambda d, n: progress(total * d / n))
    fp = first_principles(variants[0].scenario.params, s.inertias)
    rows = [annotate(r, v, fp, s) for r, v in zip(rows, variants)]

    speed = variants[0].scenario.params.design_speed
    return StudyResult(s, rows, fp, checks(rows, fp, speed), time.perf_counter() - start, simulated_seconds(variants))


def annotate(row: Row, v: Variant, fp: FirstPrinciples, s: StudySettings) -> Row:
    """The row with the variant's settings as varied values, its part, the two stability verdicts,
    the linearised loop's spectral radius and (performance) the rule of thumb."""
    inertias = fp.inertias if v.mode == "paper" else (fp.delta_min,)  # rho = 1: any J gives the same poles
    radius = linear_loop.worst_radius(v.T_P, v.T_R, v.rate_hz, v.mode, inertias, v.scenario.numerics.timestep)
    figures = dict(row.figures) | {"pole_radius": radius}
    if v.part == "performance" and "speed_dip" in row.figures:
        rule = fp.dip_rule(v.T_P)
        figures |= {"speed_dip_rule": rule, "speed_dip_bracket": fp.dip_bracket(v.T_P),
                    "speed_dip_vs_rule_rel_error": row.figures["speed_dip"] / rule - 1}
    extra = dict(row.extra) | {"part": v.part, "sim_stability": SIM_STABILITY.get(row.verdict or "", "undecided"),
                               "pole_stability": "stable" if radius < 1 else "unstable"}
    return replace(row, varied=v.varied, figures=figures, extra=extra)


__all__ = ["NAME", "PARTS", "Line", "StudySettings", "Variant", "FirstPrinciples", "StudyResult", "log_grid",
           "full_settings", "quick_settings", "make_variant", "build_variants", "first_principles", "run",
           "annotate", "simulated_seconds"]
