"""What the commands share on the command line: the output-level options every command has
(--json, -q, -v), each command's exit-code list and the files it writes, the help formatter, the
output options of `run` and `study` (and the bare command), and the live-viewer request they make.

Light on purpose: the command registry (cli.main) imports it before it knows which command runs.

The convention (README, "Command line"): `--json` prints one JSON document on stdout and nothing
else there (status lines, warnings and errors go to stderr); `-q` prints only errors and the
command's final line; `-v` prints more (every table in full, each step); all three are accepted
before the command too (`scotch-yoke --json list`).
"""

from __future__ import annotations

import argparse
import sys
import textwrap
from pathlib import Path

from .console import Console

LEVEL_HELP = {
    "json": "print one JSON document on stdout and nothing else there (status lines, warnings and errors go to stderr)",
    "quiet": "print only errors and the final line",
    "verbose": "print more: every table in full, each step as it goes",
}
"""The help of the output-level options, one text for every command (tests/cli check it)."""

SIGNALS = ("129  SIGHUP (the terminal closed), after the run under way is closed and summarised",
           "130  interrupted (Ctrl-C), likewise", "143  terminated (SIGTERM), likewise")
"""Exit codes of a signal for a command that writes runs: 128 + the signal number."""
SIGNALS_PLAIN = ("129  SIGHUP (the terminal closed)", "130  interrupted (Ctrl-C)", "143  terminated (SIGTERM)")
"""Exit codes of a signal for a command that writes no run."""
PIPE = "141  the output pipe was closed (e.g. | head)"

RUNS = ("0    every run got the verdict its scenario expects",
        "1    a run did not (its summary.json says why), or its files could not be written once runs had started",
        "2    bad input (nothing simulated), or an output folder that cannot be written", *SIGNALS, PIPE)
PRINTS = ("0    printed", "2    bad input (the message names the option or field)", *SIGNALS_PLAIN, PIPE)
CHECK = ("0    every check holds", "1    a check failed, or a run of the check did not get its verdict (the table "
         "says which)", "2    bad input (nothing simulated)", *SIGNALS_PLAIN, PIPE)
DESIGN = ("0    every simulated figure within its tolerance of the closed form (or --no-verify: the design printed)",
          "1    one is not (the verification table says which)", "2    bad input (nothing simulated)",
          *SIGNALS_PLAIN, PIPE)
REPORT = ("0    the reports (and figures) rewritten",
          "2    not a finished run, scenario or study folder, or a run's recording that cannot be read (the message "
          "says which)", *SIGNALS_PLAIN, PIPE)
VIEW = ("0    the viewer started (with --no-spawn: the recording found)",
        "1    no display here (the message says how to view the files elsewhere)",
        "2    no such folder, no recording in it, or several runs inside (the message lists them)",
        "3    the viewer could not be started", *SIGNALS_PLAIN, PIPE)
RECOVER = ("0    recovered: run.mcap, run.rrd and summary.json written (complete: false)",
           "1    nothing to recover, or the recovery failed", "2    no such folder, or several killed runs inside "
           "(the message lists them)", *SIGNALS, PIPE)
STUDY_CLOSED_FORM = ("0    every simulated figure within its tolerance of the closed form",
                     "1    one is not (report.md and the table say which), or the files could not be written",
                     "2    bad input: nothing simulated, nothing written", *SIGNALS_PLAIN, PIPE)
STUDY_CHECKS = ("0    every check holds", "1    a check failed (report.md says which), or the files could not be "
                "written", "2    bad input: nothing simulated, nothing written", *SIGNALS_PLAIN, PIPE)

OPTIMIZE = ("0    converged (within xtol, or scipy's tol) to a feasible best design, whose runs got their expected "
            "verdicts", "1    not converged within maxiter, no feasible design, a best design's run without its expected "
            "verdict, or its files could not be written (summary.json says which)",
            "2    bad input: the message names the file, table and field; nothing simulated, nothing written",
            "129  SIGHUP, after the evaluations so far are written (evaluations.parquet, .csv; summary.json: interrupted)",
            "130  interrupted (Ctrl-C), likewise", "143  terminated (SIGTERM), likewise", PIPE)
WRITES_RUNS = ("scenario.json", "model.xml", "summary.json", "run.mcap", "run.rrd", "foxglove_layout.json",
               "mujoco.log", "*.png", "report.md", "report.html", "study.json", "*.parquet", "*.csv")
WRITES_REPORT = ("report.md", "report.html", "*.png")
WRITES_RECOVER = ("run.mcap", "run.rrd", "summary.json", "*.png")
WRITES_STUDY = ("report.md", "*.parquet", "*.csv", "*.png", "*.json")
WRITES_OPTIMIZE = ("evaluations.parquet", "evaluations.csv", "summary.json", "convergence.png", "pareto.png", "report.md",
                   "best/<point>/ (the best design's runs: scenario.json, summary.json, run.mcap, run.rrd, *.png, "
                   "report.md)")


def epilog(codes: tuple[str, ...], writes: tuple[str, ...]) -> str:
    """A command's --help epilog: the files it writes (none: it prints only), then its exit codes."""
    files = f"writes (into its folder): {', '.join(writes)}" if writes else "writes no file: it prints only"
    files = textwrap.fill(files, width=100, subsequent_indent="  ", break_on_hyphens=False)
    ordered = sorted(codes, key=lambda line: int(line.split()[0]))
    return files + "\n\nexit codes:\n" + "\n".join(f"  {line}" for line in ordered)


EXIT_CODES = epilog(RUNS, WRITES_RUNS)
"""The bare command's (the paper's study) epilog."""


class Formatter(argparse.RawDescriptionHelpFormatter):
    """The epilog kept as written; an option's default shown once, where its help does not say it
    already and it is a value (not None, False or an empty list)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        shown = default is not argparse.SUPPRESS and default is not None and default is not False and default != []
        optional = bool(action.option_strings) or action.nargs in ("?", "*")  # a positional's is its absence
        if "default" in text or not shown or not optional:
            return text
        return text + " (default: %(default)s)"


def level_options(p: argparse.ArgumentParser) -> None:
    """--json, -q, -v: the output level of every command, one meaning for all (LEVEL_HELP). Given
    before the command they are kept (SUPPRESS: the command's parser does not reset them)."""
    level = p.add_mutually_exclusive_group()
    level.add_argument("--json", dest="level", action="store_const", const="json", default=argparse.SUPPRESS,
                       help=LEVEL_HELP["json"])
    level.add_argument("-q", "--quiet", dest="level", action="store_const", const="quiet", default=argparse.SUPPRESS,
                       help=LEVEL_HELP["quiet"])
    level.add_argument("-v", "--verbose", dest="level", action="store_const", const="verbose",
                       default=argparse.SUPPRESS, help=LEVEL_HELP["verbose"])


def change_options(p: argparse.ArgumentParser, which: str = "") -> None:
    """--set FIELD=VALUE (repeatable) and --duration: one value changed without a copied file;
    `which` says which scenario the change goes to where the command has several ("of the ...")."""
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", dest="settings",
                   help=f"change a field of the scenario{' ' + which if which else ''}, named as its file names it "
                        "(table.key), validated as the file would be: --set params.yoke_mass=6 "
                        "--set controller.mode=paper; repeatable")
    p.add_argument("--duration", type=float, metavar="SECONDS", default=None,
                   help="the same as --set run.duration=SECONDS [s]")


def output_options(p: argparse.ArgumentParser) -> None:
    # SUPPRESS: an option given before the subcommand is not reset by the subcommand's default
    p.add_argument("--out", type=Path, default=argparse.SUPPRESS,
                   help="output folder: one scenario's files go right into it (new or empty), several scenarios' "
                        "into a folder each, which it must not hold yet (default: logs/<date-time>-<name>)")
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


def live_request(args: argparse.Namespace, console: Console):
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
    from ..recording.live import DEFAULT_GRPC_PORT, DEFAULT_WEB_PORT, LiveError, LiveRequest  # rerun: only with --live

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


def err(msg: str) -> None:
    print(f"scotch-yoke: error: {msg}", file=sys.stderr)


__all__ = ["EXIT_CODES", "Formatter", "LEVEL_HELP", "epilog", "err", "level_options", "live_request", "output_options"]
