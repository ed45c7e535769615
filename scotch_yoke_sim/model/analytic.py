"""The paper's closed forms, for the same `Params` the simulation uses.

Every simulated figure has its first-principles twin here. Angles in rad, speeds in rad/s,
forces in N, torques in N m. Functions accept numpy arrays and broadcast.

Kinematics (eq. 2-4): the pin A is at l (cos phi, sin phi); the yoke follows s = l sin phi.
Reactions come from Newton's law for each link (names F_ji = force of link j on link i):
    yoke  (3):  m3 s''           = F23_y - k_active s        (frictionless slot: F23 along y)
    block (2):  m2 a_A           = F12 + F32,  F32 = -F23,  F21 = -F12
    crank (1):  m1 a_S1          = F01 + F21
so F21 = -(m2 a_A + F23) and F01 = m1 a_S1 + m2 a_A + F23. The equation of motion is Lagrange's
with T from eq. 5 and the spring energy V = 0.5 k l^2 sin^2 phi.

Imperfect springs (Params.spring_factor_*, seat_gap_*). Spring i (SPRING_NAMES order) has
stiffness k_i = factor_i k / 2, sits at x_i off the rail axis, and is compressed by
c_i = sigma_i s - delta_pair when that is positive (sigma = +1 upper, -1 lower; delta > 0 a gap,
< 0 an overlap); its force on the yoke is -sigma_i k_i max(c_i, 0) along y. The springs' total
restoring force is R(s) = sum_i sigma_i k_i max(c_i, 0) (a perfect set: R = k s), so
    yoke along y:       m3 s'' = F23_y - R(s)            F23_y = m3 s'' + R(s)
    yoke about z:       0 = M03 + l cos(phi) F23_y - sum_i x_i sigma_i k_i max(c_i, 0)
and, with V = sum_i 0.5 k_i max(c_i, 0)^2 and dV/dphi = R(s) l cos(phi), the EOM
    Delta(phi) phi'' + l cos(phi) (R(l sin phi) - m3 l phi'^2 sin phi) = tau + friction torque.
A left/right mismatch leaves R, hence the input torque, unchanged when the pair's total is k,
but the couple sum_i x_i sigma_i f_i has to be carried by the rail (M03). A seat gap delta on
both pairs of total k, at the tuned speed sqrt(k / m3): outside the gap the residual is
r = l cos(phi) (k (s - delta) - k s) = -k delta l cos(phi), inside it the yoke's bare
-0.5 k l^2 sin(2 phi); |r| is largest where the pair engages, sin(phi) = delta / l, so its
amplitude is k |delta| sqrt(l^2 - delta^2) (while |delta| <= l / sqrt 2; beyond it the bare
yoke's peak 0.5 k l^2 at phi = 45 deg). An overlap gives the same with the sign reversed: both
pairs push inside it (2 k s), one outside, with k |delta| more than needed.
"""

from __future__ import annotations

import numpy as np

from .params import Params
from .trace import SPRING_NAMES

ArrayLike = float | np.ndarray
SIDES = np.array([1.0 if n.startswith("upper") else -1.0 for n in SPRING_NAMES])
"""sigma_i: +1 for the upper springs (they act for s > 0), -1 for the lower, SPRING_NAMES order."""


def inertia(p: Params, phi: ArrayLike) -> ArrayLike:
    """Delta(phi) = I_S1 + m1 r_S1^2 + m2 l^2 + J_d + m3 l^2 cos^2 phi [kg m^2] (eq. 5, 22-25; J_d the
    drive's inertia on the crank, Params.drive_inertia, 0 in the paper)."""
    l, c = p.crank_length, np.cos(phi)
    # squares of the state as one multiply (c * c), as controllers.mechanism: pow() differs by machine
    return (p.I_S1 + p.crank_mass * p.r_S1**2 + p.block_mass * l**2 + p.drive_inertia
            + p.yoke_mass * l**2 * (c * c))


def inertial_input_torque(p: Params, phi: ArrayLike, speed: float | None = None) -> ArrayLike:
    """M_IN = -0.5 m3 l^2 w^2 sin(2 phi) [N m], eq. 6: the unbalanced drive torque at constant speed."""
    w = p.design_speed if speed is None else speed
    return -0.5 * p.yoke_mass * p.crank_length**2 * w**2 * np.sin(2 * phi)


def spring_forces(p: Params, s: ArrayLike) -> np.ndarray:
    """Each spring's compression force [N] (>= 0) at yoke position s [m], shape (..., 4) in
    SPRING_NAMES order: k_i max(sigma_i s - delta_i, 0) (eq. 14-15 with factors and seat gaps)."""
    c = SIDES * np.asarray(s, dtype=float)[..., None] - np.array(p.spring_gaps)
    return np.array(p.spring_stiffnesses) * np.maximum(c, 0.0)


def spring_engagement_angles(p: Params) -> list[float]:
    """Crank angles [rad] in [0, 2 pi) where a spring touches its seat (sigma_i l sin phi =
    delta_i, |delta_i| < l): the closed forms' kinks, where the pair's force starts."""
    l, out = p.crank_length, []
    for side, gap in zip(SIDES, p.spring_gaps):
        if abs(gap) < l:
            a = float(np.arcsin(side * gap / l))
            out += [a % (2 * np.pi), (np.pi - a) % (2 * np.pi)]
    return sorted(set(out))


def spring_restoring_force(p: Params, s: ArrayLike) -> ArrayLike:
    """R(s) [N]: the springs push the yoke with -R(s) along y; a perfect set gives R = k s."""
    return (spring_forces(p, s) * SIDES).sum(axis=-1)


def residual_torque(p: Params, phi: ArrayLike, dphi: ArrayLike) -> ArrayLike:
    """r(phi, phi') = l cos(phi) (R(l sin phi) - m3 l phi'^2 sin phi) [N m]: spring and yoke-inertia
    terms of the EOM; a perfect set: 0.5 l^2 sin(2 phi)(k - m3 phi'^2).

    Delta(phi) phi'' + r(phi, phi') = tau + friction torque. For a perfect set r vanishes at
    phi' = sqrt(k / m3).
    """
    l = p.crank_length
    if p.perfect_springs:
        return 0.5 * l**2 * np.sin(2 * phi) * (p.k_active - p.yoke_mass * (dphi * dphi))
    s = l * np.sin(phi)
    return l * np.cos(phi) * (spring_restoring_force(p, s) - p.yoke_mass * (dphi * dphi) * s)


def residual_amplitude(p: Params, speed: ArrayLike) -> ArrayLike:
    """Amplitude of the residual input torque at constant `speed` [rad/s], a perfect spring set:
    0.5 l^2 |k - m3 w^2| [N m] (eq. 6 and 14; zero at the tuned speed sqrt(k / m3))."""
    if not p.perfect_springs:
        raise ValueError("residual_amplitude is the perfect spring set's; with spring factors or seat gaps "
                         "use seat_gap_residual_amplitude or residual_torque over a cycle")
    return 0.5 * p.crank_length**2 * np.abs(p.k_active - p.yoke_mass * np.asarray(speed, dtype=float) ** 2)


def seat_gap_residual_amplitude(p: Params) -> float:
    """Residual input torque amplitude [N m] of both pairs of total k with the same seat gap delta
    (gap > 0 or overlap < 0), at the tuned speed sqrt(k / m3): k |delta| sqrt(l^2 - delta^2) for
    |delta| <= l / sqrt 2, else 0.5 k l^2 (module docstring)."""
    if p.seat_gap_upper != p.seat_gap_lower or len(set(p.spring_factors)) != 1:
        raise ValueError("seat_gap_residual_amplitude needs equal seat gaps and equal spring factors")
    l, d, k = p.crank_length, abs(p.seat_gap_upper), p.k_active * p.spring_factors[0]
    return float(k * d * np.sqrt(l**2 - d**2)) if d <= l / np.sqrt(2) else 0.5 * k * l**2


def pair_peak_forces(p: Params) -> tuple[float, float]:
    """Peak force of the upper and of the lower pair [N] over a stroke s in [-l, l]: the pair's
    stiffness times its largest compression l - delta (a perfect set: k x_max)."""
    f = spring_forces(p, np.array([p.x_max, -p.x_max]))
    return float(f[0, :2].sum()), float(f[1, 2:].sum())


def drive_torque(p: Params, phi: ArrayLike, dphi: ArrayLike, ddphi: ArrayLike) -> ArrayLike:
    """Torque the drive applies to move the frictionless mechanism so [N m] (inverse dynamics)."""
    return inertia(p, phi) * ddphi + residual_torque(p, phi, dphi)


def spring_stiffness(p: Params) -> float:
    """k = m3 l^2 w^2 / x_max^2 [N/m], eq. 14 (the value `Params.k` uses unless k is given)."""
    return p.yoke_mass * p.crank_length**2 * p.design_speed**2 / p.x_max**2


def spring_displacement(p: Params, phi: ArrayLike) -> ArrayLike:
    """x = x_max sin(phi) [m], eq. 15 and 19: the yoke displacement seen by the springs."""
    return p.x_max * np.sin(phi)


def reactions(p: Params, phi: ArrayLike, dphi: ArrayLike, ddphi: ArrayLike | float = 0.0) -> dict[str, np.ndarray]:
    """In-plane reaction vectors [N], shape (..., 2), for any motion (phi, phi', phi'').

    Returns F01 (frame on crank, joint O), F21 (block on crank, joint A), F23 (block on yoke,
    slot) and F03 (frame on yoke, rail: zero force, the rail carries a moment, see rail_moment).
    """
    l = p.crank_length
    phi, dphi, ddphi = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (phi, dphi, ddphi)))
    c, s = np.cos(phi), np.sin(phi)
    a_A = l * np.stack([-s * ddphi - c * dphi**2, c * ddphi - s * dphi**2], axis=-1)
    a_S1 = (p.r_S1 / l) * a_A
    s_dd = l * (c * ddphi - s * dphi**2)  # eq. 4 without the constant-speed assumption
    spring = p.k_active * l * s if p.perfect_springs else spring_restoring_force(p, l * s)
    F23 = np.stack([np.zeros_like(phi), p.yoke_mass * s_dd + spring], axis=-1)
    F21 = -(p.block_mass * a_A + F23)
    F01 = p.crank_mass * a_S1 - F21
    return {"F01": F01, "F21": F21, "F23": F23, "F03": np.zeros_like(F23)}


def rail_moment(p: Params, phi: ArrayLike, dphi: ArrayLike, ddphi: ArrayLike | float = 0.0,
                arms: np.ndarray | None = None) -> np.ndarray:
    """M03 [N m]: moment of the frame on the yoke about z at the yoke origin.

    The slot force F23 acts at the pin, x = l cos(phi) off the rail axis, and spring i pushes at
    x_i [m], `arms[i]` (Plant.spring_arms; SPRING_NAMES order); an ideal rail cancels their moment:
    M03 = -l cos(phi) F23_y + sum_i x_i sigma_i f_i. Matched left and right springs cancel their
    couple, so `arms` is needed only for a mismatch (else ValueError).
    """
    F23 = reactions(p, phi, dphi, ddphi)["F23"]
    M = -p.crank_length * np.cos(phi) * F23[..., 1]
    f = p.spring_factors
    if f[0] == f[1] and f[2] == f[3]:  # the couples of matched pairs cancel (symmetric seats)
        return M
    if arms is None:
        raise ValueError("left and right springs differ: give the springs' arms (Plant.spring_arms) for their couple")
    s = p.crank_length * np.sin(np.asarray(phi, dtype=float))
    return M + (spring_forces(p, s) * SIDES * np.asarray(arms)).sum(axis=-1)


def friction_torque_factor(mu: float) -> float:
    """mu cos(theta) with theta = atan(mu), the friction angle of eq. 20 [-]."""
    return mu * np.cos(np.arctan(mu))


def bearing_friction(p: Params, F01: ArrayLike, F21: ArrayLike) -> tuple[ArrayLike, ArrayLike]:
    """Magnitudes of M01_fr and M21_fr [N m] (eq. 20) from in-plane reaction magnitudes [N]."""
    return (p.bearing_radius_O * friction_torque_factor(p.friction_O) * F01,
            p.bearing_radius_A * friction_torque_factor(p.friction_A) * F21)


def constant_speed_reaction_magnitudes(p: Params, phi: ArrayLike, speed: float | None = None) -> dict[str, np.ndarray]:
    """|F01|, |F21|, |F23| [N] at constant crank speed (default: the design speed)."""
    w = p.design_speed if speed is None else speed
    r = reactions(p, phi, w, 0.0)
    return {name: np.hypot(v[..., 0], v[..., 1]) for name, v in r.items()}


def balanced_reactions(p: Params, speed: float | None = None) -> tuple[float, float]:
    """(|F01|, |F21|) [N] of the balanced mechanism at its design speed: constant over the cycle.

    |F01| = (m1 r_S1 + m2 l) w^2, |F21| = m2 l w^2 (section "Input torque balancing").
    """
    w = p.design_speed if speed is None else speed
    return (p.crank_mass * p.r_S1 + p.block_mass * p.crank_length) * w**2, p.block_mass * p.crank_length * w**2


def unbalanced_peaks(p: Params, speed: float | None = None) -> dict[str, float]:
    """Peak reactions [N] and torque [N m] of the unbalanced mechanism at constant speed."""
    w = p.design_speed if speed is None else speed
    l, m1, m2, m3 = p.crank_length, p.crank_mass, p.block_mass, p.yoke_mass
    F01_cos, F01_sin = (m1 * p.r_S1 + m2 * l) * w**2, (m1 * p.r_S1 + (m2 + m3) * l) * w**2
    return {
        "F01": max(F01_cos, F01_sin),
        "F21": max(m2, m2 + m3) * l * w**2,
        "F23": m3 * l * w**2,
        "torque": 0.5 * m3 * l**2 * w**2,
    }


def reaction_semi_axes(p: Params, speed: float | None = None) -> dict[str, tuple[float, float]]:
    """At constant speed w, a perfect spring set of stiffness k = k_active: each revolute
    reaction traces an ellipse F = -(a cos phi, b sin phi) [N]; (a, b) for F01 and F21.

    From `reactions` with F23_y = (k - m3 w^2) l sin phi:
        F21 = l (m2 w^2 cos phi, ((m2 + m3) w^2 - k) sin phi)          (up to sign)
        F01 = ((m1 r_S1 + m2 l) w^2 cos phi, ((m1 r_S1 + (m2 + m3) l) w^2 - k l) sin phi)
    """
    w = p.design_speed if speed is None else speed
    if not p.perfect_springs:
        raise ValueError("reaction_semi_axes is the perfect spring set's; use reactions over a cycle")
    l, k = p.crank_length, p.k_active
    m1r, m2, m3 = p.crank_mass * p.r_S1, p.block_mass, p.yoke_mass
    return {"F01": ((m1r + m2 * l) * w**2, abs((m1r + (m2 + m3) * l) * w**2 - k * l)),
            "F21": (m2 * l * w**2, l * abs((m2 + m3) * w**2 - k))}


def ellipse_mean_radius(a: float, b: float) -> float:
    """Mean of sqrt(a^2 cos^2 phi + b^2 sin^2 phi) over a revolution: (2 / pi) A E(1 - B^2 / A^2)
    with A = max, B = min of |a|, |b| and E the complete elliptic integral of the second kind."""
    from scipy.special import ellipe

    A, B = max(abs(a), abs(b)), min(abs(a), abs(b))
    return 0.0 if A == 0 else float(2 / np.pi * A * ellipe(1 - (B / A) ** 2))


def constant_speed_loads(p: Params, speed: float | None = None) -> dict[str, float]:
    """Closed-form figures of a revolution at constant `speed` [rad/s] (default: the design
    speed), a perfect set of stiffness k_active: residual torque amplitude [N m] (eq. 6 and 14),
    peak |F01| and |F21| [N] (the ellipses' larger semi-axes), and the bearing friction torque
    at O and at A (eq. 20) [N m]: mean over the revolution (both and each) and each one's peak.
    (The peaks of the two need not coincide: off the tuned speed one ellipse is longest along
    cos phi, the other along sin phi.)"""
    w = p.design_speed if speed is None else speed
    ax = reaction_semi_axes(p, w)
    cO, cA = bearing_friction(p, 1.0, 1.0)  # e mu cos(theta) per newton at O and at A
    mO, mA = ellipse_mean_radius(*ax["F01"]), ellipse_mean_radius(*ax["F21"])
    return {"torque_amplitude": float(residual_amplitude(p, w)),
            "F01_max": max(ax["F01"]), "F21_max": max(ax["F21"]),
            "friction_mean": float(cO * mO + cA * mA), "friction_O_mean": float(cO * mO), "friction_A_mean": float(cA * mA),
            "friction_O_max": float(cO * max(ax["F01"])), "friction_A_max": float(cA * max(ax["F21"]))}
