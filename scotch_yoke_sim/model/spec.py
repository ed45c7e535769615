"""The Scotch yoke's MJCF edited from `Params` (not yet compiled): `build_spec`, and what says which
parameters a compiled model holds (`model_key`, `geometry_key`) and the engine plugin's numeric.

`build_spec` loads `models/scotch_yoke.xml` into an `MjSpec` and rewrites what the parameters
decide: the geometry scaled to the crank length, masses and inertias, each spring's stiffness and
free length (the latter shortened by its pair's seat gap), and the numerical settings.
scotch_yoke_sim.model.plant compiles it."""

from __future__ import annotations

import functools
import math
import re
import threading

import mujoco
import numpy as np

from . import plugin, resources
from .plugin import FRICTION_FIELDS, FRICTION_NUMERIC
from .friction import Friction
from .numerics import Numerics
from .params import Params
from .trace import SPRING_NAMES

_PLUGIN_BLOCK = re.compile(r"<extension>(?:(?!</extension>).)*" + re.escape(plugin.NAME) + r".*?</extension>", re.S)



def build_spec(params: Params, numerics: Numerics, model_xml: str | None = None) -> mujoco.MjSpec:
    """The model's MjSpec with the parameters and numerics applied (not yet compiled).

    `model_xml` is the MJCF text to start from; None: the shipped models/scotch_yoke.xml."""
    spec = _parsed(model_xml if model_xml is not None else resources.model_xml())
    scale = drawn_scale(spec, params)
    drawn = drawn_spring_lengths(spec, scale)
    if scale != 1.0:  # (x 1.0 changes no bit: the drawn crank length needs no pass, 0.3 ms a plant)
        for body in spec.bodies:
            body.pos = np.asarray(body.pos) * scale
        for geom in spec.geoms:
            geom.size = np.asarray(geom.size) * scale
            if not np.isnan(geom.fromto[0]):
                geom.fromto = np.asarray(geom.fromto) * scale
            geom.pos = np.asarray(geom.pos) * scale
        for site in spec.sites:
            site.pos = np.asarray(site.pos) * scale
        for light in spec.lights:
            light.pos = np.asarray(light.pos) * scale

    l = params.crank_length
    crank = spec.body("crank")
    crank.mass = params.crank_mass
    crank.ipos, crank.inertia = crank_inertial(params)
    spec.joint("O").armature = params.drive_inertia  # the drive's inertia on the crank (rotor x gear^2)
    spec.body("block").mass = params.block_mass
    spec.body("yoke").mass = params.yoke_mass
    for name, k, gap, length in zip(SPRING_NAMES, params.spring_stiffnesses, params.spring_gaps, drawn):
        tendon = spec.tendon(f"spring_{name}")
        tendon.stiffness = [k, 0.0, 0.0]  # factor k/2: two springs per pair (eq. 14: k per pair)
        # free length: the drawn length at s = 0 (scaled) less the pair's seat gap delta
        tendon.springlength = [length - gap, max(1.0, 10 * l)]

    spec.option.timestep = numerics.timestep
    for eq in spec.equalities:
        eq.solref = [numerics.constraint_timeconst_steps * numerics.timestep, 1.0]
        eq.solimp = [numerics.impedance, numerics.impedance, 0.001, 0.5, 2.0]
    # MuJoCo's dry friction opposes a + b v (its reference-corrected acceleration), not v alone:
    # with the default b = 100 1/s the slot's friction flipped sign while the block was still
    # sliding but decelerating hard. The same short time constant as the equalities keeps the
    # friction opposing the velocity to within a fraction of a degree of each reversal.
    for joint in spec.joints:
        joint.solref_friction = [numerics.constraint_timeconst_steps * numerics.timestep, 1.0]
    numeric = spec.numeric(FRICTION_NUMERIC)  # (a model written by a run has it already)
    if numeric is not None and numeric.size != len(FRICTION_FIELDS):  # (written by an earlier release)
        spec.delete(numeric)
        numeric = None
    if numeric is None:
        spec.add_numeric(name=FRICTION_NUMERIC, size=len(FRICTION_FIELDS))  # filled by Plant, unarmed
    return spec


def _numeric(params: Params) -> list[float]:
    """The plugin's numeric of a plant (FRICTION_FIELDS), unarmed and not driven."""
    f = Friction(params)
    return [f.c_O, f.c_A, params.block_mass, math.inf, 0.0, params.friction_slot, params.friction_rail,
            params.rail_guide_spacing, 0.0, 0.0, 0.0]


def drawn_scale(spec: mujoco.MjSpec, params: Params) -> float:
    """The crank length over the one drawn in the MJCF (site crank_pin): the geometry's scale."""
    return params.crank_length / float(spec.site("crank_pin").pos[0])


def drawn_spring_lengths(spec: mujoco.MjSpec, scale: float) -> list[float]:
    """Each spring's free length as drawn in the (unedited) MJCF, scaled [m], in SPRING_NAMES order."""
    return [spec.tendon(f"spring_{n}").springlength[0] * scale for n in SPRING_NAMES]


def crank_inertial(params: Params) -> tuple[list[float], list[float]]:
    """The crank's centre of mass in its frame [m] and its diagonal inertia there [kg m^2]: the
    planar one about z is I_S1; the others only need to be valid (triangle inequality)."""
    return [params.r_S1, 0.0, 0.0], [1e-3 * params.I_S1, params.I_S1, params.I_S1]


_spec_lock = threading.Lock()


def model_key(params: Params) -> tuple[float, ...]:
    """The values of `params` that `build_spec` writes into the MuJoCo model: two Params with the
    same key compile alike (friction coefficients, bearing radii and the rail guide spacing act in
    the run loop, not in the model; tests/model/test_plant.py checks the model XML)."""
    return (params.crank_length, params.crank_mass, params.r_S1, params.I_S1, params.block_mass,
            params.yoke_mass, params.k_active, *params.spring_stiffnesses, *params.spring_gaps, params.drive_inertia)


@functools.lru_cache(maxsize=4)
def _parsed_once(xml: str) -> mujoco.MjSpec:
    return mujoco.MjSpec.from_string(xml)


def _parsed(xml: str) -> mujoco.MjSpec:
    """A fresh MjSpec of the MJCF text: a copy of the one parsed the first time (parsing takes
    0.8 ms, a copy 0.07 ms: a 1024-variant sweep compiles 1024 plants). Copied under a lock, as
    sweeps build plants on several threads. The friction plugin's declaration is kept where the
    plugin is registered (MjSpec.copy leaves plugin instances out: it is added again) and left
    out where it is not (the runs then apply the friction step by step)."""
    declared = plugin.NAME in xml
    here = declared and plugin.available()
    with _spec_lock:
        spec = _parsed_once(xml if here or not declared else _PLUGIN_BLOCK.sub("", xml)).copy()
    if here:
        spec.activate_plugin(plugin.NAME)
        instance = spec.add_plugin(name=plugin.INSTANCE, plugin_name=plugin.NAME, active=True)
        instance.config = {"numeric": FRICTION_NUMERIC}
    return spec


def geometry_key(params: Params) -> tuple[float, ...]:
    """The values of `params` that shape the compiled model's structure beyond its plain fields
    (the crank length scales every body, geom and site): plants with the same key, numerics and
    MJCF differ only in the fields `Plant.fields` lists, and one compile serves them all. (A crank
    whose centre of mass is at O, within MuJoCo's 1e-6 m, compiles as a "simple" body, the flag
    of its faster paths: that too is structure.)"""
    return (params.crank_length, abs(params.r_S1) < 1e-6)
