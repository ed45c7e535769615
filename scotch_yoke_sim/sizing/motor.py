"""A motor for the crank, and its verdict on what a run asks of it.

The motor drives the crank through a gear of ratio N (motor turns per crank turn, 1: direct
drive) and efficiency eta. Of a crank torque tau [N m] at crank speed w [rad/s] the motor sees
tau_m = tau / (N eta) at N w: the gear's loss is counted against the motor both ways (motoring
and braking), which is exact when it motors and an upper bound when it brakes. Its rotor's
inertia J_r acts on the crank as J_d = J_r N^2 (Params.drive_inertia, MuJoCo's armature on
joint O), so a run with the motor's J_d already holds the torque that accelerates the rotor.

What decides the verdict (Verdict.reasons, each with the figure and the limit):
- "speed exceeded":   the crank's peak speed times N above the motor's maximum speed;
- "peak torque exceeded": the peak |tau_m| above the motor's peak torque;
- "thermal (RMS) exceeded": the RMS tau_m above the continuous torque the motor can hold at the
  duty's top speed: its rated torque up to its rated speed, rated torque x rated speed / speed
  above it (constant power, the field-weakening range);
and "fits" when none does. The copper loss is R I^2 with I = tau_m / k_t: on average
R (tau_m,rms / k_t)^2 [W] (R the winding's resistance as the torque constant's current sees it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import Error

FIELDS = {
    "name": "its name in tables and reports",
    "rated_torque": "continuous torque at the motor shaft [N m]",
    "peak_torque": "largest short-time torque at the motor shaft [N m]",
    "rated_speed": "speed up to which the rated torque holds [rad/s]",
    "max_speed": "largest speed [rad/s]",
    "rotor_inertia": "the rotor's moment of inertia [kg m^2]",
    "torque_constant": "k_t, torque per ampere [N m/A]",
    "winding_resistance": "R, the winding's resistance as the torque current sees it [ohm]",
    "gear_ratio": "N, motor turns per crank turn [-] (optional, 1: direct drive)",
    "gear_efficiency": "eta of the gear, in (0, 1] [-] (optional, 1)",
}
"""A [[motor]] entry's fields and what each means."""
OPTIONAL = {"gear_ratio": 1.0, "gear_efficiency": 1.0}


class MotorError(Error, ValueError):
    """A motor's field that is not allowed (the message names it and what is allowed)."""


@dataclass(frozen=True)
class Motor:
    """A motor and its gear (the module docstring; FIELDS gives each field's unit)."""

    name: str
    rated_torque: float
    peak_torque: float
    rated_speed: float
    max_speed: float
    rotor_inertia: float
    torque_constant: float
    winding_resistance: float
    gear_ratio: float = 1.0
    gear_efficiency: float = 1.0

    def __post_init__(self) -> None:
        for name in FIELDS:
            if name == "name":
                continue
            v = getattr(self, name)
            lowest = 0.0 if name in ("rotor_inertia", "winding_resistance") else None
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or (v < 0.0 if lowest is not None else v <= 0.0):
                allowed = ">= 0" if lowest is not None else "> 0"
                raise MotorError(f"{name} = {v!r} is not allowed: must be a finite number {allowed} ({FIELDS[name]})")
        if self.gear_efficiency > 1.0:
            raise MotorError(f"gear_efficiency = {self.gear_efficiency!r} is not allowed: must be in (0, 1]")
        if self.peak_torque < self.rated_torque:
            raise MotorError(f"peak_torque = {self.peak_torque!r} is not allowed: must be >= rated_torque "
                             f"({self.rated_torque!r} N m)")
        if self.max_speed < self.rated_speed:
            raise MotorError(f"max_speed = {self.max_speed!r} is not allowed: must be >= rated_speed "
                             f"({self.rated_speed!r} rad/s)")

    @property
    def drive_inertia(self) -> float:
        """The rotor's inertia as the crank feels it, J_r N^2 [kg m^2] (Params.drive_inertia)."""
        return self.rotor_inertia * self.gear_ratio * self.gear_ratio

    def motor_torque(self, crank_torque: float) -> float:
        """|tau_m| [N m] at the motor shaft for a crank torque [N m]: |tau| / (N eta)."""
        return abs(crank_torque) / (self.gear_ratio * self.gear_efficiency)

    def motor_speed(self, crank_speed: float) -> float:
        """The motor's speed [rad/s] at a crank speed [rad/s]: N |w|."""
        return abs(crank_speed) * self.gear_ratio

    def continuous_torque(self, motor_speed: float) -> float:
        """The torque the motor holds continuously at `motor_speed` [rad/s]: rated torque up to the
        rated speed, then rated power / speed [N m]."""
        if motor_speed <= self.rated_speed:
            return self.rated_torque
        return self.rated_torque * self.rated_speed / motor_speed

    def copper_loss(self, motor_torque_rms: float) -> float:
        """Mean copper loss R (tau_m,rms / k_t)^2 [W] for an RMS motor torque [N m]."""
        current = motor_torque_rms / self.torque_constant
        return self.winding_resistance * current * current


@dataclass(frozen=True)
class Load:
    """What a run (or a duty) asks of the crank: RMS and peak input torque [N m], peak crank speed
    [rad/s], and the mean mechanical power [W]."""

    torque_rms: float
    torque_peak: float
    speed_peak: float
    power_mean: float = math.nan


@dataclass(frozen=True)
class Verdict:
    """A motor's verdict on a load: `reasons` (empty when it fits), its shaft figures [N m, rad/s],
    the continuous limit it was held to [N m] and the copper loss [W]."""

    motor: str
    reasons: tuple[str, ...]
    torque_rms: float
    torque_peak: float
    speed_peak: float
    continuous_limit: float
    copper_loss: float

    @property
    def fits(self) -> bool:
        return not self.reasons

    @property
    def text(self) -> str:
        """"fits", or the reasons joined by "; "."""
        return "fits" if self.fits else "; ".join(self.reasons)


def verdict(motor: Motor, load: Load) -> Verdict:
    """Whether `motor` drives `load` (the module docstring), and why not."""
    rms, peak = motor.motor_torque(load.torque_rms), motor.motor_torque(load.torque_peak)
    speed = motor.motor_speed(load.speed_peak)
    limit = motor.continuous_torque(speed)
    reasons = []
    if not all(math.isfinite(v) for v in (rms, peak, speed)):
        reasons.append("no figures: the run made none")
    if speed > motor.max_speed:
        reasons.append(f"speed exceeded: {speed:.4g} rad/s at the motor > max_speed {motor.max_speed:.4g} rad/s")
    if peak > motor.peak_torque:
        reasons.append(f"peak torque exceeded: {peak:.4g} N m > peak_torque {motor.peak_torque:.4g} N m")
    if rms > limit:
        reasons.append(f"thermal (RMS) exceeded: {rms:.4g} N m RMS > {limit:.4g} N m continuous at "
                       f"{speed:.4g} rad/s")
    return Verdict(motor.name, tuple(reasons), rms, peak, speed, limit, motor.copper_loss(rms))


def excess(motor: Motor, load: Load) -> float:
    """How far `load` lies beyond `motor`'s limits: the sum of the relative excesses of its speed,
    peak torque and RMS torque over max_speed, peak_torque and the continuous torque (0 when it
    fits; NaN without figures); a constraint's violation (studies.optimize_eval)."""
    v = verdict(motor, load)
    if not all(math.isfinite(x) for x in (v.torque_rms, v.torque_peak, v.speed_peak)):
        return math.nan
    return (max(v.speed_peak / motor.max_speed - 1.0, 0.0) + max(v.torque_peak / motor.peak_torque - 1.0, 0.0)
            + max(v.torque_rms / v.continuous_limit - 1.0, 0.0))


__all__ = ["FIELDS", "Load", "Motor", "MotorError", "OPTIONAL", "Verdict", "excess", "verdict"]
