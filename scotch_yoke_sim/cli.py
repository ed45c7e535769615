"""The `scotch-yoke` command: the paper's study, single scenarios, viewing runs, controller gains.

    scotch-yoke                      the paper's whole study (scenarios/paper_study.toml)
    scotch-yoke study [FILE]         a study file: a list of scenario files
    scotch-yoke run SCENARIO...      one or more scenario files
    scotch-yoke view RUN_DIR         open a run's recording in the Rerun viewer
    scotch-yoke recover RUN_DIR      repair the folder of a killed run (exit 0 recovered, 1 nothing
                                     to recover or failed, 2 no such folder)
    scotch-yoke gains [--tp T --tr T]  the controller design for horizons T_P, T_R [s]

Exit codes: 0 every run got the verdict its scenario expects (settled or held, or e.g. diverged
where a scenario demonstrates an instability); 1 a run did not (its summary.json says why); 2 bad input
(nothing simulated) or an output folder that cannot be written; 130 interrupted (Ctrl-C), 143
terminated (SIGTERM), 129 (SIGHUP, the terminal closed): 128 + the signal number, after the run
under way has been closed and summarised (scotch_yoke_sim.signals says what each signal does).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import resources, signals  # nothing heavy: mujoco, rerun and matplotlib load inside main()

DEFAULT_STUDY = resources.shipped_scenarios()["paper_study"]


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="scotch-yoke", description=__doc__.split("\n\n")[0])
    _output_options(ap)  # for the bare command, which runs the paper's study
    sub = ap.add_subparsers(dest="command")
    st = sub.add_parser("study", help="run a study file (default: the paper's study)")
    st.add_argument("file", nargs="?", type=Path, default=DEFAULT_STUDY)
    rn = sub.add_parser("run", help="run scenario files")
    rn.add_argument("files", nargs="+", type=Path)
    for p in (st, rn):
        _output_options(p)
    vw = sub.add_parser("view", help="open a run folder's run.rrd in the Rerun viewer")
    vw.add_argument("run_dir", type=Path)
    rc = sub.add_parser("recover", help="repair the folder of a killed run (run.mcap.part left, no summary.json)")
    rc.add_argument("run_dir", type=Path)
    gn = sub.add_parser("gains", help="print the controller design for T_P and T_R")
    gn.add_argument("--tp", type=float, default=1.0, help="regulator horizon T_P [s]")
    gn.add_argument("--tr", type=float, default=1.0, help="observer horizon T_R [s]")
    return ap


def _output_options(p: argparse.ArgumentParser) -> None:
    # SUPPRESS: an option given before the subcommand is not reset by the subcommand's default
    p.add_argument("--out", type=Path, default=argparse.SUPPRESS, help="output folder (default logs/<date-time>-<name>)")
    p.add_argument("--no-record", action="store_true", default=argparse.SUPPRESS, help="skip the MCAP and Rerun recordings")


def main(argv: list[str] | None = None) -> int:
    """The command; returns its exit code. SIGINT, SIGTERM and SIGHUP stop it at any moment,
    imports included, without a traceback (exit 128 + the signal number); the signal handlers
    it installs are removed again when it returns."""
    try:
        with signals.handle_signals():
            from . import mujoco_log

            with mujoco_log.nowhere_but_console():  # no MUJOCO_LOG.TXT in the user's folder; runs log to theirs
                return _main(argv)
    except KeyboardInterrupt as exc:  # outside a run: while importing, loading, or between runs
        print(f"scotch-yoke: {signals.describe(exc)}", file=sys.stderr)
        return signals.exit_code(exc)


def _main(argv: list[str] | None) -> int:
    args = _parser().parse_args(argv)
    if args.command in (None, "study"):
        return _study(getattr(args, "file", DEFAULT_STUDY), getattr(args, "out", None), getattr(args, "no_record", False))
    if args.command == "run":
        return _run(args.files, getattr(args, "out", None), getattr(args, "no_record", False))
    if args.command == "view":
        from .recording import view

        return view(args.run_dir)
    if args.command == "recover":
        return _recover(args.run_dir)
    return _gains(args.tp, args.tr)


def _err(msg: str) -> None:
    print(f"scotch-yoke: error: {msg}", file=sys.stderr)


def _study(file: Path, out: Path | None, no_record: bool) -> int:
    from .scenario import ScenarioError, check_command
    from .study import default_out, load_study

    try:
        name, scenarios = load_study(file)
        check_command(scenarios, record=not no_record)  # folders, run count, disk: before anything runs
    except ScenarioError as exc:
        _err(str(exc))
        return 2
    return _execute(name, scenarios, out or default_out(name), no_record)


def _run(files: list[Path], out: Path | None, no_record: bool) -> int:
    from .scenario import ScenarioError, check_command, load
    from .study import default_out

    try:
        scenarios = [load(f) for f in files]  # every file is checked before anything runs
        check_command(scenarios, record=not no_record)  # folders, run count, disk: before anything runs
    except ScenarioError as exc:
        _err(str(exc))
        return 2
    name = scenarios[0].name if len(scenarios) == 1 else "scenarios"
    return _execute(name, scenarios, out or default_out(name), no_record)


def _execute(name: str, scenarios, out: Path, no_record: bool) -> int:
    from .recording import RecordingError
    from .study import print_table, run_scenario, scenario_report

    print(f"{name}: writing to {out}")
    outcomes = []
    try:
        for sc in scenarios:
            outcomes.append(run_scenario(sc, out, record=not no_record))
    except RecordingError as exc:
        _err(str(exc))
        return 2
    except KeyboardInterrupt as exc:  # the interrupted run's files are written (study.run_scenario)
        _err(f"{signals.describe(exc)}; the runs so far are in {out}")
        return signals.exit_code(exc)
    for o in outcomes:
        print_table(o)
    if len(outcomes) > 1:
        from .recording.run_folder import atomic_write_bytes

        parts = [f"# {name}\n"] + [f"## {o.scenario.name}\n\n{scenario_report(o)}" for o in outcomes if o.runs]
        atomic_write_bytes(out / "report.md", "\n".join(parts).encode())
    failed = [(o.scenario.name, r) for o in outcomes for r in o.runs if not r.as_expected]
    for sc_name, r in failed:
        ended = "" if r.complete else f", ended early: {str(r.reason).splitlines()[0]}"
        _err(f"{sc_name}/{r.name}: verdict {r.verdict}{ended} (see {r.dir / 'summary.json'})")
    print(f"\nresults in {out}")
    return 1 if failed else 0


def _recover(run_dir: Path) -> int:
    """`recover RUN_DIR`: exit 0 recovered, 1 nothing to recover or the recovery failed, 2 no such folder."""
    from .recording import RecordingError
    from .recording.recover import NothingToRecover, recover

    if not run_dir.is_dir():
        _err(f"{run_dir} is not a run folder (no such directory)")
        return 2
    def figures(columns):  # the figures of what was recorded, from the run's own scenario.json
        import json

        from .figures.recorded import figures_from_recording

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
    from .controllers import (ControllerConfigError, make_design, natural_frequencies, observer_polynomial,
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
