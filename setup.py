"""The one compiled piece: the crank bearing friction as a MuJoCo callback (scotch_yoke_sim/_bearing_friction.c).

Built against the MuJoCo headers that ship in the mujoco wheel (a build requirement in
pyproject.toml). Optional: where it cannot be compiled the package still installs, and runs take
the per-step Python path for the friction (scotch_yoke_sim.native says which one is in use).
Everything else is configured in pyproject.toml."""

from pathlib import Path

import mujoco
from setuptools import Extension, setup

setup(ext_modules=[Extension(
    "scotch_yoke_sim._bearing_friction",
    sources=["scotch_yoke_sim/_bearing_friction.c"],
    include_dirs=[str(Path(mujoco.__file__).parent / "include")],
    # no fused multiply-add: the same IEEE operations as the Python path, bit for bit
    extra_compile_args=["-ffp-contract=off", "-fno-fast-math"],
    optional=True,
)])
