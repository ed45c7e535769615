"""Live streaming overhead: the paper's closed-loop run with recording off, recorded (the
default 200 Hz), and recorded and streamed live to a Rerun server on loopback (`--live`
without a display: rerun's gRPC server and web viewer, started here), in one process; prints
each wall time and its ratio to recording off, and live's ratio to recording alone.

    .venv/bin/python benchmarks/live_overhead.py [--duration 20] [--repeat 1]

Wall times on a shared machine are noisy: compare the ratios printed by one invocation.
The server is stopped at the end.
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import tempfile
import time
from pathlib import Path

from scotch_yoke_sim.runner.closed_loop import run_closed_loop
from scotch_yoke_sim.config.settings import ControllerSettings, LoopSettings
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.recording import McapRecorder, RerunRecorder, RunFolder
from scotch_yoke_sim.recording.live import start_live


def one(duration: float, record: bool, live: str | None, out: Path, name: str) -> float:
    recorders = ()
    if record:
        folder = RunFolder.create(out, name)
        recorders = (McapRecorder(folder.mcap_path), RerunRecorder(folder.rrd_path, live_url=live))
    t0 = time.perf_counter()
    result, _ = run_closed_loop(Params(), ControllerSettings(T_P=0.1, T_R=0.1),
                                LoopSettings(duration=duration), recorders=recorders)
    wall = time.perf_counter() - t0
    assert result.complete, result.reason
    return wall


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds")
    ap.add_argument("--repeat", type=int, default=1, help="runs per setting (the fastest counts)")
    args = ap.parse_args()
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    target = start_live(grpc_port=_free_port(), web_port=_free_port(), env=env)
    try:
        with tempfile.TemporaryDirectory() as tmp:
            settings = [("off", False, None), ("recorded", True, None), ("recorded + live", True, target.url)]
            walls = {}
            for k in range(args.repeat):  # interleaved, so a change of the machine's load hits all three
                for i, (label, record, live) in enumerate(settings):
                    w = one(args.duration, record, live, Path(tmp), f"setting{i}-run{k}")
                    walls[label] = min(walls.get(label, w), w)
        print(f"closed-loop run of {args.duration:g} s simulated (T_P = T_R = 0.1 s, dt 1e-4 s, recording 200 Hz); "
              f"live to {target.url}")
        for label, wall in walls.items():
            print(f"  {label:16s} wall {wall:6.2f} s  ratio to off {wall / walls['off']:5.2f}")
        print(f"  live / recorded alone: {walls['recorded + live'] / walls['recorded']:.3f}")
    finally:
        if target.pid:
            os.kill(target.pid, signal.SIGTERM)


if __name__ == "__main__":
    main()
