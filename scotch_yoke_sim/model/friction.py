"""Load-dependent bearing friction (eq. 20-21, Wilson and Sadler) from measured reactions.

At a revolute joint the friction torque is M = e mu cos(theta) |F| sgn(relative speed),
theta = atan(mu), with |F| the joint's in-plane reaction. MuJoCo's `frictionloss` is a
constant dry-friction level, so the step kernel sets it every step from the reactions measured
in the step before (`levels`): the torque then follows the load over the cycle, and the
solver's dry-friction constraint makes it oppose the motion without chattering at speed.

This is the model named "wilson-sadler" ([params] friction_model, the default). Friction models
are kept by name in a registry (`register_friction_model`): a new one is a class with the
methods of `Friction` (`crank_level`, `levels`; its parameters are Params fields) and one
registration line; the step kernel, the sweep and the trace's fric_* columns take it as it is.
Only a model with `native = True` (this one) is also the model's engine plugin
(scotch_yoke_sim.model.plugin), with which whole controller periods step inside MuJoCo; another
model is stepped step by step in Python, with the same results.

Optional Coulomb friction at the prismatic joints, mu |N| (off in the paper's case):
- slot: N is the block's load on the yoke across the slot, |(F23_y, F23_z)|;
- rail: N is the yoke's load across the rail plus the rail moment carried by the two
  bushings, spaced b apart, as a couple of normal forces: |(F03_x, F03_z)| + 2 |M03| / b.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple, Protocol, Sequence

import numpy as np

from ..registry import Registry
from .analytic import friction_torque_factor
from .params import Params


class FrictionLevels(NamedTuple):
    """Friction magnitudes for one step: bearing torques [N m], prismatic forces [N]; floats for
    one mechanism, (N,) arrays for N variants. (A named tuple: made every step, it must be cheap.)"""

    O: np.ndarray | float
    A: np.ndarray | float
    slot: np.ndarray | float
    rail: np.ndarray | float


class FrictionModel(Protocol):
    """What the step kernel needs of a friction model, made from one mechanism's Params (numbers
    out) or N variants' (a sequence of Params: (N,) arrays out)."""

    native: bool  # True: the friction plugin implements it (only "wilson-sadler")

    def crank_level(self, F01: Any, F21: Any) -> Any:
        """The bearings' torque level at O [N m] from in-plane |F01| and |F21| [N]."""

    def levels(self, F01: Any, F21: Any, N_slot: Any, N_rail: Any, M03: Any) -> "FrictionLevels":
        """The friction levels of the four joints from one step's loads (Plant.loads)."""


class Friction:
    """Turns measured loads into friction levels for one mechanism's parameters, or for N
    variants' (a sequence of Params: the coefficients become (N,) arrays)."""

    native = True

    def __init__(self, params: Params | Sequence[Params]) -> None:
        single = isinstance(params, Params)
        ps = [params] if isinstance(params, Params) else list(params)
        coef = lambda f: float(f(ps[0])) if single else np.array([f(q) for q in ps])  # noqa: E731
        self._c_O = coef(lambda q: q.bearing_radius_O * friction_torque_factor(q.friction_O))
        self._c_A = coef(lambda q: q.bearing_radius_A * friction_torque_factor(q.friction_A))
        self._mu_slot = coef(lambda q: q.friction_slot)
        self._mu_rail = coef(lambda q: q.friction_rail)
        self._rail_b = coef(lambda q: q.rail_guide_spacing)

    @property
    def c_O(self):
        """Bearing O's friction torque per newton of load, e_O mu_O cos(theta_O) [m] (eq. 21)."""
        return self._c_O

    @property
    def c_A(self):
        """Bearing A's friction torque per newton of load [m]."""
        return self._c_A

    def crank_level(self, F01, F21):
        """levels(...).O + levels(...).A: the bearings' torque level at O [N m] (the block does
        not rotate, so A's acts there too), from in-plane |F01| and |F21| [N]."""
        return self._c_O * F01 + self._c_A * F21

    def levels(self, F01, F21, N_slot, N_rail, M03) -> FrictionLevels:
        """Friction levels from one step's loads (Plant.loads): in-plane |F01|, |F21| [N], the
        slot's normal force [N], the rail's load [N] and |M03| [N m] (floats or (N,) arrays)."""
        return FrictionLevels(self._c_O * F01, self._c_A * F21, self._mu_slot * N_slot,
                              self._mu_rail * (N_rail + 2 * M03 / self._rail_b))


def signed(level, relative_speed):
    """Friction torque or force opposing a relative speed: -level sgn(speed) (eq. 20); 0 at
    rest. Floats (math, for the per-step loop) or arrays (broadcast)."""
    if isinstance(relative_speed, float):
        return -math.copysign(level, relative_speed) if relative_speed != 0 else 0.0
    return -level * np.sign(relative_speed)


FRICTION_MODELS: Registry[type] = Registry("friction model")


def register_friction_model(name: str, model: type) -> None:
    """Make `model` (a class with FrictionModel's methods, made from Params or a sequence of
    them) available as `[params] friction_model = "<name>"`; a name is registered once."""
    FRICTION_MODELS.register(name, model)


def unregister_friction_model(name: str) -> None:
    FRICTION_MODELS.unregister(name)


def friction_model(name: str) -> type:
    """The friction model registered as `name` (KeyError naming the registered ones)."""
    try:
        return FRICTION_MODELS.get(name)
    except KeyError as exc:
        raise KeyError(f"friction_model = {exc.args[0]}") from None


def friction_for(params: Params | Sequence[Params]) -> FrictionModel:
    """The friction of one mechanism, or of N variants that share one friction model."""
    names = {params.friction_model} if isinstance(params, Params) else {p.friction_model for p in params}
    if len(names) != 1:
        raise ValueError(f"variants stepped together share one friction model, not {sorted(names)}")
    model: FrictionModel = friction_model(names.pop())(params)
    return model


DEFAULT_MODEL = "wilson-sadler"
FRICTION_MODELS.register(DEFAULT_MODEL, Friction, fixed=True)
