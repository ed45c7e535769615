"""The one compiled piece: the crank bearing friction as a MuJoCo callback (scotch_yoke_sim/sim/_bearing_friction.c).

Built against the MuJoCo headers that ship in the mujoco wheel (a build requirement in
pyproject.toml). Optional: where it cannot be compiled (no C compiler, no mujoco in the build
environment) the package still installs, and runs take the per-step Python path for the
friction (scotch_yoke_sim.sim.native says which one is in use and why). Everything else is
configured in pyproject.toml."""

import sys
from pathlib import Path

from setuptools import Extension, setup

try:
    import mujoco
except ImportError as exc:  # e.g. --no-build-isolation in an environment without mujoco
    print(f"scotch-yoke-sim: not building the friction callback ({exc}); runs will use the Python path",
          file=sys.stderr)
    extensions = []
else:
    extensions = [Extension(
        "scotch_yoke_sim.sim._bearing_friction",
        sources=["scotch_yoke_sim/sim/_bearing_friction.c"],
        include_dirs=[str(Path(mujoco.__file__).parent / "include")],
        # no fused multiply-add: the same IEEE operations as the Python path, bit for bit
        extra_compile_args=["-ffp-contract=off", "-fno-fast-math"],
        optional=True,
    )]

setup(ext_modules=extensions)
