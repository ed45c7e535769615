"""The one compiled piece: the crank bearing friction as a MuJoCo engine plugin
(scotch_yoke_sim/model/_crank_friction_plugin.c), a plain shared library (no Python API: it is
loaded by mujoco.mj_loadPluginLibrary, never imported) linked against the libmujoco of the mujoco
wheel in the build environment (a build requirement in pyproject.toml), by its soname
(libmujoco.so.<version>): the plugin then loads only beside that MuJoCo release.

Optional: where it cannot be compiled (no C compiler, no mujoco in the build environment) the
package still installs, and runs take the per-step Python path for the friction
(scotch_yoke_sim.model.plugin says which one is in use and why). Everything else is configured
in pyproject.toml, except the dependencies (below: the wheel's MuJoCo requirement is the release
it was built against)."""

import sys
from pathlib import Path

from setuptools import Extension, setup

# Lower bounds: what the code needs, in versions that run on numpy 2 (which pyarrow >= 26 requires).
DEPENDENCIES = [
    "numpy>=2,<3",
    "scipy>=1.13,<2",  # the first SciPy built for numpy 2
    # one minor release: Rerun promises no stability across 0.x minors, of the Python API (blueprints,
    # send_columns), of what the recorder builds on (every BinaryStream.read() a whole RRD,
    # recording/rrd_segments.py) and of the `rerun rrd optimize` CLI that joins the segments; nothing
    # of its framing is read (tests/recording checks every RRD a run writes with Rerun's reader and CLI)
    "rerun-sdk>=0.46.1,<0.47",
    "mcap>=1.6,<2",  # reading run.mcap (recording/mcap_reader.py) and rewriting a killed run's (recover.py)
    # writing run.mcap (recording/mcap_recorder.py): open_mcap(file object, context=, writer_options=),
    # MCAPWriter.attach/write_metadata/flush, Channel(schema=, context=, metadata=); 0.x, one minor, as tested
    "foxglove-sdk>=0.30.3,<0.31",
    "zstandard>=0.22,<1",  # mcap's reader: zstd chunks
    "protobuf>=5.29.6,<8",
    "foxglove-schemas-protobuf>=0.4,<0.5",
    "matplotlib>=3.8.4,<4",  # the first Matplotlib built for numpy 2
    "tqdm>=4.66,<5",
    # reports/sweep_table.py: pa.array/schema/field/Table.from_arrays, parquet read/write, csv read/write with
    # ConvertOptions(quoted_strings_can_be_null, column_types), Table.to_pylist (pyarrow >= 7); numpy 2 wheels
    # from 16; rerun-sdk requires 18, so 18 is the lowest that installs (and the lowest tested)
    "pyarrow>=18",
    "control>=0.10.1,<0.11",  # python-control: the controller study's linearised loop (studies/linear_loop.py)
]
MUJOCO_ANY = "mujoco>=4.0.1,<5"  # the Python path runs on any of these; the plugin needs the exact release

try:
    import mujoco
except ImportError as exc:  # e.g. --no-build-isolation in an environment without mujoco
    print(f"scotch-yoke-sim: not building the friction plugin ({exc}); runs will use the Python path",
          file=sys.stderr)
    extensions = []
    mujoco_requirement = MUJOCO_ANY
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
    # the plugin links this release's libmujoco by its soname and reads its structs: the wheel
    # installs with exactly this MuJoCo (another one would leave runs on the Python path)
    mujoco_requirement = f"mujoco=={mujoco.__version__}"

# the plugin uses no Python API at all: the wheel is tagged for the stable ABI (abi3), one for every CPython 3.11+
setup(ext_modules=extensions, install_requires=[mujoco_requirement, *DEPENDENCIES],
      options={"bdist_wheel": {"py_limited_api": "cp311"}} if extensions else {})
