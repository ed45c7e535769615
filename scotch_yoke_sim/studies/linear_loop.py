"""The controller's sampled loop linearised: plant + observer + regulator as one discrete system.

Built from the objects the controller itself runs on (controllers.design.make_design's G, K and
controllers.velocity.discretise_observer's Phi, Gamma_a, Gamma_y, Gamma_dy), with the control law
of controllers.velocity: in the observer's scaled coordinates w = [phi_hat, phi_hat', d_hat]
every mode commands u = phi_R'' - g1 (phi_hat - phi_R) - g2 (phi_hat' - phi_R') - d_hat
[rad/s^2], feeds the observer a = u (unsaturated) and applies the torque tau = j_cmd u with
j_cmd = 1 in mode "paper" (the paper's unit inertia) and j_cmd = Delta(phi_hat) in the two
computed-torque modes.

Plant: Delta(phi) phi'' = tau + D, linearised about the steady motion at the design speed with
the inertia frozen at a value J [kg m^2] (the balanced mechanism's residual r(phi, phi') and its
slope in phi vanish at the design speed; the periodic terms in Delta(phi) and dr/dphi' are left
out: a frozen-inertia analysis, taken over a set of J from Delta_min to Delta_max). Between two
controller ticks the torque is held; the plant is stepped either exactly (zero-order hold) or as
MuJoCo integrates a free hinge with `implicitfast`, semi-implicit Euler in n = h / dt substeps.

Deviation states at tick k, after the controller has taken y_k = phi_k:
    x_k = [phi, phi' (plant, rad, rad/s), w_1, w_2, w_3 (observer, rad, rad/s, rad/s^2)].
Input: the disturbance torque D [N m] (friction), held; output: the crank speed phi' [rad/s].
The references drop out (the observer reproduces a ramp exactly), so the loop's stability is
that of x_{k+1} = A x_k. With J_hat = J the computed-torque modes have rho = j_cmd / J = 1 and
their poles depend on h / T_P and h / T_R only; "paper" mode has rho = 1 / J = 15 to 67 here.
"""

from __future__ import annotations

import math
from typing import Sequence

import control
import numpy as np

from ..controllers import A_E, B_E, C_E, Design, discretise_observer, make_design
from ..controllers.velocity import MODES

STATES = ("phi", "dphi", "phi_hat", "dphi_hat", "d_hat")
"""The loop's states, in order (rad, rad/s, rad, rad/s, rad/s^2)."""


def command_inertia(mode: str, inertia_hat: float) -> float:
    """j_cmd [kg m^2] of controllers.velocity: tau = j_cmd u; 1 for "paper", else Delta(phi_hat)."""
    if mode not in MODES:
        raise ValueError(f"mode = {mode!r} is not allowed: must be one of {', '.join(MODES)}")
    return 1.0 if mode == "paper" else float(inertia_hat)


def plant_step(period: float, inertia: float, physics_dt: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(Ap (2, 2), Bp (2,)): [phi, phi'] over one controller period [s] with the torque held,
    on the inertia J [kg m^2]; Bp [1/(kg m^2) s^2, 1/(kg m^2) s] per N m. physics_dt None: exact
    (ZOH); else semi-implicit Euler (v += dt tau/J; q += dt v) in period / physics_dt substeps."""
    if physics_dt is None:
        return np.array([[1.0, period], [0.0, 1.0]]), np.array([period**2 / 2, period]) / inertia
    n = round(period / physics_dt)
    if n < 1 or abs(n * physics_dt - period) > 1e-9 * period:
        raise ValueError(f"period = {period!r} s is not a whole number of physics steps of {physics_dt!r} s")
    sub = np.array([[1.0, physics_dt, physics_dt**2 / inertia],
                    [0.0, 1.0, physics_dt / inertia], [0.0, 0.0, 1.0]])  # [phi, phi', tau]
    m = np.linalg.matrix_power(sub, n)
    return m[:2, :2], m[:2, 2]


def sampled_loop(design: Design, rate_hz: float, mode: str, inertia: float, inertia_hat: float | None = None,
                 measurement_hold: str = "foh", physics_dt: float | None = None) -> control.StateSpace:
    """The discrete closed loop (python-control, dt = 1 / rate_hz [s]) of plant + observer +
    regulator for one mode, plant inertia J = `inertia` and the controller's Delta(phi_hat) =
    `inertia_hat` (default J) [kg m^2]; states STATES, input D [N m], output phi' [rad/s]."""
    h = 1.0 / rate_hz
    Phi, Ga, Gy, Gdy = discretise_observer(design, h)
    if measurement_hold == "zoh":
        Gdy = np.zeros(3)
    elif measurement_hold != "foh":
        raise ValueError(f"measurement_hold = {measurement_hold!r} is not allowed: must be foh or zoh")
    Ap, Bp = plant_step(h, inertia, physics_dt)
    j_cmd = command_inertia(mode, inertia if inertia_hat is None else inertia_hat)
    Kc = np.array([design.g1, design.g2, 1.0])  # u = -Kc w (deviations)
    tau = -j_cmd * Kc  # tau_k as a row over w_k
    A = np.zeros((5, 5))
    A[:2, :2] = Ap
    A[:2, 2:] = np.outer(Bp, tau)
    # w_{k+1} = Phi w + Gamma_a a + Gamma_y y_k + Gamma_dy (y_{k+1} - y_k), a = u, y = phi
    dy_x = A[0, :] - np.eye(5)[0]  # y_{k+1} - y_k as a row over x_k
    A[2:, 2:] = Phi - np.outer(Ga, Kc)
    A[2:, 0] += Gy
    A[2:, :] += np.outer(Gdy, dy_x)
    B = np.zeros((5, 1))
    B[:2, 0] = Bp
    B[2:, 0] = Gdy * Bp[0]  # D reaches the observer through y_{k+1}
    C = np.eye(5)[1:2]
    return control.ss(A, B, C, np.zeros((1, 1)), dt=h)


def spectral_radius(loop: control.StateSpace) -> float:
    """max |pole| of a discrete loop: stable when < 1."""
    return float(np.max(np.abs(control.poles(loop))))


def worst_radius(T_P: float, T_R: float, rate_hz: float, mode: str, inertias: Sequence[float],
                 physics_dt: float | None = None) -> float:
    """The largest spectral radius over frozen plant inertias J (the controller's Delta(phi_hat)
    = J, as at phi_hat = phi) [kg m^2]: < 1 means the linearised loop is stable at every J."""
    d = make_design(T_P, T_R)
    return max(spectral_radius(sampled_loop(d, rate_hz, mode, J, physics_dt=physics_dt)) for J in inertias)


def continuous_loop(design: Design, rho: float = 1.0) -> control.StateSpace:
    """The paper's continuous loop (eq. 27-35) on phi'' = rho u + d (rho = 1: its own unit-inertia
    plant); states STATES, input d [rad/s^2], output phi' [rad/s]."""
    Kc = np.array([design.g1, design.g2, 1.0])
    A = np.zeros((5, 5))
    A[0, 1] = 1.0
    A[1, 2:] = -rho * Kc
    A[2:, 2:] = A_E - np.outer(design.K, C_E[0]) - np.outer(B_E[:, 0], Kc)
    A[2:, 0] = design.K
    B = np.zeros((5, 1))
    B[1, 0] = 1.0
    return control.ss(A, B, np.eye(5)[1:2], np.zeros((1, 1)))


def dip_coefficient() -> float:
    """c in "speed dip = c T d": the peak speed deficit [rad/s] of the paper's continuous loop at
    T_P = T_R = T = 1 s after a unit step of the disturbance d [rad/s^2] (time scales with T,
    so the dip is c T d at any T; d = D / Delta for a torque D on the inertia Delta)."""
    t = np.linspace(0.0, 10.0, 20001)  # the response has decayed to < 1e-6 of its peak by 10 T
    response = control.step_response(continuous_loop(make_design(1.0, 1.0)), T=t)
    return float(np.max(np.abs(response.outputs)))


def critical_ratio(mode: str = "torque-observer", lo: float = 0.05, hi: float = 3.0, tol: float = 1e-4) -> float:
    """h / T at which the computed-torque loop (rho = 1, exact ZOH, T_P = T_R = T) loses
    stability: the spectral radius crosses 1, by bisection on [lo, hi] (stable at lo, not at hi)."""
    def margin(ratio: float) -> float:
        return spectral_radius(sampled_loop(make_design(1.0, 1.0), 1.0 / ratio, mode, 1.0)) - 1.0

    if not (margin(lo) < 0 < margin(hi)):
        raise ValueError(f"no stability boundary between h / T = {lo} and {hi}")
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if margin(mid) < 0 else (lo, mid)
    return 0.5 * (lo + hi)


def inertia_range(delta_min: float, delta_max: float, n: int = 9) -> list[float]:
    """n frozen inertias [kg m^2] from Delta_max to Delta_min, as Delta(phi) takes them at phi
    evenly spaced over [0, pi/2] (Delta = Delta_min + (Delta_max - Delta_min) cos^2 phi)."""
    return [delta_min + (delta_max - delta_min) * math.cos(p) ** 2 for p in np.linspace(0.0, math.pi / 2, n)]


__all__ = ["STATES", "command_inertia", "plant_step", "sampled_loop", "spectral_radius", "worst_radius",
           "continuous_loop", "dip_coefficient", "critical_ratio", "inertia_range"]
