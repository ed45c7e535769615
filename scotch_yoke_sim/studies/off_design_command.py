"""`scotch-yoke off-design-study [SCENARIO]`: the springs tuned for the design speed w0 and k* of
a band, the crank driven at --points speeds from LOW to HIGH times w0, batched; simulated
residual torque, peak reactions and bearing friction against their closed forms
(scotch_yoke_sim.studies.off_design).

Writes into --out (a new or empty folder; default logs/<date-time>-off_design): off_design.parquet
and .csv (one row per spring set and speed), off_design-<figure>.png and report.md. Exit 0 when
every figure is within max(1e-3 relative, 1e-3 absolute) of its closed form, 1 when one is
not, 2 for bad input (the option and what is allowed; nothing run, nothing written).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from dataclasses import dataclass
from typing import Callable

from ..reports import sweep_table as tables
from . import off_design, off_design_report
from .inputs import InputError, checked_base, checked_out, write_report
from .off_design import OffDesignStudy
from .registry import Outcome
from .spring_design import Comparison, DesignError

REL_TOL = ABS_TOL = 1e-3


@dataclass(frozen=True)
class OffDesignPlan:
    """The study with its options checked (studies.registry.Plan)."""

    study: OffDesignStudy
    source: str  # where the mechanism comes from (a file, with --set changes)
    out: Path
    threads: int
    command: str  # the command that reproduces it, every setting spelled out
    name: str = "off_design"

    @property
    def seconds(self) -> float:
        return off_design.planned_seconds(self.study)

    def describe(self) -> str:
        study = self.study
        n = 2 * len(study.speeds) * len(study.mechanisms())
        return (f"off-design study of {self.source}: {len(study.speeds)} speeds x {len(study.mechanisms())} spring sets "
                f"x 2 cases = {n} runs, {self.seconds:.4g} s simulated, batched; writing to {self.out}")

    def simulate(self, progress: Callable[[float], None]) -> list[Comparison]:
        return off_design.simulate(self.study, self.threads, progress)

    def write(self, comparisons: list[Comparison], wall: float) -> Outcome:
        study, out = self.study, self.out
        out.mkdir(parents=True, exist_ok=True)
        parquet, csv = tables.write_table(off_design.rows(study, comparisons, REL_TOL, ABS_TOL), out, off_design_report.NAME)
        plots = off_design_report.write_plots(study, comparisons, out)
        text = off_design_report.section(study, comparisons, plots, wall, self.command, REL_TOL, ABS_TOL)
        report = write_report(out, text)
        bad = off_design.failures(comparisons, REL_TOL, ABS_TOL)
        lines: list = []
        for mech, v in off_design.band_worst(study, comparisons).items():
            lines.append(("result", f"{off_design.LABELS[mech]}, k = {study.mechanisms()[mech]:.5g} N/m: worst residual "
                                    f"in the band {v['simulated']:.5g} N m simulated, {v['closed_form']:.5g} N m closed form"))
        lines.append(("result", f"{len(comparisons) - len(bad)} of {len(comparisons)} figures within max({REL_TOL:g} "
                                f"relative, {ABS_TOL:g} absolute) of their closed forms ({wall:.1f} s); table {parquet} "
                                f"and {csv.name}, report {report}"))
        lines += [("error", f"off-design-study: {off_design.LABELS[c.mechanism]} at w = {c.speed:.5g} rad/s: {c.figure} "
                            f"simulated {c.simulated:.6g}, closed form {c.closed_form:.6g} {c.unit}") for c in bad]
        return Outcome(not bad, lines)


def plan(args: argparse.Namespace) -> OffDesignPlan:
    """The study of the options, every input checked; raises ScenarioError, ParameterError or
    InputError (exit 2) before anything is written."""

    s, p, source, cycles = checked_base(args)
    flags = {"points": "--points", "speeds": "--speeds", "band": "--band"}
    try:
        study = off_design.plan(p, args.speeds, args.points, args.band, s.numerics, cycles)
    except DesignError as exc:
        flag = next((f for k, f in flags.items() if str(exc).startswith(k)), source)
        raise InputError(f"{flag}: {exc}") from None
    return OffDesignPlan(study, source, checked_out(args, "off_design"), args.threads, canonical(args, study))


def canonical(args: argparse.Namespace, study: OffDesignStudy) -> str:
    """The command that reproduces this study, every setting spelled out."""
    params = "".join(f" --set {t}" for t in args.settings)
    return (f"scotch-yoke off-design-study {args.scenario}{params} --speeds {study.ratios[0]:g} {study.ratios[-1]:g} "
            f"--points {len(study.ratios)} --band {study.band[0]:g} {study.band[1]:g} --cycles {study.cycles}")


__all__ = ["OffDesignPlan", "canonical", "plan"]
