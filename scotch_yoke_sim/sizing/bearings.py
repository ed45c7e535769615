"""A rolling bearing's basic rating life (ISO 281) from the equivalent load it carries.

L10 = (C / P)^p million revolutions, C the bearing's dynamic load rating [N], P its equivalent
load [N] (for the purely radial loads of joints O and A, P = the revolution-weighted p-mean of the
reaction's magnitude, metrics.drive: ((1/2 pi) int |F(phi)|^p dphi)^(1/p) at constant speed) and
p = 3 for a ball, 10/3 for a roller bearing; in hours at n revolutions per hour, L10 10^6 / n.
Ninety per cent of a large group of such bearings reach it (ISO 281's basic rating life, without
its reliability and lubrication factors a_1, a_ISO).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import Error
from ..metrics.drive import BEARING_EXPONENTS as EXPONENTS  # ISO 281's p by type: 3 ball, 10/3 roller

FIELDS = {
    "name": "its name in tables and reports",
    "type": f"{' or '.join(EXPONENTS)} (the life exponent p = 3 or 10/3)",
    "dynamic_load_rating": "C, the basic dynamic load rating [N]",
}


class BearingError(Error, ValueError):
    """A bearing's field that is not allowed (the message names it and what is allowed)."""


@dataclass(frozen=True)
class Bearing:
    """A rolling bearing: name, type ("ball" or "roller") and dynamic load rating C [N]."""

    name: str
    type: str
    dynamic_load_rating: float

    def __post_init__(self) -> None:
        if self.type not in EXPONENTS:
            raise BearingError(f"type = {self.type!r} is not allowed: must be {' or '.join(map(repr, EXPONENTS))}")
        c = self.dynamic_load_rating
        if isinstance(c, bool) or not isinstance(c, (int, float)) or not math.isfinite(c) or c <= 0.0:
            raise BearingError(f"dynamic_load_rating = {c!r} is not allowed: must be a finite number > 0 [N]")

    @property
    def exponent(self) -> float:
        """ISO 281's life exponent p [-]."""
        return EXPONENTS[self.type]

    def life_revolutions(self, load: float) -> float:
        """L10 [revolutions] under equivalent load P [N]: (C / P)^p 10^6 (inf for P = 0)."""
        if load <= 0.0:
            return math.inf
        return (self.dynamic_load_rating / load) ** self.exponent * 1e6

    def life_hours(self, load: float, revolutions_per_hour: float) -> float:
        """L10 [h] under equivalent load P [N] at `revolutions_per_hour` [1/h]."""
        return self.life_revolutions(load) / revolutions_per_hour


def life_ratio(load_a: float, load_b: float, kind: str) -> float:
    """L10(load_a) / L10(load_b) for one bearing: (P_b / P_a)^p (the rating C cancels)."""
    return (load_b / load_a) ** EXPONENTS[kind]


__all__ = ["Bearing", "BearingError", "EXPONENTS", "FIELDS", "life_ratio"]
