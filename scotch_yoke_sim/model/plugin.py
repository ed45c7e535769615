"""The per-step inputs in the model: the MuJoCo engine plugin.

The load-dependent friction (eq. 20-21) needs the reactions of the step before at every physics
step, and a constant-speed run's drive target moves every step.
`scotch_yoke_sim/model/_crank_friction_plugin.c` does both inside MuJoCo's step, as a
passive-force plugin ("scotch_yoke.crank_friction") that the shipped MJCF declares with its
coefficients (models/scotch_yoke.xml, `<extension>` and the custom numeric FRICTION_NUMERIC): the
crank's bearing torque at every step, and after it the next step's slot and rail friction levels
and drive target. The model carries them wherever it is stepped: the package's runs (blocks of
steps in one call, Batch.rollout), `mujoco.mj_step` in a script, `python -m mujoco.viewer`. It
uses the same IEEE operations as the Python path (Plant.loads_reader, Friction.crank_level,
Friction.levels, friction.signed, StepKernel._inputs): the two give bit-identical runs
(tests/model/test_plugin.py). Nothing process-global is set: the plugin acts on the models that
declare it, and only while their numeric is armed (or driven).

`load()` loads the library into MuJoCo once per process, with its checks; `import mujoco`
loads it too, through the package's "mujoco.plugins" entry point (model.plugin_entry). `available()` says whether the
plugin is registered here and `why_not()` why not: the library could not be built against the
MuJoCo installed here (no C compiler; model.plugin_build compiles it once per MuJoCo release
into a cache), it was built against other MuJoCo headers than the ones loaded now, or loading
it failed. Then models are built without
the plugin and runs apply the friction step by step in Python (slower, the same figures). Set
SCOTCH_YOKE_PLUGIN=0 to leave it out (every run then takes the Python path).
"""

from __future__ import annotations

import ctypes
import os
import threading

import mujoco

from . import plugin_build

NAME = "scotch_yoke.crank_friction"
"""The plugin's name, as models declare it (<plugin plugin="...">)."""
INSTANCE = "crank_friction"
"""The name of its instance in the package's models."""

FRICTION_NUMERIC = "scotch_yoke_crank_friction"
"""The custom numeric from which the model's engine plugin (model.plugin) reads, at every step, the
friction and drive it applies; its fields, in order, are FRICTION_FIELDS."""
FRICTION_FIELDS = ("c_O", "c_A", "block_mass", "t_on", "armed", "mu_slot", "mu_rail", "rail_b",
                   "driven", "drive_target0", "drive_speed")
"""c_O, c_A: the bearings' torque per newton of load [m] (eq. 21, Friction); block_mass [kg];
t_on: friction acts from this time [s]; armed: 1 when the plugin applies the friction (a Plant's
model is unarmed: the step kernel arms it for the runs it steps inside MuJoCo), 0 otherwise;
mu_slot, mu_rail: the prismatic joints' friction coefficients, rail_b: the rail's guide spacing
[m] (Friction.levels); driven: 1 when the plugin moves the drive equality's target after every
step to drive_target0 [rad] + drive_speed [rad/s] t (StepKernel.step), 0 otherwise."""

_lock = threading.Lock()
_state: dict[str, str | None] = {}


def _registered() -> bool:
    """Whether MuJoCo knows the plugin (the bindings have no mjp_getPlugin: a model naming it compiles)."""
    try:
        mujoco.MjModel.from_xml_string(f'<mujoco><extension><plugin plugin="{NAME}"/></extension></mujoco>')
    except ValueError:  # "plugin ... not found"
        return False
    return True


def _load() -> str | None:
    """Load the library; None when the plugin is registered, else why it is not."""
    if os.environ.get("SCOTCH_YOKE_PLUGIN", "1") == "0":
        return "turned off by SCOTCH_YOKE_PLUGIN=0"
    build = plugin_build.library()
    if build.path is None:
        return build.why_not
    path = build.path
    try:
        lib = ctypes.CDLL(str(path))  # resolves libmujoco by its soname: the release it was built against
    except OSError as exc:
        return f"the friction plugin cannot be loaded beside MuJoCo {mujoco.__version__}: {exc}"
    lib.scotch_yoke_plugin_header_version.restype = ctypes.c_int
    built, loaded = lib.scotch_yoke_plugin_header_version(), mujoco.mj_version()
    if built != loaded:
        return f"the friction plugin was built against MuJoCo headers {built}, but MuJoCo {loaded} is loaded"
    try:
        mujoco.mj_loadPluginLibrary(str(path))  # (registered by the library's constructor; again: a no-op)
    except Exception as exc:  # mujoco.FatalError
        return f"MuJoCo could not load the friction plugin: {' '.join(str(exc).split())}"
    if not _registered():
        return "the friction plugin library loaded but did not register the plugin"
    if not _moves_the_drive():
        return ("a friction plugin of an earlier release is registered in this process (another copy of the "
                "package's library, loaded first): it does not set the drive and the prismatic friction")
    return None


def _moves_the_drive() -> bool:
    """Whether the registered plugin is this release's: on the shipped MJCF, driven, one step sets
    the drive's target to target0 + speed t (a plugin registered first by an earlier copy of the
    library, which only knew the crank's friction, leaves it; both copies cannot be registered)."""
    from . import resources

    model = mujoco.MjModel.from_xml_string(resources.model_xml())
    numeric = model.numeric_data[model.numeric_adr[model.numeric(FRICTION_NUMERIC).id]:]
    field = FRICTION_FIELDS.index
    numeric[field("driven")], numeric[field("drive_target0")], numeric[field("drive_speed")] = 1.0, 0.5, 2.0
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data)
    return bool(model.eq_data[model.equality("drive").id, 0] == 0.5 + 2.0 * data.time)


def load() -> None:
    """Load the plugin into MuJoCo once (what `import mujoco` calls through the entry point);
    never raises: `why_not()` keeps what went wrong."""
    with _lock:
        if "why" not in _state:
            try:
                _state["why"] = _load()
            except Exception as exc:  # (the entry point must not break `import mujoco`)
                _state["why"] = f"loading the friction plugin failed: {exc!r}"


def available() -> bool:
    """Whether the friction plugin is registered in MuJoCo here (loads it on first call)."""
    load()
    return _state["why"] is None


def why_not() -> str | None:
    """Why the plugin is not in use (None when it is)."""
    load()
    return _state["why"]


def status() -> str:
    """One line for the commands' output: which path the crank friction takes here."""
    why = why_not()
    if why is None:
        return f"crank bearing friction: the compiled MuJoCo plugin {NAME}"
    return f"crank bearing friction: stepped in Python (slower, the same figures): {why}"


__all__ = ["FRICTION_FIELDS", "FRICTION_NUMERIC", "INSTANCE", "NAME", "available", "load", "status", "why_not"]
