"""The integrator and constraint-solver settings of the MuJoCo model (no MuJoCo needed to hold them)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import Error


class NumericsError(Error, ValueError):
    """A numerical setting (timestep, constraint time constant) is out of range."""


TIMECONST_STEPS_RANGE = (2.0, 1000.0)
"""constraint_timeconst_steps: MuJoCo's solref time constant of the equalities, in timesteps. The
floor is MuJoCo's stability limit (2 steps). A violation decays with that time constant, so an
equality lags a target accelerating at a by about a tc^2: at the paper's speed (l w^2 = 99 m/s^2)
and the default timestep 1e-4 s, 1000 steps (0.1 s, half a revolution) lag by metres, i.e. the
loop no longer closes within a cycle and its reactions mean nothing; 200 steps (tests: "a very
soft loop closure") is already far from the ideal joint."""


@dataclass(frozen=True)
class Numerics:
    """Integrator and constraint-solver settings (see docs/performance.md, "Numerical settings").

    Attributes:
        timestep: physics timestep [s].
        constraint_timeconst_steps: solref time constant of the loop-closing and drive
            equalities, in timesteps; MuJoCo needs >= 2 for stability.
        impedance: solimp dmin = dmax of the equalities, in (0, 1); close to 1 makes the
            constraint nearly hard, so its force is the ideal joint reaction.
    """

    timestep: float = 1e-4
    constraint_timeconst_steps: float = 2.0
    impedance: float = 0.9999

    def __post_init__(self) -> None:
        if not (isinstance(self.timestep, (int, float)) and math.isfinite(self.timestep)
                and 0 < self.timestep <= 1e-2):
            raise NumericsError(f"timestep = {self.timestep!r} is not allowed: must be in (0, 0.01] s")
        lo, hi = TIMECONST_STEPS_RANGE
        if not (math.isfinite(self.constraint_timeconst_steps) and lo <= self.constraint_timeconst_steps <= hi):
            raise NumericsError(f"constraint_timeconst_steps = {self.constraint_timeconst_steps!r} is not allowed: "
                                f"must be a finite number in [{lo:g}, {hi:g}] (timesteps; {lo:g}: MuJoCo's stability "
                                "limit; above the upper end the loop-closing equality is too soft to be a joint)")
        if not (0 < self.impedance < 1):
            raise NumericsError(f"impedance = {self.impedance!r} is not allowed: must be in (0, 1)")


__all__ = ["Numerics", "NumericsError", "TIMECONST_STEPS_RANGE"]
