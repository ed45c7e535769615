"""MCAP recorder: a run written as the channels and messages of `recording.mcap_schema`.

How a write is encoded: the messages of a row have a fixed shape (`LAYOUTS`, field by
field), so `mcap_rows.RecordEncoder` builds the MCAP records of a whole chunk from the
numpy columns at once, and `mcap_writer.ChunkedWriter` writes them; both produce the bytes
that protobuf's serialiser and `mcap.writer.Writer` would (setting each message's fields
per row and adding each message to mcap's pure-Python Writer cost about 15 us a message,
0.43 s for the 28,000 messages of the paper's 20 s closed loop; built from the arrays, the
same file takes 0.07 s, zstd included). tests/recording/test_mcap_writer.py compares the two
paths' files byte for byte, after every write and at the end.

File-level records: attachments `model.xml` (the MJCF, application/xml) and
`scenario.json` (application/json); metadata `run` (application, version,
has_controller, geometry JSON), `scenario` (JSON) and, written by `close()`,
`run_status` (complete "true"/"false", reason, rows, t_end_s).

The file is written as `run.mcap.part` and renamed to its final name by
`close()` (also when `complete=False`: the file is valid and says so in
`run_status`). With `foxglove_layout=path` (as every recorded run has it), open() also
writes the Foxglove layout of the run's channels there (`foxglove_layout.json` beside
`run.mcap`: recording.foxglove_layout), so an interrupted run has it too. Every `write()` ends with the writer's current chunk closed
and handed to the OS (`ChunkedWriter.flush()`: one chunk per write, 0.5 s of
simulation in a run), so a process killed outright (SIGKILL) loses at most the
chunk being written; the `.part` it leaves then lacks only the summary and
footer, and `recording.recover` (`scotch-yoke recover RUN_DIR`) rewrites it as
a valid `run.mcap`. Writes are not fsynced until `close()` (a power loss may
lose more). A write error raises RecordingError and the file keeps its `.part`
name.
"""
from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Any, Iterator, Mapping

import numpy as np
from mcap.writer import CompressionType

from .._version import __version__
from ..rundir.run_folder import PartFileRecorder, RecordingError, recording_error, seal_part, to_json
from .foxglove_layout import write_layout
from .mcap_rows import RecordEncoder
from .mcap_schema import APPLICATION, channels, file_descriptor_set, row_encoder, row_values, scene_update
from .mcap_writer import ChunkedWriter

class McapRecorder(PartFileRecorder):
    """Records a run to an MCAP file at `path` (written as `<path>.part`, renamed at close).

    Implements the Recorder protocol: open(...), write(chunk) many times, close(...).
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
        if compression not in ("zstd", "lz4", "none"):
            raise ValueError(f"compression must be 'zstd', 'lz4' or 'none', got {compression!r}")
        self._compression = {
            "zstd": CompressionType.ZSTD,
            "lz4": CompressionType.LZ4,
            "none": CompressionType.NONE,
        }[compression]
        self._chunk_size = chunk_size
        self._writer: Any = None  # ChunkedWriter (or mcap's Writer: the same calls, see _make_writer)
        self._encoder: RecordEncoder | None = None
        self._channels: dict[str, int] = {}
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
            self._release_file()
            raise

    def _write_start(self, mjcf_xml: str, scenario_json: str, geometry_json: str, geometry: dict) -> None:
        """Everything open() writes, flushed to the OS; RecordingError (remembered) on failure."""
        with self._guard():
            w = self._writer = self._make_writer()
            w.start(profile="", library=f"{APPLICATION} {__version__}")
            self._register_channels(w)
            self._encoder = row_encoder(self._channels)
            w.add_attachment(0, 0, "model.xml", "application/xml", mjcf_xml.encode("utf-8"))
            w.add_attachment(0, 0, "scenario.json", "application/json", scenario_json.encode("utf-8"))
            w.add_metadata(
                "run",
                {
                    "application": APPLICATION,
                    "version": __version__,
                    "has_controller": "true" if self._has_controller else "false",
                    "geometry": geometry_json,
                    "time": "log_time = publish_time = simulation time in ns",
                },
            )
            w.add_metadata("scenario", {"json": scenario_json})
            w.add_message(self._channels["/scene"], log_time=0, publish_time=0,
                          data=scene_update(geometry).SerializeToString())
            w.flush()  # schemas, channels and /scene on disk before the first row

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
        with self._guard():
            self._write_rows(cols, ns)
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
        if self._failed is not None or self._writer is None:
            self._release_file()
            return
        try:
            self._writer.add_metadata(
                "run_status",
                {
                    "complete": "true" if complete else "false",
                    "reason": reason or "",
                    "verdict": verdict or "",
                    "rows": str(self._rows),
                    "t_end_s": "" if self._last_ns is None else repr(self._last_ns / 1e9),
                },
            )
            self._writer.finish()
        except OSError as exc:
            self._release_file()
            self._failed = recording_error("could not write", self.part_path, exc)
            raise self._failed from exc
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
        """Turn an OSError inside the block into this recorder's RecordingError (remembered)."""
        try:
            yield
        except OSError as exc:
            self._failed = recording_error("could not write", self.part_path, exc)
            raise self._failed from exc

    def _make_writer(self) -> ChunkedWriter:
        """The MCAP writer of the open file (a seam: the tests' reference recorder puts
        mcap's own Writer here, whose file ChunkedWriter reproduces byte for byte)."""
        assert self._file is not None  # open() made it
        return ChunkedWriter(self._file, chunk_size=self._chunk_size, compression=self._compression)

    def _register_channels(self, w: Any) -> None:
        schema_ids: dict[str, int] = {}
        for topic, cls, metadata in channels(self._has_controller):
            name = cls.DESCRIPTOR.full_name  # type: ignore[attr-defined]
            if name not in schema_ids:
                schema_ids[name] = w.register_schema(name=name, encoding="protobuf", data=file_descriptor_set(cls))
            self._channels[topic] = w.register_channel(
                topic=topic, message_encoding="protobuf", schema_id=schema_ids[name], metadata=metadata
            )

    def _write_rows(self, cols: dict[str, np.ndarray], ns: np.ndarray) -> None:
        """Every channel's message of every row, as records built at once (mcap_rows), in
        blocks of ENCODE_ROWS rows (the encoder's arrays take about 6 kB a row)."""
        assert self._writer is not None and self._encoder is not None
        values = row_values(cols)
        for start in range(0, len(ns), ENCODE_ROWS):
            block = slice(start, start + ENCODE_ROWS)
            rec = self._encoder.encode({k: v[block] for k, v in values.items()}, ns[block])
            self._writer.add_messages(rec.data, rec.channel_ids, rec.log_times, rec.ends)


ENCODE_ROWS = 1000
"""Rows encoded at a time: bounds the encoder's memory (about 6 MB) for large writes (a chunk
of 0.5 s recorded at every 0.1 ms step is 5000 rows)."""


__all__ = ["ENCODE_ROWS", "McapRecorder"]
