"""Optimal regulator and disturbance observer of the paper (eq. 27-35).

Design model (eq. 27-28): the unit-inertia double integrator

    phi'' = u + d,   y = phi,   x = [phi, phi']  (rad, rad/s),  u, d in rad/s^2,

with a constant disturbance d (eq. 32, d' = 0).

Regulator (eq. 29-31).  G_C(0, T_P) = int_0^T_P e^{At} B B^T e^{A^T t} dt is computed
numerically with Van Loan's block matrix exponential; L = [T_P C G_C C^T]^-1 (for the double
integrator C G_C C^T = T_P^3/3, hence L = 3/T_P^4); Q_C = C^T L C; Sigma_C solves
A^T S + S A - S B B^T S + Q_C = 0 (R = 1) and G = B^T Sigma_C.  This gives exactly
g1 = sqrt(L) = sqrt(3)/T_P^2 and g2 = sqrt(2 g1) = sqrt(2 sqrt 3)/T_P (eq. 31).

Observer (eq. 33-35).  The paper's definition, taken literally, reproduces its numbers:
augmented plant x_E = [phi, phi', d], A_E = triple integrator, C_E = [1, 0, 0];
G_O(0, T_R) = int_0^T_R e^{A_E^T t} C_E^T C_E e^{A_E t} dt (observability Gramian, computed as
the controllability Gramian of the dual pair (A_E^T, C_E^T)); Q_O = [T_R G_O]^-1; Sigma_O
solves the filter Riccati equation A_E S + S A_E^T + Q_O - S C_E^T C_E S = 0 and K = Sigma_O C_E^T.
For T_R = 1 s: K = [7.1983, 21.4080, 26.8328 (= 12 sqrt 5)], c1^2 - 2 c2 = 9, and the
characteristic polynomial of A_E - K C_E is (s + 3.0735)(s^2 + 4.1248 s + 8.7303), i.e. the
paper's values (checked in tests/controllers/test_design.py, also against control.lqr/lqe);
no other definition (e.g. the Gramian of the 2-state plant) was needed.

Scaling: with time scaled by T, both Gramian weightings scale so that g1 ~ 1/T_P^2,
g2 ~ 1/T_P and k_i ~ 1/T_R^i (all poles ~ 1/T); the numerical design is used for every T.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla

from .errors import ControllerConfigError, check_positive
from .variants import count_variants, per_variant

__all__ = [
    "A", "B", "C", "A_E", "B_E", "C_E",
    "ControllerConfigError", "Design", "make_design", "make_designs",
    "finite_horizon_gramian", "controllability_gramian", "observability_gramian",
    "regulator_poles", "observer_poles", "observer_polynomial", "regulator_polynomial",
    "natural_frequencies",
]

# eq. 27-28: double integrator, state [phi, phi'] (rad, rad/s), input rad/s^2
A = np.array([[0.0, 1.0], [0.0, 0.0]])
B = np.array([[0.0], [1.0]])
C = np.array([[1.0, 0.0]])
# eq. 33-34: augmented plant, state [phi, phi', d] (rad, rad/s, rad/s^2)
A_E = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])
B_E = np.array([[0.0], [1.0], [0.0]])
C_E = np.array([[1.0, 0.0, 0.0]])


def finite_horizon_gramian(a: np.ndarray, b: np.ndarray, T: float) -> np.ndarray:
    """int_0^T e^{a t} b b^T e^{a^T t} dt by Van Loan's method (units of b^2 * s)."""
    n = a.shape[0]
    m = np.zeros((2 * n, 2 * n))
    m[:n, :n] = -a
    m[:n, n:] = b @ b.T
    m[n:, n:] = a.T
    e = sla.expm(m * T)
    g = e[n:, n:].T @ e[:n, n:]  # Van Loan: F22^T F12
    return 0.5 * (g + g.T)


def controllability_gramian(T: float) -> np.ndarray:
    """G_C(0, T) of (A, B), eq. 30."""
    return finite_horizon_gramian(A, B, T)


def observability_gramian(T: float) -> np.ndarray:
    """G_O(0, T) of (A_E, C_E), eq. 35 (dual: controllability Gramian of (A_E^T, C_E^T))."""
    return finite_horizon_gramian(A_E.T, C_E.T, T)


@dataclass(frozen=True, eq=False)
class Design:
    """Regulator and observer design for horizon times T_P, T_R [s].

    G = [g1, g2] (1/s^2, 1/s); K = [k1, k2, k3] (1/s, 1/s^2, 1/s^3); L [1/s^4] and the Riccati
    solutions Sigma_C, Sigma_O are kept for reports.
    """

    T_P: float
    T_R: float
    G: np.ndarray
    K: np.ndarray
    L: float
    Q_O: np.ndarray
    Sigma_C: np.ndarray
    Sigma_O: np.ndarray

    @property
    def g1(self) -> float:
        return float(self.G[0])

    @property
    def g2(self) -> float:
        return float(self.G[1])

    @property
    def F(self) -> np.ndarray:
        """Observer error matrix A_E - K C_E (1/s)."""
        return A_E - self.K.reshape(3, 1) @ C_E


def make_design(T_P: float, T_R: float) -> Design:
    """Design the regulator (T_P [s]) and the disturbance observer (T_R [s])."""
    T_P = check_positive("T_P", T_P)
    T_R = check_positive("T_R", T_R)
    # regulator, eq. 30-31
    L = 1.0 / (T_P * (C @ controllability_gramian(T_P) @ C.T).item())
    Q_C = C.T @ C * L
    S_C = sla.solve_continuous_are(A, B, Q_C, np.eye(1))
    G = (B.T @ S_C).ravel()
    # observer, eq. 34-35: filter Riccati A_E S + S A_E^T + Q_O - S C_E^T C_E S = 0 (dual ARE)
    Q_O = np.linalg.inv(T_R * observability_gramian(T_R))
    Q_O = 0.5 * (Q_O + Q_O.T)
    S_O = sla.solve_continuous_are(A_E.T, C_E.T, Q_O, np.eye(1))
    K = (S_O @ C_E.T).ravel()
    for arr in (G, K, Q_O, S_C, S_O):
        arr.setflags(write=False)  # the design is immutable
    return Design(T_P=T_P, T_R=T_R, G=G, K=K, L=L, Q_O=Q_O, Sigma_C=S_C, Sigma_O=S_O)


def make_designs(T_P: Any, T_R: Any) -> list[Design]:
    """Designs for N variants: T_P, T_R [s] each a float (all variants) or a sequence of N;
    one make_design per distinct (T_P, T_R), shared by the variants that have it."""

    n = count_variants(None, dict(T_P=T_P, T_R=T_R))
    pairs = zip(per_variant("T_P", T_P, n, check_positive), per_variant("T_R", T_R, n, check_positive))
    cache: dict[tuple[float, float], Design] = {}
    return [cache[p] if p in cache else cache.setdefault(p, make_design(*p)) for p in pairs]


def regulator_poles(design: Design) -> np.ndarray:
    """Closed-loop regulator poles eig(A - B G) [1/s]."""
    return np.linalg.eigvals(A - B @ design.G.reshape(1, 2))


def observer_poles(design: Design) -> np.ndarray:
    """Observer poles eig(A_E - K C_E) [1/s]."""
    return np.linalg.eigvals(design.F)


def regulator_polynomial(design: Design) -> np.ndarray:
    """Coefficients of det(sI - (A - B G)), highest power first."""
    return np.real(np.poly(A - B @ design.G.reshape(1, 2)))


def observer_polynomial(design: Design) -> np.ndarray:
    """Coefficients of det(sI - (A_E - K C_E)), highest power first."""
    return np.real(np.poly(design.F))


def natural_frequencies(poles: np.ndarray, tol: float = 1e-9) -> list[tuple[float, float]]:
    """(omega_n [rad/s], zeta) per real pole or complex pair, sorted by omega_n.

    A real pole p gives (|p|, sign(-p)); a pair gives (|p|, -Re p / |p|).
    """
    out: list[tuple[float, float]] = []
    for p in np.asarray(poles, dtype=complex):
        if p.imag < -tol:
            continue  # the conjugate of a listed pair
        wn = abs(p)
        zeta = -p.real / wn if wn > 0 else 1.0
        out.append((float(wn), float(zeta)))
    return sorted(out)
