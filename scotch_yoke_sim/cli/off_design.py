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

from ..reports import sweep_table as tables
from ..studies import off_design, off_design_report
from ..studies.off_design import DEFAULT_BAND, DEFAULT_POINTS, DEFAULT_SPEEDS, plan
from ..studies.spring_design import DesignError
from .console import Console
from .design import InputError
from .study_input import checked_base, checked_out, prepared, simulate_with_progress, write_report

DEFAULT_SCENARIO = "off_design"
REL_TOL = ABS_TOL = 1e-3


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The subcommand's options."""

    p.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO, metavar="SCENARIO",
                   help="constant-speed scenario (file or shipped name) whose [params] is the mechanism, tuned at its "
                        "design_speed, and whose [numerics] and [run] cycles set the runs")
    p.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                   help="change a [params] field of the mechanism (repeatable)")
    p.add_argument("--speeds", type=float, nargs=2, default=list(DEFAULT_SPEEDS), metavar=("LOW", "HIGH"),
                   help="crank speeds as fractions of design_speed")
    p.add_argument("--points", type=int, default=DEFAULT_POINTS, help="speeds from LOW to HIGH, ends included")
    p.add_argument("--band", type=float, nargs=2, default=list(DEFAULT_BAND), metavar=("LOW", "HIGH"),
                   help="the band k* is designed for, as fractions of design_speed")
    p.add_argument("--cycles", type=int, default=argparse.SUPPRESS,
                   help="revolutions per run, the last analysed (default: the scenario's [run] cycles)")
    p.add_argument("--threads", type=int, default=0, metavar="N", help="threads of the batched runs (0: all CPUs)")
    p.add_argument("--out", type=Path, default=argparse.SUPPRESS,
                   help="output folder, new or empty (default: logs/<date-time>-off_design)")


def prepare(args: argparse.Namespace):
    """(OffDesignStudy, mechanism source, out folder), every input checked; raises
    ScenarioError, ParameterError or InputError (exit 2) before anything is written."""

    s, p, source, cycles = checked_base(args)
    flags = {"points": "--points", "speeds": "--speeds", "band": "--band"}
    try:
        study = plan(p, args.speeds, args.points, args.band, s.numerics, cycles)
    except DesignError as exc:
        flag = next((f for k, f in flags.items() if str(exc).startswith(k)), source)
        raise InputError(f"{flag}: {exc}") from None
    return study, source, checked_out(args, "off_design")


def canonical(args: argparse.Namespace, study) -> str:
    """The command that reproduces this study, every setting spelled out."""
    params = "".join(f" --param {t}" for t in args.param)
    return (f"scotch-yoke off-design-study {args.scenario}{params} --speeds {study.ratios[0]:g} {study.ratios[-1]:g} "
            f"--points {len(study.ratios)} --band {study.band[0]:g} {study.band[1]:g} --cycles {study.cycles}")


def command(console: Console, args: argparse.Namespace) -> int:
    """The command (module docstring); returns its exit code."""

    if (ready := prepared(console, prepare, args)) is None:
        return 2
    study, source, out = ready
    n = 2 * len(study.speeds) * len(study.mechanisms())
    seconds = off_design.planned_seconds(study)
    console.info(f"off-design study of {source}: {len(study.speeds)} speeds x {len(study.mechanisms())} spring sets "
                 f"x 2 cases = {n} runs, {seconds:.4g} s simulated, batched; writing to {out}")
    comparisons, wall = simulate_with_progress(console, "off_design", seconds,
                                         lambda progress: off_design.simulate(study, args.threads, progress))
    out.mkdir(parents=True, exist_ok=True)
    parquet, csv = tables.write_table(off_design.rows(study, comparisons, REL_TOL, ABS_TOL), out, off_design_report.NAME)
    plots = off_design_report.write_plots(study, comparisons, out)
    text = off_design_report.section(study, comparisons, plots, wall, canonical(args, study), REL_TOL, ABS_TOL)
    report = write_report(out, text)
    bad = off_design.failures(comparisons, REL_TOL, ABS_TOL)
    for mech, v in off_design.band_worst(study, comparisons).items():
        console.result(f"{off_design.LABELS[mech]}, k = {study.mechanisms()[mech]:.5g} N/m: worst residual in the band "
                       f"{v['simulated']:.5g} N m simulated, {v['closed_form']:.5g} N m closed form")
    console.result(f"{len(comparisons) - len(bad)} of {len(comparisons)} figures within max({REL_TOL:g} relative, "
                   f"{ABS_TOL:g} absolute) of their closed forms ({wall:.1f} s); table {parquet} and {csv.name}, "
                   f"report {report}")
    for c in bad:
        console.error(f"off-design-study: {off_design.LABELS[c.mechanism]} at w = {c.speed:.5g} rad/s: {c.figure} "
                      f"simulated {c.simulated:.6g}, closed form {c.closed_form:.6g} {c.unit}")
    return 1 if bad else 0


def run(args: argparse.Namespace, console: Console) -> int:
    return command(console, args)

