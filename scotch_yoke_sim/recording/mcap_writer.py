"""An MCAP writer that takes many message records at once: the file `mcap.writer.Writer` writes.

`mcap.writer.Writer` (mcap 1.6, pure Python) costs about 10 us a message: a Message
dataclass, a message-index tuple, statistics and a size check per message. A run records
7 messages a row (28,000 for the paper's 20 s closed loop), so that per-message cost was
most of what recording added to a run. `ChunkedWriter` keeps the same records, order and
choices as that Writer with its defaults (chunked, message indexes, repeated schemas and
channels, statistics, summary offsets, chunk and summary CRCs, no data-section CRC), and
adds `add_messages`: the message records of a whole `write()`, already framed (built by
`mcap_rows.RecordEncoder`), with their channels, log times and end offsets as arrays; the
chunk, its message indexes and the statistics are then updated per array, not per message.

The result is byte for byte what `mcap.writer.Writer` writes for the same calls
(tests/recording/test_mcap_writer.py compares the two), so any MCAP reader reads it as
before. Records other than messages are written with `mcap.records` (the package's own
serialisers).
"""

from __future__ import annotations

import struct
import zlib
from typing import IO, Any, Dict

import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.writer import CompressionType

try:
    import lz4.frame as _lz4_frame
except ImportError:  # lz4 is optional in mcap too
    _lz4_frame = None

MCAP0_MAGIC = b"\x89MCAP0\r\n"  # the first and last 8 bytes of an MCAP file
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")  # opcode, record length, channel, sequence, log, publish
_MESSAGE_INDEX_HEAD = struct.Struct("<BQHI")  # opcode, record length, channel, entries length


def _record(rec: Any) -> bytes:
    """The bytes of one `mcap.records` record."""
    rb = RecordBuilder()
    rec.write(rb)
    return rb.end()


class ChunkedWriter:
    """Writes an MCAP file to `stream` (binary, with tell()) in chunks of about `chunk_size`
    bytes (a chunk is closed after the message that takes it past `chunk_size`, or by
    flush()), compressed with `compression`.

    The methods are those of `mcap.writer.Writer` that McapRecorder uses (start,
    register_schema, register_channel, add_attachment, add_metadata, add_message, flush,
    finish), with the same effect on the file, plus `add_messages` for many records at once.
    OSError from the stream propagates.
    """

    def __init__(self, stream: IO[bytes], *, chunk_size: int = 1024 * 1024,
                 compression: CompressionType = CompressionType.ZSTD) -> None:
        if compression == CompressionType.LZ4 and _lz4_frame is None:
            raise ValueError("lz4 compression needs the lz4 package")
        self._stream = stream
        self._chunk_size = chunk_size
        self._compression = compression
        self._schemas: Dict[int, Schema] = {}
        self._channels: Dict[int, Channel] = {}
        self._attachment_indexes: list[AttachmentIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._stats = Statistics(
            attachment_count=0, channel_count=0, channel_message_counts={}, chunk_count=0,
            message_count=0, metadata_count=0, message_start_time=0, message_end_time=0, schema_count=0,
        )
        # the chunk under way: its records, size [bytes], message count and time span [ns],
        # and per channel (in order of its first message in the chunk) its index entries
        self._parts: list[bytes] = []
        self._size = 0
        self._messages = 0
        self._t_start = 0
        self._t_end = 0
        self._index: dict[int, list[np.ndarray]] = {}

    # --- the records outside messages, as mcap.writer.Writer writes them --------------------

    def start(self, profile: str = "", library: str = "") -> None:
        self._stream.write(MCAP0_MAGIC + _record(Header(profile, library)))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        schema_id = len(self._schemas) + 1
        schema = Schema(id=schema_id, data=data, encoding=encoding, name=name)
        self._schemas[schema_id] = schema
        self._stats.schema_count += 1
        self._add_to_chunk(_record(schema))
        self._maybe_finish_chunk()
        return schema_id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: Dict[str, str] | None = None) -> int:
        channel_id = len(self._channels) + 1
        channel = Channel(id=channel_id, topic=topic, message_encoding=message_encoding,
                          schema_id=schema_id, metadata=dict(metadata or {}))
        self._channels[channel_id] = channel
        self._stats.channel_count += 1
        self._add_to_chunk(_record(channel))
        self._maybe_finish_chunk()
        return channel_id

    def add_attachment(self, create_time: int, log_time: int, name: str, media_type: str, data: bytes) -> None:
        offset = self._stream.tell()
        self._stats.attachment_count += 1
        rec = _record(Attachment(create_time=create_time, log_time=log_time, name=name,
                                 media_type=media_type, data=data))
        self._stream.write(rec)
        self._attachment_indexes.append(AttachmentIndex(
            offset=offset, length=len(rec), create_time=create_time, log_time=log_time,
            data_size=len(data), name=name, media_type=media_type,
        ))

    def add_metadata(self, name: str, data: Dict[str, str]) -> None:
        offset = self._stream.tell()
        self._stats.metadata_count += 1
        rec = _record(Metadata(name=name, metadata=data))
        self._stream.write(rec)
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=len(rec), name=name))

    # --- messages ---------------------------------------------------------------------------

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int = 0) -> None:
        """One message (as `mcap.writer.Writer.add_message`)."""
        rec = _MESSAGE_HEAD.pack(Opcode.MESSAGE, 22 + len(data), channel_id, sequence, log_time, publish_time) + data
        self.add_messages(rec, np.array([channel_id]), np.array([log_time], dtype=np.int64),
                          np.array([len(rec)], dtype=np.int64))

    def add_messages(self, records: bytes, channel_ids: np.ndarray, log_times: np.ndarray, ends: np.ndarray) -> None:
        """Message records, framed and concatenated in `records`: record k belongs to channel
        `channel_ids[k]`, has log time `log_times[k]` [ns, >= 0] and ends at byte `ends[k]` of
        `records` (increasing). The same file as `mcap.writer.Writer.add_message` called for
        each in turn, a chunk closing after the record that takes it past `chunk_size`."""
        n = len(ends)
        if n == 0:
            return
        channel_ids = np.asarray(channel_ids, dtype=np.int64)
        log_times = np.asarray(log_times, dtype=np.int64)
        ends = np.asarray(ends, dtype=np.int64)
        self._count(channel_ids, log_times)
        k = 0
        while k < n:
            begin = 0 if k == 0 else int(ends[k - 1])
            # the first record (from k) after which the chunk holds more than chunk_size bytes
            room = self._chunk_size - self._size + begin
            j = k + int(np.searchsorted(ends[k:], room, side="right"))
            stop = min(j + 1, n)
            offsets = self._size + np.concatenate(([begin], ends[k:stop - 1])) - begin
            self._add_to_chunk(records[begin:int(ends[stop - 1])])
            self._index_messages(channel_ids[k:stop], log_times[k:stop], offsets)
            if j < n:
                self._finish_chunk()
            k = stop

    def flush(self) -> None:
        """Close the chunk under way (if it has messages) and flush the stream (no fsync)."""
        self._finish_chunk()
        self._stream.flush()

    def finish(self) -> None:
        """Close the chunk under way and write the data end, the summary and the footer
        (as `mcap.writer.Writer.finish`). The stream is not closed."""
        self._finish_chunk()
        self._stream.write(_record(DataEnd(0)))
        summary_start = self._stream.tell()
        groups: list[tuple[Opcode, list[Any]]] = [
            (Opcode.SCHEMA, list(self._schemas.values())),
            (Opcode.CHANNEL, list(self._channels.values())),
            (Opcode.STATISTICS, [self._stats]),
            (Opcode.CHUNK_INDEX, self._chunk_indexes),
            (Opcode.ATTACHMENT_INDEX, self._attachment_indexes),
            (Opcode.METADATA_INDEX, self._metadata_indexes),
        ]
        summary = RecordBuilder()
        offsets = []
        for opcode, records in groups:
            group_start = summary.count
            for rec in records:
                rec.write(summary)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + group_start,
                                         group_length=summary.count - group_start))
        summary_offset_start = summary_start + summary.count
        for off in offsets:
            off.write(summary)
        summary_data = summary.end()
        crc = zlib.crc32(summary_data)
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 8 + 8 + 4, summary_start, summary_offset_start), crc)
        self._stream.write(summary_data)
        footer = Footer(summary_start=summary_start, summary_offset_start=summary_offset_start, summary_crc=crc)
        self._stream.write(_record(footer) + MCAP0_MAGIC)

    # --- internals --------------------------------------------------------------------------

    def _count(self, channel_ids: np.ndarray, log_times: np.ndarray) -> None:
        s = self._stats
        t_min, t_max = int(log_times.min()), int(log_times.max())
        s.message_start_time = t_min if s.message_count == 0 else min(t_min, s.message_start_time)
        s.message_end_time = max(t_max, s.message_end_time)
        s.message_count += len(channel_ids)
        counts = s.channel_message_counts
        for ch, m in zip(*_by_first_appearance(channel_ids)):
            counts[ch] = counts.get(ch, 0) + m

    def _add_to_chunk(self, data: bytes) -> None:
        self._parts.append(data)
        self._size += len(data)

    def _index_messages(self, channel_ids: np.ndarray, log_times: np.ndarray, offsets: np.ndarray) -> None:
        t_min, t_max = int(log_times.min()), int(log_times.max())
        self._t_start = t_min if self._messages == 0 else min(self._t_start, t_min)
        self._t_end = max(self._t_end, t_max)
        self._messages += len(channel_ids)
        if len(channel_ids) == 1:
            self._index.setdefault(int(channel_ids[0]), []).append(
                np.array([[log_times[0], offsets[0]]], dtype="<u8"))
            return
        for ch, _ in zip(*_by_first_appearance(channel_ids)):
            sel = channel_ids == ch
            self._index.setdefault(ch, []).append(np.column_stack((log_times[sel], offsets[sel])).astype("<u8"))

    def _maybe_finish_chunk(self) -> None:
        if self._size > self._chunk_size:
            self._finish_chunk()

    def _finish_chunk(self) -> None:
        if self._messages == 0:
            return
        self._stats.chunk_count += 1
        data = b"".join(self._parts)
        if self._compression == CompressionType.ZSTD:
            compression, compressed = "zstd", zstandard.compress(data)
        elif self._compression == CompressionType.LZ4:
            compression, compressed = "lz4", _lz4_frame.compress(data)
        else:
            compression, compressed = "", data
        chunk = Chunk(compression=compression, data=compressed, message_start_time=self._t_start,
                      message_end_time=self._t_end, uncompressed_crc=zlib.crc32(data), uncompressed_size=len(data))
        chunk_start = self._stream.tell()
        chunk_rec = _record(chunk)
        index_start = chunk_start + len(chunk_rec)
        index_offsets: dict[int, int] = {}
        index_recs = []
        length = 0
        for ch, entries in self._index.items():
            body = entries[0].tobytes() if len(entries) == 1 else np.concatenate(entries).tobytes()
            index_offsets[ch] = index_start + length
            rec = _MESSAGE_INDEX_HEAD.pack(Opcode.MESSAGE_INDEX, 6 + len(body), ch, len(body)) + body
            index_recs.append(rec)
            length += len(rec)
        self._stream.write(chunk_rec)
        self._stream.write(b"".join(index_recs))
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=self._t_start, message_end_time=self._t_end, chunk_start_offset=chunk_start,
            chunk_length=len(chunk_rec), message_index_offsets=index_offsets, message_index_length=length,
            compression=compression, compressed_size=len(compressed), uncompressed_size=len(data),
        ))
        self._parts, self._size, self._messages, self._t_start, self._t_end = [], 0, 0, 0, 0
        self._index = {}


def _by_first_appearance(channel_ids: np.ndarray) -> tuple[list[int], list[int]]:
    """The distinct channels of `channel_ids` in order of first appearance, and their counts."""
    ids, first, counts = np.unique(channel_ids, return_index=True, return_counts=True)
    order = np.argsort(first, kind="stable")
    return ids[order].tolist(), counts[order].tolist()
