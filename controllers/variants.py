"""Per-variant settings of a controller bank: broadcasting, per-variant choices, noise
streams, and the two number representations the one implementation runs on.

A setting is either one value for every variant or a sequence (list, tuple, 1-d array) of N
values, one per variant.  Error messages name the setting as ``name=value`` for a shared value
and ``name[k]=value`` for variant k.

Representations: ``ARRAYS`` holds N variants as (N,) arrays and the observer state as (N, 3);
``FLOATS`` holds one variant as Python floats.  The controller's equations
are written once and run on either; FLOATS is the single controller (numpy costs about 1 us
per operation on a short array, so the scalar API would be twice as slow on (1,) arrays).
Every operation is the same IEEE double operation in both, so the results are identical.
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from .errors import ControllerConfigError

__all__ = ["is_sequence", "count_variants", "per_variant", "Choice", "NoiseStreams", "ARRAYS", "FLOATS"]


def is_sequence(value: Any) -> bool:
    """True for a per-variant setting: a list, a tuple or an array of one dimension."""
    return isinstance(value, (list, tuple)) or (isinstance(value, np.ndarray) and value.ndim == 1)


def count_variants(n: int | None, settings: dict[str, Any]) -> int:
    """N: ``n`` if given, else the common length of the per-variant settings (1 if none)."""
    lengths = {name: len(v) for name, v in settings.items() if is_sequence(v)}
    if n is None:
        n = max(lengths.values(), default=1)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ControllerConfigError(f"n={n!r}: must be an integer >= 1 (the number of variants)")
    for name, length in lengths.items():
        if length != n:
            raise ControllerConfigError(
                f"{name}: {length} values given; must be one value or one per variant (n = {n})")
    return int(n)


def per_variant(name: str, value: Any, n: int, check: Callable[[str, Any], Any]) -> list:
    """The n checked values of a setting: check(label, value) -> value, label as in messages."""
    if is_sequence(value):
        return [check(f"{name}[{k}]", v) for k, v in enumerate(value)]
    return [check(name, value)] * n


class Choice:
    """A per-variant choice: ``choice(a, b)`` is a where the mask is set, else b.

    mask (N,) bool; when it is all True or all False no np.where is done (a or b is returned
    as it is: the bank's usual case of one mode for every variant, and N = 1).
    """

    __slots__ = ("mask", "all", "any")

    def __init__(self, mask: Any) -> None:
        self.mask = np.asarray(mask, dtype=bool)
        self.all = bool(self.mask.all())
        self.any = bool(self.mask.any())

    def __call__(self, a: Any, b: Any) -> Any:
        if self.all:
            return a
        if not self.any:
            return b
        return np.where(self.mask, a, b)


class NoiseStreams:
    """Standard normal draws, one stream per variant: variant k draws from
    ``numpy.random.default_rng(seeds[k])`` in the order a single controller with that seed
    would (one draw per measurement), so a bank row reproduces the single run.

    Drawn in blocks of ``block`` per variant (the same numbers as one at a time); variants
    whose mask is False draw nothing and read 0 (their seeds are still checked by numpy).
    """

    def __init__(self, seeds: list, mask: np.ndarray, block: int = 256) -> None:
        gens = [np.random.default_rng(s) for s in seeds]
        self._rows = np.flatnonzero(mask)
        self._gens = [gens[k] for k in self._rows]
        self._buf = np.zeros((len(mask), block))  # row k: the next draws of variant k
        self._j = block

    def next(self) -> np.ndarray:
        """The next draw of every variant, (N,) [-]."""
        if self._j == self._buf.shape[1]:
            for k, gen in zip(self._rows, self._gens):
                gen.standard_normal(out=self._buf[k])
            self._j = 0
        z = self._buf[:, self._j]
        self._j += 1
        return z


class Arrays:
    """N variants: (N,) arrays."""

    scalar = False

    @staticmethod
    def take(v: np.ndarray) -> np.ndarray:
        """A per-variant constant or draw (N, ...) as stored."""
        return v

    @staticmethod
    def angles(phi: Any, n: int) -> np.ndarray:
        """The measured angles as a fresh (N,) float array."""
        y = np.array(phi, dtype=float)
        if y.shape != (n,):
            raise ValueError(f"phi: shape {y.shape}, expected ({n},) (one angle per variant)")
        return y

    @staticmethod
    def clip(x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        return np.minimum(np.maximum(x, lo), hi)

    floor = staticmethod(np.floor)

    @staticmethod
    def positive_finite(x: Any) -> bool:
        return bool(np.all((np.asarray(x) > 0.0) & (np.asarray(x) < math.inf)))

    @staticmethod
    def estimates(names: tuple[str, ...], values: tuple, n: int) -> dict[str, Any]:
        """names[0] ("t") as it is, the others as (N,) arrays (read-only views of shared values)."""
        return {names[0]: values[0],  # (an (N,) array as it is: broadcast_to costs 6 us a call, 7 a tick)
                **{k: v if getattr(v, "shape", None) == (n,) else np.broadcast_to(v, (n,))
                   for k, v in zip(names[1:], values[1:])}}


class Floats:
    """One variant (N = 1): Python floats."""

    scalar = True

    @staticmethod
    def take(v: np.ndarray) -> Any:
        """Variant 0 of a per-variant constant or draw (N,): a float."""
        return v.item()

    @staticmethod
    def angles(phi: Any, n: int) -> float:
        return float(phi)

    @staticmethod
    def clip(x: float, lo: float, hi: float) -> float:
        return min(max(x, lo), hi)

    floor = staticmethod(math.floor)

    @staticmethod
    def positive_finite(x: float) -> bool:
        return math.isfinite(x) and x > 0.0

    @staticmethod
    def estimates(names: tuple[str, ...], values: tuple, n: int) -> dict[str, float]:
        return dict(zip(names, map(float, values)))


ARRAYS, FLOATS = Arrays(), Floats()
