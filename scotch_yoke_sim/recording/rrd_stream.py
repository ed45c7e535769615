"""Append the output of a Rerun binary stream to one `.rrd` file, read after read.

rerun-sdk's `BinaryStream.read()` (0.41 and 0.46) returns, at every call, a complete RRD
stream: the 12-byte stream header (`RRF2`, version, options), the messages
encoded since the last read, an `End` message whose payload is a manifest of
those messages only, and a 32-byte stream footer. Concatenating reads as they
are gives a file with several manifests that Rerun's reader refuses (their
offsets and CRCs are per read). So `RrdAppender` writes the stream header once
and then only the messages of every read, dropping each read's `End` message
and footer. The file is at every moment an RRD stream without a footer: the
layout of Rerun's own `FileSink(write_footer=False)`, the one its docs advise
for long streams (a footer's manifest grows with the run) and that
`rerun.chunk.RrdReader` and the viewer read by scanning it; `rerun rrd optimize`
adds a footer if one is wanted.

Framing, as rerun-sdk 0.41 and 0.46 write it: each message is a 16-byte header
(kind, little-endian u64; payload length in bytes, little-endian u64) and its
payload; kind 0 is `End`.
"""

from __future__ import annotations

import os
import struct
from typing import IO

STREAM_HEADER_SIZE = 12
MAGIC = b"RRF2"
_MESSAGE_HEADER = struct.Struct("<QQ")
KIND_END = 0


class RrdFormatError(ValueError):
    """Bytes from the SDK that do not have the layout this module expects."""


def split_read(data: bytes) -> tuple[bytes, memoryview]:
    """(stream header, messages before `End`) of one binary-stream read."""
    if len(data) < STREAM_HEADER_SIZE or data[:4] != MAGIC:
        raise RrdFormatError(f"an RRD stream starts with {MAGIC!r}, this one with {data[:4]!r}")
    view = memoryview(data)
    off = STREAM_HEADER_SIZE
    while off + _MESSAGE_HEADER.size <= len(data):
        kind, length = _MESSAGE_HEADER.unpack_from(data, off)
        if kind == KIND_END:
            return bytes(view[:STREAM_HEADER_SIZE]), view[STREAM_HEADER_SIZE:off]
        off += _MESSAGE_HEADER.size + length
    if off != len(data):
        raise RrdFormatError(f"RRD stream of {len(data)} bytes ends inside a message (at byte {off})")
    return bytes(view[:STREAM_HEADER_SIZE]), view[STREAM_HEADER_SIZE:]


class RrdAppender:
    """Writes successive binary-stream reads to `file` (opened for binary writing, nothing
    buffered in it) as one footerless RRD stream, straight to its file descriptor.

    A write that fails part-way (a full disk writes what fits, then ENOSPC) is cut back to
    the last whole message, so the file stays readable; the OSError propagates."""

    def __init__(self, file: IO[bytes]) -> None:
        self.file = file
        self._header: bytes | None = None
        self.bytes_written = 0

    def append(self, data: bytes | None) -> int:
        """Write the messages of one read (and, the first time, its stream header) to the OS.
        Returns the bytes written."""
        if not data:
            return 0
        header, messages = split_read(data)
        if self._header is not None and header != self._header:
            raise RrdFormatError("the stream header changed between reads (encoding options differ)")
        out = messages if self._header is not None else memoryview(header + bytes(messages))
        fd = self.file.fileno()
        self.file.flush()
        done = 0
        try:
            while done < len(out):
                done += os.write(fd, out[done:])
        except OSError:
            if done:
                try:
                    os.ftruncate(fd, self.bytes_written)
                    os.lseek(fd, self.bytes_written, os.SEEK_SET)
                except OSError:
                    pass
            raise
        self._header = header
        self.bytes_written += len(out)
        return len(out)
