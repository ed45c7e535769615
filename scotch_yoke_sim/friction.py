"""Load-dependent bearing friction (eq. 20-21, Wilson and Sadler) from measured reactions.

At a revolute joint the friction torque is M = e mu cos(theta) |F| sgn(relative speed),
theta = atan(mu), with |F| the joint's in-plane reaction. MuJoCo's `frictionloss` is a
constant dry-friction level, so the run loop sets it every step from the reactions measured
in the step before (`levels`): the torque then follows the load over the cycle, and the
solver's dry-friction constraint makes it oppose the motion without chattering at speed.

Optional Coulomb friction at the prismatic joints, mu |N| (off in the paper's case):
- slot: N is the block's load on the yoke across the slot, |(F23_y, F23_z)|;
- rail: N is the yoke's load across the rail plus the rail moment carried by the two
  bushings, spaced b apart, as a couple of normal forces: |(F03_x, F03_z)| + 2 |M03| / b.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .analytic import friction_torque_factor
from .params import Params


@dataclass(frozen=True)
class FrictionLevels:
    """Friction magnitudes for one step: bearing torques [N m], prismatic forces [N]."""

    O: float
    A: float
    slot: float
    rail: float


class Friction:
    """Turns measured reactions into friction levels for one mechanism's parameters."""

    def __init__(self, params: Params) -> None:
        self.params = params
        self._c_O = params.bearing_radius_O * friction_torque_factor(params.friction_O)
        self._c_A = params.bearing_radius_A * friction_torque_factor(params.friction_A)

    def levels(self, F01: float, F21: float, N_slot: float, N_rail: float, M03: float) -> FrictionLevels:
        """Friction levels from one sample of the loads (Plant.reaction_magnitudes): in-plane
        |F01|, |F21| [N], the slot's normal force [N], the rail's load [N] and |M03| [N m]."""
        p = self.params
        return FrictionLevels(
            O=self._c_O * F01,
            A=self._c_A * F21,
            slot=p.friction_slot * N_slot,
            rail=p.friction_rail * (N_rail + 2 * M03 / p.rail_guide_spacing),
        )


def signed(level: float, relative_speed: float) -> float:
    """Friction torque or force opposing a relative speed: -level sgn(speed) (eq. 20)."""
    return -math.copysign(level, relative_speed) if relative_speed != 0 else 0.0
