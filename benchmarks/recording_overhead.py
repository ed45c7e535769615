"""Recording overhead: the paper's 20 s closed-loop run with recording off, at the default
rate and at every physics step, measured in one process; prints ratios and file sizes.

    .venv/bin/python benchmarks/recording_overhead.py [--duration 20] [--repeat 1]

Wall times on a shared machine are noisy: compare the ratios printed by one invocation.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from scotch_yoke_sim.runner.closed_loop import run_closed_loop
from scotch_yoke_sim.config.settings import ControllerSettings, LoopSettings
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.recording import DEFAULT_RECORD_RATE_HZ, McapRecorder, RerunRecorder, RunFolder


def one(duration: float, rate: float | None, record: bool, out: Path, name: str) -> tuple[float, int, int]:
    recorders, folder = (), None
    if record:
        folder = RunFolder.create(out, name)
        recorders = (McapRecorder(folder.mcap_path), RerunRecorder(folder.rrd_path))
    t0 = time.perf_counter()
    result, _ = run_closed_loop(Params(), ControllerSettings(T_P=0.1, T_R=0.1),
                                LoopSettings(duration=duration, record_rate_hz=rate), recorders=recorders)
    wall = time.perf_counter() - t0
    assert result.complete, result.reason
    if folder is None:
        return wall, 0, 0
    return wall, folder.mcap_path.stat().st_size, folder.rrd_path.stat().st_size


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds")
    ap.add_argument("--repeat", type=int, default=1, help="runs per setting (the fastest counts)")
    args = ap.parse_args()
    settings = [("off", None, False), (f"default {DEFAULT_RECORD_RATE_HZ:g} Hz", DEFAULT_RECORD_RATE_HZ, True),
                ("every step (10 kHz)", None, True)]
    with tempfile.TemporaryDirectory() as tmp:
        results = {}
        for label, rate, record in settings:
            runs = [one(args.duration, rate, record, Path(tmp), f"{label.split()[0]}-{k}") for k in range(args.repeat)]
            results[label] = min(runs)
        base = results["off"][0]
        print(f"closed-loop run of {args.duration:g} s simulated (T_P = T_R = 0.1 s, 1 kHz controller, dt 1e-4 s)")
        for label, (wall, mcap, rrd) in results.items():
            size = "" if not mcap else (f", MCAP {mcap / args.duration / 1e3:.0f} kB/s + RRD {rrd / args.duration / 1e3:.0f} kB/s "
                                        f"= {(mcap + rrd) / 1e6:.1f} MB")
            print(f"  recording {label:22s} wall {wall:6.2f} s  ratio {wall / base:5.2f}{size}")


if __name__ == "__main__":
    main()
