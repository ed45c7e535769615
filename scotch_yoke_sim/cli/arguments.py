"""Every command's options: one function a command, `NAME(parser)`, which the registry
(cli.main's `Command.options`) calls for the command given.

Light on purpose, like cli.options: argparse and constants only, so that `scotch-yoke COMMAND
--help` parses without importing the command's module (which loads MuJoCo, numpy, Rerun, ...);
that module is imported only when the command runs. `tests/cli/test_main.py` checks that
`COMMAND --help` of every command imports none of them.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import DASK_EXTRA
from ..model.resources import PATH_RULE
from ..studies.options import add_set_argument
from .options import change_options, output_options


def study(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", nargs="?", default="paper_study",
                   help=f"study file (a [study] table listing scenario files), or a shipped study's name; {PATH_RULE}")
    output_options(p)


def run(p: argparse.ArgumentParser) -> None:
    p.add_argument("files", nargs="+", metavar="SCENARIO",
                   help=f"scenario file (TOML), or the name of a shipped scenario; {PATH_RULE}")
    dask = p.add_mutually_exclusive_group()
    dask.add_argument("--batched", action="store_true",
                      help="the default for a scenario with a [sweep]: its variants batched here (mujoco.batch) into "
                           "one table (Parquet + CSV) and plots, none recorded but those of --record-variants")
    dask.add_argument("--one-by-one", action="store_true",
                      help="run each sweep variant as a run of its own (folder, recordings, report), at most "
                           "1000 runs a command")
    dask.add_argument("--workers", type=int, metavar="N", default=None,
                      help="run the sweeps on a Dask LocalCluster of N worker processes here, into one table each "
                           f"(needs Dask: {DASK_EXTRA})")
    dask.add_argument("--scheduler", metavar="ADDRESS", default=None,
                      help="run the sweeps on the Dask cluster of that scheduler (tcp://host:8786), into one table each "
                           f"(needs Dask: {DASK_EXTRA})")
    p.add_argument("--trust-scheduler", action="store_true",
                   help="allow a --scheduler on another machine: Dask's scheduler can run code in this process "
                        "(client and scheduler exchange pickles), so only one that is yours")
    p.add_argument("--record-variants", metavar="LIST", default=None,
                   help="sweep variants to run again as single runs with recordings (MCAP, Rerun) beside the table: "
                        "comma-separated variant names or 0-based indices, or 'all'")
    p.add_argument("--resume", type=Path, metavar="FOLDER", default=None,
                   help="continue the unfinished sweep in FOLDER (OUT/<scenario>, as an interrupted sweep names it): "
                        "only its missing variants run, and its table then equals an uninterrupted sweep's")
    p.add_argument("--chunk-size", type=int, default=64, metavar="N",
                   help="variants per Dask task (about 100 keep the overhead within 5 %%, docs/performance.md)")
    p.add_argument("--threads", type=int, default=0, metavar="N", help="threads of a batched run (0: all CPUs)")
    change_options(p)
    output_options(p)


def listing(p: argparse.ArgumentParser) -> None:
    """No options but --json, -q, -v (--json: the list as JSON; -v: with each file's path)."""


def show(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", metavar="SCENARIO", help=f"scenario file, or the name of a shipped scenario; {PATH_RULE}")
    change_options(p)


def check(p: argparse.ArgumentParser) -> None:
    change_options(p, "of the checked scenarios that has it (paper_constant_speed, paper_ideal_plant)")


def report(p: argparse.ArgumentParser) -> None:
    p.add_argument("run_dir", metavar="RUN_DIR", type=Path,
                   help="a finished run's folder, or any folder above runs (a scenario's, a study's, the one a command printed)")
    p.add_argument("--no-figures", action="store_true", help="rewrite the reports only, keep the figures")


def view(p: argparse.ArgumentParser) -> None:
    p.add_argument("run_dir", metavar="RUN_DIR", type=Path,
                   help="a run's folder (holding run.rrd), or a folder above runs: the one run inside, or their list")
    p.add_argument("--no-spawn", action="store_true",
                   help="find the run's recording and say how to open it, without starting a viewer")


def recover(p: argparse.ArgumentParser) -> None:
    p.add_argument("run_dir", metavar="RUN_DIR", type=Path,
                   help="the killed run's folder, or a folder above it: the one killed run inside, or their list")


def design(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", nargs="?", default=None, metavar="SCENARIO",
                   help=f"scenario file or shipped scenario whose [params] is the mechanism (default: the paper's); {PATH_RULE}")
    add_set_argument(p, "a [params] field of the mechanism (design takes the mechanism only)")
    speeds = p.add_mutually_exclusive_group()
    speeds.add_argument("--speed", type=float, metavar="W", help="one crank speed [rad/s] (default: design_speed)")
    speeds.add_argument("--range", type=float, nargs=2, metavar=("W_MIN", "W_MAX"), dest="w_range",
                        help="the speed range [rad/s]")
    speeds.add_argument("--band", type=float, nargs=2, metavar=("LOW", "HIGH"),
                        help="the speed range as fractions of the mechanism's design_speed, e.g. 0.8 1.2")
    p.add_argument("--points", type=int, default=5, help="speeds of the verification across the range, ends included")
    p.add_argument("--cycles", type=int, default=2, help="crank revolutions per verification run (the last analysed)")
    p.add_argument("--no-verify", action="store_true", help="print the closed-form design only, simulate nothing")
    p.add_argument("--threads", type=int, default=0, metavar="N", help="threads of the batched verification (0: all CPUs)")


OPTIMIZE_STUDY = "band_k_star"
"""The optimisation study `scotch-yoke optimize` runs without one (scenarios/optimize/)."""


def optimize(p: argparse.ArgumentParser) -> None:
    p.add_argument("study", nargs="?", default=OPTIMIZE_STUDY, metavar="STUDY",
                   help=f"optimisation study file (TOML with an [optimize] table), or a shipped one by name; {PATH_RULE}")
    p.add_argument("--set", action="append", default=[], metavar="TABLE.KEY=VALUE", dest="settings",
                   help="change a key of the study file, validated as the file would be: --set optimizer.seed=3 "
                        "--set optimizer.maxiter=20; repeatable")
    p.add_argument("--threads", type=int, default=0, metavar="N",
                   help="threads of each generation's batched sweep (0: all CPUs)")
    p.add_argument("--no-record", action="store_true",
                   help="run the best design at its operating points without their MCAP and Rerun recordings")
    p.add_argument("--out", type=Path, default=argparse.SUPPRESS,
                   help="output folder, new or empty (default: logs/<date-time>-<the study's name>)")


def gains(p: argparse.ArgumentParser) -> None:
    p.add_argument("--tp", type=float, default=1.0, help="regulator horizon T_P [s]")
    p.add_argument("--tr", type=float, default=1.0, help="observer horizon T_R [s]")


__all__ = ["OPTIMIZE_STUDY", "check", "design", "gains", "listing", "optimize", "recover", "report", "run", "show", "study",
           "view"]
