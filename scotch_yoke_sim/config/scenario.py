"""Scenario files: one TOML file per study, validated before anything is simulated.

A scenario names its kind and overrides what differs from the paper:

    [scenario]  name = "...", kind = "constant-speed" | "closed-loop", description = "..."
    [params]    any `Params` field (masses, crank_length, design_speed, springs, ...)
    [numerics]  timestep, constraint_timeconst_steps, impedance
    [run]       constant-speed: cases = [...], cycles = 2, record_rate_hz
                closed-loop:    duration, friction_start (s, or false), reference,
                                ramp_time, record_rate_hz (a number, or false for every step),
                                plant ("mujoco", or "ideal": the paper's double integrator)
    [duty]      closed-loop only: the reference's duty cycle, points = [[t, w], ...] or file = (config.duty)
    [controller] closed-loop only: mode, T_P, T_R, rate_hz, compensate_residual,
                encoder_counts, noise_std, torque_limit, seed
    [verdict]   thresholds of the run's verdict: band, hold [s], oscillation, speed_tolerance
                (see figures.verdict); [scenario] expected = the verdict the runs should get
    [sweep]     the variants: one field, a grid or a Monte Carlo sample (below)

A sweep takes one of three forms (scotch_yoke_sim.config.sweep_spec; fields are "table.key"):

    [sweep]                                   # one field: variants key=value, as written
    field = "controller.mode"
    values = ["torque-observer", "acceleration-observer"]

    [sweep.product]                           # a grid: every combination, variants grid-0000, ...
    "params.yoke_mass" = [4.0, 5.0, 6.0]
    "controller.T_P" = [0.1, 0.2]
    [sweep.zip]                               # optional: fields that move together (equal lengths),
    "params.design_speed" = [20.0, 31.4]      # one more axis of the product (or alone)
    "params.spring_stiffness" = [2000.0, 4934.8]

    [sweep]                                   # Monte Carlo: variants mc-0000, ...
    samples = 1000                            # 1 to limits.SWEEP_VALUES_MAX
    seed = 7                                  # numpy default_rng(seed); default 0
    [sweep.random]
    "params.yoke_mass" = { distribution = "normal", mean = 5.0, std = 0.1 }   # std [field's unit]
    "params.spring_stiffness" = { distribution = "normal", rel_std = 0.03 }   # std = 0.03 |mean|;
                                              # mean omitted: the scenario's own value (here eq. 14)
    "controller.T_P" = { distribution = "uniform", low = 0.05, high = 0.2 }

Grid order: the product's fields alphabetically, then the zip group, the last varying fastest.
Monte Carlo: the fields alphabetically, each drawing its N samples in one call. Varied: every
[params], [numerics], [controller] and [run] field except run.cases and run.plant; only plain
numbers can be drawn (not rates, whole numbers, flags or names): `sweep_spec.FIELDS` lists them.
Keys may be quoted ("params.yoke_mass") or dotted (params.yoke_mass). Every variant is validated
as a scenario of its own; `Scenario.sweep_table()` gives each variant's varied values.
`load(path, batched=True)` is for the batched sweep path: without it, a sweep of more than
limits.MAX_RUNS_PER_COMMAND runs is refused before its variants are built.

Every error names the file, the table and field, the value and what is allowed. Everything
knowable from the settings alone is checked here, for every sweep variant: names are safe folder
names, durations, timesteps and rates are within the bounds of `limits`. `check_command` then
checks what one command runs as a whole: distinct folders, the number of runs, the disk. What
needs the model (it compiles with the parameters, a run's memory fits) is the runner's preflight
(`runner.preflight.check_runnable`), run before anything is simulated; the loader loads no MuJoCo.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Sequence

from ..errors import did_you_mean
from ..metrics.verdict import (
    CLOSED_LOOP_VERDICTS,
    CONSTANT_SPEED_VERDICTS,
    LEGACY_EXPECTED,
    VerdictSettings,
    VerdictSettingsError,
    expected_verdict,
    settings_from_table,
)
from ..model.numerics import Numerics
from ..model.params import Params
from . import duty as duties, limits, sweep_spec
from .controllers import ControllerTableError, controller_table, is_whole, parse_controller
from .limits import NAME_RULE, safe_name
from .settings import CASES, ControllerSettings, LoopSettings, RunConfigError, record_every
from .as_file import as_tables
from .sweep_spec import Sweep
from .tables import (RUN_KEYS, ScenarioError, check_keys, check_nesting, fail, friction_cut, late_friction_note,
                     parse_loop, parse_numerics, parse_params, read_toml, record_rate, table_of)

KINDS = ("constant-speed", "closed-loop")
EXPECTED = CLOSED_LOOP_VERDICTS + CONSTANT_SPEED_VERDICTS[:2] + tuple(LEGACY_EXPECTED)
"""What a scenario's runs may be expected to do: a verdict of its kind (see figures.verdict), or
"completes" (settled, or held) and "diverges" (a demonstration of instability)."""
CASE_NAMES = tuple(c.name for c in CASES)
_TABLES = ("scenario", "params", "numerics", "run", "controller", "verdict", "sweep", "duty")


@dataclass(frozen=True)
class Scenario:
    """A validated scenario, made by `load` / `from_dict` (and `api.with_values`), never changed
    after. `variants()` expands its sweep, if any; a variant's `varied` holds the values its sweep
    gave it ({"params.yoke_mass": 5.0, ...}; empty when not a variant)."""

    name: str
    kind: str
    description: str = ""
    params: Params = field(default_factory=Params)
    numerics: Numerics = field(default_factory=Numerics)
    cases: tuple[str, ...] = CASE_NAMES
    cycles: int = 2
    controller: ControllerSettings = field(default_factory=ControllerSettings)
    loop: LoopSettings = field(default_factory=LoopSettings)
    sweep: Sweep | None = None  # the variants' names and values (any form)
    varied: dict[str, Any] = field(default_factory=dict, compare=False)
    source: str = "<scenario>"
    expected: str = "settled"
    verdict: VerdictSettings = field(default_factory=VerdictSettings)
    # the sweep's variants as validated with it (a Scenario built by hand with a sweep has none:
    # variants() validates them then, each call)
    sweep_variants: tuple[tuple[str, "Scenario"], ...] | None = field(default=None, repr=False, compare=False)
    # the tables it was validated from (from_dict), for a copy with some fields changed (api.with_values)
    given: dict[str, Any] | None = field(default=None, repr=False, compare=False)
    # a friction_start [s] at or after the end of a shortened run, dropped (config.tables.parse_loop)
    friction_cut: float | None = field(default=None, compare=False)

    @property
    def notes(self) -> tuple[str, ...]:
        """What a user should know of this scenario before it runs (its friction starting after
        its end); written into scenario.json and each run's summary.json too."""
        if self.friction_cut is None:
            return ()
        return (late_friction_note(self.friction_cut, self.loop.duration),)

    @property
    def sweep_field(self) -> str | None:
        """The one-field sweep's field ("table.key"); None for a grid, a Monte Carlo sample or no sweep."""
        return self.sweep.fields[0] if self.sweep and self.sweep.form == "values" else None

    @property
    def sweep_values(self) -> tuple[Any, ...]:
        """The one-field sweep's values, as written; () otherwise."""
        return tuple(r[0] for r in self.sweep.rows) if self.sweep and self.sweep_field else ()

    def resolved(self) -> dict[str, Any]:
        """Every setting, derived values included, as plain data (for scenario.json)."""
        out: dict[str, Any] = {"name": self.name, "kind": self.kind, "description": self.description,
                               "expected": self.expected, "source": self.source, "params": self.params.resolved(),
                               "numerics": asdict(self.numerics), "verdict": asdict(self.verdict)}
        if self.kind == "constant-speed":
            out["run"] = {"cases": list(self.cases), "cycles": self.cycles,
                          "record_rate_hz": self.loop.record_rate_hz}
        else:
            out["run"] = asdict(self.loop)
            duty = out["run"].pop("duty")
            if duty:  # a duty's points as JSON has them (lists); without one, run is as it always was
                out["run"]["duty"] = [list(pt) for pt in duty]
            out["controller"] = controller_table(self.controller, keep_none=True)
        if self.sweep:
            out["sweep"] = self.sweep.spec
        if self.varied:
            out["varied"] = dict(self.varied)
        if self.notes:
            out["notes"] = list(self.notes)
        return out

    def tables(self) -> dict[str, Any]:
        """The scenario as the nested tables of a scenario file (a new copy): as given to
        `from_dict`, or, for a scenario made otherwise, every field written out (the sweep left out)."""
        return copy.deepcopy(self.given) if self.given is not None else as_tables(self)

    def variants(self) -> list[tuple[str, "Scenario"]]:
        """(variant name, scenario) per sweep variant; the scenario itself when there is no sweep."""
        if not self.sweep:
            return [(self.name, self)]
        if self.sweep_variants is None:
            return list(_build_variants(as_tables(self), self.source, self.sweep, self.friction_cut is not None))
        return list(self.sweep_variants)

    def only(self, names: Sequence[str]) -> "Scenario":
        """This sweep with only the named variants, in the sweep's order (to record chosen ones)."""
        keep = set(names)
        return dataclasses.replace(self, sweep_variants=tuple((n, v) for n, v in self.variants() if n in keep))

    def sweep_table(self) -> list[dict[str, Any]]:
        """Each variant's varied values {"table.key": value}, in the order of `variants()`."""
        return [varied for _, varied in self.sweep.points()] if self.sweep else [{}]


def load(path: Path | str, batched: bool = False) -> Scenario:
    """Read and validate a scenario file; raise ScenarioError naming the file and field.

    `batched`: its sweep runs on the batched path, so the one-by-one limit of
    limits.MAX_RUNS_PER_COMMAND runs does not apply (limits.SWEEP_VALUES_MAX variants does)."""
    path = Path(path)
    return from_dict(read_toml(path, "scenario"), source=str(path), batched=batched)


def check_command(scenarios: Sequence[Scenario], record: bool = True, batched: bool = False) -> None:
    """What the scenarios of one command must satisfy together, checked before anything runs:
    distinct names (their folders would collide; also a file given twice), at most
    `limits.MAX_RUNS_PER_COMMAND` runs (unless `batched`), and recordings (when `record`) within
    `limits.DISK_LIMIT_BYTES`."""
    seen: dict[str, Scenario] = {}
    for s in scenarios:
        other = seen.get(s.name.casefold())  # casefold: "A" and "a" collide on macOS and Windows
        if other is not None:
            what = "is given twice" if other.source == s.source else f"has the name of {other.source} ({other.name!r})"
            raise fail(s.source, "scenario", f"name = {s.name!r}: the file {what}; its run folder would collide: "
                                              "give each scenario its own name, and each file once")
        seen[s.name.casefold()] = s
    if not batched:
        _check_run_count(scenarios)
    if record:
        _check_disk(scenarios)


def _check_run_count(scenarios: Sequence[Scenario]) -> None:
    runs = [len(s.sweep or (None,)) * (len(s.cases) if s.kind == "constant-speed" else 1) for s in scenarios]
    if sum(runs) > limits.MAX_RUNS_PER_COMMAND:
        n, s = max(zip(runs, scenarios), key=lambda x: x[0])
        raise fail(s.source, "sweep" if s.sweep else "scenario",
                    f"this command would run {sum(runs)} runs one by one ({n} from this file), more than "
                    f"{limits.MAX_RUNS_PER_COMMAND}: sweeps larger than that need "
                    f"the batched sweep path, or split the sweep into files of at most {limits.MAX_RUNS_PER_COMMAND} runs")


def _check_disk(scenarios: Sequence[Scenario]) -> None:
    sizes = []
    for s in scenarios:
        cases = len(s.cases) if s.kind == "constant-speed" else 1
        sizes.append((sum(limits.estimate_recording_bytes(v) for _, v in s.variants()) * cases, s))
    total = sum(n for n, _ in sizes)
    if total > limits.DISK_LIMIT_BYTES:
        n, s = max(sizes, key=lambda x: x[0])
        rate = s.loop.record_rate_hz
        rate_text = f"record_rate_hz = {rate:g} Hz" if rate is not None else "record_rate_hz = false (every step)"
        length = (f"duration = {s.loop.duration:g} s" if s.kind == "closed-loop" else f"cycles = {s.cycles}")
        raise fail(s.source, "run", f"{length} at {rate_text} records about {limits.gb(n)} "
                                     f"({limits.RECORDING_BYTES_PER_SAMPLE} bytes a sample in run.mcap + run.rrd); "
                                     f"this command would record {limits.gb(total)}, more than "
                                     f"{limits.gb(limits.DISK_LIMIT_BYTES)}: lower "
                                     "record_rate_hz, shorten the run, or run with --no-record")


def from_dict(raw: dict[str, Any], source: str = "<scenario>", batched: bool = False,
              late_friction: bool = False) -> Scenario:
    """Validate a scenario given as nested tables (what a TOML file parses to); `batched` as in
    `load`; `late_friction`: a stated friction_start at or after the run's end is dropped with a
    note instead of refused (the duration was shortened by a change: config.changes)."""
    check_nesting(raw, source)
    return _build(raw, source, allow_sweep=True, batched=batched, given=copy.deepcopy(raw), late_friction=late_friction)


def _build(raw: dict[str, Any], source: str, allow_sweep: bool, batched: bool = False,
           varied: dict[str, Any] | None = None, given: dict[str, Any] | None = None,
           late_friction: bool = False) -> Scenario:
    unknown = sorted(set(raw) - set(_TABLES))
    if unknown:
        hint = "".join(did_you_mean(u, _TABLES) for u in unknown[:1])
        raise ScenarioError(f"{source}: unknown table(s) {', '.join(unknown)}{hint}; allowed: {', '.join(_TABLES)}")
    head = _head(raw, source)
    numerics = parse_numerics(table_of(raw, "numerics", source), source)
    scenario = Scenario(**head, params=parse_params(table_of(raw, "params", source), source), numerics=numerics,
                        source=source, varied=varied or {}, given=given,
                        **_run_tables(raw, head["kind"], numerics, source, late_friction))
    sweep_table = table_of(raw, "sweep", source)
    if not sweep_table:
        _check_duration(scenario)
        return scenario
    if not allow_sweep:
        raise fail(source, "sweep", "a sweep cannot sweep itself")
    sweep = _sweep(sweep_table, scenario, source)
    scenario = dataclasses.replace(scenario, sweep=sweep)
    if not batched:  # a sweep too large to run one by one is refused before its variants are built
        _check_run_count([scenario])
    # every variant must be valid before anything runs; keep them for variants()
    return dataclasses.replace(scenario, sweep_variants=_build_variants(raw, source, sweep, late_friction))


def _head(raw: dict[str, Any], source: str) -> dict[str, Any]:
    """The [scenario] and [verdict] tables: name, kind, description, expected, verdict."""
    head = table_of(raw, "scenario", source)
    check_keys(head, ("name", "kind", "description", "expected"), source, "scenario")
    name, kind = head.get("name"), head.get("kind")
    problem = safe_name(name)
    if problem or not isinstance(name, str):  # safe_name refuses what is not a string
        raise fail(source, "scenario", f"name = {name!r} is not allowed: it {problem}; {NAME_RULE}")
    if kind not in KINDS:
        raise fail(source, "scenario", f"kind = {kind!r} is not allowed: must be one of {', '.join(KINDS)}")
    try:
        expected = expected_verdict(head.get("expected", "completes"), kind)
    except ValueError as exc:
        raise fail(source, "scenario", str(exc)) from None
    try:
        verdict = settings_from_table(table_of(raw, "verdict", source))
    except (VerdictSettingsError, TypeError) as exc:
        raise fail(source, "verdict", str(exc)) from None
    description = head.get("description", "")
    if limits.description_problem(description):
        raise fail(source, "scenario", str(limits.description_problem(description)))
    return {"name": name, "kind": kind, "description": description, "expected": expected, "verdict": verdict}


def _run_tables(raw: dict[str, Any], kind: str, numerics: Numerics, source: str,
                late_friction: bool = False) -> dict[str, Any]:
    """The [run] table, and [controller] for a closed loop: the Scenario fields they give."""
    run_raw = table_of(raw, "run", source)
    check_keys(run_raw, RUN_KEYS[kind], source, "run")
    rate = record_rate(run_raw, source)
    if rate is not None:
        try:
            record_every(run_raw.get("record_rate_hz", rate), numerics.timestep)  # the value as written
        except RunConfigError as exc:
            raise fail(source, "run", str(exc)) from None
    if kind == "closed-loop":
        loop = parse_loop(run_raw, rate, numerics.timestep, source, late_friction, duties.of_scenario(raw, source, kind))
        try:
            controller = parse_controller(table_of(raw, "controller", source), numerics, loop.plant)
        except ControllerTableError as exc:
            raise fail(source, "controller", str(exc)) from None
        if loop.duration < 1.0 / controller.rate_hz:
            raise fail(source, "run", f"duration = {loop.duration!r} is not allowed: must last at least one controller "
                                       f"period 1 / rate_hz = {1.0 / controller.rate_hz:g} s")
        return {"loop": loop, "controller": controller, "friction_cut": friction_cut(run_raw, loop)}
    if "controller" in raw:
        raise fail(source, "controller", "is not allowed in a constant-speed scenario (the crank motion is prescribed)")
    duties.of_scenario(raw, source, kind)  # refused here
    cases = run_raw.get("cases", list(CASE_NAMES))
    if not (isinstance(cases, list) and cases and all(c in CASE_NAMES for c in cases)
            and len(set(cases)) == len(cases)):
        raise fail(source, "run", f"cases = {cases!r} is not allowed: must be a non-empty list of "
                                   f"{', '.join(CASE_NAMES)}, each once")
    cycles = run_raw.get("cycles", 2)
    lo, hi = limits.CYCLES_RANGE
    if not is_whole(cycles) or not lo <= cycles <= hi:
        raise fail(source, "run", f"cycles = {cycles!r} is not allowed: must be an integer in [{lo}, {hi}]")
    return {"cases": tuple(cases), "cycles": cycles, "loop": LoopSettings(record_rate_hz=rate)}


def _build_variants(raw: dict[str, Any], source: str, sweep: Sweep,
                    late_friction: bool = False) -> tuple[tuple[str, Scenario], ...]:
    """Each variant of `sweep` validated as a scenario of its own (tables `raw` with its values)."""
    base = {k: v for k, v in raw.items() if k != "sweep"}
    out = []
    for name, varied in sweep.points():
        variant = dict(base)  # only the tables a variant changes are copied
        for target, value in varied.items():
            table, key = target.split(".", 1)
            variant[table] = {**variant.get(table, {}), key: value}
        try:
            scenario = _build(variant, source, allow_sweep=False, varied=varied, given=variant,
                              late_friction=late_friction)
        except ScenarioError as exc:
            given = ", ".join(f"{k} = {v!r}" for k, v in varied.items())
            hint = (" (a drawn value can leave the field's allowed range: narrow the normal's std, or keep a "
                    "uniform's low and high within the range)" if sweep.form == "monte-carlo" else "")
            raise ScenarioError(f"{exc}; in sweep variant {name}: {given}{hint}") from None
        out.append((name, scenario))
    return tuple(out)


def _sweep(table: dict[str, Any], scenario: Scenario, source: str) -> Sweep:
    """The [sweep] table's variants (sweep_spec), the form checked, the variants not yet built."""
    check_keys(table, sweep_spec.KEYS, source, "sweep")
    try:
        return sweep_spec.parse(table, scenario.kind, lambda target: _own_value(scenario, target))
    except sweep_spec.SweepError as exc:
        raise fail(source, "sweep", str(exc)) from None


def _own_value(s: Scenario, target: str) -> Any:
    """The scenario's value of a sweep field "table.key": derived where the file leaves it out
    (crank_com r_S1, crank_inertia I_S1, spring_stiffness k by eq. 14); None when it has none."""
    table, key = target.split(".", 1)
    derived = {"crank_com": "r_S1", "crank_inertia": "I_S1", "spring_stiffness": "k"}
    if table == "params":
        return getattr(s.params, derived.get(key, key))
    if table == "run" and key == "cycles":
        return s.cycles
    return getattr({"numerics": s.numerics, "run": s.loop, "controller": s.controller}[table], key, None)


def _check_duration(s: Scenario) -> None:
    """A constant-speed run's simulated time within limits.DURATION_MAX_S (the closed loop's
    duration is checked with the [run] table). The checks that need the model (it compiles, a run's
    memory fits) are the runner's preflight (runner.preflight), not the loader's."""
    duration = limits.run_duration_s(s)
    if s.kind == "constant-speed" and duration > limits.DURATION_MAX_S:
        raise fail(s.source, "run", f"cycles = {s.cycles} at design_speed = {s.params.design_speed:g} rad/s last "
                                     f"{duration:.4g} s, more than {limits.DURATION_MAX_S:g} s: "
                                     "use fewer cycles or a higher [params] design_speed")
