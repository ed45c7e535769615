"""The tolerance study's plots (PNG) and its report.md section."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from ..reports import sweep_table as tables
from ..reports.sweep_plots import write_plots as write_sweep_plots
from .tolerance import OUTPUTS, PERCENTILES, Sensitivity, ToleranceResult, centre_and_sigma, percentiles
from ..config import sweep_spec
from ..reports.plots import pyplot, save_png  # Agg backend; PNG written atomically

NAME = "tolerance"
SENSITIVITY = "tolerance_sensitivity"


def _cell(text: str) -> str:
    """Text for a Markdown table cell (| escaped)."""
    return text.replace("|", "\\|")


def _unit(field: str) -> str:
    u = sweep_spec.unit(field)
    return "" if u == "1" else f" {u}"


def write_plots(result: ToleranceResult, items: Sequence[Sensitivity], folder: Path) -> list[Path]:
    """reports.sweep_plots.write_plots of the samples (each output against each drawn field, the
    costliest tolerances first, and the histograms, tolerance-histograms.png) and
    tolerance-sensitivity.png: each tolerance's one-at-a-time cost per output, as bars."""

    order = [s.field for s in items]
    rows = [tables.Row(r.name, {f: r.varied[f] for f in order if f in r.varied}, r.verdict, r.complete, r.reason,
                       r.figures) for r in result.samples]
    paths = write_sweep_plots(rows, folder, NAME, monte_carlo=True, figures=[f"{o}_sim" for o in OUTPUTS])
    plt = pyplot()
    fig, axes = plt.subplots(1, len(OUTPUTS), figsize=(3.3 * len(OUTPUTS), 0.45 * len(items) + 1.8), sharey=True)
    names = [s.field.split(".", 1)[1] for s in items]
    for ax, (o, (_, label, unit)) in zip(axes, OUTPUTS.items()):
        ax.barh(range(len(items)), [s.cost(o) for s in items], color="C0")
        ax.set(title=label, xlabel=f"change at mean -+ sigma [{unit}]")
        ax.grid(alpha=0.3, axis="x")
    axes[0].set_yticks(range(len(items)), names, fontsize=8)
    axes[0].invert_yaxis()
    fig.suptitle("one tolerance at a time: the larger change from the nominal run at mean - sigma and mean + sigma")
    paths.append(save_png(fig, folder / f"{NAME}-sensitivity.png", plt))
    return paths


def section(result: ToleranceResult, items: Sequence[Sensitivity], plots: Sequence[Path], wall_seconds: float,
            command: str, failed: int, rel_tol: float = 1e-3, abs_tol: float = 1e-3) -> str:
    """The study's report.md section (Markdown): distributions, percentiles, sensitivity, check, plots."""
    study = result.study
    p = study.nominal.params
    n_runs = (1 + study.samples + len(study.one_at_a_time)) * 2
    lines = ["# Tolerance study", "",
             f"`{command}`: {study.samples} Monte Carlo samples (seed {study.seed}), the nominal run and "
             f"{len(study.one_at_a_time)} one-at-a-time runs, each with and without bearing friction: {n_runs} batched "
             f"constant-speed runs ({study.nominal.cycles} revolutions at {p.design_speed:.6g} rad/s, the last analysed) "
             f"in {wall_seconds:.1f} s.", "",
             f"Nominal mechanism: l = {p.crank_length:g} m, m2 = {p.block_mass:g} kg, m3 = {p.yoke_mass:g} kg, "
             f"springs made to k = {p.k:.5g} N/m per pair (fixed in every sample).", "",
             "| tolerance | distribution | mean | sigma |", "|---|---|---:|---:|"]
    for name, d in study.distributions.items():
        mean, sigma = centre_and_sigma(d)
        shape = (f"normal, std {d['std']:.4g}{_unit(name)}" if d["distribution"] == "normal"
                 else f"uniform [{d['low']:.4g}, {d['high']:.4g}]{_unit(name)}")
        lines.append(f"| {name} | {shape} | {mean:.6g}{_unit(name)} | {sigma:.4g}{_unit(name)} |")
    pct = percentiles(result)
    lines += ["", "Over the samples (simulated):", "",
              "| output | unit | nominal | " + " | ".join(f"P{q}" for q in PERCENTILES) + " | mean | std |",
              "|---|---|" + "---:|" * (len(PERCENTILES) + 3)]
    for o, (_, label, unit) in OUTPUTS.items():
        v = pct[o]
        cells = [v["nominal"], *[v[f"P{q}"] for q in PERCENTILES], v["mean"], v["std"]]
        lines.append(f"| {_cell(label)} | {unit} | " + " | ".join(f"{x:.5g}" for x in cells) + " |")
    lines += ["", "Sensitivity, one tolerance at a time at mean - sigma and mean + sigma (the others nominal): the "
              "larger change from the nominal run, costliest first by the residual torque (why one at a time: "
              "`scotch_yoke_sim/studies/tolerance.py`).", "",
              "| tolerance | sigma | " + " | ".join(f"{_cell(label)} [{unit}]" for _, label, unit in OUTPUTS.values()) + " |",
              "|---|---:|" + "---:|" * len(OUTPUTS)]
    for s in items:
        lines.append(f"| {s.field} | {s.sigma:.4g}{_unit(s.field)} | " + " | ".join(f"{s.cost(o):.4g}" for o in OUTPUTS) + " |")
    total = (1 + study.samples + len(study.one_at_a_time)) * len(OUTPUTS)
    lines += ["", f"**check: {total - failed} of {total} figures (every run, every output) within max({rel_tol:g} "
              f"relative, {abs_tol:g} absolute) of their closed forms (peaks: over the whole revolution).**", ""]
    first = sorted(plots, key=lambda x: not Path(x).stem.endswith(("histograms", "sensitivity")))  # stable
    lines += [f"![{Path(x).stem}]({Path(x).name})" for x in first]
    return "\n".join(lines) + "\n"
