"""The mechanism's parameters in one place (the paper's eq. 23 and example section).

`Params` holds what a designer chooses: link lengths and masses, the design speed, bearing
sizes and friction coefficients, and the balancing springs. Derived values (eq. 14's spring
stiffness, the crank's centre of mass and inertia when not given) are properties, computed,
never stored twice. Every field is checked before anything is simulated: a bad value raises
`ParameterError`, whose message names the field, the value and what is allowed. Besides their
sign, values have physical bounds (the *_RANGE constants below, SI units) so that an absurd
value (a mass of 1e-30 kg, a crank of 1 nm) is refused with a clear message before MuJoCo.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any, Mapping

from ..errors import Error, did_you_mean
from .trace import SPRING_NAMES


class ParameterError(Error, ValueError):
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
        friction_model: the friction model's name (model.friction's registry; "wilson-sadler":
            eq. 20-21 at the bearings, Coulomb at slot and rail).
        springs: True for the balanced mechanism, False for the unbalanced one.
        spring_stiffness: k, total stiffness of each spring pair [N/m]; None: eq. 14.
        spring_factor_upper_left, spring_factor_upper_right, spring_factor_lower_left, spring_factor_lower_right:
            each spring's stiffness as a multiple of its nominal k/2 [-], in [0, 10]; 1 (the default) is a perfect spring, 0 a missing one. A left/right
            mismatch gives the yoke a moment that the rail carries (analytic.rail_moment).
        drive_inertia: J_d, the drive's inertia on the crank [kg m^2]: the motor rotor's (and
            gearbox's) inertia times the gear ratio squared; MuJoCo's armature on joint O, and part
            of Delta(phi) for the controller and the closed forms; 0 (the default): the paper's.
        seat_gap_upper, seat_gap_lower: delta, a pair's seat gap [m], |delta| <= crank_length:
            the pair engages when the yoke has moved delta past s = 0 towards it (free length =
            length at s = 0 minus delta). Positive: a dead zone around s = 0 where no spring acts;
            negative: an overlap, both pairs preloaded near s = 0; 0 (the default): the paper's.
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
    friction_model: str = "wilson-sadler"
    springs: bool = True
    spring_stiffness: float | None = None
    spring_factor_upper_left: float = 1.0
    spring_factor_upper_right: float = 1.0
    spring_factor_lower_left: float = 1.0
    spring_factor_lower_right: float = 1.0
    seat_gap_upper: float = 0.0
    seat_gap_lower: float = 0.0
    drive_inertia: float = 0.0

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

    @property
    def spring_factors(self) -> tuple[float, ...]:
        """Each spring's stiffness factor [-], in SPRING_NAMES order (upper/lower, left/right)."""
        return tuple(float(getattr(self, f"spring_factor_{n}")) for n in SPRING_NAMES)

    @property
    def spring_stiffnesses(self) -> tuple[float, ...]:
        """Each spring's stiffness acting in the model [N/m], SPRING_NAMES order: factor k_active / 2
        (two springs per pair, eq. 14's k per pair)."""
        return tuple(f * self.k_active / 2 for f in self.spring_factors)

    @property
    def spring_gaps(self) -> tuple[float, ...]:
        """Each spring's seat gap delta [m], SPRING_NAMES order (its pair's)."""
        return tuple(float(self.seat_gap_upper if n.startswith("upper") else self.seat_gap_lower)
                     for n in SPRING_NAMES)

    @property
    def perfect_springs(self) -> bool:
        """True when every spring has its nominal stiffness and no pair has a seat gap."""
        return all(f == 1.0 for f in self.spring_factors) and self.seat_gap_upper == self.seat_gap_lower == 0.0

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


FIELD_NAMES = tuple(f.name for f in fields(Params))


def from_mapping(values: Mapping[str, Any], source: str = "parameters") -> Params:
    """Params from a mapping (e.g. a scenario's [params] table); unknown keys are refused.

    `source` names where the values came from (a file and table) for error messages.
    """
    unknown = sorted(set(values) - set(FIELD_NAMES))
    if unknown:
        raise ParameterError(
            f"{source}: unknown parameter(s) {', '.join(unknown)}"
            f"{''.join(did_you_mean(u, FIELD_NAMES) for u in unknown)}; allowed: {', '.join(FIELD_NAMES)}"
        )
    try:
        return Params(**dict(values))
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc}") from None


def _check(name: str, value: Any, allowed: str, ok: bool) -> None:
    if not ok:
        raise ParameterError(f"{name} = {value!r} is not allowed: must be {allowed}")


def finite(value: Any) -> bool:
    """True for an int or float (not bool) that is a finite number, also as a float."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:  # an int beyond float's range
        return False


def _number(name: str, value: Any) -> float:
    _check(name, value, "a finite number", finite(value))
    return float(value)


LENGTH_RANGE_M = (1e-6, 1e6)
"""Lengths: crank_length, rail_guide_spacing, and the upper end of the bearing radii [m]."""
MASS_RANGE_KG = (1e-6, 1e6)
"""Masses of crank, block and yoke [kg]."""
INERTIA_RANGE_KG_M2 = (1e-12, 1e12)
"""crank_inertia [kg m^2] when given."""
DESIGN_SPEED_RANGE_RAD_S = (1e-3, 500.0)
"""design_speed [rad/s]: up to half the run loop's divergence threshold (1000 rad/s)."""
STIFFNESS_MAX_N_M = 1e9
"""spring_stiffness [N/m] when given."""
SPRING_FACTOR_RANGE = (0.0, 10.0)
"""spring_factor_* [-]: 0 is a missing spring; 10 times nominal is beyond any tolerance."""


def _in(name: str, value: Any, bounds: tuple[float, float], unit: str) -> None:
    lo, hi = bounds
    v = _number(name, value)
    _check(name, value, f"a finite number > 0 within [{lo:g}, {hi:g}] {unit}", lo <= v <= hi)


def _validate(p: Params) -> None:
    for name in ("crank_length", "rail_guide_spacing"):
        _in(name, getattr(p, name), LENGTH_RANGE_M, "m")
    for name in ("crank_mass", "block_mass", "yoke_mass"):
        _in(name, getattr(p, name), MASS_RANGE_KG, "kg")
    _in("design_speed", p.design_speed, DESIGN_SPEED_RANGE_RAD_S, "rad/s")
    coefficients = ("friction_O", "friction_A", "friction_slot", "friction_rail")
    for name in ("bearing_radius_O", "bearing_radius_A"):
        v = _number(name, getattr(p, name))
        _check(name, v, f"a finite number >= 0, at most {LENGTH_RANGE_M[1]:g} m", 0 <= v <= LENGTH_RANGE_M[1])
    for name in coefficients:
        v = _number(name, getattr(p, name))
        _check(name, v, "a friction coefficient in [0, 1)", 0 <= v < 1)
    if p.crank_com is not None:
        v = _number("crank_com", p.crank_com)
        _check("crank_com", v, f"in [0, crank_length = {p.crank_length}] or omitted",
               0 <= v <= p.crank_length)
    if p.crank_inertia is not None:
        lo, hi = INERTIA_RANGE_KG_M2
        v = _number("crank_inertia", p.crank_inertia)
        _check("crank_inertia", v, f"a finite number > 0 within [{lo:g}, {hi:g}] kg m^2, or omitted", lo <= v <= hi)
    v = _number("drive_inertia", p.drive_inertia)
    _check("drive_inertia", v, f"a finite number >= 0, at most {INERTIA_RANGE_KG_M2[1]:g} kg m^2 (0: no drive inertia)",
           0 <= v <= INERTIA_RANGE_KG_M2[1])
    if p.spring_stiffness is not None:
        v = _number("spring_stiffness", p.spring_stiffness)
        _check("spring_stiffness", v, f"a finite number >= 0, at most {STIFFNESS_MAX_N_M:g} N/m, or omitted (eq. 14)",
               0 <= v <= STIFFNESS_MAX_N_M)
    _check("friction_model", p.friction_model, "the name of a registered friction model (a string)",
           isinstance(p.friction_model, str) and bool(p.friction_model))
    _check("springs", p.springs, "true or false", isinstance(p.springs, bool))
    lo, hi = SPRING_FACTOR_RANGE
    for name in SPRING_NAMES:
        field = f"spring_factor_{name}"
        v = _number(field, getattr(p, field))
        _check(field, v, f"a finite number within [{lo:g}, {hi:g}] (times the nominal k/2; 1: nominal)", lo <= v <= hi)
    for field in ("seat_gap_upper", "seat_gap_lower"):
        v = _number(field, getattr(p, field))
        _check(field, v, f"a finite number within [-crank_length, crank_length] = [{-p.crank_length:g}, "
                         f"{p.crank_length:g}] m (> 0 a gap, < 0 an overlap)", abs(v) <= p.crank_length)
