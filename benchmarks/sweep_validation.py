"""Time the validation of a large batched sweep, before anything runs: the loader
(config.scenario.load(..., batched=True): every variant built and checked), check_command, and
the model checks (runner.preflight.check_runnable: the model compiles, a run's memory fits).

    .venv/bin/python benchmarks/sweep_validation.py [--values 100000] [--field params.design_speed]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from scotch_yoke_sim.config.scenario import check_command, load
from scotch_yoke_sim.runner.preflight import check_runnable


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--values", type=int, default=100_000)
    ap.add_argument("--field", default="params.design_speed")
    args = ap.parse_args()
    values = ", ".join(f"{20 + i * 1e-4:.6f}" for i in range(args.values))
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "sweep.toml"
        path.write_text(f'[scenario]\nname = "big"\nkind = "constant-speed"\n[sweep]\nfield = "{args.field}"\n'
                        f"values = [{values}]\n")
        t0 = time.perf_counter()
        scenario = load(path, batched=True)
        t1 = time.perf_counter()
        check_command([scenario], record=False, batched=True)
        t2 = time.perf_counter()
        check_runnable([scenario])
        t3 = time.perf_counter()
    print(f"{args.values} values of {args.field}: load {t1 - t0:.1f} s, check_command {t2 - t1:.2f} s, "
          f"check_runnable {t3 - t2:.1f} s, total {t3 - t0:.1f} s")


if __name__ == "__main__":
    main()
