"""A sampled signal's true peak, between its samples.

A running maximum over samples reads low: the signal's peak lies between two samples. Two
shapes of peak occur in this mechanism, and each has its own estimate from the samples around
the largest one, x[i-2] .. x[i+2] (evenly spaced, in sample steps u; x[i] the largest sample):

- a smooth peak (a sine's crest, a reaction ellipse's end): the parabola through x[i-1], x[i],
  x[i+1] has its vertex at u = (x[i-1] - x[i+1]) / (2 (x[i-1] - 2 x[i] + x[i+1])), |u| <= 1/2,
  of height x[i] - (x[i-1] - x[i+1]) u / 4 (error of order the step^4 for a sine);
- a kink, where the slope jumps (a spring pair engaging at its seat gap, |x| where x changes
  sign): the signal is straight on either side, so the line through the two samples on one
  side meets the line through the two on the other side at the peak. The kink lies between
  x[i] and x[i+1] when x[i-2], x[i-1], x[i] are in line (their second difference is small
  against the one of x[i-1], x[i], x[i+1], x[i+2]), between x[i-1] and x[i] in the mirror case.

Which applies is read from the second differences d(j) = x[j-1] - 2 x[j] + x[j+1]: along a
smooth peak they are nearly equal (the curvature times the step squared); at a kink the jump
in slope sits in the two that straddle it and the other side's is near zero. A side counts as
straight when its second difference is below KINK_RATIO times the mean of the two that
straddle the kink.

Where the kinks' positions are known (the crank angles at which the spring pairs engage,
analytic.spring_engagement_angles), they are used instead of that test: two pairs engaging
within one step of each other put two kinks between two samples, where the lines of the
samples either side meet above the peak. Then the peak is the largest value, at a known kink
within a step of x[i], of a line through two samples with no kink between them and the kink
(refine_max's `kinks`): the signal's own value there, never above it; with no known kink within
a step, the parabola.

The sample x[i] stands where neither applies: a flat top (a neighbour equal to x[i], e.g. a
held torque), the edge of the samples handed over (a neighbour missing: NaN), a kink whose
lines meet outside the interval between the samples, and a jump beside x[i] (a reaction when
the controller's held torque steps: a second difference beside x[i] bent the other way, above
KINK_RATIO times |x[i-1] - 2 x[i] + x[i+1]| at a maximum, where a smooth peak's and a kink's
are all <= 0). Both estimates lie between x[i] and the
largest of the neighbours' differences to it (at most x[i] + (x[i] - x[i-1]) for a kink and
x[i] + |x[i-1] - x[i+1]| / 8 for a parabola), so noise of a constant signal (a balanced
reaction) moves the peak by no more than the noise; a linear signal peaks at an edge, a
constant one is a flat top: both keep their sample.

`Neighbourhood` keeps those five samples around a running extremum while samples arrive in
chunks, so the refinement needs no trace in memory, and gives the same five samples however
the chunks fall (a sweep's row and a single run agree to the bit); for samples that are one
period of a signal (a constant-speed revolution) it wraps the ends round, so an extremum at
either end has its neighbours. metrics.streaming.Extrema uses it.
"""

from __future__ import annotations

import numpy as np

SIDE = 2
"""Samples kept on each side of the largest one."""
WIDTH = 2 * SIDE + 1
KINK_RATIO = 0.25
"""A side is straight when its second difference is below this fraction of the mean of the
two that straddle the kink (a smooth peak: about 1); one beside the extreme bent the other way
by more than this fraction of the middle one marks a jump."""


def _parabola(a1: np.ndarray, c: np.ndarray, b1: np.ndarray) -> np.ndarray:
    """Height of the parabola's vertex through (-1, a1), (0, c), (1, b1); c where it is flat."""
    d = a1 - 2 * c + b1
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(d < 0, 0.5 * (a1 - b1) / d, 0.0)
    return c - 0.25 * (a1 - b1) * u


def _kink_right(a1: np.ndarray, c: np.ndarray, b1: np.ndarray, b2: np.ndarray) -> np.ndarray:
    """Where the line through (-1, a1), (0, c) meets the line through (1, b1), (2, b2), if that
    is in [0, 1]; NaN otherwise."""
    rise, fall = c - a1, b2 - b1
    with np.errstate(divide="ignore", invalid="ignore"):
        u = (b1 - c - fall) / (rise - fall)
        return np.where((rise > fall) & (u >= 0) & (u <= 1), c + rise * u, np.nan)


def _at_known_kinks(w: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The largest value at a known kink u in (-1, 1), u != 0 (positions in sample steps from
    x[i], shape + (K,), NaN for none), from a straight piece's line: for u > 0 the line through
    x[i-1], x[i] when no other kink lies in (-1, u), and the line through x[i+1], x[i+2] when
    none lies in (u, 2); the mirror for u < 0. Each is the signal's value at u when it is
    straight between its kinks; -inf where there is none."""
    a2, a1, c, b1, b2 = (w[..., k, None] for k in range(WIDTH))
    others = u[..., None, :]  # [..., k, j]: kink j seen from kink k
    with np.errstate(invalid="ignore"):
        def clear(lo, hi):  # no kink strictly between lo and hi (per kink of u)
            return ~np.any((others > lo[..., None]) & (others < hi[..., None]), axis=-1)
        one, r, right = np.ones_like(u), np.abs(u), u > 0
        near_line = np.where(right, c + (c - a1) * r, c + (c - b1) * r)
        near_ok = np.where(right, clear(-one, u), clear(u, one))
        far_line = np.where(right, b1 + (b1 - b2) * (1 - r), a1 + (a1 - a2) * (1 - r))
        far_ok = np.where(right, clear(u, 2 * one), clear(-2 * one, u))
        inside = (u > -1) & (u < 1) & (u != 0)
        values = np.fmax(np.where(inside & near_ok, near_line, np.nan), np.where(inside & far_ok, far_line, np.nan))
    return np.fmax.reduce(values, axis=-1, initial=-np.inf)


def refine_max(window: np.ndarray, kinks: np.ndarray | None = None) -> np.ndarray:
    """The peak of a signal from the samples around its largest one, window[..., 2] (the last
    axis holds x[i-2] .. x[i+2], NaN where there is none); see the module docstring.

    kinks: where the signal's kinks are known (shape + (K,): positions in sample steps from
    x[i], NaN for none), those are its only kinks: the peak is the largest value at one within
    a step of x[i] (_at_known_kinks; two kinks between two samples too), else the parabola."""
    w = np.asarray(window, dtype=float)
    a2, a1, c, b1, b2 = (w[..., k] for k in range(WIDTH))
    d_left, d_mid, d_right = a2 - 2 * a1 + c, a1 - 2 * c + b1, c - 2 * b1 + b2
    with np.errstate(invalid="ignore"):  # bent the other way beside x[i] (a jump); a NaN (an end) is not
        bent_left, bent_right = (d > KINK_RATIO * np.abs(d_mid) for d in (d_left, d_right))
    smooth = np.where(bent_left | bent_right, c, _parabola(a1, c, b1))
    if kinks is not None:
        u = np.asarray(kinks, dtype=float)
        with np.errstate(invalid="ignore"):
            near = np.any((u > -1) & (u < 1), axis=-1)
        known = np.maximum(c, _at_known_kinks(w, u))
        flat = np.isnan(a1) | np.isnan(b1) | (a1 == c) | (b1 == c)
        return np.where(np.isnan(c), c, np.where(near, known, np.where(flat, c, smooth)))
    with np.errstate(invalid="ignore"):
        right = (np.abs(d_left) < KINK_RATIO * np.abs(d_mid + d_right) / 2) & ~bent_right  # between x[i], x[i+1]
        left = (np.abs(d_right) < KINK_RATIO * np.abs(d_left + d_mid) / 2) & ~bent_left  # between x[i-1], x[i]
        left &= ~right | (np.abs(d_right) < np.abs(d_left))
        right &= ~left
    kink = np.where(right, _kink_right(a1, c, b1, b2), _kink_right(b1, c, a1, a2))
    peak = np.where(right | left, np.where(np.isnan(kink), c, kink), smooth)
    whole = ~(np.isnan(a2) | np.isnan(b2))
    peak = np.where(whole, peak, smooth)  # too few samples for the kink test: the parabola
    flat = np.isnan(a1) | np.isnan(b1) | (a1 == c) | (b1 == c)
    return np.where(flat | np.isnan(c), c, peak)


def refine_min(window: np.ndarray, kinks: np.ndarray | None = None) -> np.ndarray:
    """The trough from the samples around the smallest one (refine_max of -x)."""
    return -refine_max(-np.asarray(window, dtype=float), kinks)


class Neighbourhood:
    """The samples around a running extremum, kept as samples arrive in chunks.

    `window` (shape + (5,)) holds x[i-2] .. x[i+2] around the extremum x[i] chosen so far
    (NaN before the first sample and past the ends of the samples handed over). A chunk may end
    right after the extremum: the samples still missing on its right come from the next
    chunks, and the two samples before a chunk (the end of the one before) stand on its left.
    `around(periodic=True)` wraps the ends instead: the samples are one period of a periodic
    signal, so the last ones stand before the first and the first ones after the last.
    """

    def __init__(self, shape: tuple[int, ...] = ()) -> None:
        self.window = np.full(shape + (WIDTH,), np.nan)
        self.missing = np.zeros(shape, dtype=np.int64)  # samples still to come right of the extremum
        self.start = np.zeros(shape, dtype=np.int64)  # index of the extremum among the samples
        self.seen = 0  # samples handed over
        self.head = np.full(shape + (SIDE,), np.nan)  # the first samples handed over
        self.tail = np.full(shape + (SIDE,), np.nan)  # the last samples handed over

    def add(self, x: np.ndarray, i: np.ndarray, better: np.ndarray) -> None:
        """Add a chunk x (time along the last axis) whose sample i (shape of x without its last
        axis) is the new extremum where `better` is true."""
        n = x.shape[-1]
        for j in range(min(SIDE, n)):  # the samples the previous extremum still waited for
            wait = self.missing > 0
            slot = np.where(wait, WIDTH - self.missing, 0)[..., None]
            filled = np.where(wait[..., None], x[..., j:j + 1], np.take_along_axis(self.window, slot, axis=-1))
            np.put_along_axis(self.window, slot, filled, axis=-1)
            self.missing = self.missing - wait
            if self.seen + j < SIDE:
                self.head[..., self.seen + j] = x[..., j]
        ext = np.concatenate([self.tail, x], axis=-1)  # ext[k + SIDE] is x[k]
        idx = np.asarray(i)[..., None] + np.arange(WIDTH)  # x[i-2] .. x[i+2] in ext
        past = idx >= n + SIDE
        new = np.where(past, np.nan, np.take_along_axis(ext, np.minimum(idx, n + SIDE - 1), axis=-1))
        self.window = np.where(better[..., None], new, self.window)
        self.missing = np.where(better, past.sum(axis=-1), self.missing)
        self.start = np.where(better, self.seen + np.asarray(i), self.start)
        self.tail = ext[..., -SIDE:]
        self.seen += n

    def around(self, periodic: bool = False) -> np.ndarray:
        """x[i-2] .. x[i+2] around the extremum (shape + (5,)); `periodic`: the samples handed
        over are one period (at least 5 samples), the indices taken modulo their count."""
        if not periodic or self.seen < WIDTH:
            return self.window
        w = self.window.copy()
        for k in range(SIDE):  # before the first sample: the last ones
            before = self.start < SIDE - k
            w[..., k] = np.where(before, np.take_along_axis(self.tail, np.minimum(self.start + k, SIDE - 1)[..., None],
                                                            axis=-1)[..., 0], w[..., k])
        for j in range(SIDE):  # after the last sample: the first ones
            after = self.missing > j
            slot = np.where(after, WIDTH - self.missing + j, 0)[..., None]
            np.put_along_axis(w, slot, np.where(after[..., None], self.head[..., j:j + 1],
                                                np.take_along_axis(w, slot, axis=-1)), axis=-1)
        return w
