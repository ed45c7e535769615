"""The "mujoco.plugins" entry point (pyproject.toml): `import mujoco` calls `load`, which registers
the crank friction plugin (model.plugin) in MuJoCo by loading its library.

It uses ctypes only and imports nothing of MuJoCo: it runs while `mujoco` is being imported. A
library that cannot be loaded here (not built, linked against another MuJoCo release) is left
out silently; model.plugin.why_not() says why when the package asks."""

from __future__ import annotations

import ctypes
import importlib.util
import os

LIBRARY = "scotch_yoke_sim.model._crank_friction_plugin"


def load() -> None:
    """Load the plugin's library (its constructor registers the plugin); never raises."""
    if os.environ.get("SCOTCH_YOKE_PLUGIN", "1") == "0":
        return
    try:
        spec = importlib.util.find_spec(LIBRARY)
        if spec is not None and spec.origin is not None:
            ctypes.CDLL(spec.origin)
    except (ImportError, OSError):
        pass


__all__ = ["LIBRARY", "load"]
