"""One run = one folder: `out_dir/name/` holding `run.mcap`, `run.rrd` and small JSON/text files.

Nothing in a run folder poses as complete before it is: every file is written
under a temporary name (`<file>.part`) and renamed into place only once it has
been written and synced. A write that fails (a full disk, ENOSPC, or any other
OSError) raises `RecordingError` with the path and the reason, and leaves at
most the `.part` file behind, never a file under its final name.

`RunFolder.create` checks up front that the run folder can be made and written
to, and leaves nothing behind when it cannot (not even the run folder).
`RunFolder.own` makes a command's output folder itself the run's folder (a
single run: its files where the command says they are), on the same terms.

Names of run folders and of the files in them are single, plain path components
(`check_path_name`: no separators, no '.' or '..', no control or bidi
characters, no surrounding whitespace, at most 100 characters), and the
resolved path must lie inside the resolved parent folder (`inside`), checked
before anything is created.
"""

from __future__ import annotations

import errno
import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, Mapping

import numpy as np

from ..errors import RecordingError
from ..config.limits import NAME_RULE, safe_name
from ..model.trace import validate_chunk
from .preflight import folder_problem

MCAP_NAME = "run.mcap"
RRD_NAME = "run.rrd"
PART_SUFFIX = ".part"


def os_error_reason(exc: OSError) -> str:
    """A short human reason for an OSError, with a hint for the common cases."""
    reason = exc.strerror or str(exc) or type(exc).__name__
    hints = {
        errno.ENOSPC: "the disk is full",
        errno.EDQUOT: "the disk quota is exceeded",
        errno.EFBIG: "the file size limit is exceeded",
        errno.EROFS: "the file system is read-only",
    }
    hint = hints.get(exc.errno) if exc.errno is not None else None
    return f"{reason} ({hint})" if hint and hint.lower() != reason.lower() else reason


def recording_error(action: str, path: Path | str, exc: OSError) -> RecordingError:
    """RecordingError for `action` ("could not write", ...) on `path` failing with `exc`."""
    return RecordingError(f"{action} {path}: {os_error_reason(exc)}", path)


def part_path(final: Path | str) -> Path:
    """The temporary name a file is written under before it is renamed to `final`."""
    final = Path(final)
    return final.with_name(final.name + PART_SUFFIX)


def fsync_dir(directory: Path) -> None:
    """Make a rename in `directory` durable (best effort where directories cannot be opened)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def commit_part(part: Path, final: Path, durable: bool = True) -> None:
    """Rename a fully written and closed `part` file to `final` (`durable`: the rename synced to
    disk too); RecordingError on failure."""
    try:
        os.replace(part, final)
    except OSError as exc:
        raise recording_error("could not rename the finished file to", final, exc) from exc
    if durable:
        fsync_dir(final.parent)


def close_quietly(f: IO[bytes] | None) -> None:
    """Close a file whose contents no longer matter (after a failure), ignoring errors."""
    if f is not None:
        try:
            f.close()
        except OSError:
            pass


def sync_close(f: IO[bytes], part: Path) -> None:
    """Flush, fsync and close the open `part` file; an OSError closes it and raises
    RecordingError naming `part`."""
    try:
        f.flush()
        os.fsync(f.fileno())
        f.close()
    except OSError as exc:
        close_quietly(f)
        raise recording_error("could not write", part, exc) from exc


def seal_part(f: IO[bytes], part: Path, final: Path) -> None:
    """Flush, fsync and close the open `part` file (sync_close), then rename it to `final`."""
    sync_close(f, part)
    commit_part(part, final)


class PartFileRecorder:
    """The life cycle both recorders share: one file written under its `.part` name, opened
    once, the first write error remembered, closed idempotently, renamed when sealed."""

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        self.part_path = part_path(self.path)
        self._file: IO[bytes] | None = None
        self._failed: RecordingError | None = None
        self._opened = False
        self._closed = False
        self._last_ns: int | None = None  # time of the last row accepted [ns]

    def _accept(self, chunk: Mapping[str, np.ndarray], ready: bool) -> tuple[dict[str, np.ndarray], np.ndarray] | None:
        """The checks of write(): opened (`ready`: its writer exists), not closed, no earlier
        error, every column present, times non-decreasing and after the last row. Returns the
        columns and their times [ns], or None for an empty chunk."""
        name = type(self).__name__
        if not self._opened or not ready:
            if self._failed is not None:
                raise self._failed
            raise RuntimeError(f"{name}.write() before open()")
        if self._closed:
            raise RuntimeError(f"{name}.write() after close()")
        if self._failed is not None:
            raise self._failed
        cols = validate_chunk(chunk)
        if len(cols["t"]) == 0:
            return None
        ns = np.rint(cols["t"] * 1e9).astype(np.int64)
        if np.any(np.diff(ns) < 0) or (self._last_ns is not None and ns[0] < self._last_ns):
            raise ValueError("rows must be written in time order (t is not non-decreasing)")
        return cols, ns

    def _mark_opened(self) -> None:
        if self._opened:
            raise RuntimeError(f"{type(self).__name__}.open() called twice")
        self._opened = True

    def _create_part(self) -> None:
        """Create the `.part` file; RecordingError (remembered) if it cannot be created."""
        try:
            self._file = open(self.part_path, "wb")
        except OSError as exc:
            self._failed = recording_error("cannot create", self.part_path, exc)
            raise self._failed from exc

    def _release_file(self) -> None:
        close_quietly(self._file)
        self._file = None


def atomic_write_bytes(path: Path, data: bytes, durable: bool = True) -> Path:
    """Write `data` to `path` atomically: `<path>.part`, fsync, rename. RecordingError on failure.
    `durable=False`: no fsync, the file only handed to the OS (it survives a kill of this process,
    not a power loss), for files written often while a run goes.

    On failure the temporary file is removed and `path` is left as it was.
    """
    path = Path(path)
    tmp = part_path(path)
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            if durable:
                os.fsync(f.fileno())
    except OSError as exc:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise recording_error("could not write", path, exc) from exc
    commit_part(tmp, path, durable)
    return path


def _json_default(obj: Any) -> Any:
    """JSON for numpy scalars and arrays, paths and other odd values of a scenario."""
    if hasattr(obj, "tolist"):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, (set, frozenset, tuple)):
        return list(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def to_json(obj: Any) -> str:
    """Stable, readable JSON (sorted keys, numpy values as lists); NaN/inf are refused."""
    return json.dumps(obj, indent=2, sort_keys=True, default=_json_default, allow_nan=False)


@dataclass(frozen=True)
class RunFolder:
    """The folder of one run. Paths: `dir`, `mcap_path` (run.mcap), `rrd_path` (run.rrd); `name`:
    the run's name where the folder has another (`own`: a command's output folder), else ""."""

    dir: Path
    name: str = ""

    @property
    def run_name(self) -> str:
        """The run's name: `name`, or the folder's."""
        return self.name or self.dir.name

    @property
    def mcap_path(self) -> Path:
        return self.dir / MCAP_NAME

    @property
    def rrd_path(self) -> Path:
        return self.dir / RRD_NAME

    def path(self, name: str) -> Path:
        """Path of the file `name` in this run folder (a safe single name, see check_path_name)."""
        return inside(self.dir, name, "file name")

    @classmethod
    def create(cls, out_dir: Path | str, name: str) -> RunFolder:
        """Make `out_dir/name` and check it can be written to.

        `out_dir` is made if missing. Raises RecordingError naming the path when
        `out_dir` is not a directory or not writable, when the run folder exists
        already, or when a probe file cannot be written in it; in that case
        nothing is left behind (neither the run folder nor any part of `out_dir`
        that this call made). A `name` that is not a safe single path component
        (check_path_name), or whose resolved path is not inside the resolved
        `out_dir` (a symbolic link leading out), is a ValueError raised before
        anything is created.
        """
        out_dir = Path(out_dir)
        run_dir = inside(out_dir, name, "run name")
        problem = folder_problem(out_dir)
        if problem:  # a dangling link, a file or a link to one, a folder not writable (on the way to) out_dir
            raise RecordingError(f"cannot use the output folder {out_dir}: {problem}", out_dir)
        if os.path.lexists(run_dir) and not run_dir.is_dir():
            raise RecordingError(f"cannot create the run folder {run_dir}: {folder_problem(run_dir)}", run_dir)
        made = _make_dirs(out_dir)
        try:
            try:
                run_dir.mkdir()
            except FileExistsError as exc:
                raise RecordingError(
                    f"run folder {run_dir} exists already; choose another run name", run_dir
                ) from exc
            except OSError as exc:
                raise recording_error("cannot create the run folder", run_dir, exc) from exc
            try:
                _probe_writable(run_dir)
            except OSError as exc:
                _remove_tree(run_dir)
                raise recording_error("cannot write in the run folder", run_dir, exc) from exc
        except RecordingError:
            for d in reversed(made):
                try:
                    d.rmdir()
                except OSError:
                    pass
            raise
        return cls(run_dir)

    @classmethod
    def own(cls, folder: Path | str, name: str) -> RunFolder:
        """`folder` itself as the folder of run `name`: a command's output folder that holds one run
        (made if missing, as `create` makes `out_dir`). RecordingError naming the path when it
        is not a folder, is not writable, or holds a run already (its scenario.json, summary.json
        or a recording); what this call made is removed again then."""
        folder = Path(folder)
        problem = folder_problem(folder)
        if problem:
            raise RecordingError(f"cannot use the output folder {folder}: {problem}", folder)
        made = _make_dirs(folder)
        held = [n for n in ("scenario.json", "summary.json", MCAP_NAME, RRD_NAME) if (folder / n).exists()]
        try:
            if held:
                raise RecordingError(f"output folder {folder} holds a run already ({', '.join(held)})", folder)
            try:
                _probe_writable(folder)
            except OSError as exc:
                raise recording_error("cannot write in the output folder", folder, exc) from exc
        except RecordingError:
            _rmdirs(made)
            raise
        return cls(folder, name)

    def write_json(self, name: str, obj: Any) -> Path:
        """Write `obj` as JSON to `name` in the run folder, atomically. Returns the path."""
        return atomic_write_bytes(self.path(name), (to_json(obj) + "\n").encode("utf-8"))

    def write_text(self, name: str, text: str) -> Path:
        """Write `text` (UTF-8) to `name` in the run folder, atomically. Returns the path."""
        return atomic_write_bytes(self.path(name), text.encode("utf-8"))


def check_path_name(name: str, what: str) -> None:
    """Refuse a `name` that is not a safe single path component (ValueError naming `what`):
    the rule of scotch_yoke_sim.config.limits.safe_name, which scenario validation applies too."""
    problem = safe_name(name)
    if problem:
        raise ValueError(f"{what} {name!r} is not allowed: it {problem}; {NAME_RULE}")


def inside(folder: Path | str, name: str, what: str) -> Path:
    """`folder / name` after check_path_name, verified to resolve inside the resolved `folder`
    (symbolic links followed); ValueError otherwise. Creates nothing."""
    check_path_name(name, what)
    folder = Path(folder)
    target = folder / name
    base = folder.resolve()
    resolved = target.resolve()
    if resolved.parent != base:
        raise ValueError(f"{what} {name!r} is not allowed: {target} resolves to {resolved}, outside {base}")
    return target


def _make_dirs(out_dir: Path) -> list[Path]:
    """mkdir -p out_dir; returns the folders made (outermost first). RecordingError if impossible."""
    missing: list[Path] = []
    p = out_dir
    while not p.exists():
        missing.append(p)
        if p.parent == p:
            break
        p = p.parent
    missing.reverse()
    made: list[Path] = []
    for d in missing:
        try:
            d.mkdir()
        except FileExistsError:
            if not d.is_dir():
                _rmdirs(made)
                raise RecordingError(f"output folder {d} exists and is not a directory", d)
        except OSError as exc:
            _rmdirs(made)
            raise recording_error("cannot create the output folder", out_dir, exc) from exc
        else:
            made.append(d)
    if not out_dir.is_dir():
        _rmdirs(made)
        raise RecordingError(f"output folder {out_dir} is not a directory", out_dir)
    return made


def _rmdirs(made: list[Path]) -> None:
    for d in reversed(made):
        try:
            d.rmdir()
        except OSError:
            pass


def _probe_writable(run_dir: Path) -> None:
    """Write, sync and remove a small file in `run_dir` (raises the OSError if that fails)."""
    fd, probe = tempfile.mkstemp(prefix=".write-probe-", dir=run_dir)
    try:
        os.write(fd, b"probe")
        os.fsync(fd)
    finally:
        os.close(fd)
        os.unlink(probe)


def _remove_tree(d: Path) -> None:
    for child in d.iterdir():
        try:
            child.unlink()
        except OSError:
            pass
    try:
        d.rmdir()
    except OSError:
        pass
