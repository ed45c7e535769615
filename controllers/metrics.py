"""Speed-loop figures from sampled arrays t [s], dphi [rad/s], dphi_ref [rad/s] (pure numpy).

Speed error e = dphi - dphi_ref [rad/s].  Bands are relative to |dphi_ref| sample by sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

__all__ = ["SpeedLoopMetrics", "speed_dip", "settling_time", "steady_state_error",
           "rms_ripple", "speed_loop_metrics"]


def _arrays(t, dphi, dphi_ref) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    dphi = np.asarray(dphi, dtype=float)
    ref = np.broadcast_to(np.asarray(dphi_ref, dtype=float), t.shape)
    if t.ndim != 1 or dphi.shape != t.shape or t.size == 0:
        raise ValueError("t and dphi must be 1-D arrays of one length "
                         f"(got {t.shape}, {dphi.shape})")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    return t, dphi, ref


def speed_dip(t, dphi, dphi_ref, t_disturbance: float) -> tuple[float, float, float]:
    """Peak dip after t_disturbance: (max(dphi_ref - dphi) [rad/s], that / |dphi_ref| [-],
    time of the peak after t_disturbance [s]); NaNs if no sample at or after t_disturbance."""
    t, dphi, ref = _arrays(t, dphi, dphi_ref)
    m = t >= t_disturbance
    if not m.any():
        return math.nan, math.nan, math.nan
    dip = ref[m] - dphi[m]
    i = int(np.argmax(dip))
    r = abs(ref[m][i])
    return float(dip[i]), float(dip[i] / r) if r > 0 else math.nan, float(t[m][i] - t_disturbance)


def settling_time(t, dphi, dphi_ref, t_disturbance: float, band: float = 0.01) -> float:
    """Time [s] after t_disturbance from which |dphi - dphi_ref| <= band |dphi_ref| holds
    at every later sample: 0 if it never leaves the band, inf if the last sample is outside,
    NaN if there is no sample at or after t_disturbance."""
    t, dphi, ref = _arrays(t, dphi, dphi_ref)
    m = t >= t_disturbance
    if not m.any():
        return math.nan
    tm = t[m]
    out = np.abs(dphi[m] - ref[m]) > band * np.abs(ref[m])
    if not out.any():
        return 0.0
    last = int(np.flatnonzero(out)[-1])
    if last == tm.size - 1:
        return math.inf
    return float(tm[last + 1] - t_disturbance)


def _window(t: np.ndarray, t_start: Optional[float], t_stop: Optional[float]) -> np.ndarray:
    lo = -math.inf if t_start is None else t_start
    hi = math.inf if t_stop is None else t_stop
    m = (t >= lo) & (t <= hi)
    if not m.any():
        raise ValueError(f"no samples in the window [{t_start}, {t_stop}] s")
    return m


def steady_state_error(t, dphi, dphi_ref, window: float = 1.0) -> float:
    """Mean speed error [rad/s] over the last ``window`` seconds of the record."""
    t, dphi, ref = _arrays(t, dphi, dphi_ref)
    m = _window(t, t[-1] - window, None)
    return float(np.mean(dphi[m] - ref[m]))


def rms_ripple(t, dphi, dphi_ref, t_start: Optional[float] = None,
               t_stop: Optional[float] = None) -> float:
    """RMS [rad/s] of the speed error about its mean over [t_start, t_stop] (the ripple)."""
    t, dphi, ref = _arrays(t, dphi, dphi_ref)
    e = (dphi - ref)[_window(t, t_start, t_stop)]
    return float(np.sqrt(np.mean((e - e.mean()) ** 2)))


@dataclass(frozen=True)
class SpeedLoopMetrics:
    """dip [rad/s], dip_rel [-], t_dip, settle_1pct, settle_01pct [s after the disturbance],
    steady_state_error [rad/s, mean over the last second], ripple_rms [rad/s, last second]."""

    dip: float
    dip_rel: float
    t_dip: float
    settle_1pct: float
    settle_01pct: float
    steady_state_error: float
    ripple_rms: float


def speed_loop_metrics(t, dphi, dphi_ref, t_disturbance: float,
                       window: float = 1.0) -> SpeedLoopMetrics:
    """All figures; steady state and ripple over the last ``window`` seconds."""
    t, dphi, ref = _arrays(t, dphi, dphi_ref)
    dip, rel, t_dip = speed_dip(t, dphi, ref, t_disturbance)
    return SpeedLoopMetrics(
        dip=dip, dip_rel=rel, t_dip=t_dip,
        settle_1pct=settling_time(t, dphi, ref, t_disturbance, 0.01),
        settle_01pct=settling_time(t, dphi, ref, t_disturbance, 0.001),
        steady_state_error=steady_state_error(t, dphi, ref, window),
        ripple_rms=rms_ripple(t, dphi, ref, t[-1] - window, None))
