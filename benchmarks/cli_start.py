"""The command's start: `scotch-yoke --help`, `--version`, `list`, `show`, `check` and every
command's `COMMAND --help`, against a bare `python -c pass`, each a fresh process
(`python -m scotch_yoke_sim ...`, in the current folder), alternating, in one run of this script.

Prints the median, minimum and maximum wall time of each over `--repeat` starts, and the median
of each command minus the median of `python -c pass`: the time the package adds before the
command does its work (issue 19's targets: `--help` and every `COMMAND --help` within 0.3 s of
`python -c pass`; `check`, which runs its short simulations, within 1.5 s). The commands are
the registry's (cli.main), so a new command is timed too. `--only` picks rows by name.

    .venv/bin/python benchmarks/cli_start.py [--repeat 9] [--only check]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

from scotch_yoke_sim.cli.main import _commands

SY = [sys.executable, "-m", "scotch_yoke_sim"]
TARGETS = {"--help": 0.3, "--version": 0.3, "list": 0.3, "check": 1.5}
"""Seconds over `python -c pass` a row may take (issue 19); every `COMMAND --help` 0.3 s too."""


def commands() -> dict[str, list[str]]:
    rows = {
        "python -c pass": [sys.executable, "-c", "pass"],
        "--help": [*SY, "--help"],
        "--version": [*SY, "--version"],
        "list": [*SY, "list"],
        "show paper_closed_loop": [*SY, "show", "paper_closed_loop"],
        "check": [*SY, "check"],
    }
    rows.update({f"{c.name} --help": [*SY, c.name, "--help"] for c in _commands()})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=9, help="starts of each command")
    ap.add_argument("--only", action="append", default=[], metavar="NAME", help="time only the rows named so (repeatable)")
    args = ap.parse_args()
    rows = {k: v for k, v in commands().items() if k == "python -c pass" or not args.only or k in args.only}
    times: dict[str, list[float]] = {name: [] for name in rows}
    for _ in range(args.repeat):
        for name, cmd in rows.items():  # alternating: the machine's load falls on every command alike
            t0 = time.perf_counter()
            subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
            times[name].append(time.perf_counter() - t0)
    base = statistics.median(times["python -c pass"])
    print(f"{'command':28s} {'median':>8s} {'min':>8s} {'max':>8s} {'median - pass':>14s} {'target':>7s}"
          f"   ({args.repeat} starts each)")
    for name, ts in times.items():
        med = statistics.median(ts)
        target = TARGETS.get(name, 0.3 if name.endswith(" --help") else "")
        verdict = "" if target == "" else ("ok" if med - base <= target else "OVER")
        print(f"{name:28s} {med:8.3f} {min(ts):8.3f} {max(ts):8.3f} {med - base:+14.3f} s "
              f"{target if target == '' else f'{target:.1f}':>5s} {verdict}")


if __name__ == "__main__":
    main()
