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
    scotch-yoke size-motor [SCENARIO] [--speed W | --duty FILE] [--catalogue FILE]
                                     motor and bearings for a speed or a duty cycle, with the
                                     unbalanced, eq. 14, band k* and RMS-optimal springs
    scotch-yoke optimize [STUDY]     a design optimised by differential evolution (scipy), each
                                     generation one batched sweep (exit 1: not converged)

Exit codes: 0 every run got the verdict its scenario expects (settled or held, or e.g. diverged
where a scenario demonstrates an instability), or every check holds; 1 a run did not (its
summary.json says why), or a check failed; 2 bad input (nothing simulated) or an output folder
that cannot be written; 130 interrupted (Ctrl-C), 143 terminated (SIGTERM), 129 (SIGHUP, the
terminal closed): 128 + the signal number, after the run under way has been closed and
summarised (scotch_yoke_sim.sim.interrupts says what each signal does); 141 the output pipe was closed.
"""

from __future__ import annotations

import argparse
import functools
import importlib
import os
import sys
from dataclasses import dataclass
from typing import Callable

from .._version import __version__
from ..model import resources
from ..rundir.preflight import out_problem
from ..sim import interrupts
from ..studies.registry import STUDIES, StudyType
from . import arguments
from .console import Console, guard
from . import options as cli_options
from .options import EXIT_CODES, Formatter, level_options, output_options

DEFAULT_STUDY = resources.shipped_scenarios()["paper_study"]


@dataclass(frozen=True)
class Command:
    """One subcommand: its name, the module of this folder that implements it, its one-line help,
    its exit codes (lines of cli.options), the files it writes (patterns; none: it prints only),
    whether it may step MuJoCo (then MuJoCo's log goes to the console), and the function that adds
    its options (cli.arguments). Every command also gets --json, -q and -v (cli.options.level_options).

    The module defines `run(args, console) -> int`; it is imported only when its command runs, so
    `--help`, `COMMAND --help` and the light commands load nothing heavy. Its options come from
    `options(parser)`, a function of a light module (cli.arguments), or, without one, from the
    module's own `add_arguments(parser)` (then `COMMAND --help` imports the module)."""

    name: str
    module: str
    help: str
    codes: tuple[str, ...] = cli_options.PRINTS
    writes: tuple[str, ...] = ()
    simulates: bool = False
    study: StudyType | None = None  # a registered study, run by cli.study_command
    options: Callable[[argparse.ArgumentParser], None] | None = None

    @property
    def epilog(self) -> str:
        """--help's closing text: what the command writes, and its exit codes."""
        return cli_options.epilog(self.codes, self.writes)


COMMANDS: tuple[Command, ...] = (
    Command("study", "study", "run a study file (default: the paper's study)", cli_options.RUNS, cli_options.WRITES_RUNS,
            True, options=arguments.study),
    Command("run", "run", "run scenario files or shipped scenarios by name", cli_options.RUNS, cli_options.WRITES_RUNS, True,
            options=arguments.run),
    Command("list", "listing", "list the shipped scenarios and studies with their descriptions",
            options=arguments.listing),
    Command("show", "show", "print a scenario resolved: every parameter, derived ones, the controller design",
            options=arguments.show),
    Command("check", "check", "check the paper's numbers and the closed forms against the simulation", cli_options.CHECK,
            simulates=True, options=arguments.check),
    Command("report", "report", "re-render a finished folder's figures and report.md/html, without simulating",
            cli_options.REPORT, cli_options.WRITES_REPORT, options=arguments.report),
    Command("view", "view", "open a run folder's run.rrd in the Rerun viewer", cli_options.VIEW, options=arguments.view),
    Command("recover", "recover", "repair the folder of a killed run (run.mcap.part left, no summary.json)",
            cli_options.RECOVER, cli_options.WRITES_RECOVER, simulates=True, options=arguments.recover),
    Command("design", "design", "size the springs for a speed range and check the design by simulation",
            cli_options.DESIGN, simulates=True, options=arguments.design),
    Command("gains", "gains", "print the controller design for T_P and T_R", options=arguments.gains),
    Command("optimize", "optimize", "optimise a design (differential evolution, each generation one batched sweep): "
            "decision fields, objectives, constraints from a study file", cli_options.OPTIMIZE,
            cli_options.WRITES_OPTIMIZE, simulates=True, options=arguments.optimize),
)
"""The command registry: a new command is a module in this folder and one line here. The studies
(studies.registry) are commands too, after these, each run by cli.study_command."""


def _commands() -> tuple[Command, ...]:
    studies = tuple(Command(s.name, "study_command", s.help, cli_options.STUDY_CLOSED_FORM if s.exit_codes == "closed-form"
                            else cli_options.STUDY_CHECKS, cli_options.WRITES_STUDY, True, study=s) for s in STUDIES)
    return COMMANDS + studies


def _module(command: Command):
    return importlib.import_module(f".{command.module}", __package__)


def _add_arguments(command: Command, parser: argparse.ArgumentParser) -> None:
    """The command's options: its `options`, a study's `StudyType.options` ("module:function",
    light), else its module's add_arguments."""
    if command.study is not None:
        module, _, function = (command.study.options or command.study.module).partition(":")
        getattr(importlib.import_module(module), function or "add_arguments")(parser)
    elif command.options is not None:
        command.options(parser)
    else:
        _module(command).add_arguments(parser)
    level_options(parser)

class _ProbeError(Exception):
    pass


class _Probe(argparse.ArgumentParser):
    """Finds which command is given without knowing any command's options (errors are left to
    the real parser, which reports them)."""

    def error(self, message: str):  # type: ignore[override]
        raise _ProbeError(message)


def _chosen(argv: list[str] | None) -> str | None:
    """The command named in argv (the first word after the global options), or None."""
    probe = _Probe(add_help=False)
    output_options(probe)
    level_options(probe)
    try:
        _, rest = probe.parse_known_args(sys.argv[1:] if argv is None else argv)
    except _ProbeError:
        return None
    return next((a for a in rest if not a.startswith("-")), None)


def _parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser: every command listed with its help; the options of the command given in argv
    (only that one's module is imported)."""
    chosen = _chosen(argv)
    ap = argparse.ArgumentParser(prog="scotch-yoke", description=__doc__.split("\n\n")[0] + "\n\nWithout a command: "
                                 "run the paper's study (like `scotch-yoke study`).", epilog=EXIT_CODES,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    output_options(ap)  # for the bare command, which runs the paper's study
    level_options(ap)  # and for every command, given before it
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    for command in _commands():
        p = sub.add_parser(command.name, help=command.help, formatter_class=Formatter, epilog=command.epilog)
        if command.name == chosen:
            _add_arguments(command, p)
    return ap


def _global_options_not_taken(parser: argparse.ArgumentParser, args: argparse.Namespace) -> str | None:
    """Why an option given before the command is not one the command takes (`scotch-yoke --out D
    list`), or None: such an option would otherwise be dropped without a word."""
    if not args.command:
        return None
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    taken = {a.dest for a in sub.choices[args.command]._actions}
    for action in parser._actions:
        if action.default is argparse.SUPPRESS and action.dest not in taken and hasattr(args, action.dest):
            return (f"{'/'.join(action.option_strings)} is not an option of `scotch-yoke {args.command}` "
                    f"(see `scotch-yoke {args.command} --help`)")
    return None


def main(argv: list[str] | None = None) -> int:
    """The command; returns its exit code. SIGINT, SIGTERM and SIGHUP stop it at any moment,
    imports included, without a traceback (exit 128 + the signal number of the first; a burst
    after it changes nothing). Called with `argv` (from Python) it puts the signal handlers it
    installs back when it returns; as the process's own command (argv None: the console script,
    `python -m scotch_yoke_sim`) it leaves those signals ignored, the process then exiting."""
    _plain_rerun_logs()
    try:
        with interrupts.handle_signals(then_ignore=argv is None):
            return _main(argv)
    except KeyboardInterrupt as exc:  # outside a run: while importing, loading, or between runs
        print(f"scotch-yoke: {interrupts.describe(exc)}", file=sys.stderr)
        return interrupts.exit_code(exc)


def _plain_rerun_logs() -> None:
    """Rerun's own log lines (its Rust logger) without ANSI colour codes unless both stdout and
    stderr are terminals: NO_COLOR, which that logger honours, set before Rerun loads (a NO_COLOR
    of the user's is kept)."""
    def tty(stream) -> bool:
        try:
            return bool(stream.isatty())
        except (AttributeError, ValueError):
            return False

    if not (tty(sys.stdout) and tty(sys.stderr)):
        os.environ.setdefault("NO_COLOR", "1")


def _main(argv: list[str] | None) -> int:
    parser = _parser(argv)
    args = parser.parse_args(argv)
    console = Console(getattr(args, "level", "normal"))
    misplaced = _global_options_not_taken(parser, args)
    if misplaced:
        console.error(misplaced)
        return 2
    too_long = out_problem(args.out) if getattr(args, "out", None) is not None else None
    if too_long is None and getattr(args, "run_dir", None) is not None:  # report, view, recover: RUN_DIR
        too_long = out_problem(args.run_dir, "RUN_DIR")
    if too_long:  # every command that takes a folder, before it loads or writes anything
        console.error(too_long)
        return 2
    command = {c.name: c for c in _commands()}[args.command or "study"]
    run = _module(command).run
    if command.study is not None:
        run = functools.partial(run, command.study)
    if not command.simulates:
        return guard(_then_document, run, args, console)
    from ..model import plugin  # MuJoCo: loaded here, for the commands that step it
    from ..sim import mujoco_log

    if not plugin.available():  # said first: every run of this command steps its friction in Python
        console.warning(plugin.status())
    with mujoco_log.nowhere_but_console():  # no MUJOCO_LOG.TXT in the user's folder; runs log to theirs
        return guard(_then_document, run, args, console)


def _then_document(run: Callable[[argparse.Namespace, Console], int], args: argparse.Namespace,
                   console: Console) -> int:
    """The command, then its --json document (one, at its end)."""
    code = run(args, console)
    console.flush()
    return code


if __name__ == "__main__":
    sys.exit(main())
