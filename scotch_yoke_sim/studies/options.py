"""The shipped studies' options: one function a study, named by its `StudyType.options`
("scotch_yoke_sim.studies.options:off_design"), and the option helpers and defaults they share.

Light on purpose: argparse and constants only, so that `scotch-yoke STUDY --help` parses without
importing the study (numpy, MuJoCo, pyarrow, matplotlib); the study's module is imported only
when it runs. The defaults shown in the help live here, and the studies take them from here.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import DASK_EXTRA
from ..model.resources import PATH_RULE

DEFAULT_SPEEDS = (0.5, 1.5)
"""off-design-study: the speed range as fractions of the design speed w0 [-]."""
DEFAULT_POINTS = 41
"""off-design-study: speeds across the range, ends included (41: a point every 2.5 % of w0 over 0.5 to 1.5 w0)."""
DEFAULT_BAND = (0.8, 1.2)
"""off-design-study: the band k* is designed for, as fractions of w0 [-]."""
DEFAULT_SAMPLES = 1000
"""tolerance-study: Monte Carlo samples."""
DEFAULT_SEED = 0
"""tolerance-study: the seed of numpy's default_rng."""
OFF = "off"
"""tolerance-study: `--tolerance FIELD=off` leaves a field at its nominal value."""
OFF_DESIGN_SCENARIO = "off_design"
SIZING_SCENARIO = "paper_constant_speed"
"""size-motor: the mechanism (the paper's)."""
EXAMPLE_CATALOGUE = "example_catalogue.toml"
"""size-motor: the shipped catalogue of motors and bearings (an example: illustrative values)."""
TOLERANCE_SCENARIO = "tolerance"


PARAM_GONE = ("--param is not an option any more: change a value with --set TABLE.KEY=VALUE, as `run` does "
              "(e.g. --set params.yoke_mass=6.0)")
"""What a command says to the --param KEY=VALUE of earlier releases (exit 2)."""


class _ParamGone(argparse.Action):
    """--param, refused naming --set (argparse's error: usage, the message, exit 2)."""

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        parser.error(PARAM_GONE)


def add_set_argument(p: argparse.ArgumentParser, what: str, example: str = "params.yoke_mass=6.0") -> None:
    """--set TABLE.KEY=VALUE (repeatable, dest "settings"), changing `what`; the old --param refused."""
    p.add_argument("--set", action="append", default=[], metavar="TABLE.KEY=VALUE", dest="settings",
                   help=f"change {what}, named as a scenario file names it (table.key), validated as the file "
                        f"would be: --set {example}; repeatable")
    p.add_argument("--param", action=_ParamGone, help=argparse.SUPPRESS)


def add_mechanism_arguments(p: argparse.ArgumentParser, default: str, mechanism: str, tuned: str = "") -> None:
    """SCENARIO (positional, default `default`) and --set: the study's mechanism, which
    `mechanism` names ("the nominal mechanism"), `tuned` says how its springs are chosen."""
    p.add_argument("scenario", nargs="?", default=default, metavar="SCENARIO",
                   help=f"constant-speed scenario (file or shipped name) whose [params] is {mechanism}{tuned} and "
                        f"whose [numerics] and [run] cycles set the runs; {PATH_RULE}")
    add_set_argument(p, f"a field of the scenario ([params]: {mechanism}; [numerics]; [run] cycles)")


def add_run_arguments(p: argparse.ArgumentParser, name: str) -> None:
    """--cycles, --threads and --out (default logs/<date-time>-`name`) of a batched study."""
    p.add_argument("--cycles", type=int, default=argparse.SUPPRESS,
                   help="revolutions per run, the last analysed (default: the scenario's [run] cycles)")
    p.add_argument("--threads", type=int, default=0, metavar="N", help="threads of the batched runs (0: all CPUs)")
    p.add_argument("--out", type=Path, default=argparse.SUPPRESS,
                   help=f"output folder, new or empty (default: logs/<date-time>-{name})")


def off_design(p: argparse.ArgumentParser) -> None:
    """off-design-study's options."""
    add_mechanism_arguments(p, OFF_DESIGN_SCENARIO, "the mechanism", ", tuned at its design_speed,")
    p.add_argument("--speeds", type=float, nargs=2, default=list(DEFAULT_SPEEDS), metavar=("LOW", "HIGH"),
                   help="crank speeds as fractions of design_speed")
    p.add_argument("--points", type=int, default=DEFAULT_POINTS, help="speeds from LOW to HIGH, ends included")
    p.add_argument("--band", type=float, nargs=2, default=list(DEFAULT_BAND), metavar=("LOW", "HIGH"),
                   help="the band k* is designed for, as fractions of design_speed")
    add_run_arguments(p, "off_design")


def tolerance(p: argparse.ArgumentParser) -> None:
    """tolerance-study's options."""
    add_mechanism_arguments(p, TOLERANCE_SCENARIO, "the nominal mechanism")
    p.add_argument("--samples", type=int, default=DEFAULT_SAMPLES, help="Monte Carlo samples")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help="seed of numpy's default_rng")
    p.add_argument("--tolerance", action="append", default=[], metavar="FIELD=DIST",
                   help="replace or add a field's distribution, as in a sweep's [sweep.random]: e.g. "
                        "--tolerance 'yoke_mass={distribution=\"normal\", rel_std=0.02}' or "
                        "'seat_gap_upper={distribution=\"uniform\", low=-0.001, high=0.001}' [the field's unit]; "
                        f"FIELD={OFF} leaves a field at its nominal value (repeatable)")
    p.add_argument("--scale", type=float, default=1.0, help="every spread times this (0: no tolerances at all)")
    add_run_arguments(p, "tolerance")


def size_motor(p: argparse.ArgumentParser) -> None:
    """size-motor's options."""
    add_mechanism_arguments(p, SIZING_SCENARIO, "the mechanism", " (eq. 14's springs tuned at its design_speed)")
    what = p.add_mutually_exclusive_group()
    what.add_argument("--speed", type=float, default=None, metavar="W",
                      help="one constant crank speed [rad/s] (default: the mechanism's design_speed)")
    what.add_argument("--duty", default=None, metavar="FILE",
                      help="a duty cycle (a file ending in .csv or .toml or holding a /, any other word the name of a "
                           "shipped one: band_duty): a CSV of t [s], w [rad/s] "
                           "points, or a TOML file with a [duty] table "
                           "(points = [[t, w], ...] or file = \"PATH\"); holds and ramps; a step (two points at one time) is "
                           "refused here, its acceleration unbounded for the peak torque: give it a ramp")
    p.add_argument("--catalogue", default=None, metavar="FILE",
                   help="motors ([[motor]]) and bearings ([[bearing]]) to choose from, a TOML file (ending in .toml or "
                        "holding a /, any other word the name of a shipped one; default: the shipped example "
                        f"{EXAMPLE_CATALOGUE}, illustrative values)")
    add_run_arguments(p, "size_motor")


def controller(cs: argparse.ArgumentParser) -> None:
    """controller-study's options."""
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
                    help="run on a Dask LocalCluster of N worker processes instead (distributed.run_distributed; "
                         f"needs Dask: {DASK_EXTRA})")


__all__ = ["DEFAULT_BAND", "DEFAULT_POINTS", "DEFAULT_SAMPLES", "DEFAULT_SEED", "DEFAULT_SPEEDS", "OFF",
           "EXAMPLE_CATALOGUE", "OFF_DESIGN_SCENARIO", "SIZING_SCENARIO", "TOLERANCE_SCENARIO", "add_mechanism_arguments", "add_run_arguments",
           "controller", "off_design", "size_motor", "tolerance"]
