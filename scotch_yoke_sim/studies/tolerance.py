"""Tolerance study: the nominal mechanism's parts drawn from manufacturing distributions (Monte
Carlo through the sweep path), and which tolerance costs the most.

The springs are made for the nominal mechanism: their pair stiffness is eq. 14's k of the nominal
parameters (Params.k), fixed in every sample, so a heavier yoke is a detuned oscillator, not a
retuned one. Each sample draws the fields of `tolerances` (sweep_spec's Monte Carlo:
numpy default_rng(seed), normal with mean and std or rel_std, or uniform; a mean left out is the
nominal value) and runs the constant-speed cases "balanced" (residual input torque, |F01|,
|F21|, rail moment |M03|) and "balanced_friction" (bearing friction torque) at the design speed,
all batched (sweep.run_batch); every figure is also compared with its closed form's true extreme
over the revolution (CycleFigures' *_analytic: model.extremes of analytic.residual_torque,
reactions, rail_moment; the simulated peaks are refined between samples, metrics.peaks).

Sensitivity, one at a time: each tolerance alone at its mean - sigma and mean + sigma (sigma its
standard deviation: std, or (high - low) / sqrt(12) for a uniform), the others nominal; its cost
is the larger change of each output from the nominal run. Not a regression on the drawn
samples, because the outputs are not linear in the inputs about the nominal: the residual
amplitude is 0.5 l^2 |k - m3 w^2| (a V with its tip at the nominal yoke mass), a seat gap costs
k |delta| sqrt(l^2 - delta^2) whichever its sign, so a linear slope fitted through the samples
is near zero for exactly the tolerances that cost the most. Two runs per tolerance, batched
with the samples.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..model.params import Params
from ..model.plant import Numerics
from ..metrics.catalogue import Figure, declare
from ..reports.sweep_table import Row
from ..config.scenario import from_dict
from ..runner.sweep import run_batch
from .options import DEFAULT_SAMPLES, DEFAULT_SEED
from ..errors import Error

DEFAULT_TOLERANCES: dict[str, dict[str, Any]] = {
    "params.yoke_mass": {"distribution": "normal", "rel_std": 0.01},
    "params.block_mass": {"distribution": "normal", "rel_std": 0.02},
    "params.spring_factor_upper_left": {"distribution": "normal", "mean": 1.0, "std": 0.03},
    "params.spring_factor_upper_right": {"distribution": "normal", "mean": 1.0, "std": 0.03},
    "params.spring_factor_lower_left": {"distribution": "normal", "mean": 1.0, "std": 0.03},
    "params.spring_factor_lower_right": {"distribution": "normal", "mean": 1.0, "std": 0.03},
    "params.seat_gap_upper": {"distribution": "uniform", "low": -0.0005, "high": 0.0005},
    "params.seat_gap_lower": {"distribution": "uniform", "low": -0.0005, "high": 0.0005},
    "params.crank_length": {"distribution": "normal", "std": 2.5e-5},
}
"""The default distributions (assumptions, not the paper's): yoke mass 1 % and block mass 2 %
(one standard deviation), each spring's rate 3 % (about +-9 % at 3 sigma, a common spring-rate
tolerance), seat gaps uniform within +-0.5 mm (springs shimmed at assembly), crank length
0.025 mm. Units are the fields' (sweep_spec.FIELDS): kg, 1, m."""
CASES = ("balanced", "balanced_friction")
OUTPUTS: dict[str, tuple[str, str, str]] = {
    "torque_amplitude": ("balanced", "residual input torque amplitude", "N m"),
    "F01_max": ("balanced", "peak |F01|, joint O", "N"),
    "F21_max": ("balanced", "peak |F21|, joint A", "N"),
    "M03_max": ("balanced", "rail moment, peak |M03|", "N m"),
    "friction_mean": ("balanced_friction", "bearing friction torque O + A (mean)", "N m"),
}
"""Output: (constant-speed case, label, unit); the case's figures <output>_sim and _analytic
(metrics.catalogue's constant-speed figures); the sensitivity's own are declared here."""

declare(*(Figure(f"{o}_{kind}", unit, f"{label}{text}")
          for o, (_, label, unit) in OUTPUTS.items()
          for kind, text in (("change_minus", ", change at -1 sigma of a tolerance"),
                             ("change_plus", ", change at +1 sigma of a tolerance"),
                             ("cost", ", largest |change| at +-1 sigma of a tolerance"))))
PERCENTILES = (50, 95, 99)


class ToleranceError(Error, ValueError):
    """A study setting that is not allowed; the message names it and what is allowed."""


def scaled(tolerances: Mapping[str, Mapping[str, Any]], scale: float) -> dict[str, dict[str, Any]]:
    """Every spread times `scale` >= 0: a normal's std or rel_std, a uniform's half-width about
    its centre (0: every sample at the mean, the nominal mechanism where means are nominal)."""
    if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale >= 0):
        raise ToleranceError(f"scale = {scale!r} is not allowed: must be a finite number >= 0")
    out = {}
    for name, d in tolerances.items():
        if not isinstance(d, Mapping):  # not a distribution: sweep_spec says what is allowed
            out[name] = d
            continue
        d = dict(d)
        for key in ("std", "rel_std"):
            if isinstance(d.get(key), (int, float)):
                d[key] = d[key] * scale
        if d.get("distribution") == "uniform" and all(isinstance(d.get(k), (int, float)) for k in ("low", "high")):
            mid, half = (d["low"] + d["high"]) / 2, (d["high"] - d["low"]) / 2
            d["low"], d["high"] = mid - half * scale, mid + half * scale
        out[name] = d
    return out


def _raw(params: Params, numerics: Numerics, cycles: int, name: str) -> dict[str, Any]:
    """The tables of a constant-speed scenario of the study's two cases, the springs fixed at
    the nominal mechanism's pair stiffness (eq. 14's k unless the mechanism gives one)."""
    values = {k: v for k, v in asdict(params).items() if v is not None} | {"spring_stiffness": params.k,
                                                                             "springs": True}
    return {"scenario": {"name": name, "kind": "constant-speed"}, "params": values, "numerics": asdict(numerics),
            "run": {"cycles": cycles, "cases": list(CASES), "record_rate_hz": False}}


@dataclass(frozen=True)
class ToleranceStudy:
    """The nominal run, the Monte Carlo sweep (its resolved distributions in
    monte_carlo.sweep.spec["random"]) and the one-at-a-time runs [(field, -1 | +1, Scenario)]."""

    nominal: Any
    monte_carlo: Any
    one_at_a_time: list[tuple[str, int, Any]] = field(default_factory=list)

    @property
    def distributions(self) -> dict[str, dict[str, Any]]:
        """Each drawn field's distribution, mean and std resolved (sweep_spec)."""
        return self.monte_carlo.sweep.spec["random"]

    @property
    def samples(self) -> int:
        return len(self.monte_carlo.sweep)

    @property
    def seed(self) -> int:
        return self.monte_carlo.sweep.spec["seed"]


def centre_and_sigma(d: Mapping[str, Any]) -> tuple[float, float]:
    """(mean, standard deviation) of a resolved distribution, in the field's unit."""
    if d["distribution"] == "normal":
        return d["mean"], d["std"]
    return (d["low"] + d["high"]) / 2, (d["high"] - d["low"]) / math.sqrt(12)


def plan(params: Params = Params(), tolerances: Mapping[str, Mapping[str, Any]] = DEFAULT_TOLERANCES,
         samples: int = DEFAULT_SAMPLES, seed: int = DEFAULT_SEED, numerics: Numerics = Numerics(),
         cycles: int = 2) -> ToleranceStudy:
    """The study of nominal mechanism `params`: every sample and one-at-a-time run validated as a
    scenario (scenario.from_dict). Raises ScenarioError naming the [sweep] field and what is
    allowed (a distribution, a drawn value outside the field's range), ToleranceError for none."""

    if not tolerances:
        raise ToleranceError("tolerances = {} is not allowed: draw at least one field")
    random = {k: dict(v) if isinstance(v, Mapping) else v for k, v in tolerances.items()}
    sweep = {"samples": samples, "seed": seed, "random": random}
    mc = from_dict(_raw(params, numerics, cycles, "tolerance") | {"sweep": sweep}, source="tolerance-study", batched=True)
    nominal = from_dict(_raw(params, numerics, cycles, "nominal"), source="tolerance-study")
    oat = []
    assert mc.sweep is not None  # made with one just above
    for name, d in mc.sweep.spec["random"].items():
        mean, sigma = centre_and_sigma(d)
        if sigma == 0:
            continue
        table, key = name.split(".", 1)
        for sign in (-1, 1):
            raw = _raw(params, numerics, cycles, f"{key}{'-+'[sign > 0]}sigma")
            raw[table] = {**raw[table], key: mean + sign * sigma}
            oat.append((name, sign, from_dict(raw, source=f"tolerance-study: {name} at mean {'-+'[sign > 0]} sigma")))
    return ToleranceStudy(nominal, mc, oat)


def planned_seconds(study: ToleranceStudy) -> float:
    """Simulated seconds of the whole study, summed over its runs [s]."""
    s = study.nominal
    runs = (1 + study.samples + len(study.one_at_a_time)) * len(CASES)
    return runs * s.cycles * 2 * math.pi / s.params.design_speed


@dataclass
class ToleranceResult:
    """The study's runs: nominal figures, one Row per sample ({output}_sim, _analytic), and the
    one-at-a-time figures {field: {-1: figures, +1: figures}}, figures {output: (sim, analytic)}."""

    study: ToleranceStudy
    nominal: dict[str, tuple[float, float]]
    samples: list[Row]
    one_at_a_time: dict[str, dict[int, dict[str, tuple[float, float]]]]


def _outputs(row: Row) -> dict[str, tuple[float, float]]:
    """{output: (simulated, closed form)} of one run's row (NaN if missing)."""
    f = row.figures
    return {o: (f.get(f"{case}.{o}_sim", math.nan), f.get(f"{case}.{o}_analytic", math.nan))
            for o, (case, _, _) in OUTPUTS.items()}


def simulate(study: ToleranceStudy, nthread: int = 0, progress: Callable[[float], None] | None = None) -> ToleranceResult:
    """Run the nominal mechanism, every sample and every one-at-a-time run in one batched call."""

    mc = study.monte_carlo.variants()
    runs = [("nominal", study.nominal), *mc, *[(s.name, s) for _, _, s in study.one_at_a_time]]
    rows = run_batch(runs, nthread=nthread, progress=progress)
    nominal, mc_rows, oat_rows = rows[0], rows[1:1 + len(mc)], rows[1 + len(mc):]
    samples = []
    for r in mc_rows:
        figures = {f"{o}_{kind}": v for o, pair in _outputs(r).items() for kind, v in zip(("sim", "analytic"), pair)}
        samples.append(Row(r.name, dict(r.varied), None, r.complete, r.reason, figures))
    oat: dict[str, dict[int, dict[str, tuple[float, float]]]] = {}
    for (name, sign, _), r in zip(study.one_at_a_time, oat_rows):
        oat.setdefault(name, {})[sign] = _outputs(r)
    return ToleranceResult(study, _outputs(nominal), samples, oat)


def within(simulated: float, closed_form: float, rel_tol: float = 1e-3, abs_tol: float = 1e-3) -> bool:
    """|simulated - closed form| <= max(rel_tol |closed form|, abs_tol) (abs_tol in the output's unit)."""
    return abs(simulated - closed_form) <= max(rel_tol * abs(closed_form), abs_tol)


def failures(result: ToleranceResult, rel_tol: float = 1e-3, abs_tol: float = 1e-3) -> list[tuple[str, str, float, float]]:
    """(run, output, simulated, closed form) of every figure of every run outside tolerance of its
    closed form, or of a run that did not complete (NaN)."""
    runs = [("nominal", result.nominal)] + [(r.name, {o: (r.figures[f"{o}_sim"], r.figures[f"{o}_analytic"])
                                                      for o in OUTPUTS}) for r in result.samples]
    runs += [(f"{name} {'-+'[sign > 0]}sigma", figs) for name, by in result.one_at_a_time.items()
             for sign, figs in by.items()]
    return [(run, o, s, a) for run, figs in runs for o, (s, a) in figs.items() if not within(s, a, rel_tol, abs_tol)]


def with_verdicts(result: ToleranceResult, rel_tol: float = 1e-3, abs_tol: float = 1e-3) -> list[Row]:
    """The sample rows with verdict "ok" (every output within tolerance of its closed form) or "off"."""
    out = []
    for r in result.samples:
        good = all(within(r.figures[f"{o}_sim"], r.figures[f"{o}_analytic"], rel_tol, abs_tol) for o in OUTPUTS)
        out.append(Row(r.name, r.varied, "ok" if good else "off", r.complete, r.reason, r.figures))
    return out


def percentiles(result: ToleranceResult) -> dict[str, dict[str, float]]:
    """Per output over the complete samples (simulated): P50, P95, P99 (numpy's linear
    interpolation), mean, std, and the nominal run's value, in the output's unit."""
    out = {}
    for o in OUTPUTS:
        v = np.array([r.figures[f"{o}_sim"] for r in result.samples if r.complete], dtype=float)
        p = np.percentile(v, PERCENTILES) if len(v) else [math.nan] * len(PERCENTILES)
        out[o] = {f"P{q}": float(x) for q, x in zip(PERCENTILES, p)} | {
            "mean": float(v.mean()) if len(v) else math.nan, "std": float(v.std(ddof=1)) if len(v) > 1 else math.nan,
            "nominal": result.nominal[o][0]}
    return out


@dataclass(frozen=True)
class Sensitivity:
    """One tolerance alone at mean -+ sigma: its distribution, sigma [field's unit], and per
    output the change from the nominal run at -sigma and +sigma and the larger of the two."""

    field: str
    distribution: str
    sigma: float
    minus: dict[str, float]
    plus: dict[str, float]

    def cost(self, output: str) -> float:
        """max(|change at -sigma|, |change at +sigma|) of an output [its unit]."""
        return max(abs(self.minus[output]), abs(self.plus[output]))


def sensitivity(result: ToleranceResult) -> list[Sensitivity]:
    """Every tolerance, the one that changes the residual torque amplitude most first (ties and
    zero spreads by name)."""
    out = []
    for name, d in result.study.distributions.items():
        _, sigma = centre_and_sigma(d)
        by = result.one_at_a_time.get(name, {})
        change = {sign: {o: (by[sign][o][0] - result.nominal[o][0]) if sign in by else 0.0 for o in OUTPUTS}
                  for sign in (-1, 1)}
        out.append(Sensitivity(name, d["distribution"], sigma, change[-1], change[1]))
    return sorted(out, key=lambda s: (-s.cost("torque_amplitude"), s.field))


def sensitivity_rows(items: Sequence[Sensitivity]) -> list[Row]:
    """The sensitivity table: one row per tolerance, <output>_change_minus, _change_plus, _cost."""
    rows = []
    for s in items:
        figures: dict[str, float] = {}
        for o in OUTPUTS:
            figures |= {f"{o}_change_minus": s.minus[o], f"{o}_change_plus": s.plus[o], f"{o}_cost": s.cost(o)}
        rows.append(Row(s.field, {}, None, True, None, figures, {"distribution": s.distribution, "sigma": s.sigma}))
    return rows


__all__ = ["CASES", "DEFAULT_SAMPLES", "DEFAULT_SEED", "DEFAULT_TOLERANCES", "OUTPUTS", "PERCENTILES", "Sensitivity",
           "ToleranceError", "ToleranceResult", "ToleranceStudy", "centre_and_sigma", "failures", "percentiles", "plan",
           "planned_seconds", "scaled", "sensitivity", "sensitivity_rows", "simulate", "with_verdicts", "within"]
