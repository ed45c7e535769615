"""What the command prints, and how: levels, progress bars, a closed pipe.

- Levels (the commands' --json, -q, -v; cli.options.LEVEL_HELP): `quiet` prints errors and the
  command's final line only; `normal` status lines, short tables and the final line; `verbose`
  every table in full and each step too; `json` prints one JSON document on stdout at the end
  (`document` collects it, `flush` prints it) and nothing else there: the status lines, warnings,
  errors and the final line go to stderr. A document's numbers that are not finite are null.
- Progress: on a terminal (stderr), tqdm bars for a study (all of its simulated seconds) and for
  each run that takes longer than a second, with simulated seconds per wall second and the time
  left. Without a terminal no bar and no control character: a plain progress line at most every
  `PLAIN_EVERY` wall seconds of a long run.
- A closed pipe (`scotch-yoke ... | head -1`): the first failed write points stdout at
  /dev/null and raises `PipeClosed`; inside a run the run loop ends that run as a fault (its
  files closed, its summary saying why), the next write raises again, and the command exits
  with 141 (128 + SIGPIPE) without a traceback.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from typing import IO, Any

from tqdm import tqdm

PLAIN_EVERY = 10.0
"""Wall seconds between plain progress lines of one run (no terminal)."""
LEVELS = ("quiet", "normal", "verbose", "json")
EXIT_PIPE = 141


class PipeClosed(Exception):
    """The reader of our standard output went away (EPIPE)."""


def silence_stdout() -> None:
    """Point file descriptor 1 at /dev/null, so that the interpreter's final flush cannot fail."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass


class Console:
    """The command's output at one level (see the module docstring)."""

    def __init__(self, level: str = "normal", out: IO[str] | None = None, err: IO[str] | None = None) -> None:
        if level not in LEVELS:
            raise ValueError(f"level {level!r} is not one of {', '.join(LEVELS)}")
        self.level = level
        self.out = out if out is not None else sys.stdout
        self.err = err if err is not None else sys.stderr
        self.closed = False
        self.bars_active = 0  # tqdm bars on screen: lines go through tqdm.write
        self._document: Any = None  # the --json document so far (`document`)

    # --- writing ---------------------------------------------------------------------
    def _write(self, stream: IO[str], text: str) -> None:
        if self.closed and stream is self.out:
            raise PipeClosed("standard output was closed")
        try:
            if self.bars_active:

                tqdm.write(text, file=stream)
            else:
                stream.write(text + "\n")
            stream.flush()
        except BrokenPipeError:
            if stream is self.out:
                self.closed = True
                if stream is sys.stdout or stream is sys.__stdout__:
                    silence_stdout()
                raise PipeClosed("standard output was closed") from None

    @property
    def lines(self) -> IO[str]:
        """Where the progress and status lines go: stdout, or stderr under --json."""
        return self.err if self.level == "json" else self.out

    def info(self, text: str) -> None:
        """A status line (normal, verbose; on stderr under --json)."""
        if self.level != "quiet":
            self._write(self.lines, text)

    @property
    def json(self) -> bool:
        """The command prints a JSON document (--json) instead of its text."""
        return self.level == "json"

    def result(self, text: str) -> None:
        """A table or result (normal, verbose; not under --json, whose result is the document)."""
        if self.level in ("normal", "verbose"):
            self._write(self.out, text)

    def detail(self, text: str) -> None:
        """Only with --verbose."""
        if self.level == "verbose":
            self._write(self.out, text)

    def final(self, text: str) -> None:
        """The command's final line, which says how it ended: at every level (-q too; on stderr under --json)."""
        self._write(self.lines, text)

    def document(self, data: Any) -> None:
        """The --json document, or a part of it: dicts given in turn are merged (a command that runs
        scenarios and sweeps gives one document). Printed by `flush`, once, at the command's end."""
        if self._document is None:
            self._document = data
        elif isinstance(self._document, dict) and isinstance(data, dict):
            self._document = {**self._document, **data}
        else:
            raise TypeError("a --json document is one value: only dicts can be merged")

    def flush(self) -> None:
        """Print the --json document on stdout (nothing when there is none: a refused command)."""
        if self.level == "json" and self._document is not None:
            self._write(self.out, json.dumps(_plain(self._document), indent=2, allow_nan=False))
            self._document = None

    def error(self, text: str) -> None:
        self._write(self.err, f"scotch-yoke: error: {text}")

    def warning(self, text: str) -> None:
        """A warning (on stderr; not under -q, which prints errors and the final line only)."""
        if self.level != "quiet":
            self._write(self.err, f"scotch-yoke: warning: {text}")

    def log(self, text: str) -> None:
        """runner.folders.run_into_folders' log lines, as status lines."""
        self.info(text)

    # --- progress --------------------------------------------------------------------
    def progress(self, title: str | None = None, total_seconds: float | None = None) -> "Progress":
        return Progress(self, title, total_seconds)


def _plain(value: Any) -> Any:
    """`value` for JSON: floats that are not finite (NaN: not measured, inf: never reached) as null,
    tuples as lists, paths and other objects as text."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if hasattr(value, "item"):  # a numpy scalar
        return _plain(value.item())
    return str(value)


def _size(stream: IO[str]) -> dict[str, int]:
    """tqdm's ncols and nrows for the terminal; 100 x 24 where it reports none (a bare
    pseudo-terminal says 0 x 0, and tqdm then hides every bar)."""
    try:
        size = os.get_terminal_size(stream.fileno())
        return {"ncols": size.columns or 100, "nrows": size.lines or 24}
    except (AttributeError, OSError, ValueError):
        return {"ncols": 100, "nrows": 24}


def _is_tty(stream: IO[str]) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


class Progress:
    """Progress of runs: `start(label, seconds)`, `update(t, duration)`, `end()` per run, `close()`.

    With `total_seconds` (a study) an overall bar counts the simulated seconds of every run."""

    def __init__(self, console: Console, title: str | None, total_seconds: float | None) -> None:
        self.console = console
        self.bars = console.level != "quiet" and _is_tty(console.err)
        self.plain = console.level != "quiet" and not self.bars
        self.total = total_seconds
        self.done = 0.0  # simulated seconds of finished runs
        self.run_bar = None
        self.study_bar = None
        self.label = ""
        self.t = self.seconds = 0.0
        self.runs_started = 0  # runs begun (simulated, if only for a step)
        if self.bars:
            console.bars_active += 1
        if self.bars and total_seconds:

            self.study_bar = tqdm(total=total_seconds, desc=title or "study", unit="s", position=0, leave=False,
                                  file=console.err, **_size(console.err),
                                  bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} s simulated "
                                             "[{elapsed}<{remaining}, {rate_fmt}]")

    def start(self, label: str, seconds: float) -> None:
        self.label, self.seconds, self.t = label, seconds, 0.0
        self.runs_started += 1
        self.t_wall = self.last_plain = time.perf_counter()
        if self.bars:

            self.run_bar = tqdm(total=seconds, desc=label, unit="s", position=1 if self.study_bar else 0,
                                leave=False, delay=1.0, file=self.console.err, **_size(self.console.err),
                                bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s "
                                           "[{elapsed}<{remaining}, {rate_fmt}]")

    def update(self, t: float, duration: float) -> None:
        """The run loop's progress callback: simulated time t of duration [s]."""
        step, self.t = t - self.t, t
        if self.run_bar is not None:
            self.run_bar.update(step)
        if self.study_bar is not None:
            self.study_bar.update(step)
        if self.plain:
            now = time.perf_counter()
            if now - self.last_plain >= PLAIN_EVERY:
                self.last_plain = now
                rate = t / max(now - self.t_wall, 1e-9)
                left = (duration - t) / rate if rate > 0 else float("inf")
                self.console.info(f"  {self.label}: {t:.1f} of {duration:.1f} s simulated, "
                                  f"{rate:.2f} s/s, about {left:.0f} s left")

    def end(self) -> None:
        if self.study_bar is not None and self.seconds > self.t:
            self.study_bar.update(self.seconds - self.t)  # a run that ended early counts as done
        if self.run_bar is not None:
            self.run_bar.close()
            self.run_bar = None

    def close(self) -> None:
        self.end_quietly()
        if self.study_bar is not None:
            self.study_bar.close()
            self.study_bar = None
        if self.bars:
            self.bars = False
            self.console.bars_active -= 1

    def end_quietly(self) -> None:
        if self.run_bar is not None:
            self.run_bar.close()
            self.run_bar = None


def guard(fn, *args, **kwargs) -> int:
    """Run a command; a closed standard output ends it quietly with 141."""
    try:
        return fn(*args, **kwargs)
    except (BrokenPipeError, PipeClosed):
        silence_stdout()
        return EXIT_PIPE
