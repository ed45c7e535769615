"""Signals that stop the command: SIGINT (Ctrl-C), SIGTERM (`kill`, a job scheduler) and SIGHUP
(the terminal went away). POSIX (Linux); SIGHUP only where the platform has it.

`handle_signals()` (entered by `cli.main`) makes the first of the three raise `Interrupted`, a
KeyboardInterrupt that carries the signal, so every `except KeyboardInterrupt` treats all three
like Ctrl-C: the run under way ends, its recordings are closed, its summary.json says
`"complete": false` and why ("interrupted (Ctrl-C) at t = ...", "terminated (SIGTERM) at t =
..."), and the command stops with `exit_code()`: 128 + the signal number (130, 143, 129), the
shell's convention. A signal that is ignored when the command starts (`nohup` ignores SIGHUP, a
shell's background job SIGINT) stays ignored.

`deferred_interrupts()` holds those signals while the files of a run are being written, so
none is cut short: a signal arriving inside the block is recorded and delivered when the block
ends. The run loop, which may stop at any step, calls `check()` at every step to receive a held
signal at once. Inside a block a second (third, ...) signal is held too and dropped: the first
one already stops the command, and nothing half-written results. Only a signal the process
cannot catch (SIGKILL) cuts the writing short.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Any, Iterator

SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))
"""The signals that stop the command."""


class Interrupted(KeyboardInterrupt):
    """A stopping signal (`signum`) turned into an exception."""

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        super().__init__(signal.Signals(self.signum).name)


def exit_code(exc: BaseException) -> int:
    """The command's exit status after `exc`: 128 + the signal number, 130 for a plain
    KeyboardInterrupt (Ctrl-C as Python itself reports it)."""
    return 128 + getattr(exc, "signum", signal.SIGINT)


def describe(exc: BaseException) -> str:
    """How a run ended by `exc` is described: "interrupted (Ctrl-C)" or "terminated (SIGTERM)"."""
    signum = getattr(exc, "signum", signal.SIGINT)
    return "interrupted (Ctrl-C)" if signum == signal.SIGINT else f"terminated ({signal.Signals(signum).name})"


def _install(handler, wanted) -> dict[int, object]:
    """Set `handler` for each of SIGNALS whose current handler passes `wanted`; return the
    previous handlers. Nothing happens outside the main thread (only it receives signals)."""
    previous: dict[int, object] = {}
    if threading.current_thread() is not threading.main_thread():
        return previous
    for signum in SIGNALS:
        current = signal.getsignal(signum)
        if wanted(current):
            signal.signal(signum, handler)
            previous[signum] = current
    return previous


def _restore(previous: dict[int, Any]) -> None:
    for signum, handler in previous.items():
        signal.signal(signum, handler)


class _FirstOnly:
    """The handler of handle_signals(): the first signal raises `Interrupted`; the ones after it
    (a burst, a second Ctrl-C) are dropped, since the first already stops the command and
    raising again would cut short its ending (the interrupted run's files, the error line)."""

    def __init__(self) -> None:
        self.raised: int | None = None

    def __call__(self, signum: int, frame) -> None:
        if self.raised is None:
            self.raised = signum
            raise Interrupted(signum)


@contextlib.contextmanager
def handle_signals(then_ignore: bool = False) -> Iterator[None]:
    """Inside: the first SIGINT, SIGTERM or SIGHUP raises `Interrupted`, later ones are dropped
    (ignored ones stay ignored). On exit the previous handlers are back, or, `then_ignore`, the
    signals are ignored from then on: the process is about to exit with the command's code (a
    burst of signals would otherwise meet Python's own handlers there: a KeyboardInterrupt
    traceback, or death by SIGTERM)."""
    previous = _install(_FirstOnly(), lambda current: current not in (signal.SIG_IGN, None))  # None: set outside Python
    try:
        yield
    finally:
        if then_ignore:
            _ignore_from_now(list(previous))
        else:
            _restore(previous)


def _ignore_from_now(signums: list[int]) -> None:
    """Ignore `signums` from now on, also one that arrived a moment ago and is still pending in
    Python: a pending signal that finds its handler SIG_IGN makes Python raise OSError ("Signal 2
    ignored due to race condition") at the next bytecode, wherever that is, even between two of
    the signal.signal calls that ignore them; so those calls and a backward jump (where the
    interpreter handles pending signals) are inside the loop below, which drops that OSError and
    ignores them again. Once all are ignored, the system discards new ones before Python sees them."""
    for _ in range(2 * len(signums) + 2):
        try:  # both steps inside: a handler already SIG_IGN (a second call) makes the first raise too
            _restore({s: (lambda signum, frame: None) for s in signums})  # pending ones run a handler that does nothing
            _restore({s: signal.SIG_IGN for s in signums})
            for _ in range(3):  # a backward jump: the interpreter handles pending signals here
                pass
            return
        except OSError:
            continue


class _Deferral:
    def __init__(self) -> None:
        self.previous: dict[int, Any] = {}
        self.held: int | None = None

    def hold(self, signum: int, frame) -> None:
        if self.held is None:  # the first signal counts; later ones are dropped
            self.held = signum

    def deliver(self) -> None:
        """Hand the held signal to the handler it was kept from (which raises, as a rule)."""
        signum, self.held = self.held, None
        if signum is not None:
            self.previous[signum](signum, None)


_active: list[_Deferral] = []  # the deferred_interrupts() blocks under way, innermost last


@contextlib.contextmanager
def deferred_interrupts() -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP inside the block; deliver the first one that arrived
    when the block ends (or at a `check()` inside it).

    Only signals that currently have a Python handler are held (Ctrl-C's KeyboardInterrupt,
    `handle_signals()`'s `Interrupted`, an enclosing block's holding); a signal that would
    kill the process or is ignored is left as it is. If the block ends with a KeyboardInterrupt
    already (the command stops anyway) the held signal is dropped. Nests; usable as a
    decorator. Outside the main thread it does nothing.
    """
    deferral = _Deferral()
    deferral.previous = _install(deferral.hold, callable)
    _active.append(deferral)
    stopping = False
    try:
        yield
    except KeyboardInterrupt:
        stopping = True
        raise
    finally:
        _active.remove(deferral)
        _restore(deferral.previous)
        if deferral.held is not None and not stopping:
            deferral.deliver()


def check() -> None:
    """A point where the work may stop (the run loop calls it every step): a signal held by a
    `deferred_interrupts()` block is delivered now. Costs next to nothing otherwise."""
    for deferral in reversed(_active):
        if deferral.held is not None:
            deferral.deliver()
