"""One command at a time in an output folder: a lock held for the command's life.

`claim(out, names, command)` checks the folder (preflight: nothing created when it cannot take
the scenarios), takes its lock, and checks it again under the lock, so that of two commands
started at once on one `--out` exactly one runs; the other gets FolderTaken naming the holder
(pid, host, command, since when) and exits 2 with nothing written.

The lock is `fcntl.flock` on `<out>/.scotch-yoke.lock`, held by an open file for the command's
life: the kernel releases it when the process ends however it ends (SIGKILL, the OOM killer), so
a dead holder's lock is stale by construction and the next command takes it. The file says who
holds it (JSON) for the refusal message; it is removed when released, and a folder the lock
created is removed too if nothing else was written into it. (flock is per host: on a network
file system two hosts may not see each other's locks.)
"""

from __future__ import annotations

import datetime as _dt
import errno
import fcntl
import json
import os
import socket
from pathlib import Path

from ..errors import RecordingError
from .preflight import preflight

LOCK_NAME = ".scotch-yoke.lock"


class FolderRefused(RecordingError):
    """The output folder cannot take this command's files (the reason says why); nothing written."""


class FolderTaken(FolderRefused):
    """Another command holds the output folder's lock."""


class OutputLock:
    """The lock of output folder `out`, for `command` (text for the refusal message)."""

    def __init__(self, out: Path, command: str, option: str = "--out") -> None:
        self.out = Path(out)
        self.option = option  # how the caller names the folder ("--out", the API's "out=")
        self.path = self.out / LOCK_NAME
        self.command = command
        self._fd: int | None = None
        self._made_out = False

    def acquire(self) -> None:
        """Take the lock (creating `out` if needed); FolderTaken when another process holds it,
        FolderRefused when the folder or the lock file cannot be made."""
        try:
            self._made_out = not self.out.exists()
            self.out.mkdir(parents=True, exist_ok=True)
            while True:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except OSError as exc:
                    os.close(fd)
                    if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN):
                        raise FolderTaken(self._taken_message(), self.out) from None
                    raise
                if self._same_file(fd):  # not a file a releasing holder unlinked meanwhile
                    break
                os.close(fd)
            os.ftruncate(fd, 0)
            os.write(fd, json.dumps(self._holder()).encode())
            self._fd = fd
        except OSError as exc:
            self._remove_made_out()
            raise FolderRefused(f"cannot take the output folder {self.out}: {exc.strerror or exc}", self.out) from exc

    def release(self) -> None:
        """Give the lock up (idempotent): the lock file goes, and `out` too if the lock made it
        and nothing else is in it."""
        fd, self._fd = self._fd, None
        if fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)  # before the unlock: a waiting taker then sees another file
        except OSError:
            pass
        os.close(fd)
        self._remove_made_out()

    def __enter__(self) -> "OutputLock":
        if self._fd is None:
            self.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

    def _same_file(self, fd: int) -> bool:
        try:
            st = os.stat(self.path)
        except FileNotFoundError:
            return False
        mine = os.fstat(fd)
        return (st.st_dev, st.st_ino) == (mine.st_dev, mine.st_ino)

    def _holder(self) -> dict:
        return {"pid": os.getpid(), "host": socket.gethostname(), "command": self.command,
                "since": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")}

    def _taken_message(self) -> str:
        try:
            h = json.loads(self.path.read_text())
            who = f"pid {h['pid']} on {h['host']}, `{h['command']}`, since {h['since']}"
        except (OSError, ValueError, KeyError, TypeError):
            who = "a process that has not said which yet"
        return (f"output folder {self.out} is in use by another scotch-yoke command ({who}): "
                f"wait for it to end, or choose another {self.option}")

    def _remove_made_out(self) -> None:
        if self._made_out:
            try:
                self.out.rmdir()  # only if empty
            except OSError:
                pass
            self._made_out = False


def claim(out: Path, names: list[str], command: str, option: str = "--out", own: bool = False) -> OutputLock:
    """The held lock of `out` for a command writing scenarios `names` into it; FolderRefused
    (with preflight's reason, or FolderTaken) when it cannot have it. The folder is checked
    before the lock is taken (a folder that cannot be used is not created) and again under it
    (a command that finished meanwhile may have written one of `names`). `option`: how the
    caller names the folder in its messages ("--out", the API's "out="); `own`: the one
    scenario's files go into `out` itself (preflight)."""
    why = preflight(out, names, option, own)
    if why:
        raise FolderRefused(why, out)
    lock = OutputLock(out, command, option)
    lock.acquire()
    why = preflight(out, names, option, own)
    if why:
        lock.release()
        raise FolderRefused(why, out)
    return lock


__all__ = ["FolderRefused", "FolderTaken", "LOCK_NAME", "OutputLock", "claim"]
