"""`scotch-yoke tolerance-study [SCENARIO]`: the nominal mechanism's masses, spring stiffnesses,
seat gaps and crank length drawn from distributions (Monte Carlo through the sweep path), and
the cost of each tolerance alone (scotch_yoke_sim.studies.tolerance).

Writes into --out (a new or empty folder; default logs/<date-time>-tolerance): tolerance.parquet
and .csv (one row per sample: drawn values, outputs simulated and closed form),
tolerance_sensitivity.parquet and .csv, the plots (PNG: outputs against the drawn fields,
histograms, sensitivity bars) and report.md with P50/P95/P99. Exit 0 when every output of every
run is within max(1e-3 relative, 1e-3 absolute) of its closed form (a peak: the closed form's
over the whole revolution), 1 when one is not, 2 for bad input (the option and what is allowed;
nothing run, nothing written).
"""

from __future__ import annotations

import argparse
import shlex
import tomllib
from pathlib import Path

from dataclasses import dataclass
from typing import Callable

from ..config.scenario import ScenarioError
from ..reports import sweep_table as tables
from . import tolerance, tolerance_report
from .inputs import InputError, checked_base, checked_out, write_report
from .registry import Outcome
from .options import OFF
from .tolerance import DEFAULT_TOLERANCES, ToleranceError, ToleranceResult, ToleranceStudy, scaled

REL_TOL = ABS_TOL = 1e-3


def tolerances(specs: list[str]) -> dict:
    """The default distributions with the --tolerance changes; InputError naming the one not allowed."""

    out = {k: dict(v) for k, v in DEFAULT_TOLERANCES.items()}
    for text in specs:
        key, sep, value = text.partition("=")
        key = key.strip()
        if not sep or not key:
            raise InputError(f"--tolerance {text!r} is not allowed: must be FIELD=DIST, e.g. "
                             "yoke_mass={distribution=\"normal\", rel_std=0.02}, or FIELD=off")
        name = key if "." in key else f"params.{key}"
        if value.strip() == OFF:
            if name not in out:
                raise InputError(f"--tolerance {text!r} is not allowed: {name} is not drawn (drawn: {', '.join(out)})")
            del out[name]
            continue
        try:
            out[name] = tomllib.loads(f"v = {value.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            raise InputError(f"--tolerance {text!r}: {value.strip()!r} is not allowed: must be a TOML inline table "
                             "such as {distribution=\"normal\", rel_std=0.02}, or off") from None
    return out


@dataclass(frozen=True)
class TolerancePlan:
    """The study with its options checked (studies.registry.Plan)."""

    study: ToleranceStudy
    source: str  # where the nominal mechanism comes from (a file, with --set changes)
    out: Path
    threads: int
    command: str  # the command that reproduces it
    name: str = "tolerance"

    @property
    def seconds(self) -> float:
        return tolerance.planned_seconds(self.study)

    def describe(self) -> str:
        study = self.study
        return (f"tolerance study of {self.source}: {study.samples} samples, {len(study.distributions)} tolerances, "
                f"{len(study.one_at_a_time)} one-at-a-time runs, {self.seconds:.4g} s simulated, batched; "
                f"writing to {self.out}")

    def simulate(self, progress: Callable[[float], None]) -> ToleranceResult:
        return tolerance.simulate(self.study, self.threads, progress)

    def write(self, result: ToleranceResult, wall: float) -> Outcome:
        study, out = self.study, self.out
        bad = tolerance.failures(result, REL_TOL, ABS_TOL)
        items = tolerance.sensitivity(result)
        out.mkdir(parents=True, exist_ok=True)
        parquet, csv = tables.write_table(tolerance.with_verdicts(result, REL_TOL, ABS_TOL), out, tolerance_report.NAME)
        tables.write_table(tolerance.sensitivity_rows(items), out, tolerance_report.SENSITIVITY)
        plots = tolerance_report.write_plots(result, items, out)
        report = write_report(out, tolerance_report.section(result, items, plots, wall, self.command, len(bad),
                                                             REL_TOL, ABS_TOL))
        pct = tolerance.percentiles(result)
        lines: list = []
        for o, (_, label, unit) in tolerance.OUTPUTS.items():
            v = pct[o]
            lines.append(("result", f"{label}: nominal {v['nominal']:.5g}, P50 {v['P50']:.5g}, P95 {v['P95']:.5g}, "
                                    f"P99 {v['P99']:.5g} {unit}"))
        top = items[0]
        lines.append(("result", f"costliest tolerance (residual torque, one at a time at -+ sigma): {top.field}, "
                                f"{top.cost('torque_amplitude'):.4g} N m"))
        total = (1 + study.samples + len(study.one_at_a_time)) * len(tolerance.OUTPUTS)
        lines.append(("result", f"{total - len(bad)} of {total} figures within max({REL_TOL:g} relative, {ABS_TOL:g} "
                                f"absolute) of their closed forms ({wall:.1f} s); table {parquet} and {csv.name}, "
                                f"report {report}"))
        lines += [("error", f"tolerance-study: {run}: {o} simulated {s:.6g}, closed form {a:.6g}")
                  for run, o, s, a in bad[:20]]
        return Outcome(not bad, lines)


def plan(args: argparse.Namespace) -> TolerancePlan:
    """The study of the options, every input checked; raises ScenarioError, ParameterError or
    InputError (exit 2) before anything is written."""

    s, p, source, cycles = checked_base(args)
    try:
        dists = scaled(tolerances(args.tolerance), args.scale)
        study = tolerance.plan(p, dists, args.samples, args.seed, s.numerics, cycles)
    except ToleranceError as exc:
        raise InputError(f"{'--scale' if 'scale' in str(exc) else '--tolerance'}: {exc}") from None
    except ScenarioError as exc:
        text = str(exc)
        flag = "--samples" if "samples =" in text else "--seed" if "seed =" in text else "--tolerance"
        raise InputError(f"{flag}: {text}") from None
    return TolerancePlan(study, source, checked_out(args, "tolerance"), args.threads, canonical(args, study))


def canonical(args: argparse.Namespace, study: ToleranceStudy) -> str:
    """The command that reproduces this study."""

    extra = "".join(f" --set {shlex.quote(t)}" for t in args.settings)
    extra += "".join(f" --tolerance {shlex.quote(t)}" for t in args.tolerance)
    extra += f" --scale {args.scale:g}" if args.scale != 1 else ""
    return (f"scotch-yoke tolerance-study {args.scenario}{extra} --samples {study.samples} --seed {study.seed} "
            f"--cycles {study.nominal.cycles}")


__all__ = ["TolerancePlan", "canonical", "plan", "tolerances"]
