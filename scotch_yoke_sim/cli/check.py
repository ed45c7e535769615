"""`scotch-yoke check`: every number the paper states, and the closed forms, against the
simulation, each with its stated tolerance; exit 0 when all hold, 1 otherwise.

It runs, without recordings or files, the shipped scenarios that produce the paper's numbers:
`paper_constant_speed` (its four cases: Figures 2, 3, 6, 7, the reactions, the friction torque
and the reductions; about 2 s of computing) and `paper_ideal_plant` (Figures 8-9 on the paper's
own plant: u and the disturbance; about 1 s), plus the controller design for T_P = T_R = 1 s.
The rest of the paper's study (the MuJoCo closed loop, about 90 s) holds no number the paper
states; `scotch-yoke` runs it.

Tolerances:
- a paper value holds when the simulated (or designed) value rounds to it: half a unit in its
  last stated digit (24.7 N m: +-0.05); "about N %" (the reductions at joints A and O): +-1
  percentage point, since the paper rounds 71.4 % at joint O to "about 72 %";
- a closed form holds to the accuracy the numerics reach (docs/performance.md, "Numerical settings"):
  relative 1e-4 for the reactions and torques, 0.05 percentage points for the reductions;
  design identities to 1e-9.
`--set FIELD=VALUE` and `--duration` change the checked scenarios as they change a run's
(`scenarios` says which scenario takes which field); the paper's numbers then need not hold.

The paper's "approaches at t = 12 s" is read off a curve with no band, so it is printed by the
study but not checked here. Reference values are read from `scotch_yoke_sim.model.paper` when the
check runs (`paper_values` replaces them), never used as results.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import asdict, dataclass
from typing import Any, Mapping, Sequence

from ..config.changes import apply_settings, parse_setting
from ..config.scenario import Scenario, ScenarioError, load
from ..config.tables import RUN_KEYS
from ..config.settings import CASES
from ..controllers import make_design
from ..model import plugin
from ..metrics.constant_speed import reductions
from ..model import analytic, paper, resources
from ..reports.comparison import grid_table
from ..runner.closed_loop import run_closed_loop
from ..runner.constant_speed import run_case
from .console import Console

SCENARIOS = ("paper_constant_speed", "paper_ideal_plant")


@dataclass(frozen=True)
class Check:
    """One comparison: |measured - reference| <= tolerance (relative: times |reference|)."""

    label: str
    unit: str
    measured: float
    reference: float
    tolerance: float
    relative: bool
    against: str  # "paper" or "closed form"

    @property
    def limit(self) -> float:
        return self.tolerance * abs(self.reference) if self.relative else self.tolerance

    @property
    def passed(self) -> bool:
        return math.isfinite(self.measured) and abs(self.measured - self.reference) <= self.limit


def scenarios(settings: Sequence[str] = (), duration: float | None = None) -> tuple[Scenario, Scenario]:
    """The checked scenarios (SCENARIOS), each with the --set changes it has the field of
    (params, numerics and verdict: both; run: the one whose kind has the key; controller: the
    closed loop) and --duration (the closed loop's [run] duration [s]). ScenarioError naming the
    option for a field neither has, or a value the scenario does not allow."""
    shipped = resources.shipped_scenarios()
    cs, ideal = (load(shipped[n]) for n in SCENARIOS)
    mine: dict[str, list[str]] = {cs.name: [], ideal.name: []}
    for text in settings:
        target, _ = parse_setting(text)
        takers = [s.name for s in (cs, ideal) if _has_field(s, target)]
        if not takers:
            raise ScenarioError(f"--set {text!r} is not allowed: {target} is a field of neither scenario check runs; "
                                f"allowed: params.*, numerics.*, verdict.*, "
                                f"{', '.join('run.' + k for k in RUN_KEYS['constant-speed'])} ({cs.name}), "
                                f"{', '.join('run.' + k for k in RUN_KEYS['closed-loop'])}, controller.* ({ideal.name})")
        for name in takers:
            mine[name].append(text)
    return apply_settings(cs, mine[cs.name]), apply_settings(ideal, mine[ideal.name], duration)


def _has_field(s: Scenario, target: str) -> bool:
    """Whether `target` ("table.key") is a field a scenario of s's kind has."""
    table, _, key = target.partition(".")
    if table in ("params", "numerics", "verdict"):
        return True
    if table == "run":
        return key in RUN_KEYS[s.kind]
    return table == "controller" and s.kind == "closed-loop"


def measure(checked: tuple[Scenario, Scenario] | None = None) -> dict[str, Any]:
    """Run what the check needs (see the module docstring) on the checked scenarios (default the
    shipped ones, see `scenarios`); return the figures by source."""

    cs, ideal = scenarios() if checked is None else checked
    cases, verdicts = {}, {}
    for case in CASES:
        if case.name in cs.cases:
            _, result, figures = run_case(case, cs.params, cs.numerics, cs.cycles, record_rate_hz=None,
                                          verdict=cs.verdict)
            cases[case.name], verdicts[case.name] = figures, result.verdict
    result, ideal_figs = run_closed_loop(ideal.params, ideal.controller, ideal.loop, ideal.numerics, verdict=ideal.verdict)
    verdicts["paper_ideal_plant"] = result.verdict
    return {"params": cs.params, "cases": cases, "reductions": reductions(cases), "ideal": ideal_figs,
            "ideal_params": ideal.params, "design": make_design(1.0, 1.0), "verdicts": verdicts,
            "duration": ideal.loop.duration}


def checks(m: Mapping[str, Any], paper_values: Mapping[str, float] | None = None) -> list[Check]:
    """The comparisons of measurements `m` (from `measure`) with the paper and the closed forms."""
    P = dict(paper.CONSTANT_SPEED) | dict(paper.CLOSED_LOOP) if paper_values is None else dict(paper_values)
    p, c, red, ideal, d = m["params"], m["cases"], m["reductions"], m["ideal"], m["design"]
    u, b, bf = c["unbalanced"], c["balanced"], c["balanced_friction"]
    friction = float(sum(analytic.bearing_friction(m["ideal_params"], *analytic.balanced_reactions(m["ideal_params"]))))
    out = [
        # the paper's numbers: rounding of the simulated / designed value
        Check("input torque amplitude, unbalanced (Fig. 2)", "N m", u["torque_amplitude_sim"], P["torque_amplitude_unbalanced"], 0.05, False, "paper"),
        Check("spring stiffness k of a pair (eq. 14)", "N/m", p.k, P["spring_stiffness"], 0.05, False, "paper"),
        Check("|F01| joint O, balanced, min", "N", b["F01_min_sim"], P["F01_balanced"], 0.005, False, "paper"),
        Check("|F01| joint O, balanced, max", "N", b["F01_max_sim"], P["F01_balanced"], 0.005, False, "paper"),
        Check("|F21| joint A, balanced, min", "N", b["F21_min_sim"], P["F21_balanced"], 0.005, False, "paper"),
        Check("|F21| joint A, balanced, max", "N", b["F21_max_sim"], P["F21_balanced"], 0.005, False, "paper"),
        Check("input torque, balanced + friction (Fig. 7)", "N m", bf["torque_mean_sim"], P["torque_balanced_friction"], 0.005, False, "paper"),
        Check("reduction of input torque", "%", red["input_torque_sim"], P["reduction_input_torque"], 0.5, False, "paper"),
        Check("reduction of peak reaction, joint A (about)", "%", red["joint_A_sim"], P["reduction_joint_A"], 1.0, False, "paper"),
        Check("reduction of peak reaction, joint O (about)", "%", red["joint_O_sim"], P["reduction_joint_O"], 1.0, False, "paper"),
        Check("gain g1, T_P = 1 s", "1/s^2", d.g1, P["g1"], 0.0005, False, "paper"),
        Check("gain g2, T_P = 1 s", "1/s", d.g2, P["g2"], 0.0005, False, "paper"),
        Check("observer k1 = c1, T_R = 1 s", "1/s", float(d.K[0]), P["c1"], 0.0005, False, "paper"),
        Check("observer k2 = c2, T_R = 1 s", "1/s^2", float(d.K[1]), P["c2"], 0.0005, False, "paper"),
        Check("observer k3 = c3, T_R = 1 s", "1/s^3", float(d.K[2]), P["c3"], 0.005, False, "paper"),
        Check("ideal plant: disturbance d = -friction", "N m", -friction, P["disturbance"], 0.005, False, "paper"),
        Check(f"ideal plant: u at t = {m['duration']:g} s (Fig. 9)", "N m", ideal["u_final"], P["u_final"], 0.005, False, "paper"),
        # the closed forms: the accuracy of the numerics
        Check("input torque amplitude, unbalanced vs eq. 6", "N m", u["torque_amplitude_sim"], u["torque_amplitude_analytic"], 1e-4, True, "closed form"),
        Check("peak |F01|, unbalanced", "N", u["F01_max_sim"], u["F01_max_analytic"], 1e-4, True, "closed form"),
        Check("peak |F21|, unbalanced", "N", u["F21_max_sim"], u["F21_max_analytic"], 1e-4, True, "closed form"),
        Check("peak |F23| slot, unbalanced", "N", u["F23_max_sim"], u["F23_max_analytic"], 1e-4, True, "closed form"),
        Check("|F01| balanced, min", "N", b["F01_min_sim"], b["F01_min_analytic"], 1e-4, True, "closed form"),
        Check("|F01| balanced, max", "N", b["F01_max_sim"], b["F01_max_analytic"], 1e-4, True, "closed form"),
        Check("|F21| balanced, min", "N", b["F21_min_sim"], b["F21_min_analytic"], 1e-4, True, "closed form"),
        Check("|F21| balanced, max", "N", b["F21_max_sim"], b["F21_max_analytic"], 1e-4, True, "closed form"),
        Check("peak |F23| slot, balanced (0)", "N", b["F23_max_sim"], 0.0, 1e-3, False, "closed form"),
        Check("max |x - l sin(phi)|, balanced (eq. 15)", "m", b["spring_x_max_error"], 0.0, 1e-5, False, "closed form"),
        Check("mean friction torque, unbalanced (eq. 20-21)", "N m", c["unbalanced_friction"]["friction_mean_sim"],
              c["unbalanced_friction"]["friction_mean_analytic"], 1e-3, True, "closed form"),
        Check("input torque, balanced + friction (eq. 20-21)", "N m", bf["torque_mean_sim"], bf["torque_mean_analytic"], 1e-4, True, "closed form"),
        Check("reduction of input torque", "%", red["input_torque_sim"], red["input_torque_analytic"], 0.05, False, "closed form"),
        Check("reduction of peak reaction, joint A", "%", red["joint_A_sim"], red["joint_A_analytic"], 0.05, False, "closed form"),
        Check("reduction of peak reaction, joint O", "%", red["joint_O_sim"], red["joint_O_analytic"], 0.05, False, "closed form"),
        Check("k = m3 w^2 (eq. 14, x_max = l)", "N/m", p.k, p.yoke_mass * p.design_speed**2, 1e-9, True, "closed form"),
        Check("g1 = sqrt(3) / T_P^2", "1/s^2", d.g1, math.sqrt(3.0), 1e-9, True, "closed form"),
        Check("g2 = sqrt(2 sqrt(3)) / T_P", "1/s", d.g2, math.sqrt(2 * math.sqrt(3.0)), 1e-9, True, "closed form"),
        Check("c3 = 12 sqrt(5) / T_R^3 (paper)", "1/s^3", float(d.K[2]), 12 * math.sqrt(5.0), 1e-9, True, "closed form"),
        Check("c1^2 - 2 c2 = 9 / T_R^2 (paper)", "1/s^2", float(d.K[0] ** 2 - 2 * d.K[1]), 9.0, 1e-9, True, "closed form"),
        Check(f"ideal plant: u at t = {m['duration']:g} s vs friction", "N m", ideal["u_final"], friction, 1e-3, True, "closed form"),
        Check("ideal plant: D_hat, last second vs -friction", "N m", ideal["D_hat_mean_last_s"], -friction, 1e-3, True, "closed form"),
    ]
    return out


def _num(v: float) -> str:
    return f"{v:.6g}" if v == 0 or 1e-3 <= abs(v) < 1e6 else f"{v:.3e}"


def table(rows: list[Check]) -> str:
    body = [[r.label, r.unit, _num(r.measured), _num(r.reference), f"{r.tolerance:g}" + (" rel" if r.relative else ""),
             r.against, "ok" if r.passed else "FAIL"] for r in rows]
    return grid_table(["check", "unit", "measured", "reference", "+-", "against", "result"], body)


def command(console: Console, paper_values: Mapping[str, float] | None = None, settings: Sequence[str] = (),
            duration: float | None = None) -> int:
    """The check (see the module docstring) with the scenarios changed by --set / --duration; its exit code."""
    try:
        checked = scenarios(settings, duration)
    except ScenarioError as exc:
        console.error(str(exc))
        return 2
    changes = [f"--set {t}" for t in settings] + ([f"--duration {duration:g}"] if duration is not None else [])
    if changes:
        console.info(f"note: {' '.join(changes)} changed the checked scenarios: the paper's numbers are for its own "
                     "mechanism and runs, so checks against the paper may fail; the closed forms follow the changes")
    for sc in checked:
        for note in sc.notes:
            console.warning(f"{sc.name}: {note}")
    console.info(f"measuring {', '.join(SCENARIOS)} (no recordings, nothing written) ...")
    m = measure(checked)
    rows = checks(m, paper_values)
    failed = [r for r in rows if not r.passed]
    bad_verdicts = {k: v for k, v in m["verdicts"].items() if v not in ("held", "settled")}
    console.document({"scenarios": list(SCENARIOS), "changes": changes, "verdicts": m["verdicts"],
                      "checks": [asdict(r) | {"passed": r.passed} for r in rows],
                      "friction_plugin": {"in_use": plugin.available(), "why_not": plugin.why_not()},
                      "passed": not failed and not bad_verdicts})
    console.result(f"the paper's numbers and the closed forms against scenarios {', '.join(SCENARIOS)}\n"
                   f"(no recordings) and the controller design for T_P = T_R = 1 s:\n")
    console.result(table(rows))
    console.result(f"\nruns: {', '.join(f'{k} {v}' for k, v in m['verdicts'].items())}")
    console.result(plugin.status())
    for k, v in bad_verdicts.items():
        console.error(f"check: run {k} got the verdict {v}")
    console.final(f"{len(rows) - len(failed)} of {len(rows)} checks hold" + ("" if not failed else
                  ": FAILED " + "; ".join(f"{r.label} ({r.against})" for r in failed)))
    return 1 if failed or bad_verdicts else 0


def run(args: argparse.Namespace, console: Console) -> int:
    return command(console, settings=args.settings, duration=args.duration)
