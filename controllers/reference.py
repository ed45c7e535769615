"""Crank reference trajectories: (phi_R [rad], phi_R' [rad/s], phi_R'' [rad/s^2]) at t [s].

The paper's reference (after eq. 35) is phi_R = 10 pi t, phi_R' = 10 pi, phi_R'' = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from .design import ControllerConfigError, check_positive

__all__ = ["Reference", "ConstantSpeed", "SmoothStart"]


class Reference(Protocol):
    """Anything callable as ref(t [s]) -> (phi_R [rad], phi_R' [rad/s], phi_R'' [rad/s^2])."""

    def __call__(self, t: float) -> tuple[float, float, float]: ...


def _finite(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ControllerConfigError(f"{name}={value!r}: must be a finite number") from None
    if not math.isfinite(v):
        raise ControllerConfigError(f"{name}={value!r}: must be a finite number")
    return v


@dataclass(frozen=True)
class ConstantSpeed:
    """phi_R = omega t + phi0; omega [rad/s], phi0 [rad]."""

    omega: float
    phi0: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "omega", _finite("omega", self.omega))
        object.__setattr__(self, "phi0", _finite("phi0", self.phi0))

    def __call__(self, t: float) -> tuple[float, float, float]:
        return self.omega * t + self.phi0, self.omega, 0.0


@dataclass(frozen=True)
class SmoothStart:
    """From rest at t <= 0 to omega [rad/s] at t >= ramp_time [s], then constant speed.

    Speed ramp: phi_R' = omega S(s), s = t / ramp_time, with the quintic smoothstep
    S = 10 s^3 - 15 s^4 + 6 s^5 (S', S'' vanish at both ends, so phi_R' is C2);
    phi_R is its exact integral: phi0 + omega ramp_time (5/2 s^4 - 3 s^5 + s^6).
    """

    omega: float
    ramp_time: float
    phi0: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "omega", _finite("omega", self.omega))
        object.__setattr__(self, "ramp_time", check_positive("ramp_time", self.ramp_time))
        object.__setattr__(self, "phi0", _finite("phi0", self.phi0))

    def __call__(self, t: float) -> tuple[float, float, float]:
        w, T = self.omega, self.ramp_time
        if t <= 0.0:
            return self.phi0, 0.0, 0.0
        if t >= T:
            return self.phi0 + w * (0.5 * T + (t - T)), w, 0.0
        s = t / T
        s2 = s * s
        phi = self.phi0 + w * T * s2 * s2 * (2.5 - 3.0 * s + s2)
        dphi = w * s2 * s * (10.0 - 15.0 * s + 6.0 * s2)
        ddphi = w / T * 30.0 * s2 * (1.0 - s) ** 2
        return phi, dphi, ddphi
