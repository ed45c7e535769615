"""The true extremes of a closed form over one crank revolution, for the figures' closed forms.

A closed form f(phi) of the crank angle phi [rad] (analytic's torques, reactions, moments) is
searched over a whole revolution, not at a run's stepped angles, so that a figure refined
between its samples (metrics.peaks) is compared with the closed form's own peak. The search:

1. f on an even grid of `points` angles over [0, 2 pi), plus the angles where f has a kink
   (analytic.spring_engagement_angles: a spring pair touching its seat): a maximum there is
   then a grid point, exactly;
2. every local maximum of the grid (up to `candidates` of them, the highest first: two crests
   of nearly equal height are both followed) is zoomed into: f on `zoom` (odd) even angles
   across the bracket between its grid neighbours, the best of them with its two neighbours
   the next bracket, `levels` times; the largest value seen (the grid's included) is the max.

Each level narrows the bracket by (zoom - 1) / 2, so the defaults (512 points, 4 candidates, 6
levels of 17) leave 2 pi / 512 / 8^6 = 4.7e-8 rad: a smooth peak's error (its curvature times
the square of that, over 2) is below round-off, a kink's off the grid (a reaction magnitude
through zero, at a minimum) within its slope times 4.7e-8 rad. The search only evaluates f, so
it never reads above f's true maximum. Several closed forms evaluated together (f giving
shape + (M,)) are searched together, each at its own angles, in one call of f per level (the
constant-speed figures' five: 7 calls, a few ms).
"""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

import numpy as np

ClosedForm = Callable[[np.ndarray], np.ndarray]
"""f(phi [rad], any shape) -> values of the same shape, or of that shape + (M,) for M closed
forms evaluated together (revolution_extremes then gives each one's)."""


def revolution_extremes(f: ClosedForm, kinks: Sequence[float] = (), points: int = 512, levels: int = 6,
                        zoom: int = 17, candidates: int = 4) -> tuple[Any, Any]:
    """(min, max) of f over a crank revolution, phi in [0, 2 pi) (see the module docstring):
    two floats, or two arrays of shape (M,) when f gives M closed forms together."""
    grid = np.unique(np.concatenate([np.linspace(0.0, 2 * math.pi, points, endpoint=False),
                                     np.mod(np.asarray(kinks, dtype=float), 2 * math.pi)]))
    on_grid = np.asarray(f(grid), dtype=float)
    single = on_grid.ndim == 1

    def both(v: np.ndarray) -> np.ndarray:  # every form and its negative: maxima of both are the extremes
        v = v[..., None] if single else v
        return np.concatenate([v, -v], axis=-1)

    best = _zoomed_max(lambda phi: both(np.asarray(f(phi), dtype=float)), grid, both(on_grid), levels, zoom,
                       candidates)
    m = len(best) // 2
    low, high = -best[m:], best[:m]
    return (float(low[0]), float(high[0])) if single else (low, high)


def _zoomed_max(f: ClosedForm, grid: np.ndarray, values: np.ndarray, levels: int, zoom: int,
                candidates: int) -> np.ndarray:
    """The largest value of each column of f (values: f on the grid, shape (n, J)) found by
    zooming into the grid's highest local maxima of that column."""
    n, columns = values.shape
    before, after = np.roll(values, 1, axis=0), np.roll(values, -1, axis=0)  # the revolution is periodic
    crests = np.empty((columns, candidates), dtype=np.int64)
    for j in range(columns):
        found = np.flatnonzero((values[:, j] > before[:, j]) & (values[:, j] >= after[:, j]))
        if len(found) == 0:  # a constant: no crest, every point as high
            found = np.array([int(np.argmax(values[:, j]))])
        found = found[np.argsort(-values[found, j], kind="stable")][:candidates]
        crests[j] = np.resize(found, candidates)  # fewer crests: followed twice, harmless
    low = np.where(crests > 0, grid[(crests - 1) % n], grid[-1] - 2 * math.pi)
    high = np.where(crests < n - 1, grid[(crests + 1) % n], grid[0] + 2 * math.pi)
    best = values.max(axis=0)
    own = np.arange(columns)
    for _ in range(levels):
        angles = np.linspace(low, high, zoom, axis=-1)  # (J, candidates, zoom)
        v = np.asarray(f(angles), dtype=float)[own, :, :, own]  # column j of f at column j's angles
        top = np.argmax(v, axis=-1)
        best = np.maximum(best, v.max(axis=(1, 2)))  # never below what a level found (a kink on the grid stays)
        j = np.clip(top, 1, zoom - 2)[..., None]  # the next bracket: the best's neighbours, symmetric about it
        low = np.take_along_axis(angles, j - 1, axis=-1)[..., 0]
        high = np.take_along_axis(angles, j + 1, axis=-1)[..., 0]
    return best


__all__ = ["ClosedForm", "revolution_extremes"]
