"""The controller study's checks, each a (name, holds, detail) triple; the command exits 1 if one fails.

- stability: for mode torque-observer over the T x rate grid, the simulation's stability verdict
  (settled: stable; diverged or oscillating: unstable) equals the linearised loop's (spectral radius
  < 1) at every point where the simulation is decisive and the frozen-inertia linearisation holds:
  the crank turns at most pi / 5 (a fifth of Delta(phi)'s period) per controller period, w h <= pi/5.
  The other points and the other two modes are reported, not checked: the frozen-inertia
  linearisation leaves out the periodic inertia Delta(phi) that their simulations respond to
  (docs/studies/controller-study.md).
- the baseline line (torque-observer, exact angle, the lines' first rate) settles at every T;
- rule of thumb: for that line the measured dip is above c T D / Delta_max at every T, and within
  RULE_TOLERANCE (below) to RULE_OVER (above) of the rule c T D / Delta_min at T >= pi / (2 w)
  (0.05 s at 10 pi rad/s): the friction starts where Delta is largest (phi = 0 mod pi) and the crank
  reaches the smallest inertia a quarter of Delta's period, pi / (2 w), later; a loop faster than
  that has its dip over before, and the dip falls toward c T D / Delta_max.
"""

from __future__ import annotations

import math

from typing import Sequence

from ..reports.sweep_table import Row

RULE_TOLERANCE = 0.35
"""Largest relative shortfall of the measured dip below the rule of thumb at T >= pi / (2 w)."""
RULE_OVER = 0.05
"""Largest relative excess of the measured dip over the rule of thumb at T >= pi / (2 w)."""
CHECKED_MODE = "torque-observer"


def frozen_inertia_holds(rate_hz: float, speed: float) -> bool:
    """The crank turns at most pi / 5 rad per controller period (speed [rad/s], rate [Hz])."""
    return abs(speed) / rate_hz <= math.pi / 5 + 1e-12


def agreement(rows: Sequence[Row], part: str, mode: str, speed: float | None = None) -> tuple[int, int, list[Row]]:
    """(agreeing, decisive, disagreeing rows) of one mode's stability grid: decisive rows are those
    whose simulation said stable or unstable; with `speed` [rad/s], only the rows whose rate keeps
    w h <= pi / 5 (frozen_inertia_holds)."""
    grid = [r for r in rows if r.extra.get("part") == part and r.varied["controller.mode"] == mode
            and (speed is None or frozen_inertia_holds(r.varied["controller.rate_hz"], speed))]
    decisive = [r for r in grid if r.extra["sim_stability"] != "undecided"]
    bad = [r for r in decisive if r.extra["sim_stability"] != r.extra["pole_stability"]]
    return len(decisive) - len(bad), len(decisive), bad


def baseline(rows: Sequence[Row]) -> list[Row]:
    """The performance rows of the first line (torque-observer, exact angle), sorted by T."""
    perf = [r for r in rows if r.extra.get("part") == "performance"]
    if not perf:
        return []
    first = perf[0].varied
    key = ("controller.mode", "controller.rate_hz", "controller.encoder_counts")
    line = [r for r in perf if all(r.varied[k] == first[k] for k in key)]
    return sorted(line, key=lambda r: r.varied["controller.T_P"])


def checks(rows: Sequence[Row], fp, speed: float) -> list[tuple[str, bool, str]]:
    """The study's checks (module docstring) on its annotated rows, first principles `fp` and the
    design speed w [rad/s]."""
    out = []
    agree, decisive, bad = agreement(rows, "rate", CHECKED_MODE, speed)
    if decisive:
        out.append((f"{CHECKED_MODE}: simulation and poles agree on stability over the T x rate grid where "
                    f"w h <= pi/5 (rates >= {5 * speed / math.pi:g} Hz)",
                    not bad, f"{agree} of {decisive} decisive points agree"
                    + "".join(f"; {r.name} (T = {r.varied['controller.T_P']:g} s, {r.varied['controller.rate_hz']:g} Hz): "
                              f"sim {r.verdict}, pole radius {r.figures['pole_radius']:.4f}" for r in bad)))
    line = baseline(rows)
    if line:
        unsettled = [r for r in line if r.verdict != "settled"]
        out.append((f"{line[0].varied['controller.mode']} at {line[0].varied['controller.rate_hz']:g} Hz settles at every T",
                    not unsettled, ", ".join(f"T = {r.varied['controller.T_P']:g} s: {r.verdict}" for r in unsettled)
                    or f"{len(line)} of {len(line)} settled"))
        t_min = math.pi / (2 * abs(speed))
        above, near = [], []
        for r in line:
            f, T = r.figures, r.varied["controller.T_P"]
            if "speed_dip" not in f:
                continue
            above.append("" if f["speed_dip"] > f["speed_dip_bracket"] else
                         f"T = {T:g} s: {f['speed_dip']:.4g} <= {f['speed_dip_bracket']:.4g}")
            if T >= t_min - 1e-12:
                near.append((T, f["speed_dip_vs_rule_rel_error"]))
        failed = [b for b in above if b]
        out.append(("speed dip above c T D / Delta_max at every T", not failed,
                    "; ".join(f"fails at {b}" for b in failed) or f"holds at {len(above)} horizons"))
        if near:
            out.append((f"speed dip within -{RULE_TOLERANCE:.0%} to +{RULE_OVER:.0%} of the rule c T D / Delta_min "
                        f"at T >= pi / (2 w) = {t_min:.3g} s", all(-RULE_TOLERANCE <= e <= RULE_OVER for _, e in near),
                        ", ".join(f"T = {T:g} s: {e:+.1%}" for T, e in near)))
    return out


__all__ = ["RULE_TOLERANCE", "RULE_OVER", "CHECKED_MODE", "frozen_inertia_holds", "agreement", "baseline", "checks"]
