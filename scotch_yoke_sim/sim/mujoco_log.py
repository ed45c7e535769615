"""MuJoCo's own log messages into a file of our choosing, never MUJOCO_LOG.TXT in the current folder.

What writes MUJOCO_LOG.TXT (MuJoCo 4.0.1, found by experiment): MuJoCo's default log handler,
for every warning it is given, e.g. mj_step's "Nan, Inf or huge value in QACC at DOF 0. The
simulation is unstable." (mj_warning). It appends "WARNING <date>: <message>" to the file named by
its log configuration (default "MUJOCO_LOG.TXT", relative to the current folder) and prints the
message to stdout. A model that does not compile is not logged: the Python bindings raise it
(ValueError), and fatal errors become `mujoco.FatalError`.

The redirect uses the documented log configuration (mjLogConfig, exposed as
`mujoco.MjLogConfig` with `get()` and `set()`, see the bindings' doc APIreference/APItypes.rst):
`logfile` names the file, `logto_file` and `logto_console` switch the outputs. The deprecated
`mju_user_warning` hook would also work but bypasses the timestamps and the file.

The configuration is global to the process (all threads), as MuJoCo's is.
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Iterator

import mujoco


@contextlib.contextmanager
def log_to(path: Path | str, console: bool = False) -> Iterator[Path]:
    """Route MuJoCo's warning and error messages into `path` while inside, then restore the
    previous configuration.

    MuJoCo appends each message with a timestamp ("WARNING Mon Dec 14 18:06:43 2026: ...").
    The file's folder must exist (MuJoCo silently drops messages it cannot write). `console`
    True also prints them to stdout, as MuJoCo does by default.
    """
    path = Path(path).absolute()  # the run may change the current folder; the log must not follow
    previous = mujoco.MjLogConfig.get()
    config = mujoco.MjLogConfig.get()
    config.logfile = str(path)
    if config.logfile != str(path):  # MuJoCo keeps at most 1023 bytes of the name
        raise ValueError(f"MuJoCo cannot log to {path}: the path is longer than it keeps ({len(config.logfile)} characters)")
    config.logto_file = True
    config.logto_console = console
    config.set()
    try:
        yield path
    finally:
        previous.set()


@contextlib.contextmanager
def nowhere_but_console() -> Iterator[None]:
    """No MuJoCo log file at all while inside (messages go to the console): for the work of a command
    outside its runs, which has no run folder to log into. `log_to` inside it still works."""
    previous = mujoco.MjLogConfig.get()
    config = mujoco.MjLogConfig.get()
    config.logto_file = False
    config.logto_console = True
    config.set()
    try:
        yield
    finally:
        previous.set()
