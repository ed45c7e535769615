"""The figures of a constant-speed run's last revolution, computed chunk by chunk.

The crank is driven at the design speed w; the last full revolution (the last
round(2 pi / |w| / dt) samples of the planned run) is analysed. Keys ending in `_sim` come from
the simulation, `_analytic` from the closed forms (scotch_yoke_sim.model.analytic) ([N], [N m],
[m], [rad/s]). The drive's figures (metrics.drive: torque RMS, power, bearing loads, sliding work,
shaking force) carry no suffix when simulated and `_analytic` for their closed forms
(model.drive_loads, over the whole revolution at the same speed).

Peaks are the true peaks, between the samples: the extremes of the continuous signals (input
torque: torque_amplitude_sim, torque_peak_sim; reactions: F01_min/max_sim, F21_min/max_sim,
F23_max_sim, F03_max_sim; the rail moment M03_max_sim; spring_pair_force_max; friction_min_sim,
friction_max_sim) are refined from the samples around each extreme (metrics.peaks: a parabola
through a smooth peak, the lines' meeting point at a kink; with imperfect springs the kinks are
the pairs' engagement angles, analytic.spring_engagement_angles, and the peak is the signal's
value at one). When the revolution is a whole number of steps (2000 at 10 pi rad/s and 1e-4 s)
its samples are one period and an extreme at either end has its neighbours at the other; else
it keeps fewer. Their closed forms (torque_amplitude_analytic, torque_peak_analytic,
F01_min/max_analytic, F21_min/max_analytic, F23_max_analytic, M03_max_analytic) are the closed
form's own extremes over a whole revolution (model.extremes), not at the run's stepped angles;
spring_pair_force_max_analytic is analytic.pair_peak_forces (k x_max for a perfect set). Not
refined, as the samples give them: the means (at the run's crank angles, closed forms too), the
errors' maxima (F01_max_rel_error and F21_max_rel_error, over the sampled closed form's peak;
spring_x_max_error, friction_vs_eq20_max_rel_error, speed_max_deviation) and the spring forces
that must be zero (spring_upper_force_when_s_negative, spring_lower_force_when_s_positive).
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from ..model import analytic, drive_loads
from ..model.extremes import revolution_extremes
from ..model.params import Params
from ..model.trace import in_plane
from .drive import DriveFigures
from .peaks import refine_max, refine_min
from .streaming import Extrema, Moments

_EXTREMA = ("tau", "F01", "F21", "F01_ideal", "F21_ideal", "F01_err", "F21_err", "F23", "F03", "M03_abs", "x_err",
            "upper_when_s_neg", "lower_when_s_pos", "upper", "lower", "speed_dev", "fr_sim_abs", "fr_ratio_err",
            "fr_formula")
_MEANS = ("tau", "tau_ideal", "fr_sim_abs", "fr_ideal", "fric_O_abs", "fric_A_abs")
_REFINED = ("tau", "F01", "F21", "F23", "F03", "M03_abs", "upper", "lower", "fr_sim_abs")
"""The continuous signals whose extremes are figures, refined between the samples."""


def cycle_rows(n_steps: int, dt: float, speed: float) -> int:
    """Samples in one crank revolution at `speed` [rad/s] with step dt [s], checked to fit."""
    n = int(round(2 * math.pi / abs(speed) / dt))
    if n > n_steps:
        raise ValueError(f"a run of {n_steps} samples is shorter than one revolution ({n} samples)")
    return n


class CycleFigures:
    """Streams a constant-speed run into the figures of its last revolution; `result()`.

    params: the mechanism as run (springs on or off); n_steps: planned samples; dt [s];
    friction: whether bearing friction acts (adds the friction figures); spring_arms: the
    springs' x off the rail axis [m] (Plant.spring_arms), for the rail moment of left and right
    springs that differ (analytic.rail_moment).
    """

    def __init__(self, params: Params, n_steps: int, dt: float, friction: bool,
                 spring_arms: np.ndarray | None = None) -> None:
        self.p, self.friction, self.arms = params, friction, spring_arms
        rows = cycle_rows(n_steps, dt, params.design_speed)
        self.first = n_steps - rows
        # a whole revolution in whole steps: the samples are one period, an extreme at an end has its neighbours
        self.periodic = abs(rows * abs(params.design_speed) * dt - 2 * math.pi) <= 1e-9 * 2 * math.pi
        self.step = params.design_speed * dt  # crank angle per sample [rad]
        self.kinks = np.array(analytic.spring_engagement_angles(params) if params.springs else [])
        self.extremes: dict[str, tuple[float, float]] | None = None
        self.x = {k: Extrema() for k in _EXTREMA}
        self.m = {k: Moments() for k in _MEANS}
        self.drive = DriveFigures(params, self.first, dt, np.zeros(4) if spring_arms is None else spring_arms)

    def update(self, c: Mapping[str, np.ndarray], start: int) -> None:
        """Add a chunk of trace columns whose first row is row `start` of the run."""
        sl = slice(max(0, self.first - start), len(c["t"]))
        t = c["t"][sl]
        if len(t) == 0:
            return
        p, w = self.p, self.p.design_speed
        phi, dphi, ddphi, tau = c["phi"][sl], c["dphi"][sl], c["ddphi"][sl], c["tau"][sl]
        F01, F21 = in_plane(c["F01"][sl]), in_plane(c["F21"][sl])
        ideal, fr_O, fr_A, tau_ideal = closed_forms(p, phi, self.friction)
        s, forces = c["s"][sl], c["spring_force"][sl]
        upper, lower = forces[:, :2].sum(axis=1), forces[:, 2:].sum(axis=1)
        # friction measured: input torque minus the frictionless inverse dynamics of the same motion
        fr_sim = np.abs(tau - analytic.drive_torque(p, phi, dphi, ddphi))
        fr_formula = sum(analytic.bearing_friction(p, F01, F21))  # eq. 20 with simulated |F|
        values = {
            "tau": tau, "F01": F01, "F21": F21,
            "F01_ideal": ideal["F01"], "F21_ideal": ideal["F21"],
            "F01_err": np.abs(F01 - ideal["F01"]), "F21_err": np.abs(F21 - ideal["F21"]),
            "F23": in_plane(c["F23"][sl]), "F03": in_plane(c["F03"][sl]), "M03_abs": np.abs(c["M03"][sl]),
            "x_err": np.abs(s - analytic.spring_displacement(p, phi)),
            "upper_when_s_neg": np.where(s < 0, upper, 0.0), "lower_when_s_pos": np.where(s > 0, lower, 0.0),
            "upper": upper, "lower": lower, "speed_dev": np.abs(dphi - w),
            "fr_sim_abs": fr_sim, "fr_formula": fr_formula,
            "fr_ratio_err": np.abs(fr_sim - fr_formula) / np.where(fr_formula > 0, fr_formula, np.nan),
        }
        for k, x in self.x.items():
            x.add(t, values[k], also=phi)
        means = {"tau": tau, "tau_ideal": tau_ideal, "fr_sim_abs": fr_sim, "fr_ideal": fr_O + fr_A,
                 "fric_O_abs": np.abs(c["fric_O"][sl]), "fric_A_abs": np.abs(c["fric_A"][sl])}
        for k, m in self.m.items():
            m.add(means[k])
        self.drive.update(c, start)

    def kinks_near(self, phi: np.ndarray) -> np.ndarray | None:
        """The spring pairs' engagement angles (analytic.spring_engagement_angles, the signals'
        kinks) in sample steps from crank angles phi [rad] (shape (K,) -> (K, kinks)); None for a
        perfect spring set or none."""
        if self.p.perfect_springs or len(self.kinks) == 0:
            return None
        return (np.mod(self.kinks - np.asarray(phi)[..., None] + math.pi, 2 * math.pi) - math.pi) / self.step

    def peaks(self, which: str) -> dict[str, float]:
        """The refined "max" or "min" of every signal in _REFINED (metrics.peaks, all in one call)."""
        x = [self.x[k] for k in _REFINED]
        hoods = [e.around_max if which == "max" else e.around_min for e in x]
        windows = np.stack([h.around(self.periodic) for h in hoods])
        kinks = self.kinks_near(np.array([e.at_max if which == "max" else e.at_min for e in x]))
        values = (refine_max if which == "max" else refine_min)(windows, kinks)
        return {k: float(v) for k, v in zip(_REFINED, values)}

    def result(self) -> dict[str, float]:
        """The figures of the last revolution (see the module docstring)."""
        mx = lambda k: float(self.x[k].value("max"))  # noqa: E731
        mn = lambda k: float(self.x[k].value("min"))  # noqa: E731
        tops, bottoms = self.peaks("max"), self.peaks("min")
        top, bottom = tops.__getitem__, bottoms.__getitem__
        mean = lambda k: float(self.m[k].average())  # noqa: E731
        if self.extremes is None:  # the closed forms' own, once (a run's verdict asks for the figures too)
            self.extremes = revolution_closed_forms(self.p, self.friction, self.arms)
        p, cf = self.p, self.extremes
        out = {
            "torque_amplitude_sim": (top("tau") - bottom("tau")) / 2,
            "torque_amplitude_analytic": (cf["tau"][1] - cf["tau"][0]) / 2,
            "torque_mean_sim": mean("tau"),
            "torque_mean_analytic": mean("tau_ideal"),
            "torque_peak_sim": max(abs(top("tau")), abs(bottom("tau"))),
            "torque_peak_analytic": max(abs(cf["tau"][1]), abs(cf["tau"][0])),
            "F01_min_sim": bottom("F01"), "F01_max_sim": top("F01"),
            "F01_min_analytic": cf["F01"][0], "F01_max_analytic": cf["F01"][1],
            "F21_min_sim": bottom("F21"), "F21_max_sim": top("F21"),
            "F21_min_analytic": cf["F21"][0], "F21_max_analytic": cf["F21"][1],
            "F01_max_rel_error": mx("F01_err") / mx("F01_ideal"),
            "F21_max_rel_error": mx("F21_err") / mx("F21_ideal"),
            "F23_max_sim": top("F23"), "F23_max_analytic": cf["F23"][1],
            "F03_max_sim": top("F03"),
            "M03_max_sim": top("M03_abs"),
            "M03_max_analytic": max(abs(cf["M03"][1]), abs(cf["M03"][0])),
            "spring_x_max_error": mx("x_err"),
            "spring_upper_force_when_s_negative": mx("upper_when_s_neg"),
            "spring_lower_force_when_s_positive": mx("lower_when_s_pos"),
            "spring_pair_force_max": max(top("upper"), top("lower")),
            "spring_pair_force_max_analytic": max(analytic.pair_peak_forces(p)),  # k x_max, perfect set
            "speed_max_deviation": mx("speed_dev"),
        }
        out |= self.drive.result()
        out |= {f"{k}_analytic": v for k, v in drive_loads.revolution(p, p.design_speed, self.friction, self.arms).items()}
        if self.friction:
            out |= {
                "friction_mean_sim": mean("fr_sim_abs"),
                "friction_mean_analytic": mean("fr_ideal"),
                "friction_min_sim": bottom("fr_sim_abs"),
                "friction_max_sim": top("fr_sim_abs"),
                # NaN: no bearing friction to compare with
                "friction_vs_eq20_max_rel_error": mx("fr_ratio_err") if mn("fr_formula") > 0 else math.nan,
                "friction_O_mean_sim": mean("fric_O_abs"),
                "friction_A_mean_sim": mean("fric_A_abs"),
            }
        return out


def closed_forms(p: Params, phi: np.ndarray, friction: bool) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray,
                                                                        np.ndarray]:
    """At crank angles phi [rad] and the design speed: the reaction magnitudes [N]
    (analytic.constant_speed_reaction_magnitudes), the bearing friction torques at O and A
    [N m] (eq. 20 on them) and the input torque [N m] (eq. 6 with the springs, plus the
    friction when `friction`)."""
    w = p.design_speed
    ideal = analytic.constant_speed_reaction_magnitudes(p, phi)
    tau_ideal = analytic.residual_torque(p, phi, w)  # eq. 6 plus the springs
    fr_O, fr_A = analytic.bearing_friction(p, ideal["F01"], ideal["F21"])
    if friction:
        tau_ideal = tau_ideal + np.sign(w) * (fr_O + fr_A)
    return ideal, np.asarray(fr_O), np.asarray(fr_A), np.asarray(tau_ideal)


def revolution_closed_forms(p: Params, friction: bool, arms: np.ndarray | None = None) -> dict[str, tuple[float, float]]:
    """(min, max) over a whole revolution at the design speed (model.extremes) of the closed
    forms: input torque "tau" [N m], reaction magnitudes "F01", "F21", "F23" [N] and the rail
    moment "M03" [N m] (signed; `arms` as for analytic.rail_moment)."""
    names = ("tau", "F01", "F21", "F23", "M03")

    def forms(phi: np.ndarray) -> np.ndarray:
        ideal, _, _, tau = closed_forms(p, phi, friction)
        moment = analytic.rail_moment(p, phi, p.design_speed, arms=arms)
        return np.stack([tau, ideal["F01"], ideal["F21"], ideal["F23"], np.asarray(moment)], axis=-1)

    low, high = revolution_extremes(forms, analytic.spring_engagement_angles(p))
    return {name: (float(a), float(b)) for name, a, b in zip(names, low, high)}


def last_cycle(trace, speed: float) -> slice:
    """Rows of the last full crank revolution (2 pi / speed seconds) of a trace or window."""
    t = trace["t"]
    n = int(round(2 * math.pi / abs(speed) / (t[1] - t[0])))
    if n > trace.n:
        raise ValueError(f"trace of {trace.n} samples is shorter than one revolution ({n} samples)")
    return slice(trace.n - n, trace.n)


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
