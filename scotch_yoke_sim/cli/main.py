"""The `scotch-yoke` command: the paper's study, scenarios, reports, checks, controller gains.

    scotch-yoke                      the paper's whole study (scenarios/paper_study.toml)
    scotch-yoke study [FILE|NAME]    a study file: a list of scenario files
    scotch-yoke run SCENARIO...      scenario files, or shipped scenarios by name
    scotch-yoke list                 the shipped scenarios and studies
    scotch-yoke show SCENARIO        a scenario resolved: every parameter, derived ones too
    scotch-yoke check                the paper's numbers and the closed forms, pass or fail
    scotch-yoke report RUN_DIR       re-render a finished folder's figures and report
    scotch-yoke view RUN_DIR         open a run's recording in the Rerun viewer
    scotch-yoke recover RUN_DIR      repair the folder of a killed run (exit 0 recovered, 1 nothing
                                     to recover or failed, 2 no such folder)
    scotch-yoke gains [--tp T --tr T]  the controller design for horizons T_P, T_R [s]
    scotch-yoke design [SCENARIO] [--speed W | --range W_MIN W_MAX | --band LOW HIGH]
                                     springs for a speed range, checked by batched simulation
    scotch-yoke off-design-study [SCENARIO]
                                     springs tuned for one speed, run at 0.5 to 1.5 times it
    scotch-yoke tolerance-study [SCENARIO]
                                     manufacturing tolerances: Monte Carlo and sensitivity
    scotch-yoke controller-study [--out DIR] [--quick]  T_P = T_R, controller rate and encoder
                                     swept on the MuJoCo plant; stability by simulation and poles

Exit codes: 0 every run got the verdict its scenario expects (settled or held, or e.g. diverged
where a scenario demonstrates an instability), or every check holds; 1 a run did not (its
summary.json says why), or a check failed; 2 bad input (nothing simulated) or an output folder
that cannot be written; 130 interrupted (Ctrl-C), 143 terminated (SIGTERM), 129 (SIGHUP, the
terminal closed): 128 + the signal number, after the run under way has been closed and
summarised (scotch_yoke_sim.sim.interrupts says what each signal does); 141 the output pipe was closed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..model import resources
from ..sim import interrupts as signals  # nothing heavy: mujoco, rerun and matplotlib load inside main()

DEFAULT_STUDY = resources.shipped_scenarios()["paper_study"]


EXIT_CODES = """exit codes:
  0    every run got the verdict its scenario expects, or every check holds
  1    a run did not (its summary.json says why), or a check failed
  2    bad input (nothing simulated), or an output folder that cannot be written
  129  SIGHUP (the terminal closed), after the run under way is closed and summarised
  130  interrupted (Ctrl-C), likewise
  141  the output pipe was closed (e.g. | head)
  143  terminated (SIGTERM), likewise"""


EXIT_CODES_STUDY = """exit codes:
  0    every simulated figure within its tolerance of the closed form
  1    one is not (report.md and the table say which)
  2    bad input: nothing simulated, nothing written
  130  interrupted (Ctrl-C); 143 terminated (SIGTERM); 129 SIGHUP"""


class _Formatter(argparse.RawDescriptionHelpFormatter, argparse.ArgumentDefaultsHelpFormatter):
    """Defaults shown, the exit-code list kept as written."""


def _parser() -> argparse.ArgumentParser:
    from .._version import __version__

    fmt = _Formatter
    ap = argparse.ArgumentParser(prog="scotch-yoke", description=__doc__.split("\n\n")[0] + "\n\nWithout a command: "
                                 "run the paper's study (like `scotch-yoke study`).", epilog=EXIT_CODES,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    _output_options(ap)  # for the bare command, which runs the paper's study
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    st = sub.add_parser("study", help="run a study file (default: the paper's study)", formatter_class=fmt, epilog=EXIT_CODES)
    st.add_argument("file", nargs="?", default="paper_study",
                    help="study file (a [study] table listing scenario files), or a shipped study's name")
    rn = sub.add_parser("run", help="run scenario files or shipped scenarios by name", formatter_class=fmt, epilog=EXIT_CODES)
    rn.add_argument("files", nargs="+", metavar="SCENARIO",
                    help="scenario file (TOML), or the name of a shipped scenario (see `scotch-yoke list`)")
    dask = rn.add_mutually_exclusive_group()
    dask.add_argument("--batched", action="store_true",
                      help="the default for a scenario with a [sweep]: its variants batched here (mujoco.batch) into "
                           "one table (Parquet + CSV) and plots, none recorded but those of --record-variants")
    dask.add_argument("--one-by-one", action="store_true",
                      help="run each sweep variant as a run of its own (folder, recordings, report), at most "
                           "1000 runs a command")
    dask.add_argument("--workers", type=int, metavar="N", default=None,
                      help="run the sweeps on a Dask LocalCluster of N worker processes here, into one table each")
    dask.add_argument("--scheduler", metavar="ADDRESS", default=None,
                      help="run the sweeps on the Dask cluster of that scheduler (tcp://host:8786), into one table each")
    rn.add_argument("--record-variants", metavar="LIST", default=None,
                    help="sweep variants to run again as single runs with recordings (MCAP, Rerun) beside the table: "
                         "comma-separated variant names or 0-based indices, or 'all'")
    rn.add_argument("--chunk-size", type=int, default=16, metavar="N", help="variants per Dask task")
    rn.add_argument("--threads", type=int, default=0, metavar="N", help="threads of a batched run (0: all CPUs)")
    for p in (st, rn):
        _output_options(p)
    ls = sub.add_parser("list", help="list the shipped scenarios and studies with their descriptions")
    ls.add_argument("--json", action="store_true", help="as JSON")
    sh = sub.add_parser("show", help="print a scenario resolved: every parameter, derived ones, the controller design")
    sh.add_argument("scenario", metavar="SCENARIO", help="scenario file, or the name of a shipped scenario")
    sh.add_argument("--json", action="store_true", help="as JSON (scenario.json's content and the design) instead of TOML")
    ck = sub.add_parser("check", help="check the paper's numbers and the closed forms against the simulation",
                        epilog=EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter)
    ck.add_argument("--json", action="store_true", help="the checks as JSON")
    rp = sub.add_parser("report", help="re-render a finished folder's figures and report.md/html, without simulating")
    rp.add_argument("run_dir", metavar="RUN_DIR", type=Path, help="a study, scenario or run folder of a finished run")
    rp.add_argument("--no-figures", action="store_true", help="rewrite the reports only, keep the figures")
    vw = sub.add_parser("view", help="open a run folder's run.rrd in the Rerun viewer")
    vw.add_argument("run_dir", metavar="RUN_DIR", type=Path, help="a run folder (holding run.rrd)")
    rc = sub.add_parser("recover", help="repair the folder of a killed run (run.mcap.part left, no summary.json)")
    rc.add_argument("run_dir", metavar="RUN_DIR", type=Path, help="the killed run's folder")
    dg = sub.add_parser("design", help="size the springs for a speed range and check the design by simulation",
                        formatter_class=fmt, epilog=EXIT_CODES)
    dg.add_argument("scenario", nargs="?", default=None, metavar="SCENARIO",
                    help="scenario file or shipped scenario whose [params] is the mechanism (default: the paper's)")
    dg.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                    help="change a [params] field of the mechanism, e.g. --param yoke_mass=6.0 (repeatable)")
    speeds = dg.add_mutually_exclusive_group()
    speeds.add_argument("--speed", type=float, metavar="W", help="one crank speed [rad/s] (default: design_speed)")
    speeds.add_argument("--range", type=float, nargs=2, metavar=("W_MIN", "W_MAX"), dest="w_range",
                        help="the speed range [rad/s]")
    speeds.add_argument("--band", type=float, nargs=2, metavar=("LOW", "HIGH"),
                        help="the speed range as fractions of the mechanism's design_speed, e.g. 0.8 1.2")
    dg.add_argument("--points", type=int, default=5, help="speeds of the verification across the range, ends included")
    dg.add_argument("--cycles", type=int, default=2, help="crank revolutions per verification run (the last analysed)")
    dg.add_argument("--no-verify", action="store_true", help="print the closed-form design only, simulate nothing")
    dg.add_argument("--threads", type=int, default=0, metavar="N", help="threads of the batched verification (0: all CPUs)")
    dg.add_argument("--json", action="store_true", help="the design and its verification as one JSON document")
    from . import off_design, tolerance  # design studies: their options live beside them

    off_design.add_parser(sub, fmt, EXIT_CODES_STUDY)
    tolerance.add_parser(sub, fmt, EXIT_CODES_STUDY)
    gn = sub.add_parser("gains", help="print the controller design for T_P and T_R", formatter_class=fmt)
    gn.add_argument("--tp", type=float, default=1.0, help="regulator horizon T_P [s]")
    gn.add_argument("--tr", type=float, default=1.0, help="observer horizon T_R [s]")
    from .controller_study import add_parser as controller_study_parser

    controller_study_parser(sub, fmt, EXIT_CODES)
    return ap


def _output_options(p: argparse.ArgumentParser) -> None:
    # SUPPRESS: an option given before the subcommand is not reset by the subcommand's default
    p.add_argument("--out", type=Path, default=argparse.SUPPRESS,
                   help="output folder, which must not hold these scenarios yet (default: logs/<date-time>-<name>)")
    p.add_argument("--no-record", action="store_true", default=argparse.SUPPRESS, help="skip the MCAP and Rerun recordings")
    live = p.add_mutually_exclusive_group()
    live.add_argument("--live", action="store_true", default=argparse.SUPPRESS,
                      help="stream each run to a Rerun viewer while it runs: a viewer spawned here where there is a "
                           "display, else a gRPC server and the web viewer on 127.0.0.1 (the address is printed)")
    live.add_argument("--connect", metavar="ADDRESS", default=argparse.SUPPRESS,
                      help="stream each run, while it runs, to the Rerun viewer or server already running at ADDRESS "
                           "(rerun+http://HOST:PORT/proxy, HOST:PORT or PORT)")
    p.add_argument("--live-port", type=int, metavar="PORT", default=argparse.SUPPRESS,
                   help="gRPC port of the viewer or server --live starts on 127.0.0.1 (default 9876)")
    p.add_argument("--web-port", type=int, metavar="PORT", default=argparse.SUPPRESS,
                   help="port of the web viewer --live serves where there is no display (default 9090)")
    level = p.add_mutually_exclusive_group()
    level.add_argument("-q", "--quiet", dest="level", action="store_const", const="quiet", default=argparse.SUPPRESS,
                       help="print errors only")
    level.add_argument("-v", "--verbose", dest="level", action="store_const", const="verbose", default=argparse.SUPPRESS,
                       help="print every table in full")
    level.add_argument("--json", dest="level", action="store_const", const="json", default=argparse.SUPPRESS,
                       help="print the runs' summaries as one JSON document on stdout (status lines on stderr)")


def main(argv: list[str] | None = None) -> int:
    """The command; returns its exit code. SIGINT, SIGTERM and SIGHUP stop it at any moment,
    imports included, without a traceback (exit 128 + the signal number); the signal handlers
    it installs are removed again when it returns."""
    try:
        with signals.handle_signals():
            from ..sim import mujoco_log

            with mujoco_log.nowhere_but_console():  # no MUJOCO_LOG.TXT in the user's folder; runs log to theirs
                return _main(argv)
    except KeyboardInterrupt as exc:  # outside a run: while importing, loading, or between runs
        print(f"scotch-yoke: {signals.describe(exc)}", file=sys.stderr)
        return signals.exit_code(exc)


def _main(argv: list[str] | None) -> int:
    args = _parser().parse_args(argv)
    from .console import Console
    from .execute import guard

    console = Console(getattr(args, "level", "normal"))
    live, code = _live(args, console)
    if code:
        return code
    if args.command in (None, "study"):
        return guard(_study, getattr(args, "file", "paper_study"), getattr(args, "out", None),
                     getattr(args, "no_record", False), console, live)
    if args.command == "run":
        if args.one_by_one:
            if args.record_variants is not None:
                console.error("--record-variants chooses variants of a batched sweep; with --one-by-one every "
                              "variant is recorded already (or none, with --no-record)")
                return 2
            return guard(_run, args.files, getattr(args, "out", None), getattr(args, "no_record", False), console, live)
        return guard(_run_batched, args, console, live)
    if args.command == "list":
        from . import listing

        return guard(listing.command, console, args.json)
    if args.command == "show":
        return guard(_show, args.scenario, args.json, console)
    if args.command == "check":
        from . import check

        return guard(check.command, console, args.json)
    if args.command == "report":
        from . import report

        return guard(report.command, args.run_dir, console, not args.no_figures)
    if args.command == "view":
        from ..recording import view

        return view(args.run_dir)
    if args.command == "design":
        from . import design

        return guard(design.command, console, args.scenario, args.param, args.speed, args.w_range, args.band,
                     args.points, args.cycles, not args.no_verify, args.json, args.threads)
    if args.command in ("off-design-study", "tolerance-study"):
        from . import off_design, tolerance

        return guard((off_design if args.command == "off-design-study" else tolerance).command, console, args)
    if args.command == "recover":
        return _recover(args.run_dir)
    if args.command == "controller-study":
        from . import controller_study

        return guard(controller_study.command, args, console)
    return _gains(args.tp, args.tr)


def _live(args, console):
    """(the LiveRequest of --live / --connect / --live-port / --web-port or None, exit code 2 if
    they are not allowed, else 0). Nothing is contacted here (execute starts it)."""
    wants = getattr(args, "live", False) or getattr(args, "connect", None) is not None
    ports = {k: getattr(args, k) for k in ("live_port", "web_port") if hasattr(args, k)}
    if not wants:
        if ports:
            console.error("--live-port and --web-port are for --live")
            return None, 2
        return None, 0
    if getattr(args, "no_record", False):
        console.error("--live streams the run's Rerun recording: it cannot go with --no-record")
        return None, 2
    from ..recording.live import DEFAULT_GRPC_PORT, DEFAULT_WEB_PORT, LiveError, LiveRequest

    request = LiveRequest(getattr(args, "connect", None), ports.get("live_port", DEFAULT_GRPC_PORT),
                          ports.get("web_port", DEFAULT_WEB_PORT))
    if request.connect is not None and ports:
        console.error("--live-port and --web-port are for --live; --connect names its own address")
        return None, 2
    try:
        request.check()
    except LiveError as exc:
        console.error(str(exc))
        return None, 2
    return request, 0


def _err(msg: str) -> None:
    print(f"scotch-yoke: error: {msg}", file=sys.stderr)


def _study(file: str, out: Path | None, no_record: bool, console, live=None) -> int:
    from .execute import execute
    from ..config.files import resolve
    from ..config.scenario import ScenarioError, check_command
    from ..runner.folders import load_study

    try:
        name, scenarios = load_study(resolve(file, "study"))
        check_command(scenarios, record=not no_record)  # folders, run count, disk: before anything runs
    except ScenarioError as exc:
        console.error(str(exc))
        return 2
    return execute(name, scenarios, out, not no_record, console, study=True, live=live)


def _run(files: list[str], out: Path | None, no_record: bool, console, live=None) -> int:
    from .execute import execute
    from ..config.files import resolve
    from ..config.scenario import ScenarioError, check_command, load

    try:
        scenarios = [load(resolve(f, "scenario")) for f in files]  # every file is checked before anything runs
        check_command(scenarios, record=not no_record)  # folders, run count, disk: before anything runs
    except ScenarioError as exc:
        console.error(str(exc))
        return 2
    name = scenarios[0].name if len(scenarios) == 1 else "scenarios"
    return execute(name, scenarios, out, not no_record, console, live=live)


def _run_batched(args, console, live=None) -> int:
    """`run FILES`: a scenario with a [sweep] through the batched path (here, or on Dask with
    --workers / --scheduler) into one table, the others as single runs; all into one folder."""
    from . import sweep
    from .execute import execute
    from ..config.files import resolve
    from ..config.scenario import ScenarioError, check_command, load
    from ..rundir.preflight import default_out

    if args.workers is not None and args.workers < 1 or args.chunk_size < 1 or args.threads < 0:
        console.error("--workers and --chunk-size must be at least 1, --threads at least 0")
        return 2
    no_record = getattr(args, "no_record", False)
    try:
        scenarios = [load(resolve(f, "scenario"), batched=True) for f in args.files]
        check_command(scenarios, record=False, batched=True)  # distinct names across all of them
        singles = [s for s in scenarios if s.sweep is None]
        sweeps = [s for s in scenarios if s.sweep is not None]
        if singles and (args.batched or args.workers is not None or args.scheduler is not None):
            raise ScenarioError(f"{', '.join(s.source for s in singles)}: --batched, --workers and --scheduler run "
                                "sweeps; this file has no [sweep]")
        if no_record and args.record_variants is not None:
            raise ScenarioError("--record-variants with --no-record: the chosen variants would not be recorded")
        recorded = sweep.chosen_variants(sweeps, args.record_variants)
        if live is not None and sweeps and not any(recorded.values()):
            raise ScenarioError("--live and --connect stream recorded runs; a sweep's variants go into its table "
                                "unrecorded: choose some with --record-variants, or run --one-by-one")
        check_command(singles + [s.only(recorded[s.name]) for s in sweeps if recorded.get(s.name)], record=not no_record)
    except ScenarioError as exc:
        console.error(str(exc))
        return 2
    name = scenarios[0].name if len(scenarios) == 1 else ("sweeps" if not singles else "scenarios")
    out = getattr(args, "out", None) or default_out(name)
    code = 0
    if singles:
        code = execute(name, singles, out, not no_record, console, live=live)
        if code not in (0, 1):  # refused, interrupted, a full disk: the sweeps do not start
            return code
    if sweeps:
        code = max(code, sweep.command(sweeps, out, console, workers=args.workers, scheduler=args.scheduler,
                                       chunk_size=args.chunk_size, threads=args.threads, record=recorded, live=live))
    return code


def _show(file: str, as_json: bool, console) -> int:
    from . import show
    from ..config.files import resolve
    from ..config.scenario import ScenarioError, load

    try:
        scenario = load(resolve(file, "scenario"))
    except ScenarioError as exc:
        console.error(str(exc))
        return 2
    return show.command(scenario, console, as_json)


def _recover(run_dir: Path) -> int:
    """`recover RUN_DIR`: exit 0 recovered, 1 nothing to recover or the recovery failed, 2 no such folder."""
    from ..recording import RecordingError
    from ..recording.recover import NothingToRecover, recover

    if not run_dir.is_dir():
        _err(f"{run_dir} is not a run folder (no such directory)")
        return 2
    def figures(columns):  # the figures of what was recorded, from the run's own scenario.json
        import json

        from ..metrics.recorded import figures_from_recording

        return figures_from_recording(columns, json.loads((run_dir / "scenario.json").read_text(encoding="utf-8")))

    try:
        recover(run_dir, figures_from_columns=figures)
    except NothingToRecover as exc:
        _err(str(exc))
        return 1
    except RecordingError as exc:
        _err(f"recovery of {run_dir} failed: {exc}")
        return 1
    import json

    summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    rec = summary["recorded"]
    print(f"{run_dir}: {summary['reason']}")
    print(f"  recovered {rec['rows']} rows, t = {rec['t_start_s']} to {rec['t_end_s']} s; "
          "wrote run.mcap, run.rrd and summary.json (complete: false)")
    return 0


def _gains(tp: float, tr: float) -> int:
    from ..controllers import (ControllerConfigError, make_design, natural_frequencies, observer_polynomial,
                               observer_poles, regulator_poles)

    try:
        d = make_design(tp, tr)
    except ControllerConfigError as exc:
        _err(str(exc))
        return 2
    print(f"T_P = {tp:g} s: G = [g1, g2] = [{d.g1:.4f}, {d.g2:.4f}]  (L = {d.L:.4g})")
    print(f"T_R = {tr:g} s: K = [k1, k2, k3] = [{d.K[0]:.4f}, {d.K[1]:.4f}, {d.K[2]:.4f}]")
    print("observer polynomial s^3 + " + " + ".join(f"{c:.4f} s^{2 - i}" for i, c in enumerate(observer_polynomial(d)[1:])))
    for label, poles in (("regulator", regulator_poles(d)), ("observer", observer_poles(d))):
        nf = ", ".join(f"w_n = {w:.4f} rad/s, zeta = {z:.4f}" for w, z in natural_frequencies(poles))
        print(f"{label} poles: {', '.join(f'{p:.4f}' for p in poles)}  ({nf})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
