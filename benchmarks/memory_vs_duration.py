"""Peak resident memory of a closed-loop run against its simulated duration.

Each duration runs in a fresh child process (the paper's closed loop, T_P = T_R = 0.1 s, friction
from t = 4 s, default recording to MCAP and Rerun in a temporary folder); the child's peak
resident set size comes from the operating system (wait4's ru_maxrss). Memory must stay flat:
the run keeps a fixed window of full-rate samples and computes its figures as it goes.

    .venv/bin/python benchmarks/memory_vs_duration.py [--durations 10 100 1000] [--no-record]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

CHILD = """
import sys
from pathlib import Path
from scotch_yoke_sim.runner.closed_loop import ControllerSettings, LoopSettings, run_closed_loop
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.recording import McapRecorder, RerunRecorder, RunFolder
duration, out, record = float(sys.argv[1]), Path(sys.argv[2]), sys.argv[3] == "1"
recorders = ()
if record:
    folder = RunFolder.create(out, "run")
    recorders = (McapRecorder(folder.mcap_path), RerunRecorder(folder.rrd_path))
result, figures = run_closed_loop(Params(), ControllerSettings(T_P=0.1, T_R=0.1),
                                  LoopSettings(duration=duration, friction_start=4.0), recorders=recorders)
assert result.complete, result.reason
print(result.verdict, figures["speed_mean_last_s"], result.steps)
"""


def measure(duration: float, record: bool) -> tuple[float, float, str]:
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-c", CHILD, str(duration), out, "1" if record else "0"],
                                stdout=subprocess.PIPE, text=True)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        text = proc.stdout.read().strip()
        proc.stdout.close()
        if os.waitstatus_to_exitcode(status) != 0:
            raise SystemExit(f"the {duration} s run failed: {text}")
        return usage.ru_maxrss / 1024.0, wall, text  # ru_maxrss is in KiB on Linux


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--durations", type=float, nargs="+", default=[10.0, 100.0, 1000.0])
    ap.add_argument("--no-record", action="store_true")
    args = ap.parse_args()
    print(f"{'simulated [s]':>14} {'peak RSS [MiB]':>15} {'ratio to first':>15} {'wall [s]':>9}  verdict, mean speed, steps")
    first = None
    for d in args.durations:
        rss, wall, text = measure(d, not args.no_record)
        first = first or rss
        print(f"{d:14g} {rss:15.1f} {rss / first:15.3f} {wall:9.1f}  {text}", flush=True)


if __name__ == "__main__":
    main()
