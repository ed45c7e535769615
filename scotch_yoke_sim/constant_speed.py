"""The constant-speed study (the paper's Figures 2, 3, 6, 7): four runs and their cycle figures.

The crank is driven at the design speed by prescribed motion; each case runs `cycles` crank
revolutions and the last full revolution is analysed. Cases: unbalanced and balanced, each
without and with bearing friction. Every simulated figure is paired with its closed form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import analytic
from .params import Params
from .plant import Numerics, Plant
from .run import DEFAULT_RECORD_RATE_HZ, Recorder, RunConfig, RunResult, run
from .trace import Trace, in_plane


@dataclass(frozen=True)
class Case:
    """One constant-speed run: springs on or off, bearing friction on or off."""

    name: str
    springs: bool
    friction: bool


CASES: tuple[Case, ...] = (
    Case("unbalanced", springs=False, friction=False),
    Case("unbalanced_friction", springs=False, friction=True),
    Case("balanced", springs=True, friction=False),
    Case("balanced_friction", springs=True, friction=True),
)


def last_cycle(trace: Trace, speed: float) -> slice:
    """Rows of the last full crank revolution (2 pi / speed seconds) of a trace."""
    dt = trace["t"][1] - trace["t"][0]
    n = int(round(2 * math.pi / abs(speed) / dt))
    if n > trace.n:
        raise ValueError(f"trace of {trace.n} samples is shorter than one revolution ({n} samples)")
    return slice(trace.n - n, trace.n)


def cycle_figures(params: Params, trace: Trace, friction: bool) -> dict[str, float]:
    """Figures of the last revolution, simulated and analytic side by side ([N], [N m], [m]).

    Keys ending in `_sim` come from the simulation, `_analytic` from the closed forms at the
    same crank angles and speed.
    """
    sl = last_cycle(trace, params.design_speed)
    phi, dphi, ddphi = trace["phi"][sl], trace["dphi"][sl], trace["ddphi"][sl]
    tau = trace["tau"][sl]
    F01, F21 = in_plane(trace["F01"][sl]), in_plane(trace["F21"][sl])
    F23, F03 = in_plane(trace["F23"][sl]), in_plane(trace["F03"][sl])
    M03 = trace["M03"][sl]
    s, forces = trace["s"][sl], trace["spring_force"][sl]
    ideal = analytic.constant_speed_reaction_magnitudes(params, phi)
    fr_O, fr_A = analytic.bearing_friction(params, ideal["F01"], ideal["F21"])
    tau_ideal = analytic.residual_torque(params, phi, params.design_speed)  # eq. 6 plus the springs
    if friction:
        tau_ideal = tau_ideal + np.sign(params.design_speed) * (fr_O + fr_A)
    # friction measured: input torque minus the frictionless inverse dynamics of the same motion
    fr_sim = tau - analytic.drive_torque(params, phi, dphi, ddphi)
    fr_formula_sim = sum(analytic.bearing_friction(params, F01, F21))  # eq. 20 with simulated |F|
    upper = forces[:, :2].sum(axis=1)
    lower = forces[:, 2:].sum(axis=1)
    out = {
        "torque_amplitude_sim": float((tau.max() - tau.min()) / 2),
        "torque_amplitude_analytic": float((tau_ideal.max() - tau_ideal.min()) / 2),
        "torque_mean_sim": float(tau.mean()),
        "torque_mean_analytic": float(tau_ideal.mean()),
        "torque_peak_sim": float(np.abs(tau).max()),
        "torque_peak_analytic": float(np.abs(tau_ideal).max()),
        "F01_min_sim": float(F01.min()), "F01_max_sim": float(F01.max()),
        "F01_min_analytic": float(ideal["F01"].min()), "F01_max_analytic": float(ideal["F01"].max()),
        "F21_min_sim": float(F21.min()), "F21_max_sim": float(F21.max()),
        "F21_min_analytic": float(ideal["F21"].min()), "F21_max_analytic": float(ideal["F21"].max()),
        "F01_max_rel_error": float(np.max(np.abs(F01 - ideal["F01"])) / ideal["F01"].max()),
        "F21_max_rel_error": float(np.max(np.abs(F21 - ideal["F21"])) / ideal["F21"].max()),
        "F23_max_sim": float(F23.max()), "F23_max_analytic": float(ideal["F23"].max()),
        "F03_max_sim": float(F03.max()),
        "M03_max_sim": float(np.abs(M03).max()),
        "M03_max_analytic": float(np.abs(analytic.rail_moment(params, phi, params.design_speed)).max()),
        "spring_x_max_error": float(np.max(np.abs(s - analytic.spring_displacement(params, phi)))),
        "spring_upper_force_when_s_negative": float(upper[s < 0].max(initial=0.0)),
        "spring_lower_force_when_s_positive": float(lower[s > 0].max(initial=0.0)),
        "spring_pair_force_max": float(max(upper.max(), lower.max())),
        "spring_pair_force_max_analytic": float(params.k_active * params.x_max),
        "speed_max_deviation": float(np.max(np.abs(dphi - params.design_speed))),
    }
    if friction:
        out |= {
            "friction_mean_sim": float(np.mean(np.abs(fr_sim))),
            "friction_mean_analytic": float(np.mean(fr_O + fr_A)),
            "friction_min_sim": float(np.abs(fr_sim).min()),
            "friction_max_sim": float(np.abs(fr_sim).max()),
            "friction_vs_eq20_max_rel_error": float(np.max(np.abs(np.abs(fr_sim) - fr_formula_sim) / fr_formula_sim))
            if np.all(fr_formula_sim > 0) else math.nan,  # NaN: no bearing friction to compare with
            "friction_O_mean_sim": float(np.mean(np.abs(trace["fric_O"][sl]))),
            "friction_A_mean_sim": float(np.mean(np.abs(trace["fric_A"][sl]))),
        }
    return out


def run_case(case: Case, params: Params = Params(), numerics: Numerics = Numerics(), cycles: int = 2,
             recorders: tuple[Recorder, ...] = (), record_rate_hz: float | None = DEFAULT_RECORD_RATE_HZ,
             scenario: dict | None = None, on_step=None) -> tuple[Params, RunResult, dict[str, float]]:
    """Run one case at the design speed for `cycles` revolutions; return its figures too."""
    p = params.replace(springs=case.springs)
    plant = Plant(p, numerics)
    period = 2 * math.pi / abs(p.design_speed)
    config = RunConfig(duration=cycles * period, speed=p.design_speed,
                       friction_start=0.0 if case.friction else None, record_rate_hz=record_rate_hz)
    result = run(plant, config, recorders=recorders, scenario=scenario, on_step=on_step)
    figures = cycle_figures(p, result.trace, case.friction) if result.complete else {}
    return p, result, figures


def reductions(figures: dict[str, dict[str, float]]) -> dict[str, float]:
    """Reductions [%] from unbalanced to balanced: peak reactions at A and O, and input torque."""
    u, b, bf = figures["unbalanced"], figures["balanced"], figures["balanced_friction"]
    return {
        "joint_A_sim": 100 * (1 - b["F21_max_sim"] / u["F21_max_sim"]),
        "joint_A_analytic": 100 * (1 - b["F21_max_analytic"] / u["F21_max_analytic"]),
        "joint_O_sim": 100 * (1 - b["F01_max_sim"] / u["F01_max_sim"]),
        "joint_O_analytic": 100 * (1 - b["F01_max_analytic"] / u["F01_max_analytic"]),
        "input_torque_sim": 100 * (1 - bf["torque_peak_sim"] / u["torque_peak_sim"]),
        "input_torque_analytic": 100 * (1 - bf["torque_peak_analytic"] / u["torque_peak_analytic"]),
    }
