"""What a scenario may ask for, checked before anything runs: names, bounds, compile, memory, disk.

Every limit is a module constant, stated in the error messages that use it. The functions here
are small and pure (they return a problem as text, or a number); `scenario.py` turns a problem
into a `ScenarioError` naming the file, table and field.

Memory of one run (`estimate_run_memory_bytes`), SI units:

    window_s   = max(WINDOW_MIN_S, 2 pi / design_speed)      full-rate rows the run loop keeps
    window     = min(window_s, duration) / timestep            rows
    chunk      = min(CHUNK_S, duration) * sample rate          rows handed to the recorders at once
                 (sample rate = record_rate_hz, or 1 / timestep when every step is recorded)
    bytes      = (window + chunk) * ROW_FLOATS * 8 + FIXED_BYTES

The ideal plant (no MuJoCo) keeps every controller sample of the run instead of a window:
rows = duration * controller rate_hz, and hands them to the recorders in one chunk.

Recording size on disk (`estimate_recording_bytes`): samples at the record rate times
RECORDING_BYTES_PER_SAMPLE (run.mcap and run.rrd together, measured; see the constant).
"""

from __future__ import annotations

import math
import unicodedata
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:  # pragma: no cover
    from ..model.params import Params
    from ..model.numerics import Numerics
    from .settings import ControllerSettings, LoopSettings


class Scenario(Protocol):
    """What the estimates below read of a scenario (config.scenario.Scenario has it)."""

    @property
    def kind(self) -> str: ...
    @property
    def cycles(self) -> int: ...
    @property
    def params(self) -> "Params": ...
    @property
    def numerics(self) -> "Numerics": ...
    @property
    def loop(self) -> "LoopSettings": ...
    @property
    def controller(self) -> "ControllerSettings": ...

# Names ---------------------------------------------------------------------------------------
NAME_MAX_CHARS = 100
NAME_RULE = (f"a name is a folder name: 1 to {NAME_MAX_CHARS} characters, not '.' or '..', no '/' or '\\', "
             "no control or format characters (e.g. bidi marks), no leading or trailing whitespace")


def safe_name(value: Any) -> str | None:
    """The problem with `value` as a folder name (see NAME_RULE), or None when it is safe."""
    if not isinstance(value, str):
        return f"must be a string ({NAME_RULE})"
    if value == "":
        return "is empty"
    if value in (".", ".."):
        return f"{value!r} names the current or parent folder"
    if len(value) > NAME_MAX_CHARS:
        return f"is {len(value)} characters long, more than {NAME_MAX_CHARS}"
    for ch in ("/", "\\"):
        if ch in value:
            return f"contains {ch!r}, a path separator"
    for ch in value:
        if unicodedata.category(ch) in ("Cc", "Cf"):
            return f"contains the control or format character U+{ord(ch):04X} ({unicodedata.name(ch, 'unnamed')})"
    if value.strip() == "":
        return "is only whitespace"
    if value != value.strip():
        return "has leading or trailing whitespace"
    return None


NESTING_MAX = 16
"""Levels of tables and arrays a scenario or study may nest (the file's top level is 1): the
deepest field, a sweep over spring anchors ([[x, y, z], ...] a value), is 5; Python's TOML parser
gives up (RecursionError) somewhere above 300, and copying or printing such a value too."""


def nesting_problem(value: Any) -> str | None:
    """Why `value` (tables as dicts, arrays as lists) nests too deeply, or None; walked without
    recursion, so a value of any depth is measured."""
    stack = [(value, 1)]
    while stack:
        item, depth = stack.pop()
        children = item.values() if isinstance(item, dict) else item if isinstance(item, (list, tuple)) else None
        if children is None:
            continue
        if depth > NESTING_MAX:
            return (f"arrays or tables nested too deeply: more than {NESTING_MAX} levels")
        stack.extend((child, depth + 1) for child in children)
    return None


DESCRIPTION_MAX_CHARS = 10_000
"""Characters of a scenario's description (a paragraph or a page; it is written into
scenario.json, both reports and the recordings, so a huge one multiplied unseen by the disk check)."""


def description_problem(value: Any) -> str | None:
    """Why `value` is not allowed as [scenario] description, or None."""
    if not isinstance(value, str):
        return f"description = {value!r} is not allowed: must be a string"
    if len(value) > DESCRIPTION_MAX_CHARS:
        return (f"description is {len(value)} characters long, more than {DESCRIPTION_MAX_CHARS}")
    return None


# Time bounds [s] and rates -------------------------------------------------------------------
TIMESTEP_RANGE_S = (1e-6, 1e-2)
"""Physics timestep [s]: below 1 us a run of a second is a million steps of rounding noise."""
DURATION_MAX_S = 1e6
"""Longest closed-loop run [s] (11.6 days simulated); the lower end is one timestep."""
RATE_MIN_HZ = 1e-3
"""Slowest record_rate_hz and controller rate_hz [Hz]; the fastest is the physics rate 1 / timestep,
and either must divide it into a whole number of steps."""
CYCLES_RANGE = (2, 1000)
"""Crank revolutions of a constant-speed run: the first settles, the last is analysed."""
HORIZON_RANGE_S = (1e-4, 1e4)
"""Controller horizons T_P and T_R [s] for which the design's Riccati solutions are verified
(tests/test_scenario.py); at 1e-6 s scipy's solver fails as ill-conditioned."""

# Memory and disk -----------------------------------------------------------------------------
WINDOW_MIN_S = 1.0
CHUNK_S = 0.5
ROW_FLOATS = 100
"""float64 numbers per full-rate row (trace columns, MuJoCo's raw outputs, controller states)."""
FIXED_BYTES = 50 * 10**6
"""MuJoCo model and data, Python, numpy, the recorders' libraries [bytes]."""
MEMORY_LIMIT_BYTES = 2 * 2**30
RECORDING_BYTES_PER_SAMPLE = 1100
"""run.mcap + run.rrd per recorded sample [bytes]: measured with closed-loop runs of 4 s at 200
and 1000 Hz (the difference of their sizes: MCAP 429, RRD 654 bytes a sample)."""
DISK_LIMIT_BYTES = 20 * 10**9
MAX_RUNS_PER_COMMAND = 1000
"""Runs (sweep variants x constant-speed cases) one command runs one by one."""
SWEEP_VALUES_MAX = 100_000
"""Variants of one sweep (a file): values of one field, grid points or Monte Carlo samples; more
than MAX_RUNS_PER_COMMAND need the batched sweep path (scenario.load(batched=True))."""


def gib(n: float) -> str:
    return f"{n / 2**30:.3g} GiB"


def gb(n: float) -> str:
    return f"{n / 1e9:.3g} GB"


def run_duration_s(scenario: "Scenario") -> float:
    """Simulated time of one run [s]: `duration`, or `cycles` revolutions at the design speed."""
    if scenario.kind == "constant-speed":
        return scenario.cycles * 2 * math.pi / scenario.params.design_speed
    return scenario.loop.duration


def _sample_rate_hz(scenario: "Scenario") -> float:
    """Rate of the samples handed to the recorders [Hz]."""
    rate = scenario.loop.record_rate_hz
    if scenario.kind == "closed-loop" and scenario.loop.plant == "ideal":
        return rate if rate is not None else scenario.controller.rate_hz
    return rate if rate is not None else 1.0 / scenario.numerics.timestep


def estimate_run_memory_bytes(scenario: "Scenario") -> int:
    """Memory one run of `scenario` (a variant, not a sweep) needs [bytes]; see the module doc."""
    duration = run_duration_s(scenario)
    row = ROW_FLOATS * 8
    if scenario.kind == "closed-loop" and scenario.loop.plant == "ideal":
        rows = duration * scenario.controller.rate_hz
        return int((rows + duration * _sample_rate_hz(scenario)) * row + FIXED_BYTES)
    window_s = max(WINDOW_MIN_S, 2 * math.pi / scenario.params.design_speed)
    window = min(window_s, duration) / scenario.numerics.timestep
    chunk = min(CHUNK_S, duration) * _sample_rate_hz(scenario)
    return int((window + chunk) * row + FIXED_BYTES)


def estimate_recording_bytes(scenario: "Scenario") -> int:
    """Disk one run's run.mcap and run.rrd take together [bytes] (a variant, not a sweep)."""
    return int(run_duration_s(scenario) * _sample_rate_hz(scenario) * RECORDING_BYTES_PER_SAMPLE)


def memory_message(s: Scenario, need: int, duration: float) -> str:
    """Why a run that needs `need` bytes is refused, and what to change (config.scenario's check)."""
    dt, rate = s.numerics.timestep, s.loop.record_rate_hz
    rate_text = f"record_rate_hz = {rate:g} Hz" if rate is not None else "record_rate_hz = false (every step)"
    head = f"a run needs about {gib(need)} of memory, more than {gib(MEMORY_LIMIT_BYTES)} " \
           "(MEMORY_LIMIT_BYTES): "
    if s.kind == "closed-loop" and s.loop.plant == "ideal":
        return head + (f"the ideal plant keeps every controller sample of duration = {duration:g} s at [controller] "
                       f"rate_hz = {s.controller.rate_hz:g} Hz; shorten the run or lower rate_hz")
    window = max(WINDOW_MIN_S, 2 * math.pi / s.params.design_speed)
    return head + (f"the run loop keeps max({WINDOW_MIN_S:g} s, one revolution 2 pi / [params] design_speed = "
                   f"{s.params.design_speed:g} rad/s) = {window:.4g} s of full-rate rows at [numerics] timestep = {dt:g} s, "
                   f"and {CHUNK_S:g} s of samples at {rate_text} per recorder chunk, "
                   f"{ROW_FLOATS} float64 a row; raise timestep or design_speed, lower record_rate_hz, "
                   "or shorten the run")
