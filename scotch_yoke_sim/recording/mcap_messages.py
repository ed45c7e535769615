"""A run's rows as protobuf messages: one message object per channel, refilled row after row
from the trace columns and serialised by protobuf itself.

Every row's messages have the same shape; only the numbers change. So a *layout* names, per
channel, the fields a message carries and where each value comes from (a value column, a
constant, the row's time as a google.protobuf.Timestamp, or a nested message), and
`RowMessages` builds each channel's message once from it: constants and names are set once,
nested messages made present once (a proto3 sub-message that is never cleared stays present),
and for every row only the value fields and the timestamps are assigned before
`SerializeToString()` (upb). Reusing the objects is what makes this fast enough for a 200 Hz
recording (about 2.6 us a message on this project's machine, against 8 us for messages built
new per row); the bytes are protobuf's own for the values set, so any protobuf reader (the
mcap reader's decoder, Foxglove, Rerun's MCAP import) decodes them.
"""

from __future__ import annotations

from typing import Any, Iterator, Mapping, Sequence, Union

import numpy as np
from google.protobuf.descriptor import FieldDescriptor
from google.protobuf.message import Message

TIME = "<time>"
"""Layout value of a google.protobuf.Timestamp field: the row's log time."""

Value = Union[str, float, "Layout"]
Layout = Sequence[tuple[str, Value]]
"""(field name, value) pairs. Value: for a double field the name of a value column (str) or a
constant (float); for a string field the text; for a message field a Layout of its own (the
message is always present), or TIME for a Timestamp. A repeated message field may appear
several times (one element each, in order)."""


def _repeated(f: FieldDescriptor) -> bool:
    """Whether `f` is repeated (protobuf >= 6 has is_repeated; `label` is older and deprecated)."""
    rep = getattr(f, "is_repeated", None)
    return bool(rep) if rep is not None else f.label == FieldDescriptor.LABEL_REPEATED


class RowMessages:
    """The messages of a row on several channels, from one reused message object each.

    `channels`: (message class, layout) per channel, in the order a row's messages are made.
    `keys` are the value columns the layouts name. A layout that names a field the message
    does not have, or gives a value of the wrong kind, is refused here (ValueError).
    """

    def __init__(self, channels: Sequence[tuple[type, Layout]]) -> None:
        self._messages: list[Message] = []
        self._setters: list[tuple[Message, str, str]] = []  # (message, field, value column)
        self._stamps: list[Any] = []  # Timestamp messages that take the row's time
        for cls, layout in channels:
            msg = cls()
            self._fill(msg, layout, cls.__name__)
            self._messages.append(msg)
        self.keys: tuple[str, ...] = tuple(dict.fromkeys(col for _, _, col in self._setters))

    def _fill(self, msg: Any, layout: Layout, where: str) -> None:
        fields = msg.DESCRIPTOR.fields_by_name
        for name, value in layout:
            f = fields.get(name)
            if f is None:
                raise ValueError(f"{where}: {msg.DESCRIPTOR.full_name} has no field {name!r}")
            if f.type == FieldDescriptor.TYPE_MESSAGE:
                sub = getattr(msg, name).add() if _repeated(f) else getattr(msg, name)
                sub.SetInParent()
                if isinstance(value, str) and value == TIME:
                    if f.message_type.full_name != "google.protobuf.Timestamp":
                        raise ValueError(f"{where}.{name}: TIME needs a google.protobuf.Timestamp field")
                    self._stamps.append(sub)
                elif isinstance(value, (str, float, int)):
                    raise ValueError(f"{where}.{name}: a message field needs a layout")
                else:
                    self._fill(sub, value, f"{where}.{name}")
            elif _repeated(f):
                raise ValueError(f"{where}.{name}: repeated scalar fields are not supported")
            elif f.type == FieldDescriptor.TYPE_DOUBLE and isinstance(value, str):
                self._setters.append((msg, name, value))
            elif f.type == FieldDescriptor.TYPE_DOUBLE and isinstance(value, (float, int)):
                setattr(msg, name, float(value))
            elif f.type == FieldDescriptor.TYPE_STRING and isinstance(value, str):
                setattr(msg, name, value)
            else:
                raise ValueError(f"{where}.{name}: cannot set a field of type {f.type} from {value!r}")

    def rows(self, values: Mapping[str, np.ndarray], log_ns: np.ndarray) -> Iterator[tuple[int, list[bytes]]]:
        """(log time [ns], the serialised message of every channel) for each row: value column
        `key` of row i is `values[key][i]` (float64, shape (n,), for every key in `keys`);
        `log_ns` int64, >= 0, shape (n,)."""
        times = np.asarray(log_ns, dtype=np.int64).tolist()
        if times and min(times) < 0:
            raise ValueError("MCAP log times must be >= 0 ns")
        columns = {key: np.asarray(values[key], dtype=np.float64).tolist() for key in self.keys}
        setters = [(msg, name, columns[col]) for msg, name, col in self._setters]
        stamps, messages = self._stamps, self._messages
        for i, t in enumerate(times):
            seconds, nanos = divmod(t, 1_000_000_000)
            for stamp in stamps:
                stamp.seconds, stamp.nanos = seconds, nanos
            for msg, name, column in setters:
                setattr(msg, name, column[i])
            yield t, [msg.SerializeToString() for msg in messages]


__all__ = ["Layout", "RowMessages", "TIME", "Value"]
