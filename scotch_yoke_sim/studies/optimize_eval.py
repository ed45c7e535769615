"""Evaluating designs of an optimisation study (config.optimize_spec): a population of designs
(decision vectors), each run at every operating point, all of them as ONE batched sweep
(runner.sweep.run_batch), then each goal's figure combined over its points.

`Evaluator.evaluate(X)` turns the (S, N) array of S designs into S `Evaluation`s: the design's
values, each objective and constraint combined (config.optimize_goals: max, min, mean, rms over
the points, weighted by their time [s]), the constraint violation (0: feasible), every point's
figures. A design that is not a valid scenario (its values together out of range), or a run that
did not complete (diverged), or a figure that was not measured, is infeasible: its objective is
NaN and it loses to every feasible design. Nothing is cached across calls: each call simulates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol, Sequence

import numpy as np

from ..config.changes import with_changes
from ..config.optimize_goals import Goal
from ..config.optimize_motor import MotorRule
from ..config.optimize_spec import OptimizeSpec
from ..config.scenario import Scenario, ScenarioError
from ..reports.sweep_table import Row
from ..runner.sweep import run_batch
from ..sizing.motor import Load, excess

FAILED = 1e30
"""The violation of a constraint whose figure was not measured (a run that did not complete):
larger than any a measured figure gives, finite so that violations still compare and add up."""
_GOOD = ("held", "settled")


@dataclass
class Evaluation:
    """One design evaluated: its place in the optimisation (run: the DE run, 0 but for a Pareto
    front's scan; generation 0 the initial population; member; stage "initial", "evolve" or
    "single": a design scipy asks for alone), its values, each objective's and constraint's
    combined value in the figure's unit, the total violation of the constraints (verdicts: runs
    without an allowed verdict), how its runs ended, and every point's figures ("<point>.<figure>")."""

    index: int
    run: int
    generation: int
    member: int
    stage: str
    x: tuple[float, ...]
    design: dict[str, Any]
    objectives: tuple[float, ...]
    constraints: tuple[float, ...]
    violations: tuple[float, ...]
    verdict: str | None
    complete: bool
    reason: str | None
    figures: dict[str, float] = field(default_factory=dict)
    pareto: bool = False

    @property
    def name(self) -> str:
        return f"e{self.index:06d}"

    @property
    def feasible(self) -> bool:
        """Complete, every objective measured, every constraint held."""
        return self.complete and all(math.isfinite(v) for v in self.objectives) and not any(self.violations)

    def row(self, spec: OptimizeSpec) -> Row:
        """The evaluations table's row (reports.sweep_table): the decision fields as varied values."""
        figures = {g.column: v for g, v in zip(spec.objectives, self.objectives)}
        figures |= {g.column: v for g, v in zip(spec.constraints, self.constraints)}
        extra = {"run": self.run, "generation": self.generation, "member": self.member, "stage": self.stage,
                 "feasible": self.feasible, "violation": float(sum(self.violations)), "pareto": self.pareto}
        return Row(self.name, dict(self.design), self.verdict, self.complete, self.reason, figures | self.figures, extra)


def combine(how: str, values: np.ndarray, weights: np.ndarray) -> float:
    """A figure's values at the operating points [unit] combined with their weights [s]."""
    if values.size == 0 or np.isnan(values).any():  # not measured (inf is: e.g. a speed that never settled)
        return math.nan
    if how == "max" or how == "each":
        return float(values.max())
    if how == "min":
        return float(values.min())
    if how == "mean":
        return float(np.sum(weights * values) / np.sum(weights))
    return float(np.sqrt(np.sum(weights * values**2) / np.sum(weights)))  # rms


def violation(goal: Goal, values: np.ndarray, weights: np.ndarray) -> float:
    """How far a constraint's figure lies outside [low, high] [unit]: each point's ("each"), or the
    combined value's; FAILED when a value was not measured."""
    if values.size == 0 or np.isnan(values).any():
        return FAILED
    v = values if goal.combine == "each" else np.array([combine(goal.combine, values, weights)])
    outside = np.maximum(goal.low - v, 0.0) + np.maximum(v - goal.high, 0.0)
    return float(outside.max()) if np.all(np.isfinite(outside)) else FAILED


def motor_violation(rule: MotorRule, rows: dict[int, Row]) -> float:
    """How far a design's load lies beyond the rule's motor (sizing.motor.excess: 0 when it fits),
    its RMS torque combined over the points by their weights [s]; FAILED when not measured."""
    def at(key: str) -> np.ndarray:
        return np.array([float(rows[p].figures.get(rule.prefix + key, math.nan)) if p in rows else math.nan
                         for p in rule.points])
    w = np.array(rule.weights)
    load = Load(combine("rms", at("input_torque_rms"), w), combine("max", at("input_torque_peak"), w),
                combine("max", at("crank_speed_peak"), w))
    v = excess(rule.motor, load)
    return FAILED if math.isnan(v) else v


class Progress(Protocol):
    """What follows a batch (the command's progress bar, cli.console.Progress): `start(label,
    seconds)` before it, `update(t, seconds)` after every chunk with the simulated seconds done
    and planned [s], `end()` after it."""

    def start(self, label: str, seconds: float) -> None: ...
    def update(self, t: float, duration: float) -> None: ...
    def end(self) -> None: ...


class Evaluator:
    """Designs of `spec` evaluated generation by generation, each generation one batched sweep;
    `nthread` as run_batch's; `progress` follows each batch. `evaluations` holds every design
    evaluated, in order."""

    def __init__(self, spec: OptimizeSpec, nthread: int = 0, progress: Progress | None = None) -> None:
        self.spec, self.nthread, self.progress = spec, nthread, progress
        self.evaluations: list[Evaluation] = []
        self.run, self.generation, self.stage = 0, 0, "initial"

    def evaluate(self, X: np.ndarray) -> list[Evaluation]:
        """Evaluate the designs X (S, N), the optimiser's coordinates; one run_batch."""
        spec = self.spec
        designs = [spec.design(x) for x in X]
        variants, owner, refused = self._variants(designs)
        seconds = sum(_seconds(s) for _, s in variants)
        bar = self.progress
        if bar is not None:
            bar.start(f"{spec.name} run {self.run} generation {self.generation}" if self.stage != "single"
                      else f"{spec.name} run {self.run} single design", seconds)
        try:
            rows = run_batch(variants, nthread=self.nthread, progress=None if bar is None else lambda t: bar.update(t, seconds))
        finally:
            if bar is not None:
                bar.end()
        by_design: list[dict[int, Row]] = [{} for _ in designs]
        for (m, p), row in zip(owner, rows):
            by_design[m][p] = row
        out = [self._evaluation(m, x, d, by_design[m], refused.get(m)) for m, (x, d) in enumerate(zip(X, designs))]
        self.evaluations += out
        return out

    def _variants(self, designs: Sequence[dict[str, Any]]):
        """(name, scenario) per design and point, (design, point) of each, and {design: why refused}."""
        spec = self.spec
        variants: list[tuple[str, Scenario]] = []
        owner: list[tuple[int, int]] = []
        refused: dict[int, str] = {}
        first = len(self.evaluations) + 1
        for m, d in enumerate(designs):
            built = []
            for p, point in enumerate(spec.points):
                try:
                    built.append((p, with_changes(spec.base, {**d, **point.changes}, source=spec.source)))
                except ScenarioError as exc:
                    refused[m] = f"not a valid scenario at {point.name}: {exc}"
                    break
            if m in refused:
                continue
            for p, s in built:
                variants.append((f"e{first + m:06d}@{spec.points[p].name}", s))
                owner.append((m, p))
        return variants, owner, refused

    def _evaluation(self, m: int, x: np.ndarray, design: dict[str, Any], rows: dict[int, Row],
                    refused: str | None) -> Evaluation:
        spec = self.spec
        figures = {f"{spec.points[p].name}.{g.figure}": float(rows[p].figures.get(g.figure, math.nan))
                   if p in rows else math.nan for g in spec.objectives + spec.constraints for p in g.points}

        def values(g: Goal) -> tuple[np.ndarray, np.ndarray]:
            return (np.array([figures[f"{spec.points[p].name}.{g.figure}"] for p in g.points]),
                    np.array(g.weights))

        objectives = tuple(combine(g.combine, *values(g)) for g in spec.objectives)
        constraints = tuple(combine(g.combine, *values(g)) for g in spec.constraints)
        violations = [violation(g, *values(g)) for g in spec.constraints]
        for rule in spec.verdicts:
            if isinstance(rule, MotorRule):
                violations.append(motor_violation(rule, rows))
                continue
            at = rule.points or range(len(spec.points))
            violations.append(float(sum(p not in rows or rows[p].verdict not in rule.allowed for p in at)))
        bad = [f"{spec.points[p].name}: {r.reason}" for p, r in rows.items() if not r.complete]
        verdicts = [r.verdict for r in rows.values()]
        verdict = next((v for v in verdicts if v not in _GOOD), verdicts[0] if verdicts else None)
        complete = refused is None and not bad
        reason = refused or ("; ".join(bad) if bad else None)
        return Evaluation(len(self.evaluations) + m + 1, self.run, self.generation, m, self.stage,
                          tuple(float(v) for v in x), dict(design), objectives, constraints, tuple(violations),
                          verdict, complete, reason, figures)


def _seconds(s: Scenario) -> float:
    """Simulated seconds of a variant's runs [s] (a constant-speed one: each of its cases)."""
    if s.kind == "constant-speed":
        return len(s.cases) * s.cycles * 2 * math.pi / abs(s.params.design_speed)
    return s.loop.duration


__all__ = ["FAILED", "Evaluation", "Evaluator", "Progress", "combine", "violation"]
