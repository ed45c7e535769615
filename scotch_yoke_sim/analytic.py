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
"""

from __future__ import annotations

import numpy as np

from .params import Params

ArrayLike = float | np.ndarray


def inertia(p: Params, phi: ArrayLike) -> ArrayLike:
    """Delta(phi) = I_S1 + m1 r_S1^2 + m2 l^2 + m3 l^2 cos^2 phi [kg m^2] (eq. 5, 22-25)."""
    l = p.crank_length
    return p.I_S1 + p.crank_mass * p.r_S1**2 + p.block_mass * l**2 + p.yoke_mass * l**2 * np.cos(phi) ** 2


def inertial_input_torque(p: Params, phi: ArrayLike, speed: float | None = None) -> ArrayLike:
    """M_IN = -0.5 m3 l^2 w^2 sin(2 phi) [N m], eq. 6: the unbalanced drive torque at constant speed."""
    w = p.design_speed if speed is None else speed
    return -0.5 * p.yoke_mass * p.crank_length**2 * w**2 * np.sin(2 * phi)


def residual_torque(p: Params, phi: ArrayLike, dphi: ArrayLike) -> ArrayLike:
    """r(phi, phi') = 0.5 l^2 sin(2 phi)(k - m3 phi'^2) [N m]: spring and yoke-inertia terms of the EOM.

    Delta(phi) phi'' + r(phi, phi') = tau + friction torque. r vanishes at phi' = sqrt(k / m3).
    """
    return 0.5 * p.crank_length**2 * np.sin(2 * phi) * (p.k_active - p.yoke_mass * dphi**2)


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
    F23 = np.stack([np.zeros_like(phi), p.yoke_mass * s_dd + p.k_active * l * s], axis=-1)
    F21 = -(p.block_mass * a_A + F23)
    F01 = p.crank_mass * a_S1 - F21
    return {"F01": F01, "F21": F21, "F23": F23, "F03": np.zeros_like(F23)}


def rail_moment(p: Params, phi: ArrayLike, dphi: ArrayLike, ddphi: ArrayLike | float = 0.0) -> np.ndarray:
    """M03 [N m]: moment of the frame on the yoke about z at the yoke origin.

    The slot force F23 acts at the pin, x = l cos(phi) off the rail axis; an ideal rail
    cancels its moment: M03 = -l cos(phi) F23_y.
    """
    F23 = reactions(p, phi, dphi, ddphi)["F23"]
    return -p.crank_length * np.cos(phi) * F23[..., 1]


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
