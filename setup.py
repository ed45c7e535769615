"""The one compiled piece: the crank bearing friction as a MuJoCo engine plugin
(scotch_yoke_sim/model/_crank_friction_plugin.c), a plain shared library (no Python API: it is
loaded by mujoco.mj_loadPluginLibrary, never imported) linked against the libmujoco of the mujoco
wheel in the build environment (a build requirement in pyproject.toml), by its soname
(libmujoco.so.<version>): the plugin then loads only beside that MuJoCo release.

Optional: where it cannot be compiled (no C compiler, no mujoco in the build environment) the
package still installs, and runs take the per-step Python path for the friction
(scotch_yoke_sim.model.plugin says which one is in use and why). Everything else is configured
in pyproject.toml."""

import sys
from pathlib import Path

from setuptools import Extension, setup

try:
    import mujoco
except ImportError as exc:  # e.g. --no-build-isolation in an environment without mujoco
    print(f"scotch-yoke-sim: not building the friction plugin ({exc}); runs will use the Python path",
          file=sys.stderr)
    extensions = []
else:
    here = Path(mujoco.__file__).parent
    libraries = sorted(here.glob("libmujoco.so.*")) or sorted(here.glob("libmujoco.*.dylib"))
    extensions = [Extension(
        "scotch_yoke_sim.model._crank_friction_plugin",
        sources=["scotch_yoke_sim/model/_crank_friction_plugin.c"],
        include_dirs=[str(here / "include")],
        library_dirs=[str(here)],
        extra_link_args=[f"-l:{libraries[0].name}"] if libraries else [],
        libraries=["m"],
        runtime_library_dirs=["$ORIGIN/../../mujoco"],  # site-packages/scotch_yoke_sim/model -> site-packages/mujoco
        # no fused multiply-add: the same IEEE operations as the Python path, bit for bit
        extra_compile_args=["-std=c11", "-ffp-contract=off", "-fno-fast-math"],
        py_limited_api=True,  # no Python API at all: one wheel for every CPython 3
        optional=True,
    )]

# the plugin uses no Python API at all: the wheel is tagged for the stable ABI (abi3), one for every CPython 3.11+
setup(ext_modules=extensions, options={"bdist_wheel": {"py_limited_api": "cp311"}} if extensions else {})
