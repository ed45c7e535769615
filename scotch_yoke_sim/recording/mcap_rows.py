"""MCAP message records of many rows at once: protobuf encoded from numpy columns.

Recording a row used to mean setting the fields of 7 protobuf messages, serialising each
and handing it to `mcap.writer.Writer.add_message`: about 15 us a message in Python, most
of what recording added to a run. Every row's messages have the same shape, only the
numbers change, so the records of a whole chunk are built here with a few numpy operations:

- a *layout* names, per channel, the fields a message carries and where each value comes
  from (a value column, a constant, the row's time as a google.protobuf.Timestamp, or a
  nested message), in field-number order; it is compiled once against the message's
  protobuf descriptor (field numbers, wire types, presence) into a row of bytes: the MCAP
  record head (opcode, length, channel, sequence, log and publish time) and the protobuf
  bytes, with every field at its largest;
- `RecordEncoder.encode` fills an (n rows, row width) byte matrix from the values, marks
  which bytes a row keeps (a proto3 field without presence is left out when its value is
  zero: +0.0 for a double, 0 for an integer; -0.0 and NaN are written; a varint keeps as
  many bytes as its value needs), writes the lengths (nested messages, records) from a
  running count of kept bytes, and takes the kept bytes in row order.

The bytes are those protobuf's own serialiser (upb) and `mcap.writer.Writer` produce for the
same values (tests/recording/test_mcap_rows.py checks that against protobuf, on generated
values including 0.0, -0.0, NaN, infinities and subnormals). Limits, checked when a layout
is compiled: double, string and message fields (integers only inside a Timestamp), scalar
fields numbered up to 15 (one-byte tags), a nested message of at most 127 bytes (its length
is one byte), no repeated scalars; times must be >= 0 ns.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence, Union

import numpy as np
from google.protobuf.descriptor import Descriptor, FieldDescriptor

TIME = "<time>"
"""Layout value of a google.protobuf.Timestamp field: the row's log time."""

_TIME_PARTS = {"<seconds>": 0, "<nanos>": 1}  # the integers a Timestamp is made of: varint sources
_VARINT_BYTES = 10  # the most a uint64 varint takes
_RECORD_HEAD = 9  # MCAP record: opcode (1 byte) and record length (8 bytes) before its body
_MESSAGE_OPCODE = 0x05

Value = Union[str, float, "Layout"]
Layout = Sequence[tuple[str, Value]]
"""(field name, value) pairs in field-number order. Value: for a double field the name of a
value column (str) or a constant (float); for a string field the text; for a message field
a Layout of its own (the message is always present), or TIME for a Timestamp. A field that
is repeated may appear several times in a row (one element each)."""


def _varint(v: int) -> bytes:
    out = bytearray()
    while True:
        b = v & 0x7F
        v >>= 7
        if v:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def _repeated(f: FieldDescriptor) -> bool:
    """Whether `f` is repeated (protobuf >= 6 has is_repeated; `label` is older and deprecated)."""
    rep = getattr(f, "is_repeated", None)
    return bool(rep) if rep is not None else f.label == FieldDescriptor.LABEL_REPEATED


class _Row:
    """One row's bytes being compiled (every channel's record): the template, which bytes every
    row keeps, and where the values, times and lengths go."""

    def __init__(self, keys: list[str]) -> None:
        self.template = bytearray()
        self.always: list[bool] = []  # per column: kept in every row
        self.keys = keys  # value columns, in the order of the encoder's double matrix
        self.double_cols: list[int] = []  # first of 8 value bytes
        self.double_src: list[int] = []  # value column index
        self.optional_cols: list[int] = []  # first of 9 bytes (tag and value) kept iff value != +0.0
        self.optional_src: list[int] = []
        self.varint_cols: list[int] = []  # tag column of a varint field (value bytes follow)
        self.varint_src: list[int] = []  # a value of _TIME_PARTS
        self.time_cols: list[int] = []  # first of 8 bytes of log and publish time
        self.nested: list[tuple[int, int, int]] = []  # (length column, first, end) of nested messages
        self.records: list[tuple[int, int, int]] = []  # (start, body start, end) of each record

    @property
    def pos(self) -> int:
        return len(self.template)

    def put(self, data: bytes, always: bool = True) -> None:
        self.template += data
        self.always += [always] * len(data)

    def key(self, name: str) -> int:
        if name not in self.keys:
            self.keys.append(name)
        return self.keys.index(name)

    def message(self, desc: Descriptor, layout: Layout, where: str) -> None:
        last = 0
        for name, value in layout:
            f = desc.fields_by_name.get(name)
            if f is None:
                raise ValueError(f"{where}: {desc.full_name} has no field {name!r}")
            if f.number < last or (f.number == last and not _repeated(f)):
                raise ValueError(f"{where}: field {name!r} out of field-number order (or repeated)")
            last = f.number
            self.field(f, value, f"{where}.{name}")

    def field(self, f: FieldDescriptor, value: Value, where: str) -> None:
        implicit = not f.has_presence and not _repeated(f)
        if f.type == FieldDescriptor.TYPE_MESSAGE:
            if isinstance(value, str) and value == TIME:
                if f.message_type.full_name != "google.protobuf.Timestamp":
                    raise ValueError(f"{where}: TIME needs a google.protobuf.Timestamp field")
                value = (("seconds", "<seconds>"), ("nanos", "<nanos>"))
            if isinstance(value, (str, float, int)):
                raise ValueError(f"{where}: a message field needs a layout")
            self.put(_varint(f.number << 3 | 2))
            length_col = self.pos
            self.put(b"\0")
            first = self.pos
            self.message(f.message_type, value, where)
            if self.pos - first > 127:
                raise ValueError(f"{where}: nested message of up to {self.pos - first} bytes (at most 127)")
            self.nested.append((length_col, first, self.pos))
        elif _repeated(f):
            raise ValueError(f"{where}: repeated scalar fields are not supported")
        elif f.number > 15:
            raise ValueError(f"{where}: scalar fields numbered above 15 (2-byte tags) are not supported")
        elif f.type == FieldDescriptor.TYPE_DOUBLE:
            tag = _varint(f.number << 3 | 1)
            if isinstance(value, str):
                start = self.pos
                self.put(tag, always=not implicit)
                self.double_cols.append(self.pos)
                self.double_src.append(self.key(value))
                self.put(bytes(8), always=not implicit)
                if implicit:
                    self.optional_cols.append(start)
                    self.optional_src.append(self.key(value))
            elif isinstance(value, (float, int)):
                data = np.float64(value).tobytes()
                if not implicit or data != bytes(8):
                    self.put(tag + data)
            else:
                raise ValueError(f"{where}: a double field takes a value column's name or a number, not {value!r}")
        elif f.type == FieldDescriptor.TYPE_STRING:
            if not isinstance(value, str):
                raise ValueError(f"{where}: a string field takes its text, not {value!r}")
            text = value.encode("utf-8")
            if not implicit or text:
                self.put(_varint(f.number << 3 | 2) + _varint(len(text)) + text)
        elif f.type in (FieldDescriptor.TYPE_INT64, FieldDescriptor.TYPE_INT32) and isinstance(value, str) \
                and value in _TIME_PARTS:
            if not implicit:
                raise ValueError(f"{where}: integer fields with presence are not supported")
            self.varint_cols.append(self.pos)
            self.varint_src.append(_TIME_PARTS[str(value)])
            self.put(_varint(f.number << 3 | 0) + bytes(_VARINT_BYTES), always=False)
        else:
            raise ValueError(f"{where}: field type {f.type} is not supported (integers only inside a TIME)")

    def record(self, channel_id: int, desc: Descriptor, layout: Layout) -> None:
        start = self.pos
        self.put(bytes([_MESSAGE_OPCODE]) + bytes(8))  # record length: written per row
        body = self.pos
        self.put(int(channel_id).to_bytes(2, "little") + bytes(4))  # channel, sequence 0
        self.time_cols += [self.pos, self.pos + 8]
        self.put(bytes(16))  # log time, publish time
        self.message(desc, layout, desc.full_name)
        self.records.append((start, body, self.pos))


@dataclass(frozen=True)
class EncodedRecords:
    """MCAP message records of n rows, concatenated in row order (each row's channels in the
    encoder's order): record k is on channel `channel_ids[k]`, has log time `log_times[k]`
    [ns] and ends at byte `ends[k]` of `data` (see ChunkedWriter.add_messages)."""

    data: bytes
    channel_ids: np.ndarray
    log_times: np.ndarray
    ends: np.ndarray


class RecordEncoder:
    """Builds the MCAP message records of many rows at once, one record per channel a row.

    `channels`: (channel id, message descriptor, layout) per channel, in the order a row's
    records are written. The value columns the layouts name are `keys`.
    """

    def __init__(self, channels: Sequence[tuple[int, Descriptor, Layout]]) -> None:
        row = _Row([])
        for channel_id, desc, layout in channels:
            row.record(channel_id, desc, layout)
        self.keys: tuple[str, ...] = tuple(row.keys)
        self._width = row.pos
        self._template = np.frombuffer(bytes(row.template), dtype=np.uint8)
        self._always = np.array(row.always, dtype=bool)
        eight = np.arange(8)
        self._double_dst = (np.array(row.double_cols, dtype=np.intp)[:, None] + eight).ravel()
        self._double_src = (np.array(row.double_src, dtype=np.intp)[:, None] * 8 + eight).ravel()
        nine = np.arange(9)
        self._optional_dst = (np.array(row.optional_cols, dtype=np.intp)[:, None] + nine).ravel()
        self._optional_src = np.repeat(np.array(row.optional_src, dtype=np.intp), 9)
        # a varint field: its tag column, then _VARINT_BYTES columns; source byte k of integer i
        # is column i * _VARINT_BYTES + k of the varint matrix
        vb = np.arange(_VARINT_BYTES)
        tags = np.array(row.varint_cols, dtype=np.intp)
        src = np.array(row.varint_src, dtype=np.intp)
        self._varint_tag = tags
        self._varint_tag_src = src * _VARINT_BYTES
        self._varint_dst = (tags[:, None] + 1 + vb).ravel()
        self._varint_src = (src[:, None] * _VARINT_BYTES + vb).ravel()
        self._time_dst = (np.array(row.time_cols, dtype=np.intp)[:, None] + eight).ravel()
        self._time_src = np.tile(eight, len(row.time_cols))
        nested = np.array(row.nested, dtype=np.intp).reshape(-1, 3)
        self._nested_col, self._nested_first, self._nested_end = nested.T
        records = np.array(row.records, dtype=np.intp).reshape(-1, 3)
        self._record_start, self._record_body, self._record_end = records.T
        self._record_len_dst = (self._record_start[:, None] + 1 + eight).ravel()
        self._channels = np.array([c for c, _, _ in channels], dtype=np.int64)
        self._shifts = (7 * np.arange(_VARINT_BYTES)).astype(np.uint64)

    def encode(self, values: Mapping[str, np.ndarray], log_ns: np.ndarray) -> EncodedRecords:
        """The records of the rows at times `log_ns` [ns, int64, >= 0, shape (n,)]: value
        column `key` of row i is `values[key][i]` (float64, shape (n,), for every key in
        `keys`)."""
        log_ns = np.asarray(log_ns, dtype=np.int64)
        n = len(log_ns)
        if n == 0:
            empty = np.zeros(0, dtype=np.int64)
            return EncodedRecords(data=b"", channel_ids=empty, log_times=empty, ends=empty)
        if log_ns.min() < 0:
            raise ValueError("MCAP log times must be >= 0 ns")
        buf = np.empty((n, self._width), dtype=np.uint8)
        buf[:] = self._template
        keep = np.empty((n, self._width), dtype=bool)
        keep[:] = self._always
        if self.keys:
            doubles = np.empty((n, len(self.keys)), dtype="<f8")
            for j, key in enumerate(self.keys):
                doubles[:, j] = values[key]
            buf[:, self._double_dst] = doubles.view(np.uint8)[:, self._double_src]
            keep[:, self._optional_dst] = (doubles.view(np.uint64) != 0)[:, self._optional_src]
        if len(self._varint_tag):
            seconds, nanos = np.divmod(log_ns, 1_000_000_000)
            ints = np.stack((seconds, nanos), axis=1).astype(np.uint64)
            shifted = ints[:, :, None] >> self._shifts  # (n, 2, bytes): byte k is kept iff != 0
            varint = ((shifted & np.uint64(0x7F)) | np.where(shifted > 0x7F, np.uint64(0x80), np.uint64(0)))
            varint = varint.astype(np.uint8).reshape(n, -1)
            kept = (shifted != 0).reshape(n, -1)
            buf[:, self._varint_dst] = varint[:, self._varint_src]
            keep[:, self._varint_dst] = kept[:, self._varint_src]
            keep[:, self._varint_tag] = kept[:, self._varint_tag_src]  # a zero is left out, tag and all
        buf[:, self._time_dst] = log_ns.astype("<u8").view(np.uint8).reshape(n, 8)[:, self._time_src]
        # lengths from a running count of kept bytes (every length byte is kept, so it counts
        # the same before and after the lengths are written)
        count = np.zeros((n, self._width + 1), dtype=np.int32)
        np.cumsum(keep, axis=1, out=count[:, 1:])
        buf[:, self._nested_col] = count[:, self._nested_end] - count[:, self._nested_first]
        record_len = (count[:, self._record_end] - count[:, self._record_body]).astype("<u8", order="C")
        buf[:, self._record_len_dst] = record_len.view(np.uint8).reshape(n, -1)
        row_start = np.zeros(n, dtype=np.int64)
        np.cumsum(count[:-1, -1], out=row_start[1:], dtype=np.int64)
        ends = (row_start[:, None] + count[:, self._record_end]).ravel()
        return EncodedRecords(
            data=buf[keep].tobytes(),
            channel_ids=np.tile(self._channels, n),
            log_times=np.repeat(log_ns, len(self._channels)),
            ends=ends,
        )
