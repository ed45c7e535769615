"""`scotch-yoke controller-study`: the controller study (studies.controller) into --out.

Every option is checked and every variant validated before anything is written; bad input exits 2
naming the option and what is allowed. Writes, in the output folder only: controller_study.parquet
and .csv (one row per run: settings, verdicts, figures, pole radius), controller_study-vs-T.png,
controller_study-stability.png and report.md. Exit 0 when every check holds, 1 when one fails.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable

from ..config import limits
from ..controllers import ControllerConfigError, check_rate
from ..reports import sweep_table as tables
from ..rundir.preflight import default_out, preflight
from ..rundir.run_folder import atomic_write_bytes
from ..runner.distributed import DaskMissing, require_dask
from . import controller as study
from . import controller_plots, controller_report
from .controller import NAME, Line, StudySettings, full_settings, log_grid, quick_settings
from .inputs import InputError
from .registry import Outcome

FILES = ("controller_study.parquet", "controller_study.csv", "controller_study-vs-T.png",
         "controller_study-stability.png", "report.md")
PHYSICS_DT = 1e-4
"""The default physics timestep [s] (plant.Numerics), which a controller rate must divide into."""


def _numbers(option: str, text: str, kind: type) -> list:
    try:
        values = [kind(x) for x in text.split(",")]
    except ValueError:
        raise InputError(f"{option} {text!r}: give comma-separated {'whole numbers' if kind is int else 'numbers'}") from None
    if not values:
        raise InputError(f"{option} {text!r}: give at least one value")
    return values


def settings_from(args):
    """StudySettings from the command's options (InputError, naming the option, when one is not allowed)."""

    s = quick_settings() if args.quick else full_settings()
    lo, hi = limits.HORIZON_RANGE_S
    if args.tmin is not None or args.tmax is not None or args.points is not None:
        tmin = min(s.T) if args.tmin is None else args.tmin
        tmax = max(s.T) if args.tmax is None else args.tmax
        points = len(s.T) if args.points is None else args.points
        for opt, v in (("--tmin", tmin), ("--tmax", tmax)):
            if not (math.isfinite(v) and lo <= v <= hi):
                raise InputError(f"{opt} {v!r} is not allowed: must be a horizon in [{lo:g}, {hi:g}] s")
        if not tmin < tmax:
            raise InputError(f"--tmin {tmin!r} must be below --tmax {tmax!r} [s]")
        if not 2 <= points <= 50:
            raise InputError(f"--points {points!r} is not allowed: must be a whole number from 2 to 50")
        s = replace(s, T=log_grid(tmin, tmax, points))
    if args.rates is not None:
        rates = _numbers("--rates", args.rates, float)
        for r in rates:
            try:
                if not r >= 1.0:
                    raise ControllerConfigError("below 1 Hz")
                check_rate(r, PHYSICS_DT)
            except ControllerConfigError:
                raise InputError(f"--rates: {r!r} Hz is not allowed: a controller rate must be at least 1 Hz and divide "
                                  f"the physics rate {1 / PHYSICS_DT:g} Hz into whole steps (1000, 500, 250, 100, ...)") from None
        s = replace(s, rates=tuple(rates))
    if args.encoders is not None:
        counts = _numbers("--encoders", args.encoders, int)
        if any(c < 1 or c > 2**31 - 1 for c in counts):
            raise InputError(f"--encoders {args.encoders!r}: counts per revolution must be whole numbers from 1 to {2**31 - 1}")
        kept = tuple(line for line in s.lines if line.encoder_counts is None)
        s = replace(s, lines=kept[:1] + tuple(Line("torque-observer", kept[0].rate_hz, c) for c in counts) + kept[1:])
    return s


def _problem(out: Path) -> str | None:
    """Why the study cannot write into `out`, or None (nothing is created)."""

    held = [f for f in FILES if (out / f).exists()]
    if held:
        return f"output folder {out} already holds {', '.join(held)} (from an earlier run): choose another --out"
    return preflight(out, [])


@dataclass(frozen=True)
class ControllerPlan:
    """The study with its options checked (studies.registry.Plan)."""

    settings: StudySettings
    variants: list
    out: Path
    threads: int
    workers: int | None
    name: str = NAME

    @property
    def seconds(self) -> float:
        return study.simulated_seconds(self.variants)

    def describe(self) -> str:
        where = f"{self.workers} Dask worker processes" if self.workers else "batched here"
        return f"{NAME}: {len(self.variants)} runs, {self.seconds:.1f} s simulated, {where}; writing to {self.out}"

    def simulate(self, progress: Callable[[float], None]) -> Any:
        return study.run(self.settings, self.variants, threads=self.threads, workers=self.workers, progress=progress)

    def write(self, result: Any, wall: float) -> Outcome:
        _write(result, self.out)
        lines: list = [("result" if ok else "warning", f"{'pass' if ok else 'FAIL'}: {name} ({detail})")
                       for name, ok, detail in result.checks]
        lines.append(("result", f"{NAME}: {len(result.rows)} runs in {result.wall_seconds:.0f} s; "
                                f"{sum(ok for _, ok, _ in result.checks)} of {len(result.checks)} checks hold; "
                                f"report {self.out / 'report.md'}"))
        return Outcome(result.ok, lines)


def plan(args: argparse.Namespace) -> ControllerPlan:
    """The study of the options, every option checked and every variant validated; raises
    InputError or ScenarioError (exit 2) before anything is written."""

    if args.threads < 0 or (args.workers is not None and args.workers < 1):
        raise InputError("--threads must be at least 0 (0: all CPUs) and --workers at least 1")
    if args.workers is not None:
        try:
            require_dask()  # Dask is optional: refused here, before anything is written
        except DaskMissing as exc:
            raise InputError(f"--workers: {exc}") from exc
    settings = settings_from(args)
    variants = study.build_variants(settings)
    out = getattr(args, "out", None) or default_out(study.NAME)
    why = _problem(out)
    if why:
        raise InputError(why)
    return ControllerPlan(settings, variants, out, args.threads, args.workers)


def _write(result, out: Path) -> None:
    """The table, the plots and report.md, each written atomically into `out`."""

    out.mkdir(parents=True, exist_ok=True)
    tables.write_table(result.rows, out, NAME)
    images = [controller_plots.figures_vs_T(result, out).name, controller_plots.stability_chart(result, out).name]
    atomic_write_bytes(out / "report.md", ("# scotch-yoke controller-study\n\n"
                                           + controller_report.section(result, images)).encode())


__all__ = ["ControllerPlan", "plan", "settings_from"]
