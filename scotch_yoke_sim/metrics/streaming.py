"""Figures computed as a run goes: running extrema, window moments and band crossings.

A run hands its samples over in chunks (a few thousand rows of a few columns at a time); the
accumulators here keep a handful of numbers each, so a figure costs the same memory whatever
the run's duration. Every accumulator takes the chunk's times `t` [s] and values along the last
axis, so the same code serves one run (shape (n,)) and a batch of variants (shape (N, n)).

Windows are fixed before the run starts: by time (`t_from <= t < t_to`) or by sample index
(the last `n` samples of a run whose length is known), so a figure computed chunk by chunk
equals the figure computed from the whole trace, to round-off.
"""

from __future__ import annotations

import math

import numpy as np

from .peaks import Neighbourhood, refine_max, refine_min


class Moments:
    """Count, mean and sum of squared deviations of the samples seen (Chan's pairwise update:
    no cancellation when the mean is large against the spread)."""

    def __init__(self, shape: tuple[int, ...] = ()) -> None:
        self.count = 0
        self.mean = np.zeros(shape)
        self.m2 = np.zeros(shape)
        self.sumsq = np.zeros(shape)

    def add(self, x: np.ndarray) -> None:
        """Add samples x (time along the last axis)."""
        n = x.shape[-1]
        if n == 0:
            return
        mean_b = x.mean(axis=-1)
        m2_b = ((x - mean_b[..., None]) ** 2).sum(axis=-1)
        total = self.count + n
        delta = mean_b - self.mean
        self.mean = self.mean + delta * (n / total)
        self.m2 = self.m2 + m2_b + delta**2 * (self.count * n / total)
        self.sumsq = self.sumsq + (x * x).sum(axis=-1)
        self.count = total

    def std(self) -> np.ndarray:
        """Standard deviation about the mean (the RMS ripple), NaN before any sample."""
        return np.sqrt(self.m2 / self.count) if self.count else np.full_like(self.mean, math.nan)

    def rms(self) -> np.ndarray:
        """Root mean square about zero, NaN before any sample."""
        return np.sqrt(self.sumsq / self.count) if self.count else np.full_like(self.mean, math.nan)

    def average(self) -> np.ndarray:
        """Mean, NaN before any sample."""
        return self.mean if self.count else np.full_like(self.mean, math.nan)


class Extrema:
    """Running minimum and maximum, the time [s] of the maximum and a companion value at each.

    `value` gives the extreme samples; `peak` the extremes refined between the samples
    (metrics.peaks: the parabola through a smooth peak, the lines' meeting point at a kink), for
    a continuous signal handed over as consecutive, evenly spaced samples. Only the samples
    around each extreme are kept (metrics.peaks.Neighbourhood), whatever the run's length.
    """

    def __init__(self, shape: tuple[int, ...] = ()) -> None:
        self.min = np.full(shape, math.inf)
        self.max = np.full(shape, -math.inf)
        self.t_max = np.full(shape, math.nan)
        self.at_max = np.full(shape, math.nan)  # `also` at the maximum
        self.at_min = np.full(shape, math.nan)  # `also` at the minimum
        self.count = 0
        self.around_min, self.around_max = Neighbourhood(shape), Neighbourhood(shape)

    def add(self, t: np.ndarray, x: np.ndarray, also: np.ndarray | None = None) -> None:
        """Add samples x at times t (time along the last axis; t is 1-D); `also` (shaped like
        x) is remembered at the maximum and at the minimum."""
        if x.shape[-1] == 0:
            return
        self.count += x.shape[-1]
        i = np.argmax(x, axis=-1)
        pick = lambda a, k: np.take_along_axis(a, np.asarray(k)[..., None], axis=-1)[..., 0]  # noqa: E731
        top = pick(x, i)
        better = (top > self.max) | np.isnan(top)  # first occurrence wins; NaN propagates, as np.max
        self.t_max = np.where(better, t[i], self.t_max)
        if also is not None:
            self.at_max = np.where(better, pick(also, i), self.at_max)
        self.max = np.where(better, top, self.max)
        self.around_max.add(x, i, better)
        j = np.argmin(x, axis=-1)
        bottom = pick(x, j)
        lower = (bottom < self.min) | (np.isnan(bottom) & ~np.isnan(self.min))
        if also is not None:
            self.at_min = np.where(lower, pick(also, j), self.at_min)
        self.min = np.minimum(self.min, bottom)
        self.around_min.add(x, j, lower)

    def value(self, which: str) -> np.ndarray:
        """"min" or "max" sample; NaN before any sample (the trace-wide reduction would raise)."""
        v = self.min if which == "min" else self.max
        return v if self.count else np.full_like(v, math.nan)

    def peak(self, which: str, periodic: bool = False, kinks: np.ndarray | None = None) -> np.ndarray:
        """"min" or "max" refined between the samples (metrics.peaks.refine_min, refine_max);
        NaN before any sample, NaN where a NaN sample came. `periodic`: the samples are one
        period of the signal, so an extreme at either end has its neighbours across the other
        (Neighbourhood.around); otherwise it has none there, and one within two samples of an
        end is the parabola's, or its sample. `kinks`: the signal's known kinks, in sample steps
        from the extreme sample (refine_max)."""
        if not self.count:
            return np.full_like(self.max, math.nan)
        if which == "min":
            return refine_min(self.around_min.around(periodic), kinks)
        return refine_max(self.around_max.around(periodic), kinks)


class BandExit:
    """The last time a signal was outside a band, for settling times.

    A sample is outside when |e| > band |ref|. `settle(t_event)` is the time after t_event from
    which every later sample is inside: 0 if none was outside, inf if the last one is outside,
    NaN if no sample came at or after t_event (controllers.metrics.settling_time, streamed).
    """

    def __init__(self, band: float, shape: tuple[int, ...] = ()) -> None:
        self.band = band
        self.any_outside = np.zeros(shape, dtype=bool)
        self.back_at = np.full(shape, math.nan)  # time of the first sample after the last outside one
        self.last_outside = np.zeros(shape, dtype=bool)  # the latest sample seen was outside
        self.count = 0

    def add(self, t: np.ndarray, e: np.ndarray, ref: np.ndarray) -> None:
        """Add errors e [unit of ref] with references ref at times t (only samples that count)."""
        n = e.shape[-1]
        if n == 0:
            return
        self.count += n
        out = np.abs(e) > self.band * np.abs(ref)
        has = out.any(axis=-1)
        last = n - 1 - np.argmax(out[..., ::-1], axis=-1)  # index of the last outside sample
        # a previous chunk ended outside and this one starts inside: the return is this chunk's first sample
        self.back_at = np.where(self.last_outside & ~out[..., 0], t[0], self.back_at)
        nxt = np.minimum(last + 1, n - 1)
        self.back_at = np.where(has & (last < n - 1), t[nxt], self.back_at)
        self.last_outside = np.where(has, last == n - 1, self.last_outside & out[..., -1])
        self.any_outside |= has

    def settle(self, t_event: float) -> np.ndarray:
        """Settling time [s] after t_event (see the class docstring)."""
        if self.count == 0:
            return np.full(self.any_outside.shape, math.nan)
        s = np.where(self.last_outside, math.inf, self.back_at - t_event)
        return np.where(self.any_outside, s, 0.0)


class Crossings:
    """Sign changes of a signal (zero crossings) among the samples seen."""

    def __init__(self, shape: tuple[int, ...] = ()) -> None:
        self.count = np.zeros(shape, dtype=np.int64)
        self._last = np.zeros(shape)  # sign of the last non-zero sample (0: none yet)

    def add(self, x: np.ndarray) -> None:
        """Add samples x (time along the last axis); a zero sample keeps the sign before it."""
        s = np.sign(x)
        nz = s != 0
        # carry the last non-zero sign forward over zeros, starting from the previous chunk's
        prev = np.concatenate([self._last[..., None], s], axis=-1)
        idx = np.where(np.concatenate([self._last[..., None] != 0, nz], axis=-1),
                       np.arange(prev.shape[-1]), 0)
        idx = np.maximum.accumulate(idx, axis=-1)
        carried = np.take_along_axis(prev, idx, axis=-1)
        flips = (carried[..., 1:] * carried[..., :-1]) < 0
        self.count = self.count + flips.sum(axis=-1)
        self._last = carried[..., -1]
