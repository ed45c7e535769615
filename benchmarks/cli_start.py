"""The command's start: `scotch-yoke --help` (and `--version`, `list`, `show`) against a bare
`python -c pass`, each a fresh process, alternating, in one run of this script.

Prints the median, minimum and maximum wall time of each over `--repeat` starts, and the median
start of each command minus the median of `python -c pass`: the time the package adds before
the command does its work (issue 16's target: `--help` within 0.3 s of `python -c pass`).

    .venv/bin/python benchmarks/cli_start.py [--repeat 15]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

COMMANDS = {
    "python -c pass": [sys.executable, "-c", "pass"],
    "--help": [sys.executable, "-m", "scotch_yoke_sim", "--help"],
    "--version": [sys.executable, "-m", "scotch_yoke_sim", "--version"],
    "list": [sys.executable, "-m", "scotch_yoke_sim", "list"],
    "show paper_closed_loop": [sys.executable, "-m", "scotch_yoke_sim", "show", "paper_closed_loop"],
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=15, help="starts of each command")
    repeat = ap.parse_args().repeat
    times: dict[str, list[float]] = {name: [] for name in COMMANDS}
    for _ in range(repeat):
        for name, cmd in COMMANDS.items():  # alternating: the machine's load falls on every command alike
            t0 = time.perf_counter()
            subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
            times[name].append(time.perf_counter() - t0)
    base = statistics.median(times["python -c pass"])
    print(f"{'command':26s} {'median':>8s} {'min':>8s} {'max':>8s} {'median - pass':>14s}   ({repeat} starts each)")
    for name, ts in times.items():
        med = statistics.median(ts)
        print(f"{name:26s} {med:8.3f} {min(ts):8.3f} {max(ts):8.3f} {med - base:+14.3f} s")


if __name__ == "__main__":
    main()
