"""`scotch-yoke size-motor [SCENARIO]`: motor and bearings for a speed (--speed) or a duty
(--duty), with the unbalanced, eq. 14, band k* and RMS-optimal springs
(scotch_yoke_sim.studies.motor_sizing), from a catalogue (--catalogue; default the shipped
example).

Writes into --out (a new or empty folder; default logs/<date-time>-size_motor): size_motor.parquet
and .csv (one row per spring set), size_motor_motors.parquet/.csv (one row per spring set and
motor: its verdict), size_motor_bearings.parquet/.csv (one row per spring set, joint and bearing:
L10), size_motor-*.png, summary.json and report.md. Exit 0 when the simulated duty figures agree
with their closed forms and at least one motor fits one spring set, 1 when not, 2 for bad input
(the option or file field and what is allowed; nothing run, nothing written). A duty with a step
of the speed (two points at one time) is bad input here: the peak torque adds the duty's largest
acceleration, unbounded at a step (give the step a ramp).
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..config import catalogue as catalogues, duty as duties
from ..config.files import is_path
from ..config.tables import ScenarioError, read_toml
from ..errors import did_you_mean
from ..model.params import DESIGN_SPEED_RANGE_RAD_S
from ..model.resources import CATALOGUES_DIR, DRIVES_DIR, shipped_file, shipped_files
from ..reports import sweep_table as tables
from ..rundir.run_folder import atomic_write_bytes
from . import motor_sizing as sizing, motor_sizing_report as report
from .inputs import InputError, checked_base, checked_out, write_report
from .options import EXAMPLE_CATALOGUE
from .registry import Outcome
from .spring_design import DesignError

NAME = "size_motor"
SINGLE_SPEED_SECONDS = 1.0
"""--speed: the duty is this one hold [s] (its figures are per revolution, per second, per hour)."""


@dataclass(frozen=True)
class SizingPlan:
    """The study with its options checked (studies.registry.Plan)."""

    study: sizing.SizingStudy
    source: str
    duty_source: str
    out: Path
    threads: int
    command: str
    name: str = NAME

    @property
    def seconds(self) -> float:
        return sizing.planned_seconds(self.study)

    def describe(self) -> str:
        return (f"motor sizing of {self.source} for {self.duty_source}: {len(sizing.SPRING_SETS)} spring sets at "
                f"their operating points, {self.study.runs} runs, batched; {len(self.study.catalogue.motors)} "
                f"motors and {len(self.study.catalogue.bearings)} bearings from {self.study.catalogue.source}; "
                f"writing to {self.out}")

    def simulate(self, progress: Callable[[float], None]) -> list[sizing.SpringSetResult]:
        return sizing.results(self.study, sizing.simulate(self.study, self.threads, progress))

    def write(self, results: list[sizing.SpringSetResult], wall: float) -> Outcome:
        out, study = self.out, self.study
        out.mkdir(parents=True, exist_ok=True)
        written = [*tables.write_table(report.spring_rows(study, results), out, NAME)]
        if study.catalogue.motors:
            written += tables.write_table(report.motor_rows(results), out, f"{NAME}_motors")
        if study.catalogue.bearings:
            written += tables.write_table(report.bearing_rows(study, results), out, f"{NAME}_bearings")
        plots = report.write_plots(study, results, out)
        summary = report.summary(study, results, self.command)
        atomic_write_bytes(out / "summary.json", (json.dumps(summary, indent=2, allow_nan=True) + "\n").encode())
        path = write_report(out, report.section(study, results, plots, wall, self.command, self.duty_source))
        off = [(r, k) for r in results for k in r.off()]
        fitting = [(r.name, v.motor) for r in results for v in r.verdicts if v.fits]
        lines: list = []
        for r in results:
            fits = [v.motor for v in r.verdicts if v.fits]
            lines.append(("result", f"{sizing.LABELS[r.name]}, k = {r.stiffness:.5g} N/m: RMS torque "
                                    f"{r.simulated['input_torque_rms']:.4g} N m, peak {r.simulated['input_torque_peak']:.4g} "
                                    f"N m; motors that fit: {', '.join(fits) if fits else 'none'}"))
        lines += [("error", f"size-motor: {sizing.LABELS[r.name]}: {k} simulated {r.simulated[k]:.6g}, closed form "
                            f"{r.closed_form[k]:.6g}") for r, k in off]
        if study.catalogue.motors and not fitting:
            lines.append(("error", f"size-motor: no motor of {study.catalogue.source} fits any spring set"))
        lines.append(("result", f"{len(results) * len(sizing.CHECKED) - len(off)} of {len(results) * len(sizing.CHECKED)} "
                                f"duty figures within max({sizing.REL_TOL:g} relative, {sizing.ABS_TOL:g} absolute) of "
                                f"their closed forms; {len(fitting)} (spring set, motor) pairs fit ({wall:.1f} s); "
                                f"report {path}"))
        return Outcome(not off and (bool(fitting) or not study.catalogue.motors), lines)


def shipped_or_path(arg: str, folder: str, suffix: str, what: str) -> Path:
    """A --duty or --catalogue argument by config.files.is_path's rule: a path when it ends in
    `suffix` or .toml or holds a /, else the shipped file of that name in the scenarios' `folder`
    (with or without `suffix`), whatever the working folder holds; InputError for a name that
    is not shipped."""
    if is_path(arg, (suffix, ".toml")):
        return Path(arg)
    for name in (arg, arg + suffix):
        try:
            return shipped_file(folder, name)
        except FileNotFoundError:
            continue
    shipped = [f.stem for f in shipped_files(folder) if f.suffix == suffix]
    raise InputError(f"{what} {arg}: no shipped {what.lstrip('-')} of that name{did_you_mean(arg, shipped)} (shipped: "
                     f"{', '.join(shipped) or 'none'}); a file's path ends in {suffix} or holds a / (./{arg})")


def read_duty(path: Path):
    """The duty of a --duty file: a TOML file with a [duty] table, else a CSV of t, w points."""
    if path.suffix.lower() == ".toml":
        raw = read_toml(path, "duty")
        if "duty" not in raw:
            raise ScenarioError(f"{path}: no [duty] table: give points = [[t, w], ...] or file = \"PATH\" in [duty]")
        return duties.from_table(raw["duty"], str(path), path.parent)
    return duties.read_file(path)


def plan(args: argparse.Namespace) -> SizingPlan:
    """The study of the options, every input checked; raises ScenarioError, ParameterError or
    InputError (exit 2) before anything is written."""
    s, p, source, cycles = checked_base(args)
    if args.duty is not None:
        duty_path = shipped_or_path(args.duty, DRIVES_DIR, ".csv", "--duty")
        duty, duty_source, duty_where = read_duty(duty_path), f"the duty {args.duty}", f"--duty {duty_path}"
    else:
        w = p.design_speed if args.speed is None else args.speed
        lo, hi = DESIGN_SPEED_RANGE_RAD_S
        if not (math.isfinite(w) and lo <= w <= hi):
            raise InputError(f"--speed {w!r} is not allowed: must be a crank speed within [{lo:g}, {hi:g}] rad/s")
        duty = duties.points([[0.0, w], [SINGLE_SPEED_SECONDS, w]], "--speed")
        duty_source = duty_where = f"the constant speed {w:.6g} rad/s"
    cat_path = (shipped_or_path(args.catalogue, CATALOGUES_DIR, ".toml", "--catalogue") if args.catalogue is not None
                else shipped_file(CATALOGUES_DIR, EXAMPLE_CATALOGUE))
    catalogue = catalogues.read(cat_path)
    refusal = sizing.step_refusal(duty, duty_where)
    if refusal is not None:
        raise InputError(refusal)
    try:
        study = sizing.plan(p, duty, catalogue, s.numerics, cycles)
    except DesignError as exc:
        raise InputError(f"{source}: {exc}") from None
    return SizingPlan(study, source, duty_source, checked_out(args, NAME), args.threads, canonical(args, study))


def canonical(args: argparse.Namespace, study: sizing.SizingStudy) -> str:
    """The command that reproduces this study, every setting spelled out."""
    params = "".join(f" --set {t}" for t in args.settings)
    what = f" --duty {args.duty}" if args.duty is not None else f" --speed {study.duty.speeds[0]!r}"
    cat = f" --catalogue {args.catalogue}" if args.catalogue is not None else ""
    return f"scotch-yoke size-motor {args.scenario}{params}{what}{cat} --cycles {study.cycles}"


__all__ = ["NAME", "SizingPlan", "canonical", "plan", "read_duty"]
