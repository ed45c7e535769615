"""Closed forms of what the drive, the bearings and the frame carry over a revolution at constant
crank speed w, for the same `Params` the simulation uses (metrics.drive streams the simulated
twins). Speeds in rad/s, torques in N m, forces in N, power in W, energy in J.

At constant speed every figure is a mean over the crank angle, evaluated here on `N_ANGLES`
equally spaced angles (the trapezoid rule of a smooth periodic function: exact to rounding for
these trigonometric polynomials, and for |F(phi)|^p of an ellipse that never passes through 0).

- Input torque (eq. 6 with the springs and eq. 20's friction): tau(phi) = r(phi, w) + friction.
  The unbalanced drive: tau = -0.5 m3 l^2 w^2 sin(2 phi), RMS 0.5 m3 l^2 w^2 / sqrt 2, power
  P = tau w, peak 0.5 m3 l^2 w^3, mean 0 (it gives back each half-revolution what it took).
  The balanced drive: tau = the constant friction torque M_fr, energy per revolution 2 pi M_fr.
- Bearing equivalent load (ISO 281, radial): P = (mean |F(phi)|^p)^(1/p); balanced, |F01| and
  |F21| are constant, so P equals them (197.39 N and 49.35 N for the paper's example). The basic
  rating life L10 = (C / P)^p scales as P^-p, so the life ratio of balanced to unbalanced is
  (P_unbalanced / P_balanced)^p, whatever the bearing's C.
- Shaking force: the frame carries minus the rate of change of the moving parts' momentum,
  -sum m_i a_i. The crank's and the block's centres turn on circles (centripetal
  (m1 r_S1 + m2 l) w^2), the yoke oscillates along the rail (m3 l w^2 sin phi): with the rail
  along y, F_shake = w^2 ((m1 r_S1 + m2 l) cos phi, (m1 r_S1 + (m2 + m3) l) sin phi), between
  (m1 r_S1 + m2 l) w^2 and (m1 r_S1 + (m2 + m3) l) w^2. The springs do not change it: anchored
  to the frame, they move the yoke's inertial force from bearing O to the seats, and the frame
  holds both.

Over a range of speeds (a duty's ramp) the figures are smooth in w except at `breakpoints`: where
a reaction's ellipse semi-axis passes through 0 (F23_y = (k - m3 w^2) l sin phi, so the slot's
and the rail's |k - m3 w^2|; F21 and F01, so eq. 20's friction on |F|), and where the drive starts
or stops regenerating (the least input torque of the revolution changes sign). A duty integral
splits its ramps there (studies.motor_sizing).
"""

from __future__ import annotations

import math

import numpy as np

from scipy import optimize

from . import analytic
from .params import Params

N_ANGLES = 4096
"""Crank angles of a revolution's means [-]."""
BREAK_SAMPLES = 129
"""Speeds sampled over a range to bracket a breakpoint's sign change [-]."""


def angles(n: int = N_ANGLES) -> np.ndarray:
    """n equally spaced crank angles over one revolution [rad] (the end left out)."""
    return 2 * math.pi * np.arange(n) / n


def input_torque(p: Params, phi: np.ndarray, speed: float, friction: bool) -> np.ndarray:
    """Input torque at constant `speed` [N m]: the residual of the springs and the yoke's inertia
    (eq. 6, 14), plus eq. 20's bearing friction on the closed-form reactions when `friction`."""
    tau = np.asarray(analytic.residual_torque(p, phi, speed), dtype=float)
    if friction:
        F = analytic.constant_speed_reaction_magnitudes(p, phi, speed)
        fr_O, fr_A = analytic.bearing_friction(p, F["F01"], F["F21"])
        tau = tau + np.sign(speed) * (fr_O + fr_A)
    return tau


def shaking_force(p: Params, phi: np.ndarray, speed: float) -> np.ndarray:
    """The frame's shaking force (x, y) [N] at constant `speed` (module docstring), (..., 2)."""
    w2, l = speed**2, p.crank_length
    m1r = p.crank_mass * p.r_S1
    return np.stack([(m1r + p.block_mass * l) * w2 * np.cos(phi),
                     (m1r + (p.block_mass + p.yoke_mass) * l) * w2 * np.sin(phi)], axis=-1)


def equivalent_load(F: np.ndarray, exponent: float) -> float:
    """ISO 281's equivalent load of a revolution's radial loads |F| [N] sampled at equal angles:
    (mean |F|^p)^(1/p) [N]."""
    return float(np.mean(np.abs(F) ** exponent) ** (1 / exponent))


def revolution(p: Params, speed: float | None = None, friction: bool = False,
               arms: np.ndarray | None = None) -> dict[str, float]:
    """The drive's figures of one revolution at constant `speed` (default: the design speed),
    named as metrics.drive's simulated ones; friction: eq. 20's bearing friction in the torque;
    arms: the springs' x off the rail axis [m] (Plant.spring_arms), needed only when left and
    right springs differ (analytic.rail_moment)."""
    w = p.design_speed if speed is None else speed
    phi = angles()
    tau = input_torque(p, phi, w, friction)
    power = tau * w
    F = analytic.constant_speed_reaction_magnitudes(p, phi, w)
    shake = np.hypot(*np.moveaxis(shaking_force(p, phi, w), -1, 0))
    out = {"input_torque_rms": float(np.sqrt(np.mean(tau**2))), "input_torque_peak": float(np.abs(tau).max()),
           "power_mean": float(power.mean()), "power_peak": float(power.max()), "power_min": float(power.min()),
           "energy_per_rev": float(power.mean() * 2 * math.pi / abs(w)),
           "regenerated_energy_per_rev": float(np.minimum(power, 0).mean() * 2 * math.pi / abs(w)),
           "shaking_force_max": float(shake.max()), "shaking_force_min": float(shake.min()),
           "shaking_moment_max": float(np.abs(tau).max())}  # tau - dH_O/dt, dH_O/dt = 0 at constant speed
    for j, name in (("O", "F01"), ("A", "F21")):
        for kind, exponent in (("ball", 3.0), ("roller", 10.0 / 3.0)):
            out[f"bearing_{j}_load_{kind}"] = equivalent_load(F[name], exponent)
    return out | sliding_work(p, phi, w, arms)


def sliding_work(p: Params, phi: np.ndarray, speed: float, arms: np.ndarray | None = None) -> dict[str, float]:
    """Sliding work per revolution [J] of the slot and the rail at constant `speed` (Archard's
    int |N| |v| dt, with dt = dphi / w over the revolution's `phi`, equally spaced): the slot's
    normal force F23_y at the block's speed l |sin phi| w, the rail's bushings' load
    2 |M03| / b (F03 = 0) at the yoke's l |cos phi| w. A perfect set of stiffness k gives
    pi l^2 |k - m3 w^2| and 8 l^3 |k - m3 w^2| / (3 b)."""
    l = p.crank_length
    F23_y = analytic.reactions(p, phi, speed)["F23"][..., 1]
    M03 = analytic.rail_moment(p, phi, speed, arms=arms)
    return {"slot_sliding_work_per_rev": float(2 * math.pi * np.mean(np.abs(F23_y) * l * np.abs(np.sin(phi)))),
            "rail_sliding_work_per_rev": float(2 * math.pi * np.mean(2 * np.abs(M03) / p.rail_guide_spacing
                                                                   * l * np.abs(np.cos(phi))))}


def breakpoints(p: Params, lo: float, hi: float, friction: bool = True) -> list[float]:
    """The speeds w in (lo, hi) [rad/s] where a revolution's figures are not smooth in w (module
    docstring), rising: the roots of F23_y, F21_y and F01_y at phi = pi/2 (the ellipses' semi-axes
    across the rail: w^2 = k / m3, k / (m2 + m3), k l / (m1 r_S1 + (m2 + m3) l) for a perfect set)
    and of the least input torque over a revolution, min_phi tau(phi, w) (the regenerated energy's
    onsets, on the same angles as `revolution`). Each is bracketed by a sign change between
    BREAK_SAMPLES speeds (and the other roots) and found by Brent's method to 1e-12 rad/s."""
    grid = np.linspace(lo, hi, BREAK_SAMPLES)
    roots: list[float] = []
    for name in ("F23", "F21", "F01"):
        roots += _roots(lambda w: float(analytic.reactions(p, math.pi / 2, w)[name][1]), grid)
    phi = angles()
    roots += _roots(lambda w: float(input_torque(p, phi, w, friction).min()), np.union1d(grid, roots))
    return sorted({r for r in roots if lo < r < hi})


def _roots(f, grid: np.ndarray) -> list[float]:
    """The roots of f between the `grid`'s speeds where f changes sign (and its zeros on the grid)."""
    v = [f(w) for w in grid]
    out = [float(w) for w, fw in zip(grid, v) if fw == 0.0]
    return out + [float(optimize.brentq(f, grid[i], grid[i + 1], xtol=1e-12))
                  for i in range(len(grid) - 1) if v[i] * v[i + 1] < 0.0]


def unbalanced_torque_rms(p: Params, speed: float | None = None) -> float:
    """RMS of eq. 6's inertial input torque, 0.5 m3 l^2 w^2 / sqrt 2 [N m]."""
    w = p.design_speed if speed is None else speed
    return 0.5 * p.yoke_mass * p.crank_length**2 * w**2 / math.sqrt(2)


def unbalanced_power_peak(p: Params, speed: float | None = None) -> float:
    """Peak mechanical power of the unbalanced drive, 0.5 m3 l^2 |w|^3 [W]."""
    w = p.design_speed if speed is None else speed
    return 0.5 * p.yoke_mass * p.crank_length**2 * abs(w) ** 3


def shaking_force_range(p: Params, speed: float | None = None) -> tuple[float, float]:
    """(smallest, largest) shaking force [N] over a revolution at constant speed (module docstring)."""
    w = p.design_speed if speed is None else speed
    m1r, l = p.crank_mass * p.r_S1, p.crank_length
    a, b = (m1r + p.block_mass * l) * w**2, (m1r + (p.block_mass + p.yoke_mass) * l) * w**2
    return min(a, b), max(a, b)


__all__ = ["BREAK_SAMPLES", "N_ANGLES", "angles", "breakpoints", "equivalent_load", "input_torque", "revolution", "shaking_force",
           "shaking_force_range", "sliding_work", "unbalanced_power_peak", "unbalanced_torque_rms"]
