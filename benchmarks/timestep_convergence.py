"""Reaction-force error against the closed form as the timestep shrinks (docs/performance.md).

    .venv/bin/python benchmarks/timestep_convergence.py

For each timestep and each of the balanced and unbalanced mechanisms at the design speed,
prints the largest relative error of |F01| and |F21| over the second crank revolution, and
the ratio to the next larger timestep (4 for second-order convergence).
"""

from __future__ import annotations

from scotch_yoke_sim.runner.constant_speed import run_case
from scotch_yoke_sim.config.settings import Case
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.model.plant import Numerics

TIMESTEPS = (8e-4, 4e-4, 2e-4, 1e-4, 5e-5)


def main() -> None:
    print("timestep    mechanism    |F01| rel. error  |F21| rel. error  ratio to the larger step")
    for springs in (True, False):
        previous = None
        for dt in TIMESTEPS:
            _, _, f = run_case(Case("c", springs, False), Params(), Numerics(timestep=dt), record_rate_hz=None)
            e01, e21 = f["F01_max_rel_error"], f["F21_max_rel_error"]
            ratio = "" if previous is None else f"{previous[0] / e01:5.2f}, {previous[1] / e21:5.2f}"
            name = "balanced" if springs else "unbalanced"
            print(f"{dt:8.1e}    {name:11s}  {e01:16.2e}  {e21:16.2e}  {ratio}")
            previous = (e01, e21)


if __name__ == "__main__":
    main()
