"""`scotch-yoke controller-study`: the controller study (scotch_yoke_sim.studies.controller) into --out.

Every option is checked and every variant validated before anything is written; bad input exits 2
naming the option and what is allowed. Writes, in the output folder only: controller_study.parquet
and .csv (one row per run: settings, verdicts, figures, pole radius), controller_study-vs-T.png,
controller_study-stability.png and report.md. Exit 0 when every check holds, 1 when one fails.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import replace
from pathlib import Path

from ..config import limits
from ..config.scenario import ScenarioError
from ..controllers import ControllerConfigError, check_rate
from ..reports import sweep_table as tables
from ..rundir.preflight import default_out, preflight
from ..rundir.run_folder import atomic_write_bytes
from ..studies import controller as study
from ..studies import controller_plots, controller_report
from ..studies.controller import NAME, Line, full_settings, log_grid, quick_settings
from .console import Console

FILES = ("controller_study.parquet", "controller_study.csv", "controller_study-vs-T.png",
         "controller_study-stability.png", "report.md")
PHYSICS_DT = 1e-4
"""The default physics timestep [s] (plant.Numerics), which a controller rate must divide into."""


class OptionError(ValueError):
    """An option's value that is not allowed; the message names the option and what is."""


def _numbers(option: str, text: str, kind: type) -> list:
    try:
        values = [kind(x) for x in text.split(",")]
    except ValueError:
        raise OptionError(f"{option} {text!r}: give comma-separated {'whole numbers' if kind is int else 'numbers'}") from None
    if not values:
        raise OptionError(f"{option} {text!r}: give at least one value")
    return values


def settings_from(args):
    """StudySettings from the command's options (OptionError when one is not allowed)."""

    s = quick_settings() if args.quick else full_settings()
    lo, hi = limits.HORIZON_RANGE_S
    if args.tmin is not None or args.tmax is not None or args.points is not None:
        tmin = min(s.T) if args.tmin is None else args.tmin
        tmax = max(s.T) if args.tmax is None else args.tmax
        points = len(s.T) if args.points is None else args.points
        for opt, v in (("--tmin", tmin), ("--tmax", tmax)):
            if not (math.isfinite(v) and lo <= v <= hi):
                raise OptionError(f"{opt} {v!r} is not allowed: must be a horizon in [{lo:g}, {hi:g}] s")
        if not tmin < tmax:
            raise OptionError(f"--tmin {tmin!r} must be below --tmax {tmax!r} [s]")
        if not 2 <= points <= 50:
            raise OptionError(f"--points {points!r} is not allowed: must be a whole number from 2 to 50")
        s = replace(s, T=log_grid(tmin, tmax, points))
    if args.rates is not None:
        rates = _numbers("--rates", args.rates, float)
        for r in rates:
            try:
                if not r >= 1.0:
                    raise ControllerConfigError("below 1 Hz")
                check_rate(r, PHYSICS_DT)
            except ControllerConfigError:
                raise OptionError(f"--rates: {r!r} Hz is not allowed: a controller rate must be at least 1 Hz and divide "
                                  f"the physics rate {1 / PHYSICS_DT:g} Hz into whole steps (1000, 500, 250, 100, ...)") from None
        s = replace(s, rates=tuple(rates))
    if args.encoders is not None:
        counts = _numbers("--encoders", args.encoders, int)
        if any(c < 1 or c > 2**31 - 1 for c in counts):
            raise OptionError(f"--encoders {args.encoders!r}: counts per revolution must be whole numbers from 1 to {2**31 - 1}")
        kept = tuple(line for line in s.lines if line.encoder_counts is None)
        s = replace(s, lines=kept[:1] + tuple(Line("torque-observer", kept[0].rate_hz, c) for c in counts) + kept[1:])
    return s


def _problem(out: Path) -> str | None:
    """Why the study cannot write into `out`, or None (nothing is created)."""

    held = [f for f in FILES if (out / f).exists()]
    if held:
        return f"output folder {out} already holds {', '.join(held)} (from an earlier run): choose another --out"
    return preflight(out, [])


def command(args, console: Console) -> int:
    """Run the study; 0 every check holds, 1 one fails, 2 bad input (nothing written)."""

    if args.threads < 0 or (args.workers is not None and args.workers < 1):
        console.error("--threads must be at least 0 (0: all CPUs) and --workers at least 1")
        return 2
    try:
        settings = settings_from(args)

        variants = study.build_variants(settings)
    except (OptionError, ScenarioError) as exc:
        console.error(str(exc))
        return 2
    out = getattr(args, "out", None) or default_out(study.NAME)
    why = _problem(out)
    if why:
        console.error(why)
        return 2
    seconds = study.simulated_seconds(variants)
    where = f"{args.workers} Dask worker processes" if args.workers else "batched here"
    console.info(f"{study.NAME}: {len(variants)} runs, {seconds:.1f} s simulated, {where}; writing to {out}")
    progress = console.progress(study.NAME, None)
    progress.start(f"{study.NAME}: {len(variants)} runs", seconds)
    try:
        result = study.run(settings, variants, threads=args.threads, workers=args.workers,
                           progress=lambda t: progress.update(t, seconds))
    finally:
        progress.close()
    _write(result, out)
    for name, ok, detail in result.checks:
        (console.result if ok else console.warning)(f"{'pass' if ok else 'FAIL'}: {name} ({detail})")
    console.result(f"{study.NAME}: {len(result.rows)} runs in {result.wall_seconds:.0f} s; "
                   f"{sum(ok for _, ok, _ in result.checks)} of {len(result.checks)} checks hold; report {out / 'report.md'}")
    return 0 if result.ok else 1


def _write(result, out: Path) -> None:
    """The table, the plots and report.md, each written atomically into `out`."""

    out.mkdir(parents=True, exist_ok=True)
    tables.write_table(result.rows, out, NAME)
    images = [controller_plots.figures_vs_T(result, out).name, controller_plots.stability_chart(result, out).name]
    atomic_write_bytes(out / "report.md", ("# scotch-yoke controller-study\n\n"
                                           + controller_report.section(result, images)).encode())


def add_arguments(cs: argparse.ArgumentParser) -> None:
    """The subcommand's options."""
    cs.formatter_class = argparse.RawDescriptionHelpFormatter
    cs.description = ("T = T_P = T_R swept with the controller rate and encoder varied, on the MuJoCo plant "
                      "with bearing friction (batched); where each controller mode is stable, by simulation and by "
                      "the linearised sampled loop's poles. Writes a table (Parquet, CSV), plots (PNG) and report.md "
                      "into --out; exit 0 when every check holds, 1 when one fails, 2 on bad input (nothing written).")
    cs.add_argument("--out", type=Path, default=argparse.SUPPRESS,  # not reset when given before the subcommand
                    help="output folder, which must not hold this study's files yet (default: logs/<date-time>-controller_study)")
    cs.add_argument("--quick", action="store_true", help="a small version: 2 horizons, 2 lines, small grids, short runs")
    cs.add_argument("--tmin", type=float, default=None, help="smallest T = T_P = T_R of the performance sweep [s] "
                    "(default 0.02; --quick 0.03)")
    cs.add_argument("--tmax", type=float, default=None, help="largest T [s] (default 1; --quick 0.1)")
    cs.add_argument("--points", type=int, default=None, help="horizons, log-spaced from --tmin to --tmax (default 9)")
    cs.add_argument("--rates", default=None, metavar="LIST",
                    help="controller rates of the stability grid [Hz], comma-separated (default 1000,500,250,100,50,25)")
    cs.add_argument("--encoders", default=None, metavar="LIST",
                    help="encoder counts per revolution of the performance lines, comma-separated (default 4096,1024)")
    cs.add_argument("--threads", type=int, default=0, metavar="N", help="threads of the batched runs (0: all CPUs)")
    cs.add_argument("--workers", type=int, default=None, metavar="N",
                    help="run on a Dask LocalCluster of N worker processes instead (distributed.run_distributed)")
    cs.add_argument("-q", "--quiet", dest="level", action="store_const", const="quiet", default=argparse.SUPPRESS,
                    help="print errors only")


def run(args: argparse.Namespace, console: Console) -> int:
    return command(args, console)

