"""`scotch-yoke gains [--tp T --tr T]`: the controller design for horizons T_P, T_R [s] (eq. 27-35)."""

from __future__ import annotations

import argparse
import math

from ..controllers import (
    ControllerConfigError,
    make_design,
    natural_frequencies,
    observer_poles,
    observer_polynomial,
    regulator_poles,
)
from ..config import limits
from .console import Console


def horizon_problem(option: str, field: str, value: float) -> str | None:
    """Why --tp / --tr `value` is not allowed (the scenario loader's bound on [controller] T_P and
    T_R, limits.HORIZON_RANGE_S), or None."""
    lo, hi = limits.HORIZON_RANGE_S
    if math.isfinite(value) and lo <= value <= hi:
        return None
    return (f"{option} {value!r} is not allowed: {field} must be a horizon in [{lo:g}, {hi:g}] s "
            "(as for [controller] in a scenario file)")


def run(args: argparse.Namespace, console: Console) -> int:
    """The gains, polynomials and poles of the design for T_P, T_R (--json: show.design's data);
    exit 2 for horizons out of range. The final line has the gains."""
    tp, tr = args.tp, args.tr
    for option, field, value in (("--tp", "T_P", tp), ("--tr", "T_R", tr)):
        problem = horizon_problem(option, field, value)
        if problem:
            console.error(problem)
            return 2
    try:
        d = make_design(tp, tr)
    except ControllerConfigError as exc:
        console.error(str(exc))
        return 2
    from .show import design  # the same data as `show --json` gives a scenario's design

    console.document(design(tp, tr))
    console.result("observer polynomial s^3 + " + " + ".join(f"{c:.4f} s^{2 - i}" for i, c in enumerate(observer_polynomial(d)[1:])))
    for label, poles in (("regulator", regulator_poles(d)), ("observer", observer_poles(d))):
        nf = ", ".join(f"w_n = {w:.4f} rad/s, zeta = {z:.4f}" for w, z in natural_frequencies(poles))
        console.result(f"{label} poles: {', '.join(f'{p:.4f}' for p in poles)}  ({nf})")
    console.detail(f"L = {d.L:.6g}")
    console.final(f"T_P = {tp:g} s: G = [g1, g2] = [{d.g1:.4f}, {d.g2:.4f}]; "
                  f"T_R = {tr:g} s: K = [k1, k2, k3] = [{d.K[0]:.4f}, {d.K[1]:.4f}, {d.K[2]:.4f}]")
    return 0
