"""The optimiser of `scotch-yoke optimize`: scipy's differential_evolution over an optimisation
study's decision fields (config.optimize_spec), each generation evaluated as one batched sweep
(studies.optimize_eval: vectorized=True, so scipy hands over the whole population at once, and
updating="deferred", which vectorized implies).

One objective: one DE run. Two objectives: a Pareto front by an epsilon-constraint scan, made of
`front_points` DE runs: the first minimises objective 1, the second objective 2 (the front's two
ends), each further one objective 1 with objective 2 held within epsilon, the epsilons evenly
spaced between the ends' values of objective 2. The front is the non-dominated set of every
feasible design any of the runs evaluated (so designs found on the way count too). Run i uses
the seed `seed + i`.

Constraints go to scipy as a NonlinearConstraint (Lampinen's rule: a feasible design beats an
infeasible one, a less violating one a more violating one); scipy asks for a generation's
violations first and then for the objective of its feasible designs, so one generation is
simulated once, in the first of the two calls. Convergence: `xtol` (every decision field's spread
over the population at most xtol times its range: measured to find k* within 1e-3 where scipy's
own `tol`, on the objective's spread, stops too early at a flat minimum), or scipy's `tol`.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
from scipy.optimize import NonlinearConstraint, differential_evolution

from ..config.optimize_spec import OptimizeSpec
from .optimize_eval import FAILED, Evaluation, Evaluator, Progress


@dataclass(frozen=True)
class Generation:
    """One generation of a DE run: evaluations so far (all runs), the best objective so far and
    the population's mean (feasible designs, the run's objective in its figure's unit), the
    population's spread (largest over the decision fields, as a fraction of its range) and how
    many of its designs are feasible."""

    run: int
    generation: int
    evaluations: int
    best: float
    mean: float
    spread: float
    feasible: int
    members: int


@dataclass
class DERun:
    """One differential_evolution run: what it minimised, its best design, how it ended."""

    run: int
    objective: int  # the objective it optimises (index)
    epsilon: float | None = None  # the scan's bound on objective 2 [its unit], None for a plain run
    best: Evaluation | None = None
    generations: int = 0
    converged: bool = False
    why: str = "not finished"
    message: str = ""


@dataclass
class Optimization:
    """An optimisation under way or finished: every evaluation, each generation, each DE run.
    `run()` fills it; what it holds when a signal stops it is what has finished."""

    spec: OptimizeSpec
    nthread: int = 0
    on_evaluated: Callable[["Optimization"], None] | None = None  # after every batch (a checkpoint)
    on_generation: Callable[[Generation], None] | None = None
    progress: Progress | None = None  # follows each batch (optimize_eval.Progress)
    generations: list[Generation] = field(default_factory=list)
    runs: list[DERun] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.evaluator = Evaluator(self.spec, self.nthread, self.progress)

    @property
    def evaluations(self) -> list[Evaluation]:
        return self.evaluator.evaluations

    @property
    def best(self) -> Evaluation | None:
        """The answer: the first run's best design (one objective: the optimum)."""
        return self.runs[0].best if self.runs else None

    def run(self) -> "Optimization":
        """Every DE run of the study (one; or the Pareto scan's), then the front marked."""
        spec = self.spec
        plan: list[tuple[int, float | None]] = [(0, None)]
        if len(spec.objectives) == 2:
            plan.append((1, None))
        for i, (objective, epsilon) in enumerate(plan):
            self.runs.append(DERun(i, objective, epsilon))
            _solve(self, self.runs[-1])
        if len(spec.objectives) == 2:
            for epsilon in self._epsilons():
                self.runs.append(DERun(len(self.runs), 0, epsilon))
                _solve(self, self.runs[-1])
        self.mark_front()
        return self

    def _epsilons(self) -> list[float]:
        """The scan's bounds on objective 2, between its values at the two ends of the front."""
        ends = [r.best for r in self.runs[:2]]
        if any(e is None for e in ends):
            return []
        g = [_scalar(self.spec, 1, e) for e in ends if e is not None]  # objective 2, minimised
        n = self.spec.optimizer.front_points
        return [float(g[1] + (g[0] - g[1]) * j / (n - 1)) for j in range(1, n - 1)]

    def mark_front(self) -> list[Evaluation]:
        """Mark and return the non-dominated feasible designs (two objectives; else none)."""
        if len(self.spec.objectives) != 2:
            return []
        feasible = [e for e in self.evaluations if e.feasible]
        points = np.array([[_scalar(self.spec, 0, e), _scalar(self.spec, 1, e)] for e in feasible]).reshape(-1, 2)
        front = []
        for i, e in enumerate(feasible):
            dominated = np.any(np.all(points <= points[i], axis=1) & np.any(points < points[i], axis=1))
            e.pareto = not dominated
            if e.pareto:
                front.append(e)
        return sorted(front, key=lambda e: _scalar(self.spec, 0, e))


def _scalar(spec: OptimizeSpec, objective: int, e: Evaluation) -> float:
    """Objective `objective` of evaluation e as minimised (its sign turned for "max"); inf when not measured."""
    v = e.objectives[objective]
    return math.inf if math.isnan(v) else (v if spec.objectives[objective].sense == "min" else -v)


def _solve(opt: Optimization, run: DERun) -> None:
    """One differential_evolution run into `run` (see the module docstring)."""
    spec = opt.spec
    opt.evaluator.run = run.run
    settings = spec.optimizer
    constrained = bool(spec.constraints or spec.verdicts or run.epsilon is not None)
    calls = _Calls(opt, run, constrained)
    constraints = NonlinearConstraint(calls.violations, -np.inf, 0.0) if constrained else ()
    rng = {("rng" if "rng" in inspect.signature(differential_evolution).parameters else "seed"):
           np.random.default_rng(settings.seed + run.run)}
    result = differential_evolution(
        calls.energies, [d.bounds for d in spec.decisions], strategy=settings.strategy, maxiter=settings.maxiter,
        popsize=settings.popsize, tol=settings.tol, atol=0.0, mutation=settings.mutation,
        recombination=settings.recombination, callback=calls.generation, polish=settings.polish, init=settings.init,
        updating="deferred", constraints=constraints, integrality=[d.integral for d in spec.decisions],
        vectorized=True, **rng)
    run.message = str(result.message)
    run.best = calls.best()
    _ending(opt, run, calls)


def _ending(opt: Optimization, run: DERun, calls: "_Calls") -> None:
    """Whether and why the run converged."""
    s = opt.spec.optimizer
    if run.best is None:
        run.converged, run.why = False, "no feasible design was found"
    elif calls.by_xtol:
        run.converged = True
        run.why = (f"converged: every decision field's spread over the population is within xtol = {s.xtol:g} of "
                   f"its range after {run.generations} generations")
    elif run.message.startswith("Optimization terminated successfully"):
        run.converged = True
        run.why = (f"converged: the objective's spread over the population is within tol = {s.tol:g} of its mean "
                   f"(scipy's test) after {run.generations} generations")
    else:
        spread = opt.generations[-1].spread if opt.generations else math.nan
        run.why = (f"not converged: {run.message} (maxiter = {s.maxiter}); the population's spread is "
                   f"{spread:.3g} of the range")


class _Calls:
    """The functions scipy calls in one DE run: the objective (energies) and the constraint
    violations of a population (N, S), and the callback after every generation."""

    def __init__(self, opt: Optimization, run: DERun, constrained: bool) -> None:
        self.opt, self.spec, self.run, self.constrained = opt, opt.spec, run, constrained
        self.seen: dict[bytes, Evaluation] = {}  # this run's evaluations by design
        self.latest: dict[bytes, Evaluation] = {}  # the generation under way (its violations came first)
        self.initial: list[Evaluation] = []  # the initial population's (kept: scipy may evaluate a design again)
        self.by_xtol = False
        self.batches = 0  # population evaluations so far: the next one's generation
        self.sign = 1.0 if self.spec.objectives[run.objective].sense == "min" else -1.0

    def _evaluate(self, X: np.ndarray, population: bool) -> list[Evaluation]:
        """Simulate designs X (S, N): a generation's population (the first: the initial one), or
        single designs ("single": scipy's probe of the constraints, its bookkeeping, the polish)."""
        ev = self.opt.evaluator
        if population:
            ev.generation, ev.stage = self.batches, "initial" if self.batches == 0 else "evolve"
            self.batches += 1
        else:
            ev.stage = "single"
        evaluations = ev.evaluate(X)
        if population and ev.stage == "initial":
            self.initial = evaluations
        for e in evaluations:
            self.seen[_key(e.x)] = self.latest[_key(e.x)] = e
        if self.opt.on_evaluated is not None:
            self.opt.on_evaluated(self.opt)
        return evaluations

    def _lookup(self, X: np.ndarray, table: dict[bytes, Evaluation]) -> list[Evaluation]:
        missing = [x for x in X if _key(tuple(float(v) for v in x)) not in table]
        if missing:
            self._evaluate(np.array(missing), population=False)
        return [self.seen[_key(tuple(float(v) for v in x))] for x in X]

    def energies(self, xT: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(xT.T)
        if self.constrained:  # simulated by violations(), which scipy calls first
            evaluations = self._lookup(X, self.latest)
        else:
            evaluations = self._evaluate(X, population=len(X) > 1)
        self.latest.clear()
        return np.array([self._energy(e) for e in evaluations])

    def _energy(self, e: Evaluation) -> float:
        v = e.objectives[self.run.objective]
        return math.inf if not e.complete or math.isnan(v) else self.sign * v

    def violations(self, xT: np.ndarray) -> np.ndarray:
        single = xT.ndim == 1  # scipy's bookkeeping of the best design, or the polish: one design
        X = np.atleast_2d(xT) if single else xT.T
        if single:
            evaluations = self._lookup(X, self.seen)
        else:  # a new generation
            self.latest.clear()
            evaluations = self._evaluate(X, population=True)
        out = np.array([self._violations(e) for e in evaluations]).T  # (M, S)
        return out[:, 0] if single else out

    def _violations(self, e: Evaluation) -> list[float]:
        out = list(e.violations)
        if self.run.epsilon is not None:
            g = _scalar(self.spec, 1, e)
            out.append(FAILED if math.isinf(g) else max(g - self.run.epsilon, 0.0))
        return out or [0.0]

    def generation(self, intermediate_result) -> bool:
        """scipy's callback after each generation: the generation's figures; True stops (xtol)."""
        pop = np.asarray(intermediate_result.population)
        energies = np.asarray(intermediate_result.population_energies)
        if not self.opt.generations or self.opt.generations[-1].run != self.run.run:  # the initial population's
            first = self.initial
            self._record(0, np.array([self._energy(e) if e.feasible else math.inf for e in first]),
                         np.array([e.x for e in first]), max(e.index for e in first))
        self._record(self.batches - 1, energies, pop, len(self.opt.evaluations))
        self.run.generations = self.batches - 1
        self.by_xtol = self.spec.optimizer.xtol > 0 and _spread(self.spec, pop) <= self.spec.optimizer.xtol
        return self.by_xtol

    def _record(self, generation: int, energies: np.ndarray, pop: np.ndarray, evaluations: int) -> None:
        finite = energies[np.isfinite(energies)]
        best = self.best(evaluations)
        g = Generation(self.run.run, generation, evaluations,
                       math.nan if best is None else best.objectives[self.run.objective],
                       float(self.sign * finite.mean()) if finite.size else math.nan, _spread(self.spec, pop),
                       int(finite.size), len(energies))
        self.opt.generations.append(g)
        if self.opt.on_generation is not None:
            self.opt.on_generation(g)

    def best(self, upto: int | None = None) -> Evaluation | None:
        """The run's best feasible design so far, or among the evaluations 1 .. `upto` (the scan's bound held too)."""
        ok = [e for e in self.seen.values()
              if e.feasible and not any(self._violations(e)) and (upto is None or e.index <= upto)]
        return min(ok, key=self._energy) if ok else None


def _spread(spec: OptimizeSpec, pop: np.ndarray) -> float:
    """The population's largest spread over the decision fields, as a fraction of each range."""
    widths = np.array([d.bounds[1] - d.bounds[0] for d in spec.decisions])
    return float(np.max((pop.max(axis=0) - pop.min(axis=0)) / widths))


def _key(x: Any) -> bytes:
    return np.asarray(x, dtype=float).tobytes()


__all__ = ["DERun", "Generation", "Optimization"]
