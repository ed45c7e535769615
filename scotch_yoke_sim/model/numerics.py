"""The integrator and constraint-solver settings of the MuJoCo model (no MuJoCo needed to hold them)."""

from __future__ import annotations

import math
from dataclasses import dataclass


class NumericsError(ValueError):
    """A numerical setting (timestep, constraint time constant) is out of range."""


@dataclass(frozen=True)
class Numerics:
    """Integrator and constraint-solver settings (see README, "Numerical settings").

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
        if not (math.isfinite(self.constraint_timeconst_steps) and self.constraint_timeconst_steps >= 2):
            raise NumericsError(f"constraint_timeconst_steps = {self.constraint_timeconst_steps!r} is not "
                                "allowed: must be a finite number >= 2 (MuJoCo's stability limit)")
        if not (0 < self.impedance < 1):
            raise NumericsError(f"impedance = {self.impedance!r} is not allowed: must be in (0, 1)")


__all__ = ["Numerics", "NumericsError"]
