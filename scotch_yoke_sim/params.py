"""The mechanism's parameters in one place (the paper's eq. 23 and example section).

`Params` holds what a designer chooses: link lengths and masses, the design speed, bearing
sizes and friction coefficients, and the balancing springs. Derived values (eq. 14's spring
stiffness, the crank's centre of mass and inertia when not given) are properties, computed,
never stored twice. Every field is checked before anything is simulated: a bad value raises
`ParameterError`, whose message names the field, the value and what is allowed.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any, Mapping


class ParameterError(ValueError):
    """A parameter is missing, unknown or out of its allowed range."""


@dataclass(frozen=True)
class Params:
    """Scotch yoke parameters, SI units. Defaults are the paper's example (eq. 23).

    Attributes:
        crank_length: l = l_OA, distance between joints O and A [m].
        crank_mass: m1, mass of link 1 [kg].
        crank_com: r_S1, distance from O to the crank's centre of mass [m]; None: l/2.
        crank_inertia: I_S1, crank inertia about its centre of mass [kg m^2]; None: m1 l^2 / 12.
        block_mass: m2, mass of the sliding block, link 2 [kg].
        yoke_mass: m3, mass of the yoke (output slider), link 3 [kg].
        design_speed: w, crank speed the springs are tuned for [rad/s].
        bearing_radius_O, bearing_radius_A: e01, e21, nominal bearing radii [m].
        friction_O, friction_A: mu01, mu21, bearing friction coefficients [-], in [0, 1).
        friction_slot, friction_rail: Coulomb coefficients at the prismatic joints [-], in
            [0, 1); 0 (off) in the paper's case.
        rail_guide_spacing: distance between the two rail bushings that carry the yoke's
            moment as a couple of normal forces (for rail friction only) [m].
        springs: True for the balanced mechanism, False for the unbalanced one.
        spring_stiffness: k, total stiffness of each spring pair [N/m]; None: eq. 14.
    """

    crank_length: float = 0.1
    crank_mass: float = 3.0
    crank_com: float | None = None
    crank_inertia: float | None = None
    block_mass: float = 0.5
    yoke_mass: float = 5.0
    design_speed: float = 10.0 * math.pi
    bearing_radius_O: float = 0.01
    bearing_radius_A: float = 0.01
    friction_O: float = 0.2
    friction_A: float = 0.2
    friction_slot: float = 0.0
    friction_rail: float = 0.0
    rail_guide_spacing: float = 0.3
    springs: bool = True
    spring_stiffness: float | None = None

    def __post_init__(self) -> None:
        _validate(self)

    # Derived values -------------------------------------------------------------------
    @property
    def r_S1(self) -> float:
        """Distance O to the crank's centre of mass S1 [m]."""
        return self.crank_length / 2 if self.crank_com is None else self.crank_com

    @property
    def I_S1(self) -> float:
        """Crank inertia about its centre of mass [kg m^2] (uniform rod: m1 l^2 / 12)."""
        if self.crank_inertia is not None:
            return self.crank_inertia
        return self.crank_mass * self.crank_length**2 / 12

    @property
    def x_max(self) -> float:
        """Largest spring compression [m]: the springs ride on the yoke, so x_max = l_OA."""
        return self.crank_length

    @property
    def k(self) -> float:
        """Stiffness of each spring pair [N/m]: eq. 14, k = m3 l^2 w^2 / x_max^2, unless given."""
        if self.spring_stiffness is not None:
            return self.spring_stiffness
        return self.yoke_mass * self.crank_length**2 * self.design_speed**2 / self.x_max**2

    @property
    def k_active(self) -> float:
        """Spring stiffness acting in the model [N/m]: k when balanced, 0 when unbalanced."""
        return self.k if self.springs else 0.0

    # Construction ---------------------------------------------------------------------
    def replace(self, **changes: Any) -> "Params":
        """A copy with some fields changed (validated again)."""
        return from_mapping({**asdict(self), **changes})

    def resolved(self) -> dict[str, Any]:
        """All fields plus the derived values, for run folders and reports."""
        return {
            **asdict(self),
            "derived": {"r_S1": self.r_S1, "I_S1": self.I_S1, "x_max": self.x_max, "k": self.k},
        }


_FIELD_NAMES = tuple(f.name for f in fields(Params))


def from_mapping(values: Mapping[str, Any], source: str = "parameters") -> Params:
    """Params from a mapping (e.g. a scenario's [params] table); unknown keys are refused.

    `source` names where the values came from (a file and table) for error messages.
    """
    unknown = sorted(set(values) - set(_FIELD_NAMES))
    if unknown:
        raise ParameterError(
            f"{source}: unknown parameter(s) {', '.join(unknown)}; allowed: {', '.join(_FIELD_NAMES)}"
        )
    try:
        return Params(**dict(values))
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc}") from None


def _check(name: str, value: Any, allowed: str, ok: bool) -> None:
    if not ok:
        raise ParameterError(f"{name} = {value!r} is not allowed: must be {allowed}")


def _number(name: str, value: Any) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    _check(name, value, "a finite number", ok)
    return float(value)


def _validate(p: Params) -> None:
    positive = ("crank_length", "crank_mass", "block_mass", "yoke_mass", "design_speed",
                "rail_guide_spacing")
    non_negative = ("bearing_radius_O", "bearing_radius_A")
    coefficients = ("friction_O", "friction_A", "friction_slot", "friction_rail")
    for name in positive:
        _check(name, getattr(p, name), "a finite number > 0", _number(name, getattr(p, name)) > 0)
    for name in non_negative:
        v = _number(name, getattr(p, name))
        _check(name, v, "a finite number >= 0", v >= 0)
    for name in coefficients:
        v = _number(name, getattr(p, name))
        _check(name, v, "a friction coefficient in [0, 1)", 0 <= v < 1)
    if p.crank_com is not None:
        v = _number("crank_com", p.crank_com)
        _check("crank_com", v, f"in [0, crank_length = {p.crank_length}] or omitted",
               0 <= v <= p.crank_length)
    if p.crank_inertia is not None:
        v = _number("crank_inertia", p.crank_inertia)
        _check("crank_inertia", v, "a finite number > 0 or omitted", v > 0)
    if p.spring_stiffness is not None:
        v = _number("spring_stiffness", p.spring_stiffness)
        _check("spring_stiffness", v, "a finite number >= 0 or omitted (eq. 14)", v >= 0)
    _check("springs", p.springs, "true or false", isinstance(p.springs, bool))
