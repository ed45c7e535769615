"""MCAP recorder: a run written as the channels and messages of `recording.mcap_schema`,
through foxglove-sdk's MCAP writer (`foxglove.open_mcap`, the Rust `mcap` crate).

How a write is encoded: each row's messages are protobuf messages refilled from the numpy
columns and serialised by protobuf (`mcap_messages.RowMessages`), and logged on foxglove-sdk
channels with the row's simulation time. Why this writer: measured on the paper's 20 s
closed loop (28,001 messages, open + 40 writes + close, encoding included, median of 11):
foxglove-sdk 0.137 s, `mcap.writer.Writer` (pure Python) 0.251 s with the same message bytes;
its writer costs 1.9 us a message against mcap's 5.7 us. The file's header names the writer
(`foxglove-sdk-python/... mcap-rust/...`); the application and its version are in the `run`
metadata. Message sequence numbers count from 1 per channel.

File-level records: attachments `model.xml` (the MJCF, application/xml) and
`scenario.json` (application/json); metadata `run` (application, version,
has_controller, geometry JSON), `scenario` (JSON) and, written by `close()`,
`run_status` (complete "true"/"false", reason, rows, t_end_s).

The file is written as `run.mcap.part` and renamed to its final name by
`close()` (also when `complete=False`: the file is valid and says so in
`run_status`). With `foxglove_layout=path` (as every recorded run has it), open() also
writes the Foxglove layout of the run's channels there (`foxglove_layout.json` beside
`run.mcap`: recording.foxglove_layout), so an interrupted run has it too. Every `write()`
ends with the writer's chunk closed and handed to the OS (`MCAPWriter.flush()`: one chunk
per write, 0.5 s of simulation in a run), so a process killed outright (SIGKILL) loses at
most the chunk being written; the `.part` it leaves then lacks only the summary and
footer, and `recording.recover` (`scotch-yoke recover RUN_DIR`) rewrites it as
a valid `run.mcap`. Writes are not fsynced until `close()` (a power loss may
lose more). A write error raises RecordingError and the file keeps its `.part`
name. The writer writes through this recorder's own file object, so the OSError of a
full disk or a file size limit is seen here with its errno (the SDK itself reports only
"I/O error" as a RuntimeError).

One `foxglove.Context` per recorder, kept for the writer's life: channels live in a context,
and two recorders in one process must not see each other's channels (a context that is
garbage collected closes its channels silently).
"""
from __future__ import annotations

import contextlib
from pathlib import Path
from typing import IO, Any, Callable, Iterator, Mapping

import foxglove
import numpy as np
from foxglove.mcap import MCAPCompression, MCAPWriteOptions, MCAPWriter

from .._version import __version__
from ..rundir.run_folder import PartFileRecorder, RecordingError, recording_error, seal_part, to_json
from .foxglove_layout import write_layout
from .mcap_messages import RowMessages
from .mcap_schema import APPLICATION, channels, file_descriptor_set, row_messages, row_topics, row_values, scene_update

_COMPRESSION = {"zstd": MCAPCompression.Zstd, "lz4": MCAPCompression.Lz4, "none": None}


class _WriteErrorKeeper:
    """The recorder's file as the SDK's writer sees it (write, seek, tell, flush), keeping the
    first OSError of any of them (a buffered file writes out on a seek too) so that the recorder
    can name its reason (errno)."""

    def __init__(self, file: IO[bytes]) -> None:
        self.file = file
        self.error: OSError | None = None

    def _keep(self, call: Callable[..., Any], *args: Any) -> Any:
        try:
            return call(*args)
        except OSError as exc:
            self.error = self.error or exc
            raise

    def write(self, data: bytes | bytearray) -> int:
        return self._keep(self.file.write, data)

    def seek(self, offset: int, whence: int = 0) -> int:
        return self._keep(self.file.seek, offset, whence)

    def tell(self) -> int:
        return self._keep(self.file.tell)

    def flush(self) -> None:
        self._keep(self.file.flush)


class McapRecorder(PartFileRecorder):
    """Records a run to an MCAP file at `path` (written as `<path>.part`, renamed at close).

    Implements the Recorder protocol: open(...), write(chunk) many times, close(...).
    `compression`: "zstd", "lz4" or "none"; `chunk_size` [bytes, uncompressed]: the writer
    closes a chunk at that size (and at the end of every write).
    `foxglove_layout`: where open() also writes the Foxglove layout of the run's channels
    (recording.foxglove_layout; a recorded run's folder has it beside run.mcap); None: none.
    """

    def __init__(
        self,
        path: Path | str,
        *,
        compression: str = "zstd",
        chunk_size: int = 512 * 1024,
        foxglove_layout: Path | str | None = None,
    ) -> None:
        super().__init__(path)
        self._layout_path = None if foxglove_layout is None else Path(foxglove_layout)
        if compression not in _COMPRESSION:
            raise ValueError(f"compression must be 'zstd', 'lz4' or 'none', got {compression!r}")
        self._compression = compression
        self._chunk_size = int(chunk_size)
        self._context: foxglove.Context | None = None
        self._sink: _WriteErrorKeeper | None = None
        self._writer: MCAPWriter | None = None
        self._channels: dict[str, foxglove.Channel] = {}
        self._row_channels: list[foxglove.Channel] = []
        self._messages: RowMessages | None = None
        self._has_controller = False
        self._rows = 0

    # --- Recorder protocol ---------------------------------------------------------------

    def open(self, *, mjcf_xml: str, scenario: dict, geometry: dict, has_controller: bool) -> None:
        """Create the file, write header, schemas, channels, attachments, metadata and /scene."""
        self._mark_opened()
        self._has_controller = bool(has_controller)
        # JSON first: a scenario or geometry that is not JSON fails before any file exists.
        scenario_json, geometry_json = to_json(scenario), to_json(geometry)
        self._create_part()
        try:
            self._write_start(mjcf_xml, scenario_json, geometry_json, geometry)
            if self._layout_path is not None:
                write_layout(self._layout_path, self._has_controller)
        except RecordingError as exc:  # the run loop does not close a recorder whose open() failed
            self._failed = self._failed or exc
            self._abandon_writer()
            self._release_file()
            raise

    def _write_start(self, mjcf_xml: str, scenario_json: str, geometry_json: str, geometry: dict) -> None:
        """Everything open() writes, flushed to the OS; RecordingError (remembered) on failure."""
        assert self._file is not None  # _create_part made it
        with self._guard():
            self._context = foxglove.Context()
            self._sink = _WriteErrorKeeper(self._file)
            options = MCAPWriteOptions(compression=_COMPRESSION[self._compression], chunk_size=self._chunk_size,
                                       profile="")
            w = self._writer = foxglove.open_mcap(self._sink, context=self._context, writer_options=options)
            self._make_channels()
            w.attach(log_time=0, create_time=0, name="model.xml", media_type="application/xml",
                     data=mjcf_xml.encode("utf-8"))
            w.attach(log_time=0, create_time=0, name="scenario.json", media_type="application/json",
                     data=scenario_json.encode("utf-8"))
            w.write_metadata("run", {
                "application": APPLICATION,
                "version": __version__,
                "has_controller": "true" if self._has_controller else "false",
                "geometry": geometry_json,
                "time": "log_time = publish_time = simulation time in ns",
            })
            w.write_metadata("scenario", {"json": scenario_json})
            self._channels["/scene"].log(scene_update(geometry).SerializeToString(), log_time=0)
            w.flush()  # the file's start and /scene on disk before the first row

    def write(self, chunk: Mapping[str, np.ndarray]) -> None:
        """Write the rows of `chunk` (every trace column, rows in time order) as messages, then
        close the MCAP chunk and flush it to the OS, so that a killed process loses at most the
        rows of the write under way."""
        accepted = self._accept(chunk, ready=self._writer is not None)
        if accepted is None:
            return
        cols, ns = accepted
        if ns[0] < 0:
            raise ValueError(f"MCAP times are >= 0: t = {ns[0] / 1e9!r} s")
        assert self._writer is not None and self._messages is not None
        with self._guard():
            channels = self._row_channels
            for t, payloads in self._messages.rows(row_values(cols), ns):
                for channel, data in zip(channels, payloads):
                    channel.log(data, log_time=t)
            self._writer.flush()
            self._rows += len(ns)
            self._last_ns = int(ns[-1])

    def close(self, *, complete: bool, reason: str | None = None, verdict: str | None = None) -> None:
        """Write `run_status` (complete, reason, verdict), the summary and the footer, and rename
        the file. Idempotent.

        Raises RecordingError if finishing or renaming fails (the file then keeps
        its `.part` name). After an earlier write error it only releases the file,
        leaves the `.part` in place and does not raise again.
        """
        if self._closed:
            return
        self._closed = True
        writer = self._writer
        if self._failed is not None or writer is None:
            self._abandon_writer()
            self._release_file()
            return
        try:
            with self._guard():
                writer.write_metadata("run_status", {
                    "complete": "true" if complete else "false",
                    "reason": reason or "",
                    "verdict": verdict or "",
                    "rows": str(self._rows),
                    "t_end_s": "" if self._last_ns is None else repr(self._last_ns / 1e9),
                })
                writer.close()
        except RecordingError:
            self._abandon_writer()
            self._release_file()
            raise
        self._writer = None
        self._context = None
        f, self._file = self._file, None
        assert f is not None
        try:
            seal_part(f, self.part_path, self.path)
        except RecordingError as exc:
            self._failed = exc
            raise

    # --- internals -----------------------------------------------------------------------

    @contextlib.contextmanager
    def _guard(self) -> Iterator[None]:
        """Turn a write error inside the block into this recorder's RecordingError (remembered):
        the OSError of the file (with its reason) when there was one, else the SDK's error."""
        try:
            yield
        except (OSError, RuntimeError) as exc:
            kept = self._sink.error if self._sink is not None else None
            os_error = kept if kept is not None else exc if isinstance(exc, OSError) else None
            if os_error is not None:
                self._failed = recording_error("could not write", self.part_path, os_error)
            else:
                self._failed = RecordingError(f"could not write {self.part_path}: {exc}", self.part_path)
            self._abandon_writer()  # now: closed later (garbage collected) it would log its own error
            raise self._failed from exc

    def _abandon_writer(self) -> None:
        """Close a writer that failed, before its file is released: closed later (when garbage
        collected) it would write to a closed file and log the error."""
        writer, self._writer = self._writer, None
        if writer is not None:
            with contextlib.suppress(Exception):
                writer.close()
        self._context = None

    def _make_channels(self) -> None:
        for topic, cls, metadata in channels(self._has_controller):
            name = cls.DESCRIPTOR.full_name  # type: ignore[attr-defined]
            schema = foxglove.Schema(name=name, encoding="protobuf", data=file_descriptor_set(cls))
            self._channels[topic] = foxglove.Channel(topic, schema=schema, message_encoding="protobuf",
                                                     context=self._context, metadata=metadata)
        topics = row_topics(self._channels)
        self._row_channels = [self._channels[topic] for topic in topics]
        self._messages = row_messages(topics)


__all__ = ["McapRecorder"]
