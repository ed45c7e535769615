"""A duty cycle: the crank speed over one cycle of the machine's work, as holds and ramps.

A duty is a list of points (t [s], w [rad/s]), t rising from 0: between two points of the same
speed the crank holds it, between two different speeds it ramps linearly; two points at one
time are a step of the speed. After the last point the speed stays at its last value. It is given in a file's [duty] table,

    [duty]
    points = [[0, 25.13], [3, 25.13], [3.5, 37.70], [6, 37.70], [6.5, 25.13]]   # (t [s], w [rad/s])

or as a file of the same points (`file = "duty.csv"`, two comma- or space-separated columns t,
w; a header line and lines starting with # are skipped; a relative path is relative to the file
that names it). The speed must stay positive (the crank turns one way; a stop has no
revolutions to weight a bearing's life with).

What a duty gives:
- `speed(t)`, `angle(t)`, `acceleration(t)`: the crank's motion, phi(t) the exact integral of
  w(t) from phi = 0 (a closed loop's reference);
- `mean_square_speed()`: E_t[w^2], time-weighted, exact for linear ramps: a ramp a -> b over T
  contributes T (a^2 + a b + b^2) / 3. The RMS-optimal spring stiffness of a duty is
  k = m3 E_t[w^2] (studies.spring_design.rms_optimal_stiffness; docs/studies/drive-sizing.md);
- `revolutions()`: the crank's revolutions over the duty, int w dt / 2 pi;
- `operating_points(edges)`: the duty as constant speeds with their times [s], for quasi-static
  figures (each evaluated by a constant-speed run and weighted by its time, or by its revolutions
  for a bearing's life): a hold is one point; a ramp is cut into pieces at `edges` (speeds where
  a figure is not smooth, and pieces halved until the 3-point rule is converged: `pieces`), each
  piece three points at its 3-point Gauss-Legendre nodes, exact for any figure polynomial of
  degree <= 5 in the piece's time (the residual torque's mean square (k - m3 w^2)^2 is of degree
  4); then the duty's extremes, every speed of its points that no hold runs (a ramp's ends, a
  step's two speeds), as points of zero time: they count for the peaks and the top speed and
  weigh nothing in the means. The quasi-static points leave out the ramps' acceleration torque
  Delta(phi) phi''; a closed-loop run of the duty has it;
- `steps()`: the points where the speed steps (two points at one time).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np


from ..controllers.reference import SpeedProfile
from ..model.params import DESIGN_SPEED_RANGE_RAD_S, finite
from . import limits
from .tables import ScenarioError, check_keys, fail

DUTY_KEYS = ("points", "file")
POINTS_MAX = limits.SWEEP_VALUES_MAX
"""Most points a duty may have."""
FILE_MAX_BYTES = 10 * 2**20
"""Largest duty file read [bytes]."""

_GAUSS_NODES = (0.5 - math.sqrt(15) / 10, 0.5, 0.5 + math.sqrt(15) / 10)
"""3-point Gauss-Legendre nodes on [0, 1] and their weights (5/18, 8/18, 5/18)."""
_GAUSS_WEIGHTS = (5 / 18, 8 / 18, 5 / 18)
PIECE_TOL = 3e-6
"""`pieces`: a piece is halved while its 3-point rule and its halves' differ by more than this
times the ramp's width and the figure's scale [-]."""
PIECE_HALVINGS = 8
"""`pieces`: most halvings of one piece [-]."""


@dataclass(frozen=True)
class OperatingPoint:
    """A constant crank speed [rad/s] held for `seconds` [s] of the duty (0: one of the duty's
    extremes, which counts for the peaks and weighs nothing in the means)."""

    speed: float
    seconds: float

    @property
    def revolutions(self) -> float:
        """Crank revolutions at this point [-]."""
        return self.speed * self.seconds / (2 * math.pi)


@dataclass(frozen=True)
class Duty:
    """A duty cycle: crank speeds [rad/s] at times [s] (see the module docstring); build with
    `points` (checked) or `from_table`."""

    times: tuple[float, ...]
    speeds: tuple[float, ...]

    @property
    def duration(self) -> float:
        """Length of one cycle [s]: the last point's time."""
        return self.times[-1]

    @property
    def speed_range(self) -> tuple[float, float]:
        """(w_min, w_max) [rad/s] over the duty."""
        return min(self.speeds), max(self.speeds)

    @functools.cached_property
    def profile(self) -> SpeedProfile:
        """The duty's motion (controllers.reference.SpeedProfile: a closed loop's reference)."""
        return SpeedProfile(self.times, self.speeds)

    def speed(self, t: Any) -> Any:
        """Crank speed w(t) [rad/s] (the first speed before 0, the last after the end; at a step,
        the speed after it)."""
        return self.profile.speed(t)

    def acceleration(self, t: Any) -> Any:
        """Crank acceleration w'(t) [rad/s^2]: a ramp's slope, 0 on holds, at steps and outside
        the duty (at a corner, the slope of the segment that starts there)."""
        return self.profile.acceleration(t)

    def angle(self, t: Any) -> Any:
        """Crank angle phi(t) [rad] from phi(0) = 0: the exact integral of w(t)."""
        return self.profile.angle(t)

    def mean_square_speed(self) -> float:
        """E_t[w^2] [rad^2/s^2] over the cycle, time-weighted (exact: linear ramps)."""
        total = 0.0
        for (t0, a), (t1, b) in zip(self._pairs(), self._pairs()[1:]):
            total += (t1 - t0) * (a * a + a * b + b * b) / 3
        return total / self.duration

    def revolutions(self) -> float:
        """Crank revolutions over one cycle [-]."""
        return float(self.angle(self.duration)) / (2 * math.pi)

    def steps(self) -> tuple[int, ...]:
        """The indices i of the points where the speed steps: points i and i + 1 at one time."""
        return tuple(i for i in range(len(self.times) - 1) if self.times[i] == self.times[i + 1])

    def operating_points(self, edges: Callable[[float, float], Sequence[float]] | None = None,
                         ) -> tuple[OperatingPoint, ...]:
        """The duty as constant speeds and their times (the module docstring): holds as one point
        each; a ramp between speeds lo < hi [rad/s] cut at edges(lo, hi) (rising speeds from lo to
        hi; default the ramp whole), each piece as three Gauss-Legendre points weighted by its share
        of the ramp's time; then the extremes no hold runs as zero-time points."""
        out: list[OperatingPoint] = []
        for (t0, a), (t1, b) in zip(self._pairs(), self._pairs()[1:]):
            T = t1 - t0
            if T == 0.0:  # a step
                continue
            if a == b:
                out.append(OperatingPoint(a, T))
                continue
            lo, hi = min(a, b), max(a, b)
            cuts = list(edges(lo, hi)) if edges is not None else [lo, hi]
            for u, v in zip(cuts, cuts[1:]):
                out.extend(OperatingPoint(u + (v - u) * x, T * (v - u) / (hi - lo) * wt)
                           for x, wt in zip(_GAUSS_NODES, _GAUSS_WEIGHTS))
        held = {op.speed for op in out if op.seconds > 0.0 and op.speed in self.speeds}
        return tuple(out) + tuple(OperatingPoint(w, 0.0) for w in sorted(set(self.speeds) - held))

    def _pairs(self) -> list[tuple[float, float]]:
        return list(zip(self.times, self.speeds))


def gauss(f: Callable[[float], np.ndarray], u: float, v: float) -> np.ndarray:
    """int_u^v f(w) dw by the 3-point Gauss-Legendre rule (f a vector of figures)."""
    return (v - u) * np.sum([wt * f(u + (v - u) * x) for x, wt in zip(_GAUSS_NODES, _GAUSS_WEIGHTS)], axis=0)


def pieces(lo: float, hi: float, breaks: Sequence[float], f: Callable[[float], np.ndarray],
           tol: float = PIECE_TOL) -> list[float]:
    """Edges [rad/s], rising from lo to hi, of the pieces a ramp's figures are integrated on: the
    ramp cut at `breaks` (speeds where a figure of f is not smooth: a kink, an onset), each piece
    halved while, for some figure of f(w) (a vector), its 3-point rule and its two halves' differ
    by more than tol (hi - lo) times the figure's scale (the largest of its |value| at the ramp's
    ends and its mean |value| over each piece cut at `breaks`), at most PIECE_HALVINGS times."""
    cuts = [lo, *sorted(w for w in breaks if lo < w < hi), hi]
    first = [gauss(f, u, v) for u, v in zip(cuts, cuts[1:])]
    scale = np.maximum.reduce([np.abs(f(lo)), np.abs(f(hi)), *(np.abs(g) / (v - u) for g, u, v in
                                                                zip(first, cuts, cuts[1:]))])
    scale = np.where(scale > 0.0, scale, 1.0)

    def halve(u: float, v: float, whole: np.ndarray, depth: int) -> list[float]:
        m = (u + v) / 2
        left, right = gauss(f, u, m), gauss(f, m, v)
        if depth >= PIECE_HALVINGS or np.all(np.abs(left + right - whole) <= tol * (hi - lo) * scale):
            return [u]
        return halve(u, m, left, depth + 1) + halve(m, v, right, depth + 1)

    out = [e for (u, v), g in zip(zip(cuts, cuts[1:]), first) for e in halve(u, v, g, 0)]
    return out + [hi]


def points(values: Any, source: str = "duty") -> Duty:
    """A Duty from (t [s], w [rad/s]) pairs; ScenarioError naming `source` and the point."""
    if isinstance(values, (str, bytes)) or not hasattr(values, "__len__"):
        raise fail(source, "duty", f"points = {values!r} is not allowed: must be a list of [t, w] pairs")
    if not 2 <= len(values) <= POINTS_MAX:
        raise fail(source, "duty", f"points: {len(values)} point(s) are not allowed: must be 2 to {POINTS_MAX} "
                                   "[t, w] pairs (t [s] from 0, w [rad/s])")
    lo, hi = DESIGN_SPEED_RANGE_RAD_S
    times: list[float] = []
    speeds: list[float] = []
    for i, pt in enumerate(values):
        where = f"points[{i}] = {pt!r}"
        if isinstance(pt, (str, bytes)) or not hasattr(pt, "__len__") or len(pt) != 2 or not all(finite(v) for v in pt):
            raise fail(source, "duty", f"{where} is not allowed: must be a pair of finite numbers [t, w] (t [s], w [rad/s])")
        t, w = float(pt[0]), float(pt[1])
        if i == 0 and t != 0.0:
            raise fail(source, "duty", f"{where} is not allowed: the first point's time must be 0 s")
        if i > 0 and (t < times[-1] or (t == times[-1] and (i == 1 or times[-2] == t))):
            raise fail(source, "duty", f"{where} is not allowed: times must increase from a positive first "
                                       f"hold or ramp (the point before is at t = {times[-1]:g} s; two points "
                                       "at one time are a step, three are not allowed)")
        if not lo <= w <= hi:
            raise fail(source, "duty", f"{where} is not allowed: the speed must be within [{lo:g}, {hi:g}] rad/s "
                                       "(the crank turns one way)")
        if t > limits.DURATION_MAX_S:
            raise fail(source, "duty", f"{where} is not allowed: a duty lasts at most {limits.DURATION_MAX_S:g} s")
        times.append(t)
        speeds.append(w)
    return Duty(tuple(times), tuple(speeds))


def from_table(table: Mapping[str, Any], source: str, folder: Path | None = None) -> Duty:
    """The duty of a file's [duty] table: `points` or `file` (relative to `folder`, the folder
    of the file that names it); ScenarioError naming `source`, the table and the field."""
    if not isinstance(table, Mapping):
        raise ScenarioError(f"{source}: [duty] must be a table, got {table!r}")
    check_keys(dict(table), DUTY_KEYS, source, "duty")
    if ("points" in table) == ("file" in table):
        raise fail(source, "duty", "give either points = [[t, w], ...] or file = \"PATH\" (a CSV of t [s], w [rad/s]), "
                                   "not both or neither")
    if "points" in table:
        return points(table["points"], source)
    name = table["file"]
    if not isinstance(name, str) or not name:
        raise fail(source, "duty", f"file = {name!r} is not allowed: must be the path of a CSV file of t [s], w [rad/s]")
    path = Path(name) if folder is None or Path(name).is_absolute() else folder / name
    return read_file(path, f"{source}: [duty] file = {name!r}")


def of_scenario(raw: Mapping[str, Any], source: str, kind: str) -> Duty | None:
    """The duty of a scenario's [duty] table (a file named in it is beside the scenario file
    `source`), None without one; a closed loop's reference. ScenarioError in a constant-speed one."""
    if "duty" not in raw:
        return None
    if kind != "closed-loop":
        raise fail(source, "duty", "is not allowed in a constant-speed scenario (it runs one speed, the design_speed): "
                                   "a closed loop follows a duty, and `scotch-yoke size-motor --duty FILE` runs one "
                                   "at constant speeds")
    return from_table(raw["duty"], source, Path(source).parent if Path(source).is_file() else None)


def read_file(path: Path, source: str | None = None) -> Duty:
    """A duty from a file of t [s], w [rad/s] lines (see the module docstring); ScenarioError
    naming the file and the line."""
    where = source or str(path)
    try:
        if path.stat().st_size > FILE_MAX_BYTES:
            raise ScenarioError(f"{where}: larger than {FILE_MAX_BYTES // 2**20} MiB: not a duty file")
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{where}: no such duty file ({path})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{where}: cannot be read: {exc}") from None
    pairs: list[list[float]] = []
    for n, line in enumerate(text.splitlines(), start=1):
        cells = line.replace(",", " ").split()
        if not cells or cells[0].startswith("#"):
            continue
        try:
            pairs.append([float(c) for c in cells])
        except ValueError:
            if not pairs:  # a header line
                continue
            raise ScenarioError(f"{where}: line {n}: {line.strip()!r} is not two numbers t [s], w [rad/s]") from None
        if len(cells) != 2:
            raise ScenarioError(f"{where}: line {n}: {line.strip()!r} has {len(cells)} columns: must be two, "
                                "t [s] and w [rad/s]")
    return points(pairs, where)


def two_speed(w1: float, seconds1: float, w2: float, seconds2: float, ramp_s: float = 0.0) -> Duty:
    """A duty of two holds, w1 [rad/s] for seconds1 [s], then w2 for seconds2, joined by a ramp of
    ramp_s [s] (0: a step of the speed)."""
    return points([[0.0, w1], [seconds1, w1], [seconds1 + ramp_s, w2], [seconds1 + ramp_s + seconds2, w2]])
