"""`scotch-yoke design [SCENARIO] [--speed W | --range W_MIN W_MAX | --band LOW HIGH]`: springs
for a speed range (scotch_yoke_sim.studies.spring_design), printed as tables and checked by simulation.

The mechanism is a scenario's [params] (a file, or a shipped scenario by name; default: the
paper's), changed by `--set params.KEY=VALUE`. The speed range defaults to the mechanism's design
speed. The verification runs every compared mechanism (unbalanced, k*, and for a range eq. 14's
k at its middle) at `--points` speeds across the range, batched (sweep.run_batch), and prints
each simulated figure next to its closed form. Exit 0 when every figure is within
max(REL_TOL |closed form|, ABS_TOL) of it, 1 when one is not, 2 for bad input (nothing run).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import asdict
from typing import Any, Sequence

from ..config.files import resolve
from ..config.scenario import ScenarioError, load
from ..model.params import ParameterError, Params, from_mapping
from ..reports.comparison import grid_table
from ..config.changes import parse_setting
from ..studies.inputs import InputError, check_cycles, check_threads
from ..studies.spring_design import DesignError, check_range, design, simulate, speed_grid
from .console import Console

REL_TOL = 1e-3
"""Relative tolerance of a simulated figure against its closed form."""
ABS_TOL = 1e-3
"""Absolute floor [N m or N] for figures whose closed form is (near) zero, e.g. the residual at
the tuned speed."""
POINTS_MAX = 1000
"""Speeds of one verification at most (each runs 2 to 3 mechanisms, 2 cases each)."""
_LABELS = {"torque_amplitude": "residual input torque amplitude", "F01_max": "peak |F01|, joint O",
           "F21_max": "peak |F21|, joint A", "friction_mean": "bearing friction torque O + A (mean)"}
_MECH = {"unbalanced": "unbalanced", "k*": "k* (range)", "eq14": "eq. 14 k (middle)"}


def speed_range(args_speed: float | None, args_range: Sequence[float] | None, args_band: Sequence[float] | None,
                design_speed: float) -> tuple[float, float, str]:
    """(w_min, w_max, which flag gave them) [rad/s]; default: the mechanism's design speed."""
    if args_speed is not None:
        return args_speed, args_speed, "--speed"
    if args_range is not None:
        return args_range[0], args_range[1], "--range"
    if args_band is not None:
        return args_band[0] * design_speed, args_band[1] * design_speed, "--band"
    return design_speed, design_speed, "[params] design_speed"


def _n(v: float) -> str:
    if v == 0:
        return "0"
    if math.isnan(v):
        return "-"
    return f"{v:.5g}" if 1e-3 <= abs(v) < 1e6 else f"{v:.3e}"


def design_tables(d) -> str:
    """The design (closed forms) as plain-text tables."""

    p, w0 = d.params, d.params.design_speed
    head = (f"mechanism: l = {p.crank_length:g} m, m1 = {p.crank_mass:g} kg, m2 = {p.block_mass:g} kg, "
            f"m3 = {p.yoke_mass:g} kg\nspeed range: {d.w_min:.6g} to {d.w_max:.6g} rad/s "
            f"({d.w_min / w0:.4g} to {d.w_max / w0:.4g} x design_speed {w0:.6g} rad/s)")
    cols = [("k* (range)", d.pair_opt, d.worst_opt, d.k_opt)]
    if not d.single_speed:
        cols.append((f"eq. 14 k at {d.w_mid:.5g} rad/s", d.pair_eq14, d.worst_eq14, d.k_eq14))
    rows = [["pair stiffness k", "N/m"], ["each spring k/2", "N/m"], ["stroke x_max", "m"],
            ["peak force of a pair k x_max", "N"], ["stored energy of a pair 0.5 k x_max^2", "J"],
            ["free length at the model's seats", "m"], ["length at full stroke", "m"],
            ["tuned speed sqrt(k/m3)", "rad/s"], ["worst residual 0.5 l^2 |k - m3 w^2| over the range", "N m"]]
    for _, pair, worst, k in cols:
        vals = [pair.stiffness, pair.spring_stiffness, pair.stroke, pair.peak_force, pair.stored_energy,
                pair.free_length, pair.length_at_full_stroke, math.sqrt(k / p.yoke_mass), worst]
        for r, v in zip(rows, vals):
            r.append(_n(v))
    springs = grid_table(["springs (each pair)", "unit", *[c[0] for c in cols]], rows)
    unb = f"unbalanced: worst residual {_n(d.worst_unbalanced)} N m"
    mechs = ["unbalanced", "k*"] + ([] if d.single_speed else ["eq14"])
    body = []
    for w in sorted(d.loads["k*"]):
        for key, unit in (("torque_amplitude", "N m"), ("F01_max", "N"), ("F21_max", "N"),
                          ("friction_mean", "N m"), ("friction_O_max", "N m"), ("friction_A_max", "N m")):
            label = {"friction_O_max": "bearing friction torque at O (peak)",
                     "friction_A_max": "bearing friction torque at A (peak)"}.get(key, _LABELS.get(key, key))
            body.append([f"{w:.5g}", label, unit, *[_n(d.loads[m][w][key]) for m in mechs]])
    ends = grid_table(["w [rad/s]", "at the ends of the range (closed form)", "unit", *[_MECH[m] for m in mechs]],
                      body, first_left=2)
    return "\n\n".join([head, springs, unb, ends])


def ok(c) -> bool:
    """A simulated figure within max(REL_TOL |closed form|, ABS_TOL) of its closed form."""
    return c.within(REL_TOL, ABS_TOL)


def verification_table(comparisons) -> str:
    body = [[_MECH[c.mechanism], f"{c.speed:.5g}", _LABELS[c.figure], c.unit, _n(c.simulated), _n(c.closed_form),
             f"{c.rel_error:.2e}" if not math.isnan(c.rel_error) else f"abs {c.abs_error:.1e}",
             "ok" if ok(c) else "FAIL"] for c in comparisons]
    return grid_table(["mechanism", "w [rad/s]", "figure", "unit", "simulated", "closed form", "rel. error", "result"],
                      body, first_left=3)


def _largest(comparisons) -> str:
    """The largest relative error (closed forms above ABS_TOL) and absolute error (below), as text."""
    big = [c for c in comparisons if abs(c.closed_form) >= ABS_TOL]
    small = [c for c in comparisons if abs(c.closed_form) < ABS_TOL]
    out = ""
    if big:
        c = max(big, key=lambda c: c.rel_error)
        out += f"; largest relative error {c.rel_error:.2e} ({_MECH[c.mechanism]}, {_LABELS[c.figure]}, w = {c.speed:.5g} rad/s)"
    if small:
        c = max(small, key=lambda c: c.abs_error)
        out += f"; where the closed form is below {ABS_TOL:g}: largest absolute error {c.abs_error:.1e} {c.unit}"
    return out


def load_params(scenario: str | None, settings: Sequence[str]):
    """The mechanism: the scenario's [params] (or the paper's) with the --set params.KEY=VALUE
    changes applied (design takes the mechanism only: another table is refused). Raises
    ScenarioError, ParameterError or InputError naming the file, flag or field."""

    if scenario is not None:
        s = load(resolve(scenario, "scenario"))
        if s.sweep:
            raise ScenarioError(f"{s.source}: [sweep] is not allowed here: design takes one mechanism; "
                                "give a scenario without a sweep, or --set params.KEY=VALUE")
        base, source = s.params, s.source
    else:
        base, source = Params(), "the paper's mechanism"
    changes = {}
    for text in settings:
        target, value = parse_setting(text)
        table, _, key = target.partition(".")
        if table != "params":
            raise InputError(f"--set {text!r} is not allowed here: design takes the mechanism only, "
                             "--set params.KEY=VALUE (e.g. --set params.yoke_mass=6.0)")
        changes[key] = value
    if not changes:
        return base, source
    values = {k: v for k, v in asdict(base).items() if v is not None}
    return from_mapping({**values, **changes}, source="--set"), f"{source} with --set {', '.join(settings)}"


def _at(where: str, work):
    """work(), a DesignError turned into an InputError naming `where` (a flag or the mechanism)."""

    try:
        return work()
    except DesignError as exc:
        raise InputError(f"{where}: {exc}") from None


def prepare(scenario: str | None, params: Sequence[str], speed: float | None, w_range: Sequence[float] | None,
            band: Sequence[float] | None, points: int, cycles: int, threads: int):
    """(mechanism source, SpringDesign, verification speeds [rad/s]) from the command's input, every
    value checked; raises ScenarioError, ParameterError or InputError (exit 2)."""

    p, source = load_params(scenario, params)
    w_min, w_max, flag = speed_range(speed, w_range, band, p.design_speed)
    _at(flag, lambda: check_range(w_min, w_max))
    d = _at(source, lambda: design(p, w_min, w_max))
    speeds = _at("--points", lambda: speed_grid(w_min, w_max, points))
    check_cycles(cycles)
    if len(speeds) > POINTS_MAX:
        raise InputError(f"--points {points!r} is not allowed: must be at most {POINTS_MAX}")
    check_threads(threads)
    return source, d, speeds


def command(console: Console, scenario: str | None, params: Sequence[str], speed: float | None,
            w_range: Sequence[float] | None, band: Sequence[float] | None, points: int, cycles: int,
            verify: bool, threads: int = 0) -> int:
    """The command (see the module docstring); returns its exit code. --json: the design and its
    verification as one document."""

    try:
        source, d, speeds = prepare(scenario, params, speed, w_range, band, points, cycles, threads)
    except (ScenarioError, ParameterError, InputError) as exc:
        console.error(str(exc))
        return 2
    p = d.params
    doc: dict[str, Any] = {"mechanism": source, "params": p.resolved(), "design": d.as_data()}
    console.result(f"spring design for {source}\n")
    console.result(design_tables(d))
    failed = []
    if not verify:
        console.document(doc)
        console.final(f"k* = {_n(d.k_opt)} N/m for {d.w_min:.6g} to {d.w_max:.6g} rad/s (closed form; --no-verify: "
                      "nothing simulated)")
        return 0
    console.info(f"\nverifying: {len(speeds)} speeds x {3 if not d.single_speed else 2} mechanisms, "
                 f"{cycles} revolutions each (the last analysed), batched ...")
    comparisons = simulate(d, speeds, cycles=cycles, nthread=threads)
    failed = [c for c in comparisons if not ok(c)]
    doc["verification"] = {"speeds": speeds, "cycles": cycles, "rel_tol": REL_TOL, "abs_tol": ABS_TOL,
                           "passed": not failed,
                           "figures": [{"mechanism": c.mechanism, "speed": c.speed, "figure": c.figure,
                                        "unit": c.unit, "simulated": c.simulated, "closed_form": c.closed_form,
                                        "abs_error": c.abs_error,
                                        "rel_error": None if math.isnan(c.rel_error) else c.rel_error,
                                        "passed": ok(c)} for c in comparisons]}
    console.document(doc)
    console.result("\nverification (batched MuJoCo runs at constant speed vs closed form):\n")
    console.result(verification_table(comparisons))
    for c in failed:
        console.error(f"design: {_MECH[c.mechanism]} at w = {c.speed:.5g} rad/s: {_LABELS[c.figure]} simulated "
                      f"{c.simulated:.6g}, closed form {c.closed_form:.6g} {c.unit}")
    console.final(f"k* = {_n(d.k_opt)} N/m: {len(comparisons) - len(failed)} of {len(comparisons)} figures within "
                  f"max({REL_TOL:g} relative, {ABS_TOL:g} absolute) of their closed forms" + _largest(comparisons))
    return 1 if failed else 0


def run(args: argparse.Namespace, console: Console) -> int:
    return command(console, args.scenario, args.settings, args.speed, args.w_range, args.band,
                   args.points, args.cycles, not args.no_verify, args.threads)
