"""What the commands share on the command line: exit-code lists, the help formatter, the output
options of `run` and `study` (and the bare command), and the live-viewer request they make.

Light on purpose: the command registry (cli.main) imports it before it knows which command runs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .console import Console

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


class Formatter(argparse.RawDescriptionHelpFormatter, argparse.ArgumentDefaultsHelpFormatter):
    """Defaults shown, the exit-code list kept as written."""


def change_options(p: argparse.ArgumentParser) -> None:
    """--set FIELD=VALUE (repeatable) and --duration: one value changed without a copied file."""
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", dest="settings",
                   help="change a field of the scenario, named as its file names it (table.key), validated as "
                        "the file would be: --set params.yoke_mass=6 --set controller.mode=paper; repeatable")
    p.add_argument("--duration", type=float, metavar="SECONDS", default=None,
                   help="the same as --set run.duration=SECONDS [s]")


def output_options(p: argparse.ArgumentParser) -> None:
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


__all__ = ["EXIT_CODES", "EXIT_CODES_STUDY", "Formatter", "err", "live_request", "output_options"]
