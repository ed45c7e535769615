"""Crank reference trajectories: (phi_R [rad], phi_R' [rad/s], phi_R'' [rad/s^2]) at t [s].

The paper's reference (after eq. 35) is phi_R = 10 pi t, phi_R' = 10 pi, phi_R'' = 0.
SpeedProfile follows a duty cycle's holds, ramps and steps. SpeedReferences gives N of them at
once as (N,) arrays (for VelocityControllerBank), each row equal bit for bit to the
ConstantSpeed, SmoothStart or SpeedProfile it stands for (same formulas).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional, Protocol, Sequence

import numpy as np

from .design import ControllerConfigError, check_positive
from .variants import Choice, count_variants, per_variant

__all__ = ["Reference", "ConstantSpeed", "SmoothStart", "SpeedProfile", "SpeedReferences"]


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
            return _cruise(w, T, self.phi0, t), w, 0.0
        return _ramp(w, T, self.phi0, t / T, _square)


class SpeedProfile:
    """A crank speed of holds, linear ramps and steps: speeds [rad/s] at times [s], rising from 0
    (two points at one time: a step of the speed). Between two points the speed is linear in t,
    before the first the first speed, after the last the last; phi_R [rad] is its exact integral
    from phi0 (a ramp a -> b over T adds T (a + b) / 2), phi_R'' [rad/s^2] a ramp's slope (0 on
    holds, at a step and outside the points). `speed`, `angle`, `acceleration` take floats or
    arrays of t; a call ref(t) gives all three as floats (config.duty.Duty is its cycle)."""

    def __init__(self, times: Sequence[float], speeds: Sequence[float], phi0: float = 0.0) -> None:
        T = np.array([_finite(f"times[{i}]", v) for i, v in enumerate(times)])
        w = np.array([_finite(f"speeds[{i}]", v) for i, v in enumerate(speeds)])
        if len(T) != len(w) or len(T) < 2:
            raise ControllerConfigError(f"times ({len(T)}) and speeds ({len(w)}): must be as many, at least 2")
        dT = np.diff(T)
        if T[0] != 0.0 or (dT < 0).any() or ((dT[1:] == 0) & (dT[:-1] == 0)).any() or dT[0] == 0:
            raise ControllerConfigError(f"times = {list(times)!r}: must rise from 0, two points at one time at most "
                                        "(a step), the first segment longer than 0")
        self.times, self.speeds, self.phi0 = tuple(T.tolist()), tuple(w.tolist()), _finite("phi0", phi0)
        self._T, self._w = _frozen(T), _frozen(w)
        self._slopes = _frozen(np.append(np.divide(np.diff(w), dT, out=np.zeros_like(dT), where=dT > 0), 0.0))
        self._at_points = _frozen(self.phi0 + np.concatenate([[0.0], np.cumsum(dT * (w[:-1] + w[1:]) / 2)]))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, SpeedProfile) and (self.times, self.speeds, self.phi0) == (
            other.times, other.speeds, other.phi0)

    def __hash__(self) -> int:
        return hash((self.times, self.speeds, self.phi0))

    def __repr__(self) -> str:
        return f"SpeedProfile(times={self.times!r}, speeds={self.speeds!r}, phi0={self.phi0!r})"

    def _segment(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For each t: the index of the point that starts its segment, the segment's slope
        [rad/s^2] (0 before the first point) and the time since that point [s]."""
        t_arr = np.asarray(t, dtype=float)
        i = np.clip(np.searchsorted(self._T, t_arr, side="right") - 1, 0, len(self._T) - 1)
        return i, np.where(t_arr < 0.0, 0.0, self._slopes[i]), t_arr - self._T[i]

    def speed(self, t: Any) -> Any:
        """phi_R'(t) [rad/s]."""
        i, slope, dt = self._segment(t)
        return _plain(self._w[i] + slope * dt)

    def acceleration(self, t: Any) -> Any:
        """phi_R''(t) [rad/s^2] (at a corner, the slope of the segment that starts there)."""
        return _plain(self._segment(t)[1])

    def angle(self, t: Any) -> Any:
        """phi_R(t) [rad], the exact integral of the speed from phi0 at t = 0."""
        i, slope, dt = self._segment(t)
        return _plain(self._at_points[i] + dt * (self._w[i] + 0.5 * slope * dt))

    def __call__(self, t: float) -> tuple[float, float, float]:
        i, slope, dt = self._segment(t)
        w = self._w[i] + slope * dt
        return (float(self._at_points[i] + dt * (self._w[i] + 0.5 * slope * dt)), float(w), float(slope))


def _plain(a: np.ndarray) -> Any:
    return float(a) if a.ndim == 0 else a


def _cruise(w: Any, T: Any, phi0: Any, t: float) -> Any:
    """phi_R after the ramp (t >= T) [rad]: half the ramp at speed w, then speed w."""
    return phi0 + w * (0.5 * T + (t - T))


def _ramp(w: Any, T: Any, phi0: Any, s: Any, square: Any) -> tuple[Any, Any, Any]:
    """(phi_R, phi_R', phi_R'') during the ramp, s = t / T in (0, 1); floats or arrays.
    square(x) = x * x, for floats and arrays alike (one IEEE multiply: the same on every machine,
    where pow() is not: numpy's SIMD pow on AVX-512 differs from C's in the last bit)."""
    s2 = s * s
    phi = phi0 + w * T * s2 * s2 * (2.5 - 3.0 * s + s2)
    dphi = w * s2 * s * (10.0 - 15.0 * s + 6.0 * s2)
    ddphi = w / T * 30.0 * s2 * square(1.0 - s)
    return phi, dphi, ddphi


def _square(x: float) -> float:
    return x * x


def _square_array(x: np.ndarray) -> np.ndarray:
    return x * x


def _check_ramp(label: str, value: Any) -> float:
    v = _finite(label, value)
    if v < 0.0:
        raise ControllerConfigError(f"{label}={value!r}: must be a finite number >= 0 "
                                    "(0: constant speed)")
    return v


class SpeedReferences:
    """N crank references at once; ``ref(t)`` returns (phi_R, phi_R', phi_R'') as (N,) arrays.

    omega [rad/s], ramp_time [s] and phi0 [rad]: one value for all or one per variant.  A row
    with ramp_time = 0 is ConstantSpeed(omega, phi0); with ramp_time > 0 it is
    SmoothStart(omega, ramp_time, phi0), bit for bit.  n: number of variants (None: from the
    sequences).  The returned arrays are read-only.
    """

    def __init__(self, omega: Any, ramp_time: Any = 0.0, phi0: Any = 0.0,
                 n: Optional[int] = None) -> None:
        n = count_variants(n, dict(omega=omega, ramp_time=ramp_time, phi0=phi0))
        self.n = n
        self.omega = _frozen(per_variant("omega", omega, n, _finite))
        self.ramp_time = _frozen(per_variant("ramp_time", ramp_time, n, _check_ramp))
        self.phi0 = _frozen(per_variant("phi0", phi0, n, _finite))
        self._constant = Choice(self.ramp_time == 0.0)
        self._T = _frozen(np.where(self.ramp_time > 0.0, self.ramp_time, 1.0))  # no 0 / 0
        self._zeros = _frozen(np.zeros(n))

    @classmethod
    def of(cls, refs: Sequence[Any]) -> "SpeedReferences | ProfileReferences":
        """The N references of a list of ConstantSpeed and SmoothStart, or of one SpeedProfile
        shared by all (ProfileReferences)."""
        if refs and all(isinstance(r, SpeedProfile) for r in refs):
            if any(r != refs[0] for r in refs):
                raise ControllerConfigError("refs: the variants' SpeedProfiles must be one and the same")
            return ProfileReferences(refs[0], len(refs))
        for k, r in enumerate(refs):
            if not isinstance(r, (ConstantSpeed, SmoothStart)):
                raise ControllerConfigError(
                    f"refs[{k}]={r!r}: must be a ConstantSpeed or a SmoothStart")
        return cls([r.omega for r in refs], [getattr(r, "ramp_time", 0.0) for r in refs],
                   [r.phi0 for r in refs], n=len(refs))

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        w, p0, zero = self.omega, self.phi0, self._zeros
        constant = (w * t + p0, w, zero)  # ConstantSpeed
        if self._constant.all:
            return constant
        if t <= 0.0:
            smooth = (p0, zero, zero)
        else:
            T = self._T
            after = t >= T
            ramp = _ramp(w, T, p0, t / T, _square_array)
            smooth = (np.where(after, _cruise(w, T, p0, t), ramp[0]),
                      np.where(after, w, ramp[1]), np.where(after, zero, ramp[2]))
        return tuple(self._constant(c, s) for c, s in zip(constant, smooth))  # type: ignore


class ProfileReferences:
    """One SpeedProfile for N variants: ``ref(t)`` returns its (phi_R, phi_R', phi_R'') as (N,)
    read-only arrays, each entry the float the SpeedProfile gives (bit for bit)."""

    def __init__(self, profile: SpeedProfile, n: int) -> None:
        self.profile, self.n = profile, int(n)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return tuple(_frozen(np.full(self.n, v)) for v in self.profile(t))  # type: ignore


def _frozen(values: Any) -> np.ndarray:
    a = np.array(values, dtype=float)
    a.setflags(write=False)
    return a
