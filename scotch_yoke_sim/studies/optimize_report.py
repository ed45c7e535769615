"""What an optimisation writes into its folder (studies.optimize): the table of every evaluation
(evaluations.parquet and .csv, reports.sweep_table: units from the catalogue), summary.json, the
convergence plot, the Pareto front's plot (two objectives) and report.md. Every file is written
atomically; the table after every generation too (a checkpoint: what an interrupted run keeps)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Sequence

from ..config.files import shown
from ..config.optimize_motor import MotorRule
from ..config.optimize_spec import OptimizeSpec
from ..reports import sweep_table as tables
from ..reports.plots import pyplot, save_png
from ..rundir.run_folder import atomic_write_bytes, to_json
from .optimize import Optimization
from .optimize_eval import Evaluation

TABLE = "evaluations"
SUMMARY = "summary.json"
CONVERGENCE = "convergence.png"
PARETO = "pareto.png"
REPORT = "report.md"


def write_evaluations(opt: Optimization, out: Path) -> tuple[Path, Path] | None:
    """out/evaluations.parquet and .csv: one row per design evaluated, in order (None: none yet)."""
    if not opt.evaluations:
        return None
    return tables.write_table([e.row(opt.spec) for e in opt.evaluations], out, TABLE)


def summary(opt: Optimization, wall_seconds: float, command: str, ended: str | None,
            best_runs: Sequence[str] = ()) -> dict[str, Any]:
    """summary.json's content: what was asked, the answer, how each DE run ended. `ended`: None
    when every run finished, else how the optimisation was stopped (a signal, a fault)."""
    spec, best = opt.spec, opt.best
    return {"name": spec.name, "command": command, "complete": ended is None, "ended": ended or "finished",
            "interrupted": ended is not None, "converged": bool(opt.runs) and all(r.converged for r in opt.runs),
            "why": "; ".join(f"run {r.run}: {r.why}" for r in opt.runs) if opt.runs else "no run finished",
            "best": _design(spec, best), "evaluations": len(opt.evaluations),
            "generations": sum(r.generations for r in opt.runs), "seed": spec.optimizer.seed,
            "wall_seconds": wall_seconds, "runs": [_run(spec, r) for r in opt.runs],
            "pareto_front": [_design(spec, e) for e in opt.mark_front()] if len(spec.objectives) == 2 else None,
            "best_runs": list(best_runs), "study": spec.resolved(),
            "history": [vars(g) for g in opt.generations]}


def _design(spec: OptimizeSpec, e: Evaluation | None) -> dict[str, Any] | None:
    if e is None:
        return None
    return {"evaluation": e.name, "run": e.run, "generation": e.generation, "design": dict(e.design),
            "units": {d.field: d.unit for d in spec.decisions},
            "objectives": {g.column: v for g, v in zip(spec.objectives, e.objectives)},
            "constraints": {g.column: v for g, v in zip(spec.constraints, e.constraints)},
            "feasible": e.feasible, "figures": dict(e.figures)}


def _run(spec: OptimizeSpec, r) -> dict[str, Any]:
    return {"run": r.run, "objective": spec.objectives[r.objective].column, "epsilon": r.epsilon,
            "seed": spec.optimizer.seed + r.run, "generations": r.generations, "converged": r.converged,
            "why": r.why, "scipy": r.message, "best": None if r.best is None else r.best.name}


def write_summary(out: Path, data: dict[str, Any]) -> Path:
    """summary.json, a value not measured (NaN: e.g. the best of a generation without a feasible
    design) written as null."""
    return atomic_write_bytes(out / SUMMARY, (to_json(_measured(data)) + "\n").encode())


def _measured(value: Any) -> Any:
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, dict):
        return {k: _measured(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_measured(v) for v in value]
    return value


def convergence_plot(opt: Optimization, out: Path) -> Path | None:
    """out/convergence.png: the best objective so far and the population's mean per generation
    (each DE run a colour), and the population's spread in the decision fields (log scale)."""
    if not opt.generations:
        return None
    plt, spec = pyplot(), opt.spec
    from matplotlib.ticker import MaxNLocator  # matplotlib: loaded by pyplot() above

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.0, 5.6), sharex=True, height_ratios=(3, 2))
    for r in sorted({g.run for g in opt.generations}):
        gs = [g for g in opt.generations if g.run == r]
        goal = spec.objectives[opt.runs[r].objective] if r < len(opt.runs) else spec.objectives[0]
        label = f"run {r}: " if len(spec.objectives) == 2 else ""
        x = [g.generation for g in gs]
        top.plot(x, [g.best for g in gs], "-o", color=f"C{r}", ms=3, label=f"{label}best {goal.column}")
        top.plot(x, [g.mean for g in gs], "--", color=f"C{r}", lw=1, label=f"{label}population mean")
        bottom.semilogy(x, [max(g.spread, 1e-12) for g in gs], "-", color=f"C{r}")
    goal = spec.objectives[0]
    top.set(ylabel=f"{goal.figure} [{goal.unit}]", title=f"{spec.name}: convergence ({goal.sense}imise "
                                                        f"{goal.combine} of {goal.figure})")
    if spec.optimizer.xtol > 0:
        bottom.axhline(spec.optimizer.xtol, color="k", lw=0.8, ls=":", label=f"xtol = {spec.optimizer.xtol:g}")
        bottom.legend(fontsize=7)
    bottom.set(xlabel="generation (0: the initial population)", ylabel="population spread / range")
    bottom.xaxis.set_major_locator(MaxNLocator(integer=True))
    top.legend(fontsize=7)
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    return save_png(fig, out / CONVERGENCE, plt)


def pareto_plot(opt: Optimization, out: Path) -> Path | None:
    """out/pareto.png (two objectives): every feasible design evaluated, the non-dominated set
    (the front) joined, each DE run's best, the scan's bounds on objective 2."""
    spec = opt.spec
    if len(spec.objectives) != 2:
        return None
    front = opt.mark_front()
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 5.0))
    feasible = [e for e in opt.evaluations if e.feasible]
    ax.plot([e.objectives[0] for e in feasible], [e.objectives[1] for e in feasible], ".", color="0.75", ms=3,
            label=f"feasible designs evaluated ({len(feasible)})")
    ax.plot([e.objectives[0] for e in front], [e.objectives[1] for e in front], "o-", color="C0", ms=4,
            label=f"non-dominated: the front ({len(front)})")
    for r in opt.runs:
        if r.epsilon is not None:
            eps = r.epsilon if spec.objectives[1].sense == "min" else -r.epsilon
            ax.axhline(eps, color="C1", lw=0.6, ls=":")
        if r.best is not None:
            ax.plot(r.best.objectives[0], r.best.objectives[1], "s", mfc="none", color="C3", ms=8)
    ax.plot([], [], "s", mfc="none", color="C3", label="each run's best")
    ax.plot([], [], ":", color="C1", label="scan bounds on objective 2")
    a, b = spec.objectives
    ax.set(xlabel=f"{a.column} [{a.unit}] ({a.sense})", ylabel=f"{b.column} [{b.unit}] ({b.sense})",
           title=f"{spec.name}: Pareto front (epsilon-constraint scan)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return save_png(fig, out / PARETO, plt)


def _n(v: float) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.6g}"


def report(opt: Optimization, data: dict[str, Any], plots: Sequence[Path]) -> str:
    """report.md: the answer first, then what was asked, how the runs ended, the plots."""
    spec, best = opt.spec, opt.best
    lines = [f"# Optimisation {spec.name}", "", spec.description, "" if spec.description else None]
    if best is None:
        lines += ["**No feasible design was found**" + (f" ({data['ended']})." if data["interrupted"] else ".")]
    else:
        values = ", ".join(f"{k} = {v:.6g} {spec.decisions[i].unit}" if isinstance(v, float) else f"{k} = {v!r}"
                           for i, (k, v) in enumerate(best.design.items()))
        goals = "; ".join(f"{g.column} = {_n(v)} {g.unit}" for g, v in zip(spec.objectives, best.objectives))
        lines += [f"**Best design: {values}** ({goals}; evaluation {best.name}).", ""]
    status = "interrupted: " + data["ended"] if data["interrupted"] else data["why"]
    lines += [f"{data['evaluations']} designs evaluated in {data['generations']} generations, {data['wall_seconds']:.1f} s;"
              f" seed {spec.optimizer.seed}; {status}.", "", f"`{data['command']}`", ""]
    lines += _asked(spec)
    if len(spec.objectives) == 2:
        lines += ["", f"Pareto front: {len(data['pareto_front'] or [])} non-dominated designs of all the feasible "
                  f"ones evaluated, found by an epsilon-constraint scan of {spec.optimizer.front_points} runs "
                  "(objective 1 alone, objective 2 alone, then objective 1 with objective 2 bounded)."]
    if data["best_runs"]:
        lines += ["", "The best design's runs, recorded (scotch-yoke view / report on them): "
                  + ", ".join(f"[{p}]({p}/report.md)" for p in data["best_runs"]) + "."]
    lines += ["", "Every evaluation: evaluations.parquet and evaluations.csv; summary.json.", ""]
    lines += [f"![{p.stem}]({p.name})" for p in plots]
    return "\n".join(x for x in lines if x is not None) + "\n"


def _asked(spec: OptimizeSpec) -> list[str]:
    names = [p.name for p in spec.points]
    rows = ["| what | value |", "|---|---|", f"| base scenario | {shown(spec.base.source)} ({spec.base.kind}) |"]
    for d in spec.decisions:
        rows.append(f"| decision {d.field} | " + (f"one of {list(d.choices)}" if d.choices else
                                                  f"[{d.low:g}, {d.high:g}] {d.unit}") + " |")
    for p in spec.points:
        rows.append(f"| operating point {p.name} | " + (", ".join(f"{k} = {v!r}" for k, v in p.changes.items())
                                                        or "the base as it is") + " |")
    for g in spec.objectives:
        over = ", ".join(f"{names[i]} ({w:g} s)" for i, w in zip(g.points, g.weights))
        rows.append(f"| objective | {g.sense} {g.combine} of {g.figure} [{g.unit}] over {over} |")
    for g in spec.constraints:
        rows.append(f"| constraint | {g.combine} of {g.figure} within [{g.low:g}, {g.high:g}] {g.unit} |")
    for v in spec.verdicts:
        if isinstance(v, MotorRule):
            over = ", ".join(f"{names[i]} ({w:g} s)" for i, w in zip(v.points, v.weights))
            rows.append(f"| constraint | the motor {v.motor.name} fits ({v.prefix}input_torque_rms, _peak, crank_speed_peak "
                        f"over {over}; {v.catalogue}) |")
        else:
            rows.append(f"| constraint | verdict one of {', '.join(v.allowed)} |")
    o = spec.optimizer
    rows.append(f"| optimiser | differential_evolution {o.strategy}, popsize {o.popsize}, maxiter {o.maxiter}, "
                f"xtol {o.xtol:g}, tol {o.tol:g}, mutation {list(o.mutation)}, recombination {o.recombination:g}, "
                f"init {o.init}, polish {str(o.polish).lower()} |")
    return rows


def write_report(out: Path, text: str) -> Path:
    return atomic_write_bytes(out / REPORT, text.encode("utf-8"))


__all__ = ["CONVERGENCE", "PARETO", "REPORT", "SUMMARY", "TABLE", "convergence_plot", "pareto_plot", "report",
           "summary", "write_evaluations", "write_report", "write_summary"]
