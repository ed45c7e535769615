"""The samples of one run: named columns of preallocated arrays, with units.

A `Trace` is what the run loop fills, one row per physics step, and what the
summary, the reports and the recorders read. Every column is listed in
`COLUMNS` with its per-sample shape, its unit and its meaning, so that readers
(MCAP schemas, Rerun entities, reports) are built from one table and never
guess. Vectors are in world axes; the plane of motion is x-y, the hinge axes
and gravity are along z.

Conventions (the paper's Figure 1, names F_ji = force of link j on link i):
- joint O: frame (0) on crank (1), F01;  joint A: block (2) on crank (1), F21;
- slot: block (2) on yoke (3), F23;      rail: frame (0) on yoke (3), F03.
Controller columns are NaN when the run has no controller.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np


@dataclass(frozen=True)
class Column:
    """One recorded signal: per-sample shape, SI unit and meaning."""

    name: str
    shape: tuple[int, ...]
    unit: str
    doc: str


SPRING_NAMES: tuple[str, ...] = ("upper_left", "upper_right", "lower_left", "lower_right")
"""The four spring tendons, by pair (upper works for s > 0, lower for s < 0) and side."""

COLUMNS: tuple[Column, ...] = (
    Column("t", (), "s", "simulation time"),
    Column("phi", (), "rad", "crank angle, unwrapped (joint O)"),
    Column("dphi", (), "rad/s", "crank angular speed"),
    Column("ddphi", (), "rad/s^2", "crank angular acceleration"),
    Column("s", (), "m", "yoke displacement along the rail (eq. 2: s = l sin phi)"),
    Column("ds", (), "m/s", "yoke speed"),
    Column("block_x", (), "m", "block position along the slot (x in world)"),
    Column("tau", (), "N m", "input torque applied by the crank actuator"),
    Column("F01", (3,), "N", "reaction of the frame on the crank at joint O"),
    Column("F21", (3,), "N", "reaction of the block on the crank at joint A"),
    Column("F23", (3,), "N", "reaction of the block on the yoke at the slot"),
    Column("F03", (3,), "N", "reaction of the frame on the yoke at the rail"),
    Column("M03", (), "N m", "moment of the frame on the yoke at the rail, about z"),
    Column("spring_length", (4,), "m", "length of each spring tendon, in SPRING_NAMES order"),
    Column("spring_force", (4,), "N", "compression force of each spring (>= 0), SPRING_NAMES order"),
    Column("fric_O", (), "N m", "bearing friction torque at joint O on the crank (eq. 20), signed"),
    Column("fric_A", (), "N m", "bearing friction torque at joint A on the crank (eq. 20), signed"),
    Column("fric_total", (), "N m", "dry-friction torque MuJoCo applied on the crank (frictionloss), signed"),
    Column("fric_slot", (), "N", "Coulomb friction force on the block along the slot, signed (0 when off)"),
    Column("fric_rail", (), "N", "Coulomb friction force on the yoke along the rail, signed (0 when off)"),
    Column("phi_ref", (), "rad", "controller reference angle phi_R"),
    Column("dphi_ref", (), "rad/s", "controller reference speed phi_R'"),
    Column("phi_hat", (), "rad", "observer estimate of the crank angle"),
    Column("dphi_hat", (), "rad/s", "observer estimate of the crank speed"),
    Column("d_hat", (), "rad/s^2", "observer estimate of the disturbance as an acceleration"),
    Column("D_hat", (), "N m", "observer estimate of the disturbance (friction) as a torque"),
    Column("u", (), "rad/s^2", "controller command of the paper's double integrator"),
)

COLUMN_BY_NAME: Mapping[str, Column] = {c.name: c for c in COLUMNS}


def in_plane(v: np.ndarray) -> np.ndarray:
    """In-plane magnitude |(v_x, v_y)| of vectors shaped (..., 3), in their unit."""
    return np.hypot(v[..., 0], v[..., 1])


class Trace:
    """Preallocated columns for `capacity` samples; `n` of them are filled.

    `trace["F01"]` is the filled part of a column (a view, shape (n, 3)).
    """

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise ValueError(f"trace capacity must be at least 1 sample, got {capacity}")
        self.capacity = capacity
        self.n = 0
        self._data: dict[str, np.ndarray] = {
            c.name: np.full((capacity, *c.shape), np.nan) for c in COLUMNS
        }

    def __getitem__(self, name: str) -> np.ndarray:
        return self._data[name][: self.n]

    @property
    def buffers(self) -> dict[str, np.ndarray]:
        """The whole preallocated arrays, for the run loop to write row `n` into."""
        return self._data

    def columns(self, start: int = 0, stop: int | None = None, step: int = 1) -> dict[str, np.ndarray]:
        """Filled rows start:stop:step of every column, as a dict of arrays (views)."""
        stop = self.n if stop is None else min(stop, self.n)
        return {name: arr[start:stop:step] for name, arr in self._data.items()}

    def __len__(self) -> int:
        return self.n


class Window:
    """The last `capacity` samples of a run, every column, at full rate (a ring buffer).

    Reads return the filled rows in time order (a copy once the ring has wrapped), so a window
    reads like a `Trace` of its last rows: `window["dphi"]`, `window.columns()`, `len(window)`.
    `total` counts every sample appended since the run started.
    """

    def __init__(self, capacity: int) -> None:
        self._ring = Trace(capacity)
        self.capacity = capacity
        self.total = 0

    @property
    def n(self) -> int:
        """Samples held (at most `capacity`)."""
        return min(self.total, self.capacity)

    def update(self, chunk: Mapping[str, np.ndarray], start: int) -> None:
        """A listener of the run loop (sim.loop.ChunkLoop): every row of `chunk`, the run's rows start..."""
        self.append(chunk, len(chunk["t"]))

    def append(self, chunk: Mapping[str, np.ndarray], n: int) -> None:
        """Append rows 0:n of every column of `chunk` (arrays shaped (>= n, ...))."""
        cap, buf = self.capacity, self._ring.buffers
        skip = max(0, n - cap)  # only the last `cap` rows of a long chunk can stay
        head = (self.total + skip) % cap
        k = n - skip
        first = min(k, cap - head)
        for name, arr in buf.items():
            src = chunk[name]
            arr[head:head + first] = src[skip:skip + first]
            arr[:k - first] = src[skip + first:n]
        self.total += n
        self._ring.n = self.n

    def __getitem__(self, name: str) -> np.ndarray:
        arr = self._ring.buffers[name]
        if self.total <= self.capacity:
            return arr[: self.total]
        head = self.total % self.capacity
        return np.concatenate([arr[head:], arr[:head]])

    def columns(self, start: int = 0, stop: int | None = None, step: int = 1) -> dict[str, np.ndarray]:
        """Held rows start:stop:step of every column, in time order."""
        return {c.name: self[c.name][start:stop:step] for c in COLUMNS}

    def __len__(self) -> int:
        return self.n


class History:
    """A whole run at a coarsening rate, in bounded memory (for plots of the run).

    Every `stride`-th sample is kept; when `capacity` rows are full, every other row is dropped
    and the stride doubles. A run of any length keeps between capacity/2 and capacity rows,
    evenly spaced in time, starting at its first sample.
    """

    def __init__(self, capacity: int = 1 << 15) -> None:
        if capacity < 2 or capacity % 2:
            raise ValueError(f"history capacity must be an even number >= 2, got {capacity}")
        self._rows = Trace(capacity)
        self.capacity = capacity
        self.stride = 1
        self.total = 0

    @property
    def n(self) -> int:
        return self._rows.n

    def update(self, chunk: Mapping[str, np.ndarray], start: int) -> None:
        """A listener of the run loop (sim.loop.ChunkLoop): every row of `chunk`, the run's rows start..."""
        self.append(chunk, len(chunk["t"]))

    def append(self, chunk: Mapping[str, np.ndarray], n: int) -> None:
        """Offer rows 0:n of `chunk` (the run's samples total .. total+n-1)."""
        start = self.total
        while True:
            first = (-start) % self.stride
            picks = np.arange(first, n, self.stride)
            room = self.capacity - self._rows.n
            take = picks[:room]
            if len(take):
                buf, m = self._rows.buffers, self._rows.n
                for name, arr in buf.items():
                    arr[m:m + len(take)] = chunk[name][take]
                self._rows.n += len(take)
            if len(take) == len(picks):
                break
            # full: keep every other row, double the stride, then place the rest of the chunk
            buf, m = self._rows.buffers, self._rows.n
            for arr in buf.values():
                kept = arr[0:m:2].copy()
                arr[: len(kept)] = kept
            self._rows.n = (m + 1) // 2
            self.stride *= 2
            done = int(take[-1]) + 1 if len(take) else 0
            chunk = {k: v[done:] for k, v in chunk.items()}
            start, n = start + done, n - done
        self.total = start + n

    def __getitem__(self, name: str) -> np.ndarray:
        return self._rows[name]

    def columns(self, start: int = 0, stop: int | None = None, step: int = 1) -> dict[str, np.ndarray]:
        return self._rows.columns(start, stop, step)

    def __len__(self) -> int:
        return self.n


def validate_chunk(chunk: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The trace columns of `chunk` (shared by the recorders) as float64 arrays of one length.

    Extra keys are ignored; a missing column or a wrong per-sample shape is a ValueError.
    """
    missing = [c.name for c in COLUMNS if c.name not in chunk]
    if missing:
        raise ValueError(f"chunk lacks trace columns: {', '.join(missing)}")
    out: dict[str, np.ndarray] = {}
    n = None
    for c in COLUMNS:
        a = np.asarray(chunk[c.name], dtype=np.float64)
        if a.shape[1:] != c.shape:
            raise ValueError(f"column {c.name}: per-sample shape {a.shape[1:]}, expected {c.shape}")
        if n is None:
            n = a.shape[0]
        elif a.shape[0] != n:
            raise ValueError(f"column {c.name} has {a.shape[0]} rows, column t has {n}")
        out[c.name] = a
    return out
