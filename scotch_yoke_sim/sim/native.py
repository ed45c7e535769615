"""The crank bearing friction (eq. 20-21) inside MuJoCo's step: the compiled callback.

The load-dependent friction needs the reactions of the step before at every physics step. In
Python that means a Python call between every two steps, which costs as much again as the step
itself; `scotch_yoke_sim/sim/_bearing_friction.c` does it in MuJoCo's passive-force callback
instead, with the same IEEE operations as the Python path (Plant.loads_reader,
Friction.crank_level, friction.signed), so a run steps a whole controller period in one call
(Batch.rollout) and the two paths give bit-identical runs (tests/test_native.py).

It acts on a model only through the custom numeric `plant.FRICTION_NUMERIC` (coefficients,
indices, friction start and whether it is armed), which every plant carries unarmed; the step
kernel arms it for the runs it steps natively. The slot's and rail's friction (MuJoCo's
frictionloss, set before each step's constraints are made) and the prescribed drive's moving
target stay in Python: runs with those step one step at a time.

`available()` says whether the callback is in use here, and `why_not()` why not: the C module
was not built (no compiler when installed), it was built against other MuJoCo headers than
the library loaded now (the structs' layout could differ), or another passive callback is
installed. Set SCOTCH_YOKE_NATIVE=0 to turn it off (every run then takes the Python path).
"""

from __future__ import annotations

import ctypes
import importlib.util
import os
import threading

import mujoco

_lock = threading.Lock()
_state: dict[str, object] = {}


def _load() -> tuple[object | None, str | None]:
    if os.environ.get("SCOTCH_YOKE_NATIVE", "1") == "0":
        return None, "turned off by SCOTCH_YOKE_NATIVE=0"
    spec = importlib.util.find_spec("scotch_yoke_sim.sim._bearing_friction")
    if spec is None or spec.origin is None:
        return None, "the C module scotch_yoke_sim.sim._bearing_friction was not built (no C compiler at install)"
    lib = ctypes.CDLL(spec.origin)
    lib.scotch_yoke_header_version.restype = ctypes.c_int
    built, loaded = lib.scotch_yoke_header_version(), mujoco.mj_version()
    if built != loaded:
        return None, f"built against MuJoCo headers {built}, but MuJoCo {loaded} is loaded (reinstall the package)"
    callback = lib.scotch_yoke_passive
    current = mujoco.get_mjcb_passive()  # (what the bindings installed; a callback set from C is not seen)
    if current is not None and ctypes.cast(current, ctypes.c_void_p).value != ctypes.cast(callback, ctypes.c_void_p).value:
        return None, "another passive-force callback (mjcb_passive) is installed"
    mujoco.set_mjcb_passive(callback)
    return callback, None


def _ensure() -> None:
    with _lock:
        if "callback" not in _state:
            _state["callback"], _state["why"] = _load()


def available() -> bool:
    """Whether the compiled friction callback is installed in MuJoCo (installs it on first call)."""
    _ensure()
    return _state["callback"] is not None


def why_not() -> str | None:
    """Why the callback is not in use (None when it is)."""
    _ensure()
    return _state["why"]  # type: ignore[return-value]


__all__ = ["available", "why_not"]
