"""The Python API: load a scenario, change fields, run it or its sweep, read the results.

    import scotch_yoke_sim as sy
    sc = sy.load_scenario("paper_closed_loop")            # a shipped name, a TOML path, or a dict
    sc = sy.with_values(sc, {"run.duration": 5.0})         # validated again, like a file
    result = sy.run_scenario(sc, out="logs/try")           # -> Result (verdict, figures, signals, paths)
    sweep = sy.run_sweep(sy.load_scenario("my_sweep.toml"))   # -> SweepResult (a table)

Runs go through the same functions as `scotch-yoke run` (scenario validation and
`check_command`, the output folder's preflight, `runner.folders.run_into_folders`, the batched
runner and Dask), so a run from Python writes the same files as the command; its `out` is a
parent folder, holding out/<scenario>/ as a study's folder does (`scotch-yoke run NAME --out D`
writes one scenario into D itself). Errors are raised, never
printed: ScenarioError (a field that is not allowed, naming it and what is allowed),
OutputError (an output folder that cannot take the scenario), LiveError (a live target that
cannot be used); in each case nothing has run or been written.
"""

from __future__ import annotations

import contextlib
import copy
import reprlib
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping

import mujoco

from .config.settings import CASES
from .model.friction import friction_model
from .model.plant import Plant
from .model.spec import FRICTION_FIELDS, FRICTION_NUMERIC, build_spec
from .reports import sweep_table as tables
from .rundir.lock import FolderRefused, claim
from .rundir.preflight import out_problem
from .runner.closed_loop import reference
from .runner.folders import run_into_folders
from .runner.in_memory import run_in_memory
from .sim import mujoco_log
from .results import Result, RunResult, SweepResult
from .config.scenario import Scenario, ScenarioError, check_command, from_dict, load
from .config.tables import check_nesting
from .config.changes import with_changes
from .runner.preflight import check_runnable
from .config.files import resolve, shown
from .runner.distributed import check_scheduler, require_dask, run_distributed
from .runner.sweep import run_batch
from .runner.sweep_folder import CheckpointedSweep, ResumeError
from .reports.sweep_report import write_sweep
from .reports.sweep_table import Row
from .recording.live import LiveRequest
from .errors import Error

LiveOption = bool | str | None
"""`live=`: False/None off; True: a viewer spawned here (a display) or a server with the web
viewer on 127.0.0.1:9876/9090 (none); a string: the address of a running viewer
(rerun+http://HOST:PORT/proxy, HOST:PORT or PORT), like `--connect`."""


class OutputError(Error, ValueError):
    """An output folder that cannot take the scenario (it holds it already, or cannot be made)."""


def load_scenario(source: str | Path | Mapping[str, Any] | Scenario) -> Scenario:
    """A validated scenario from a shipped scenario's name ("paper_closed_loop"; `scotch-yoke
    list`), a TOML file's path, or its tables as a dict ({"scenario": {"name": ..., "kind":
    ...}, "run": {...}, ...}, see docs/scenarios.md). ScenarioError naming the field otherwise."""
    if isinstance(source, Scenario):
        return source
    if isinstance(source, Mapping):
        check_nesting(source, "<dict>")  # before the copy: copying a value nested thousands deep recurses
        return from_dict(copy.deepcopy(dict(source)), source="<dict>", batched=True)

    return load(resolve(source, "scenario"), batched=True)


def with_values(scenario: Scenario | str | Path | Mapping[str, Any], changes: Mapping[str, Any]) -> Scenario:
    """A copy of `scenario` with fields changed, validated again as a whole.

    `changes`: {"table.key": value}, e.g. {"params.yoke_mass": 7.0, "run.duration": 0.5,
    "controller.T_P": 0.2} (SI units, as in a scenario file); a value None removes the field
    (back to its default, e.g. spring_stiffness to eq. 14's k). A key without a dot replaces or,
    with None, removes a whole table ({"sweep": None}: no sweep)."""
    if not isinstance(changes, Mapping):
        raise TypeError(f"changes = {changes!r:.80} is not allowed: must be a mapping {{'table.key': value}}, "
                        "e.g. {'params.yoke_mass': 7.0}")
    scenario = load_scenario(scenario)
    return with_changes(scenario, changes, source=_call("with_values", scenario, changes))


def _call(function: str, scenario: Scenario, changes: Mapping[str, Any]) -> str:
    """How an error names an API call as its source: `with_values('paper_closed_loop', {...})`,
    the scenario by its shipped name or its own source (a file, "<dict>"), the changes shortened."""
    short = reprlib.Repr()
    short.maxdict, short.maxstring, short.maxother, short.maxlevel = 6, 60, 60, 3
    return f"{function}({shown(scenario.source)!r}, {short.repr(dict(changes))})"


def compile_model(scenario: Scenario | str | Path | Mapping[str, Any], case: str | None = None) -> mujoco.MjModel:
    """The MuJoCo model a run of `scenario` steps, compiled with its [params] and [numerics], for
    scripts, notebooks, `python -m mujoco.viewer` or a loop of one's own (`mujoco.mj_step`).

    It holds one keyframe, "start": the state the run starts from (crank at rest angle 0, turning
    at the run's initial speed, the loop closed), so `mujoco.mj_resetDataKeyframe(model, data, 0)`
    puts a new MjData where the run began. A closed loop's crank is driven through
    `data.ctrl[0]` (the motor on joint O, N m; a run's `tau` column is what its controller
    applied); its drive equality is inactive. A constant-speed scenario has one model per case
    (`case`: one of its [run] cases, default the first): its crank is held by the drive equality,
    whose target `model.eq_data[drive, 0]` moves every step (phi0 + w t, led by the constraint's
    lag). The crank's bearing friction (eq. 20-21), the slot's and rail's friction and the moving
    drive target are in the model, as the engine plugin scotch_yoke.crank_friction
    (scotch_yoke_sim.model.plugin), armed from the run's friction start (its custom numeric
    `scotch_yoke_crank_friction`, model.plant.FRICTION_FIELDS), so a plain `mj_step` loop has them
    as the run had them (the plugin writes the next step's target and levels into the model).
    Where the plugin is not available (model.plugin.why_not()), or for a friction model other than
    the built-in "wilson-sadler", the model has none of them: add the run's `fric_O` + `fric_A` in
    `data.qfrc_applied` at joint O, set its slot and rail levels in `model.dof_frictionloss` and
    the target each step."""
    sc = load_scenario(scenario)
    params, speed, friction_start = sc.params, None, sc.loop.friction_start
    if sc.kind == "constant-speed":
        name = sc.cases[0] if case is None else case
        if name not in sc.cases:
            raise ScenarioError(f"{shown(sc.source)}: case = {name!r} is not allowed: must be one of {list(sc.cases)}")
        chosen = next(c for c in CASES if c.name == name)
        params, friction_start = params.replace(springs=chosen.springs), 0.0 if chosen.friction else None
        speed = params.design_speed
    elif case is not None:
        raise ScenarioError(f"{shown(sc.source)}: case = {case!r}: a closed-loop scenario has no cases")
    plant = Plant(params, sc.numerics)  # the run's own start, on the run's own model
    plant.start(0.0, speed if speed is not None else reference(params, sc.loop)[1], speed)
    spec = build_spec(params, sc.numerics)
    spec.add_key(name="start", time=0.0, qpos=plant.data.qpos.copy(), qvel=plant.data.qvel.copy())
    drive = spec.equality("drive")
    drive.active = bool(plant.data.eq_active[plant.eq_drive])
    drive.data = plant.model.eq_data[plant.eq_drive].copy()
    model: mujoco.MjModel = spec.compile()
    adr = int(model.numeric_adr[model.numeric(FRICTION_NUMERIC).id])
    numeric = plant.model.numeric_data[plant.friction_numeric:plant.friction_numeric + len(FRICTION_FIELDS)].copy()
    native = plant.has_plugin and getattr(friction_model(params.friction_model), "native", False)
    if friction_start is not None and native:
        numeric[FRICTION_FIELDS.index("t_on")] = friction_start - 0.5 * model.opt.timestep  # as the step kernel arms it
        numeric[FRICTION_FIELDS.index("armed")] = 1.0
    if speed is not None and native:  # the drive's target moves as the step kernel moves it
        numeric[FRICTION_FIELDS.index("driven")] = 1.0
        numeric[FRICTION_FIELDS.index("drive_target0")] = plant.model.eq_data[plant.eq_drive, 0]  # phi0 + lead w
        numeric[FRICTION_FIELDS.index("drive_speed")] = speed
    model.numeric_data[adr:adr + len(FRICTION_FIELDS)] = numeric
    return model


def run_scenario(scenario: Scenario | str | Path | Mapping[str, Any], *, out: str | Path | None = None, record: bool = True,
        live: LiveOption = False, log: Callable[[str], None] | None = None) -> Result:
    """Run a scenario (no sweep: see run_sweep): into `out`/<scenario>/ (its runs' folders inside,
    as in a study's folder), or, with `out` None, in memory only (nothing written anywhere;
    `folder` and `paths` empty).

    out: the output folder (e.g. "logs/try"); it must not hold the scenario yet. None: no files.
    record: write run.mcap and run.rrd (the command's --no-record is record=False); needs `out`.
    live: stream every run to a Rerun viewer while it runs (LiveOption; needs `out` and record).
    log: called with each status line (default: silent).
    Returns a Result; its runs keep their full-rate windows (signals("window"))."""
    _check_flags(record=record)
    sc = load_scenario(scenario)
    if sc.sweep is not None:
        raise ScenarioError(f"{shown(sc.source)}: [sweep] {sc.name} is a sweep of {len(sc.sweep)} variants: run it with "
                            "run_sweep(), or drop the sweep with with_values(scenario, {'sweep': None})")
    if out is None:
        if live:
            raise ValueError("live streams the runs' Rerun recordings, which out=None does not write: give out=")
        check_command([sc], record=False)
        check_runnable([sc])
        with mujoco_log.nowhere_but_console():
            runs = run_in_memory(sc)
        return Result(sc.name, sc.kind, None, tuple(_run_result(r, sc.expected) for r in runs))
    check_command([sc], record=record)
    check_runnable([sc])
    folder = Path(out)
    with _claim(folder, [sc.name]):
        live_url = _live_url(live, record, log)
        with mujoco_log.nowhere_but_console():
            outcome = run_into_folders(sc, folder, record=record, log=log or _silent, live=live_url, keep_signals=True)
    return Result(sc.name, sc.kind, outcome.dir, tuple(_run_result(r, sc.expected) for r in outcome.runs))


def run_sweep(scenario: Scenario | str | Path | Mapping[str, Any], *, out: str | Path | None = None,
              record_variants: bool = False, threads: int = 0, workers: int | None = None,
              scheduler: str | None = None, client: Any = None, chunk_size: int = 64, live: LiveOption = False,
              log: Callable[[str], None] | None = None, resume: bool = False,
              trust_scheduler: bool = False) -> SweepResult:
    """Run a sweep's variants into one table, written to `out`/<scenario>/<scenario>.parquet
    and .csv with its plots and report.md / report.html, as `scotch-yoke run SWEEP.toml
    --batched` (or --workers, --scheduler) does; with `out` None the table is returned and
    nothing is written.

    record_variants: run the variants one by one, each into its own recorded run folder (at
        most 1000), instead of batched with nothing recorded; `live` needs it (and `out`).
    threads: threads of the batched runner here (0: every CPU).
    workers / scheduler / client: run on Dask instead, a LocalCluster of `workers` processes here,
        the cluster of the scheduler at that address (tcp://host:8786), or that of a
        dask.distributed.Client of the caller's (left open), in chunks of `chunk_size`;
        Dask is the `dask` extra (pip install 'scotch-yoke-sim[dask]'): without it, an ImportError
        (runner.distributed.DaskMissing) saying so, before anything runs.
    trust_scheduler: allow a `scheduler` on another machine (Dask's scheduler can run code in
        this process); the address is checked (tcp://HOST:PORT, answering) before anything runs.
    resume: continue the unfinished sweep in out/<name> (one that raised, or was interrupted):
        only its missing variants run. Finished rows are kept as they come (runner.sweep_folder),
        so an exception leaves them, and `<name>.partial.parquet`, in out/<name>.
    The output folder is this call's while it runs (rundir.lock): OutputError if another
    command or call holds it.
    """
    _check_flags(record_variants=record_variants)
    sc = load_scenario(scenario)
    if sc.sweep is None:
        raise ScenarioError(f"{shown(sc.source)}: [sweep] {sc.name} has no sweep: run it with run_scenario()")
    dask = _check_sweep_options(workers, scheduler, client, chunk_size, threads, record_variants, live, resume, out)
    if dask:
        require_dask()  # DaskMissing (an ImportError) naming the extra, before anything is checked or written
    if scheduler is not None:
        check_scheduler(scheduler, trust=trust_scheduler)  # SchedulerError (a ValueError) saying why not
    check_command([sc], record=record_variants, batched=not record_variants)
    check_runnable([sc])
    if out is None:
        return SweepResult(sc.name, sc.expected, None, tables.to_arrow(
            _sweep_rows(sc, sc.variants(), threads, workers, scheduler, client, chunk_size, log or _silent)))
    folder = Path(out)
    with _claim(folder, [] if resume else [sc.name]):
        if not record_variants:
            return _checkpointed_sweep(sc, folder, resume, threads, workers, scheduler, client, chunk_size, log or _silent)
        live_url = _live_url(live, True, log)
        with mujoco_log.nowhere_but_console():
            outcome = run_into_folders(sc, folder, record=True, log=log or _silent, live=live_url)
        rows = _rows(sc, outcome.runs)
        base = folder / sc.name
        write_sweep(rows, base, sc, ran="one by one, each variant recorded")  # table, plots, report.md
    return SweepResult(sc.name, sc.expected, base, tables.to_arrow(rows))


def _check_sweep_options(workers: int | None, scheduler: str | None, client: Any, chunk_size: int, threads: int,
                         record_variants: bool, live: LiveOption, resume: bool, out: str | Path | None) -> bool:
    """run_sweep's options that go together, ValueError otherwise; whether it runs on Dask."""
    if workers is not None and (not isinstance(workers, int) or workers < 1) or chunk_size < 1 or threads < 0:
        raise ValueError(f"workers = {workers!r}, chunk_size = {chunk_size!r}, threads = {threads!r}: workers and "
                         "chunk_size must be at least 1, threads at least 0")
    dask = sum(x is not None for x in (workers, scheduler, client))
    if dask > 1:
        raise ValueError("give one of workers, scheduler and client (each runs the sweep on Dask)")
    if dask and (record_variants or threads):
        raise ValueError("workers, scheduler or client run on Dask, batched: record_variants and threads are for a run here")
    if live and not record_variants:
        raise ValueError("live streams recorded runs: give record_variants=True with it")
    if resume and (out is None or record_variants):
        raise ValueError("resume continues a batched sweep's table in out/<name>: give out=, without record_variants")
    if out is None and record_variants:
        raise ValueError("record_variants writes a run folder per variant: give out= with it")
    return bool(dask)


def _checkpointed_sweep(sc: Scenario, folder: Path, resume: bool, threads: int, workers: int | None,
                        scheduler: str | None, client: Any, chunk_size: int, log: Callable[[str], None]) -> SweepResult:
    """The batched sweep into folder/<name>, its rows kept as they finish (runner.sweep_folder),
    as the command does: an exception leaves the partial table and the rows for `resume=True`."""
    try:
        sweep = CheckpointedSweep(sc, folder, resume=resume)
    except ResumeError as exc:  # said for --resume; here it is resume=True, out=
        raise OutputError(str(exc).replace("--resume ", "resume=True, out=", 1).replace("--out", "out=")) from None
    try:
        _sweep_rows(sc, sweep.todo, threads, workers, scheduler, client, chunk_size, log, sweep.add)
    except BaseException:
        sweep.keep_partial()
        raise
    sweep.finish()
    return SweepResult(sc.name, sc.expected, sweep.folder, tables.to_arrow(sweep.rows()))


def _sweep_rows(sc: Scenario, variants: list, threads: int, workers: int | None, scheduler: str | None, client: Any,
                chunk_size: int, log: Callable[[str], None], on_rows: Callable[[list], None] | None = None):
    """The one place the API enters the batched sweep (scotch_yoke_sim.runner.sweep, distributed), as
    commands.sweep does: one tables.Row per variant, in order; `on_rows` as they finish."""
    if workers is None and scheduler is None and client is None:
        return run_batch(variants, nthread=threads, on_rows=on_rows)
    return run_distributed(variants, chunk_size=chunk_size, workers=workers, scheduler=scheduler, client=client,
                           on_chunk=lambda done, total: log(f"{sc.name}: chunk {done} of {total} back"), log=log,
                           on_rows=on_rows)


def _rows(sc: Scenario, runs) -> list:
    """Table rows of a sweep run one by one: a variant's runs (constant speed: its cases, their
    figures as "<case>.<figure>"), its folder, the first unexpected verdict (else the expected)."""

    varied = dict(zip([n for n, _ in sc.variants()], sc.sweep_table()))
    by_variant: dict[str, list] = {}
    for r in runs:
        by_variant.setdefault(r.variant, []).append(r)
    rows = []
    for name, rs in by_variant.items():
        figures = {(f"{r.case}.{k}" if r.case else k): v for r in rs for k, v in r.figures.items()}
        bad = [r for r in rs if r.verdict != sc.expected]
        reason = "; ".join(f"{r.name}: {r.reason}" for r in rs if not r.complete) or None
        folder = rs[0].dir if not rs[0].case else rs[0].dir.parent
        rows.append(Row(name, varied.get(name, {}), bad[0].verdict if bad else sc.expected,
                        all(r.complete for r in rs), reason, figures, {"folder": str(folder)}))
    return rows


def _run_result(r, expected: str) -> RunResult:
    return RunResult(r.name, r.dir, r.verdict, expected, r.complete, r.reason, dict(r.figures), r.wall_seconds,
                     r.variant, r.case, r.signals)


@contextlib.contextmanager
def _claim(folder: Path, names: list[str]) -> Iterator[None]:
    """The output folder held for this call (rundir.lock); OutputError when it cannot be."""
    why = out_problem(folder, "out=")
    if why:
        raise OutputError(why)
    try:
        lock = claim(folder, names, "the Python API (scotch_yoke_sim.api)", option="out=")
    except FolderRefused as exc:
        raise OutputError(str(exc)) from None
    try:
        yield
    finally:
        lock.release()


def _live_url(live: LiveOption, record: bool, log) -> str | None:
    """The gRPC URL runs stream to, started or checked now (LiveError), or None."""
    if live is None or live is False:
        return None
    if not record:
        raise ValueError("live streams the run's Rerun recording: it needs record=True")

    target = LiveRequest(connect=None if live is True else str(live)).start()
    (log or print)(target.describe())
    return target.url


def _check_flags(**flags: Any) -> None:
    """TypeError naming a flag that is not a bool (record="no" would record: a non-empty string is true)."""
    for name, value in flags.items():
        if not isinstance(value, bool):
            raise TypeError(f"{name} = {value!r:.80} is not allowed: must be True or False")


def _silent(_: str) -> None:
    pass
