"""The figures of a closed-loop run, computed chunk by chunk as the run goes.

The disturbance instant t_event is `friction_start` (the paper's d(t) at 4 s), or the end of the
ramp of a smooth start without friction, or 0. Speed error e = phi' - phi_R' [rad/s].
- speed dip: the largest phi_R' - phi' at or after t_event, relative to |phi_R'| there, and when;
- settling: the time after t_event from which |e| <= band |phi_R'| holds to the end (bands 1 %,
  0.1 %, 0.01 %, and the verdict's band), provided it held for at least the verdict's `hold`
  before the end; a band entered later than that (a signal still on its way in, the run's last
  15 ms) is not settled: inf, as for a band the run ends outside ("not settled" in the reports);
- the last `window` seconds (the last round(window / dt) + 1 samples of the planned run): mean
  and RMS ripple of e, mean speed, torque mean / RMS / peak, friction, D_hat, d_hat, u, the range
  of |F01| and |F21|, and the swing of e (extrema and zero crossings) for the verdict;
- before the event: RMS of e over [t_event - window, t_event) (or the last window if t_event = 0);
- the whole run: the peak |tau|, and the drive's figures (metrics.drive: torque RMS, power,
  energy, bearing loads, sliding work, shaking force) when given a DriveFigures.

The peaks of the continuous signals, torque_peak_abs, torque_peak_abs_last_s and the range of
|F01| and |F21| (F01_min/max_last_s, F21_min/max_last_s), are refined between the samples
(metrics.peaks; a torque held between controller ticks is a flat top, and a reaction's
extreme beside the jump where the held torque steps is a jump: both keep their sample).
The speed error's figures (dip, its swing and peak: errors), the times and the counts are the
samples'.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from ..model.trace import in_plane
from .drive import DriveFigures
from .streaming import BandExit, Crossings, Extrema, Moments

EVENT_FIGURES = ("speed_dip", "speed_dip_rel", "speed_t_dip", "speed_settle_1pct", "speed_settle_0.1pct",
                 "speed_settle_0.01pct", "speed_settle_verdict_band")
"""The figures of the samples at or after t_event (NaN when the run has none)."""
BANDS = {"speed_settle_1pct": 0.01, "speed_settle_0.1pct": 0.001, "speed_settle_0.01pct": 1e-4}
"""Settling bands reported for every closed-loop run, relative to |phi_R'|."""
_MEANS = ("dphi", "tau", "fric_total", "D_hat", "d_hat", "u")


def why_null(figures: Mapping[str, float], window: float = 1.0) -> dict[str, str]:
    """Why a closed-loop figure is NaN (then null in summary.json) because its window held no
    sample: {name: reason}; empty for a run whose windows all had samples. `window` [s]."""
    t_event, t_end = figures.get("t_event", math.nan), figures.get("t_end", math.nan)
    out = {}
    if t_event > t_end:
        for name in EVENT_FIGURES:
            out[name] = (f"no sample at or after t_event = {t_event:g} s (the friction's start, or the end of a start-up ramp): "
                         f"the run ends at t = {t_end:g} s")
    if t_event > 0 and t_event - window > t_end:
        out["speed_ripple_rms_before_event"] = (f"no sample in the second before t_event = {t_event:g} s: "
                                                f"the run ends at t = {t_end:g} s")
    return {k: v for k, v in out.items() if k in figures and math.isnan(figures[k])}


class ClosedLoopFigures:
    """Streams a closed-loop run's samples into its figures; `result()` gives them.

    n_steps: samples the run is planned to have; dt: their spacing [s]; t_event [s]; window:
    the steady-state window [s]; verdict_band: an extra settling band (relative) to report as
    `speed_settle_verdict_band`; drive: the drive's figures over the whole run (metrics.drive;
    None for a plant without reactions, the ideal double integrator); hold: the verdict's hold
    [s], the least time a band must have held before the run's end for its settling time to
    count (`settled`).
    """

    def __init__(self, n_steps: int, dt: float, t_event: float, window: float = 1.0,
                 verdict_band: float = 0.01, drive: DriveFigures | None = None, hold: float = 1.0) -> None:
        self.t_event, self.window, self.drive, self.hold = t_event, window, drive, hold
        self.first_last = max(0, n_steps - 1 - int(round(window / dt)))  # first row of the last window
        self.before = (max(0.0, t_event - window), t_event) if t_event > 0 else None
        self.dip = Extrema()
        self.bands = {k: BandExit(b) for k, b in BANDS.items()} | {"speed_settle_verdict_band": BandExit(verdict_band)}
        self.error_last = Moments()
        self.error_swing = Extrema()
        self.error_abs_last = Extrema()
        self.crossings_last = Crossings()
        self.means = {k: Moments() for k in _MEANS}
        self.tau_abs_last = Extrema()
        self.tau_abs = Extrema()
        self.F01_last, self.F21_last = Extrema(), Extrema()
        self.error_before = Moments()
        self.t_last = math.nan
        self.t_window = math.nan  # time of the last window's first sample

    def update(self, c: Mapping[str, np.ndarray], start: int) -> None:
        """Add a chunk of trace columns whose first row is row `start` of the run."""
        t, dphi, ref, tau = c["t"], c["dphi"], c["dphi_ref"], c["tau"]
        if len(t) == 0:
            return
        e = dphi - ref
        self.t_last = float(t[-1])
        after = t >= self.t_event
        self.dip.add(t[after], (ref - dphi)[after], also=ref[after])
        for band in self.bands.values():
            band.add(t[after], e[after], ref[after])
        self.tau_abs.add(t, np.abs(tau))
        last = slice(max(0, self.first_last - start), len(t))
        tl = t[last]
        if len(tl) and math.isnan(self.t_window):
            self.t_window = float(tl[0])
        if len(tl):
            el = e[last]
            self.error_last.add(el)
            self.error_swing.add(tl, el)
            self.error_abs_last.add(tl, np.abs(el))
            self.crossings_last.add(el)
            for k in _MEANS:
                self.means[k].add(c[k][last])
            self.tau_abs_last.add(tl, np.abs(tau[last]))
            self.F01_last.add(tl, in_plane(c["F01"][last]))
            self.F21_last.add(tl, in_plane(c["F21"][last]))
        if self.before is not None:
            m = (t < self.before[1]) & (t >= self.before[0])
            self.error_before.add(e[m])
        if self.drive is not None:
            self.drive.update(c, start)

    def settled(self, band: BandExit) -> float:
        """The band's settling time after t_event [s] (streaming.BandExit.settle) when the signal
        then stayed in the band for at least `hold` seconds to the end; inf when it entered later
        (or never came back), NaN when no sample came at or after t_event."""
        s = float(band.settle(self.t_event))
        return s if not math.isfinite(s) or self.t_last - (self.t_event + s) >= self.hold - 1e-9 else math.inf

    def result(self, friction_on: bool) -> dict[str, float]:
        """The figures (rad/s, s, N m, N); `friction_on`: the run had a friction disturbance."""
        f = lambda a: float(a)  # noqa: E731
        dip = f(self.dip.value("max"))
        ref_at = f(self.dip.at_max)
        m = self.means
        before = self.error_before if self.before is not None else self.error_last
        out = {
            "speed_dip": dip,
            "speed_dip_rel": dip / abs(ref_at) if ref_at else math.nan,
            "speed_t_dip": f(self.dip.t_max) - self.t_event,
            "speed_settle_1pct": self.settled(self.bands["speed_settle_1pct"]),
            "speed_settle_0.1pct": self.settled(self.bands["speed_settle_0.1pct"]),
            "speed_steady_state_error": f(self.error_last.average()),
            "speed_ripple_rms": f(self.error_last.std()),
            "speed_settle_0.01pct": self.settled(self.bands["speed_settle_0.01pct"]),
            "speed_settle_verdict_band": self.settled(self.bands["speed_settle_verdict_band"]),
            "speed_mean_last_s": f(m["dphi"].average()),
            "speed_error_mean_last_s": f(self.error_last.average()),
            "speed_ripple_peak_last_s": f(self.error_abs_last.value("max")),
            "speed_error_min_last_s": f(self.error_swing.value("min")),
            "speed_error_max_last_s": f(self.error_swing.value("max")),
            "speed_error_crossings_last_s": float(self.crossings_last.count),
            "speed_ripple_rms_before_event": f(before.rms()),
            "torque_mean_last_s": f(m["tau"].average()),
            "torque_rms_last_s": f(m["tau"].rms()),
            "torque_peak_abs": f(self.tau_abs.peak("max")),
            "torque_peak_abs_last_s": f(self.tau_abs_last.peak("max")),
            "friction_mean_last_s": f(m["fric_total"].average()),
            "D_hat_mean_last_s": f(m["D_hat"].average()),
            "d_hat_mean_last_s": f(m["d_hat"].average()),
            "u_mean_last_s": f(m["u"].average()),
            "F01_min_last_s": f(self.F01_last.peak("min")),
            "F01_max_last_s": f(self.F01_last.peak("max")),
            "F21_min_last_s": f(self.F21_last.peak("min")),
            "F21_max_last_s": f(self.F21_last.peak("max")),
            "t_event": float(self.t_event),
            "t_end": self.t_last,
            "t_last_window": self.t_window,
        }
        if friction_on and out["friction_mean_last_s"] != 0:
            # the observer's disturbance is the friction torque itself; the drive cancels it
            out["D_hat_vs_friction"] = out["D_hat_mean_last_s"] / out["friction_mean_last_s"] - 1
            out["torque_vs_friction"] = -out["torque_mean_last_s"] / out["friction_mean_last_s"] - 1
        if self.drive is not None:
            out |= self.drive.result()
        return out
