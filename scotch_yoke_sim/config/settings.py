"""The settings of a run, a closed loop and the constant-speed cases: plain values, free of MuJoCo.

The scenario loader (config.scenario) validates them; the simulation (sim.loop, runner) takes
them as they are. Units SI.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import Error

DEFAULT_RECORD_RATE_HZ = 200.0
"""Recorders' default sample rate [Hz]: 40 samples a crank turn at the design speed (5 rev/s),
20 per period of the sin(2 phi) torque (peaks within 1.2 %). A 20 s closed-loop run takes
about 4.5 MB (MCAP + RRD); every step (10 kHz) would take about 200 MB."""


class RunConfigError(Error, ValueError):
    """A run setting is out of range."""


def record_every(rate_hz: float, dt: float) -> int:
    """Physics steps between recorded samples; the rate must divide the physics rate 1/dt."""
    ratio = 1.0 / (rate_hz * dt)
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * ratio:
        raise RunConfigError(f"record_rate_hz = {rate_hz!r} is not allowed: must divide the physics rate "
                             f"{1 / dt:g} Hz into a whole number of steps (e.g. {1 / (dt * max(1, n)):g} Hz)")
    return int(n)


REFERENCES = ("constant", "smooth-start", "duty")
PLANTS = ("mujoco", "ideal")


@dataclass(frozen=True)
class ControllerSettings:
    """The controller's settings; see controllers.velocity for their meaning (SI units)."""

    mode: str = "torque-observer"
    T_P: float = 0.1
    T_R: float = 0.1
    rate_hz: float = 1000.0
    compensate_residual: bool = False
    encoder_counts: int | None = None
    noise_std: float = 0.0
    torque_limit: float | None = None
    seed: int = 0


@dataclass(frozen=True)
class LoopSettings:
    """The closed-loop run: its length, disturbance and reference.

    Attributes:
        duration: simulated time [s].
        friction_start: time the bearing friction switches on [s] (the paper's disturbance
            at t = 4 s); None: never.
        reference: "constant" (phi_R = w t from phi' = w), "smooth-start" (from rest) or "duty"
            (the speed of `duty`'s points, from its first speed).
        ramp_time: speed ramp of the smooth start [s].
        record_rate_hz: recorders' sample rate [Hz]; None: every physics step.
        plant: "mujoco", or "ideal" for the paper's unit-inertia double integrator
            phi'' = u + d (no MuJoCo), with d the friction torque the balanced MuJoCo plant
            would have, as a number (eq. 21).
        duty: the duty cycle's (t [s], w [rad/s]) points (config.duty) of reference "duty", else ().
    """

    duration: float = 20.0
    friction_start: float | None = 4.0
    reference: str = "constant"
    ramp_time: float = 2.0
    record_rate_hz: float | None = DEFAULT_RECORD_RATE_HZ
    plant: str = "mujoco"
    duty: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True)
class Case:
    """One constant-speed run: springs on or off, bearing friction on or off."""

    name: str
    springs: bool
    friction: bool


CASES: tuple[Case, ...] = (
    Case("unbalanced", springs=False, friction=False),
    Case("unbalanced_friction", springs=False, friction=True),
    Case("balanced", springs=True, friction=False),
    Case("balanced_friction", springs=True, friction=True),
)
