"""A Rerun recording on disk while the run goes: one whole RRD file per batch ("segments"),
joined into the finished `run.rrd` at the end by Rerun's own command-line tool.

Every `rerun.BinaryStream.read()` returns a complete RRD stream (header, messages, manifest,
footer), so each read is written as it is to its own numbered file in the segments folder,
`run.rrd.part/000001.rrd`, `000002.rrd`, ... Each is written under a temporary name
(`000002.rrd.part`) and renamed once whole, so every segment present is a finished Rerun
file: `rerun.chunk.RrdReader(segment).store()` and `rerun rrd verify` accept it, and the viewer
opens the folder (`rerun run.rrd.part/`) after a kill. The folder's name ends in `.part` like
every unfinished file of a run folder, so "a `.part` means unfinished" holds for it too.
No byte of Rerun's framing is read or changed here.

`join_segments` makes the finished file: `rerun rrd optimize` (the CLI bundled with
rerun-sdk) reads all the segments and writes one recording with its chunks compacted and its
footer, into `run.rrd.finished.part` opened here (so a folder that cannot be written is an
OSError of this process), fsynced and renamed to `run.rrd`; then the segments go.
`rerun rrd merge` writes a valid file too, but keeps every batch's chunks as they came:
for the paper's 20 s run 5.4 times more chunks and a 9 % larger file, in about the same time.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
from pathlib import Path

from ..rundir.run_folder import PART_SUFFIX, RecordingError, atomic_write_bytes, commit_part, part_path, recording_error
from .rerun_tool import rerun_command

SEGMENT_SUFFIX = ".rrd"
JOIN_SECONDS_PER_BYTE = 1 / 5e6  # time allowed for the join beyond the flush timeout: 5 MB/s (it ran at 45-80 MB/s)


def segments_folder(final: Path) -> Path:
    """Where the segments of the recording `final` (run.rrd) are written: `run.rrd.part/`."""
    return part_path(final)


def finished_part(final: Path) -> Path:
    """The temporary name the joined recording is written under: `run.rrd.finished.part`."""
    return final.with_name(final.name + ".finished" + PART_SUFFIX)


def segment_files(folder: Path) -> list[Path]:
    """The whole segments in `folder`, in the order they were written (none if no folder)."""
    if not folder.is_dir():
        return []
    numbered = [p for p in folder.iterdir() if p.suffix == SEGMENT_SUFFIX and p.stem.isdigit()]
    return sorted(numbered, key=lambda p: int(p.stem))


class SegmentWriter:
    """Writes each binary-stream read as the next numbered segment file in `folder`."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.count = 0
        self.bytes_written = 0

    def create(self) -> None:
        """Make the segments folder; RecordingError if it cannot be made, also if it exists
        already (the segments of another recording are never joined with these)."""
        try:
            self.folder.mkdir()
        except OSError as exc:
            raise recording_error("cannot create", self.folder, exc) from exc

    def write(self, data: bytes) -> Path:
        """`data` (one whole RRD) as the next segment: written under its `.part` name, handed to
        the OS (not fsynced: a kill of this process loses nothing the OS has), renamed. An
        OSError (full disk, file size limit, no permission) removes the unfinished file and
        raises RecordingError naming the segment."""
        segment = atomic_write_bytes(self.folder / f"{self.count + 1:06d}{SEGMENT_SUFFIX}", data, durable=False)
        self.count += 1
        self.bytes_written += len(data)
        return segment


def join_segments(folder: Path, final: Path, timeout_s: float) -> None:
    """`rerun rrd optimize` of every segment in `folder` into `final` (via
    `<final>.finished.part`, fsynced, renamed), then remove `folder`. RecordingError if that
    fails; the segments then stay, and so does nothing else."""
    segments = segment_files(folder)
    if not segments:
        raise RecordingError(f"could not finish {final}: no segment in {folder}", folder)
    finished = finished_part(final)
    try:
        size = sum(p.stat().st_size for p in segments)
        out = open(finished, "wb")
    except OSError as exc:
        raise recording_error("could not write", finished, exc) from exc
    try:
        with out:
            _optimize(segments, out.fileno(), finished, timeout_s + size * JOIN_SECONDS_PER_BYTE)
            try:
                os.fsync(out.fileno())
            except OSError as exc:
                raise recording_error("could not write", finished, exc) from exc
        commit_part(finished, final)
    except BaseException:
        finished.unlink(missing_ok=True)
        raise
    remove_segments(folder)


def _optimize(segments: list[Path], out_fd: int, out_path: Path, timeout_s: float) -> None:
    """Run `rerun rrd optimize SEGMENTS...` with its output to `out_fd` (the open `out_path`); RecordingError with
    what the tool said when it fails. The tool gets its own session: a Ctrl-C at the terminal
    (deferred by this process while it writes a run's files) does not stop it half-way. Signal
    dispositions are inherited as they are (not Python's restore_signals): under a file size limit
    with SIGXFSZ ignored, as the run's own writes have it, the tool gets EFBIG too, not killed."""
    cmd = [*rerun_command(), "rrd", "optimize", *(p.name for p in segments)]
    env = dict(os.environ, RUST_LOG="error", NO_COLOR="1")  # its INFO lines list every input
    try:
        with tempfile.TemporaryFile() as said:
            res = subprocess.run(cmd, cwd=segments[0].parent, stdin=subprocess.DEVNULL, stdout=out_fd, stderr=said,
                                 env=env, timeout=timeout_s, start_new_session=True, restore_signals=False)
            said.seek(0)
            lines = [line.strip() for line in said.read().decode("utf-8", "replace").splitlines() if line.strip()]
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise RecordingError(f"could not write {out_path} (rerun rrd optimize): {exc}", out_path) from exc
    if res.returncode != 0:
        how = f"exit {res.returncode}" if res.returncode > 0 else f"killed: {signal.strsignal(-res.returncode)}"
        raise RecordingError(f"could not write {out_path} (rerun rrd optimize of {len(segments)} segments, {how}): "
                             + " / ".join(lines)[-600:], out_path)


def remove_segments(folder: Path) -> None:
    """Remove the segments folder (and a `run.rrd.part` file of the layout before segments);
    nothing happens if there is none."""
    if folder.is_dir() and not folder.is_symlink():
        shutil.rmtree(folder, ignore_errors=True)
    else:
        folder.unlink(missing_ok=True)
