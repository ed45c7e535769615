"""The mechanism's closed forms the controller uses, for N variants at once (numpy only).

    Delta(phi)   = I_S1 + m1 r_S1^2 + m2 l^2 + m3 l^2 cos^2 phi     [kg m^2]  (eq. 5, 22-25)
    r(phi, phi') = 0.5 l^2 sin(2 phi) (k - m3 phi'^2)               [N m]

(Delta(phi) phi'' + r(phi, phi') = tau + friction torque; k is the active spring stiffness, 0
without springs.)  These are scotch_yoke_sim.model.analytic.inertia and residual_torque, evaluated in
the same order, with the squares taken as C pow() takes them for Python floats, so variant k's
row equals the scalar closed form of its parameters bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional, Sequence

import numpy as np

from .variants import count_variants, per_variant

__all__ = ["YokeModel"]


def _square(x: Any) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    return x * x  # one IEEE multiply, as analytic's floats: pow() differs by machine (numpy's SIMD pow on AVX-512)


@dataclass(frozen=True, eq=False)
class YokeModel:
    """Per-variant constants, (N,) arrays: delta0 = I_S1 + m1 r_S1^2 + m2 l^2 + J_d and
    delta1 = m3 l^2 [kg m^2], half_l2 = 0.5 l^2 [m^2], k [N/m], m3 [kg].

    ``inertia`` and ``residual`` are the vectorised callables VelocityControllerBank takes.
    """

    delta0: np.ndarray
    delta1: np.ndarray
    half_l2: np.ndarray
    k: np.ndarray
    m3: np.ndarray

    @classmethod
    def from_arrays(cls, crank_length: Any, crank_mass: Any, r_S1: Any, I_S1: Any,
                    block_mass: Any, yoke_mass: Any, k: Any, n: Optional[int] = None,
                    drive_inertia: Any = 0.0) -> "YokeModel":
        """From the parameters, each a float (all variants) or (N,): l [m], m1 [kg], r_S1 [m],
        I_S1 [kg m^2], m2 [kg], m3 [kg], k [N/m] (0 for the unbalanced mechanism), and the
        drive's inertia on the crank J_d [kg m^2] (rotor times gear ratio squared)."""
        args = dict(crank_length=crank_length, crank_mass=crank_mass, r_S1=r_S1, I_S1=I_S1,
                    block_mass=block_mass, yoke_mass=yoke_mass, k=k, drive_inertia=drive_inertia)
        n = count_variants(n, args)
        cols = {name: per_variant(name, v, n, lambda label, x: float(x)) for name, v in args.items()}
        rows = [dict(zip(cols, vals)) for vals in zip(*cols.values())]
        # per variant in Python floats, in analytic's order: l**2 is pow(l, 2)
        return cls(
            delta0=np.array([p["I_S1"] + p["crank_mass"] * p["r_S1"] ** 2
                             + p["block_mass"] * p["crank_length"] ** 2 + p["drive_inertia"] for p in rows]),
            delta1=np.array([p["yoke_mass"] * p["crank_length"] ** 2 for p in rows]),
            half_l2=np.array([0.5 * p["crank_length"] ** 2 for p in rows]),
            k=np.array([p["k"] for p in rows]), m3=np.array([p["yoke_mass"] for p in rows]))

    @classmethod
    def from_params(cls, params: Sequence[Any]) -> "YokeModel":
        """From N parameter sets with the attributes of scotch_yoke_sim.model.params.Params
        (crank_length, crank_mass, r_S1, I_S1, block_mass, yoke_mass, k_active, and drive_inertia
        if it has one)."""
        l, m1, r_S1, I_S1, m2, m3, k = ([getattr(p, a) for p in params] for a in (
            "crank_length", "crank_mass", "r_S1", "I_S1", "block_mass", "yoke_mass", "k_active"))
        return cls.from_arrays(l, m1, r_S1, I_S1, m2, m3, k, n=len(params),
                               drive_inertia=[getattr(p, "drive_inertia", 0.0) for p in params])

    @property
    def n(self) -> int:
        return len(self.delta0)

    def inertia(self, phi: np.ndarray) -> np.ndarray:
        """Delta(phi) (N,) [kg m^2] at the crank angles phi (N,) [rad]."""
        return self.delta0 + self.delta1 * _square(np.cos(phi))

    def residual(self, phi: np.ndarray, dphi: np.ndarray) -> np.ndarray:
        """r(phi, phi') (N,) [N m] at phi (N,) [rad], phi' (N,) [rad/s]."""
        return self.half_l2 * np.sin(2 * phi) * (self.k - self.m3 * _square(dphi))
