"""The "mujoco.plugins" entry point (pyproject.toml): `import mujoco` calls `load`, which registers
the crank friction plugin (model.plugin) in MuJoCo by loading its library, compiled against this
MuJoCo on first use (model.plugin_build).

It uses ctypes only and imports nothing of MuJoCo: it runs while `mujoco` is being imported. A
library that cannot be built or loaded here is left out silently; model.plugin.why_not() says why
when the package asks."""

from __future__ import annotations

import ctypes
import os

from . import plugin_build


def load() -> None:
    """Load the plugin's library (its constructor registers the plugin); never raises."""
    if os.environ.get("SCOTCH_YOKE_PLUGIN", "1") == "0":
        return
    try:
        built = plugin_build.library()
        if built.path is not None:
            ctypes.CDLL(str(built.path))
    except OSError:
        pass


__all__ = ["load"]
