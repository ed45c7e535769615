"""A duty's figures from figures at constant speeds: combined from its operating points, or
integrated exactly from closed forms (studies.motor_sizing uses both and compares them).

Of each point's figures at crank speed w [rad/s] (metrics.drive's, or model.drive_loads'
closed forms, named alike), the duty integrates over time t [s] what `per_second` gives (the
torque's mean square, the power) and over revolutions n, dn = w dt / 2 pi, what `per_revolution`
gives (energies and sliding works per revolution, a bearing's |F|^p mean); `duty_figures` turns
the integrals into the duty's figures (RMS = sqrt(int rms^2 dt / T), the bearing's p-mean
(int P^p dn / N)^(1/p), ...), and PEAKS are the largest (power_min: the least) of the points'.

- `combine`: the sums over operating points (config.duty: holds, Gauss-Legendre points of a
  ramp's pieces, zero-time extremes), each weighted by its seconds or its revolutions;
- `exact`: the integrals of the closed forms over the duty's holds and ramps, a ramp a -> b over
  T by dt = T / (b - a) dw with scipy's adaptive quad_vec (Gauss-Kronrod, to EXACT_TOL of each
  figure's scale, the breakpoints of model.drive_loads as its `points`), independent of the
  operating points' rule.
"""

from __future__ import annotations

import functools
import math
from typing import Callable, Mapping, Sequence

import numpy as np
from scipy import integrate

from ..config.duty import Duty, OperatingPoint
from ..metrics.drive import BEARING_EXPONENTS
from ..model import drive_loads
from ..model.params import Params

EXACT_TOL = 1e-6
"""`exact`: quad_vec's relative tolerance over a ramp, of each figure's scale [-]."""
BEARING_KEYS = tuple(f"bearing_{j}_load_{kind}" for j in ("O", "A") for kind in BEARING_EXPONENTS)
"""The equivalent loads of the crank bearing O and the pin bearing A, ball and roller [N]."""
PEAKS = {"input_torque_peak": max, "power_peak": max, "power_min": min, "shaking_force_max": max,
         "shaking_moment_max": max, "crank_speed_peak": max}
"""The duty figures that are the largest (smallest) of the points' (the zero-time extremes count)."""


def per_second(f: Mapping[str, float]) -> dict[str, float]:
    """What the duty integrates over time, dt [s], of a point's figures: rms^2 [N^2 m^2], power [W]."""
    return {"input_torque_rms": f["input_torque_rms"] ** 2, "power_mean": f["power_mean"]}


def per_revolution(f: Mapping[str, float]) -> dict[str, float]:
    """What the duty integrates over revolutions, dn = w dt / 2 pi: energies and sliding works per
    revolution [J], a bearing's |F|^p mean [N^p]."""
    return {"energy_per_cycle": f["energy_per_rev"], "regenerated_energy_per_cycle": f["regenerated_energy_per_rev"],
            "slot_sliding_work_per_rev": f["slot_sliding_work_per_rev"],
            "rail_sliding_work_per_rev": f["rail_sliding_work_per_rev"],
            **{key: f[key] ** BEARING_EXPONENTS[key.rsplit("_", 1)[1]] for key in BEARING_KEYS}}


def duty_figures(over_time: Mapping[str, float], over_revs: Mapping[str, float], seconds: float,
                 revolutions: float, peaks: Mapping[str, float]) -> dict[str, float]:
    """The duty's figures from the integrals of per_second over its `seconds` [s] and of
    per_revolution over its `revolutions` [-], and its peaks."""
    out = {"input_torque_rms": math.sqrt(over_time["input_torque_rms"] / seconds),
           "power_mean": over_time["power_mean"] / seconds,
           "energy_per_cycle": over_revs["energy_per_cycle"],
           "regenerated_energy_per_cycle": over_revs["regenerated_energy_per_cycle"],
           "slot_sliding_work_per_rev": over_revs["slot_sliding_work_per_rev"] / revolutions,
           "rail_sliding_work_per_rev": over_revs["rail_sliding_work_per_rev"] / revolutions,
           "revolutions_per_cycle": revolutions, **peaks}
    for key in BEARING_KEYS:
        out[key] = (over_revs[key] / revolutions) ** (1.0 / BEARING_EXPONENTS[key.rsplit("_", 1)[1]])
    return out


def combine(points: Sequence[tuple[OperatingPoint, Mapping[str, float]]]) -> dict[str, float]:
    """The duty's figures from its points' (the module docstring): time-weighted RMS and mean,
    largest peaks, revolution-weighted energies and bearing loads."""
    t = [op.seconds for op, _ in points]
    n = [op.revolutions for op, _ in points]
    over_time = {k: math.fsum(ti * per_second(f)[k] for ti, (_, f) in zip(t, points)) for k in per_second(points[0][1])}
    over_revs = {k: math.fsum(ni * per_revolution(f)[k] for ni, (_, f) in zip(n, points))
                 for k in per_revolution(points[0][1])}
    peaks = {k: float(how(f[k] for _, f in points)) for k, how in PEAKS.items() if all(k in f for _, f in points)}
    return duty_figures(over_time, over_revs, math.fsum(t), math.fsum(n), peaks)


def integrand(mech: Params, friction: bool) -> Callable[[float], np.ndarray]:
    """What a ramp integrates over w [rad/s] for mechanism `mech`: the closed forms'
    (drive_loads.revolution) per_second figures and per_revolution figures times w / 2 pi
    (dn = w dt / 2 pi), as one vector; memoised by speed."""
    at = functools.lru_cache(maxsize=None)(lambda w: drive_loads.revolution(mech, w, friction))
    return lambda w: np.array([*per_second(at(w)).values(),
                               *(v * w / (2 * math.pi) for v in per_revolution(at(w)).values())])


def exact(duty: Duty, mech: Params, friction: bool, f: Callable[[float], np.ndarray] | None = None,
          breaks: Callable[[float, float], list[float]] | None = None) -> dict[str, float]:
    """The exact duty figures of mechanism `mech` from the closed forms (model.drive_loads): a hold
    is its speed's figures times its time; a ramp a -> b over T the integral over w of
    per_second dt = T / (b - a) dw and of per_revolution dn = w dt / 2 pi, by scipy's adaptive
    quad_vec (Gauss-Kronrod, to EXACT_TOL of each figure's scale, with the breakpoints as
    `points`), independent of the operating points' rule; f: `integrand(mech, friction)`, and
    breaks(lo, hi): drive_loads.breakpoints of `mech` over a ramp, given to share their memos. Peaks are the extremes' (every speed
    of the duty's points): each peak figure grows with |k - m3 w^2| and with w^2 (inertial loads
    and friction) and so, over a ramp, is largest (power_min: least) at one of its ends
    (tests/studies/test_motor_sizing.py checks this against the ramps' interior nodes)."""
    d, f = duty, f or integrand(mech, friction)
    breaks = breaks or (lambda lo, hi: drive_loads.breakpoints(mech, lo, hi, friction))
    ends = {w: drive_loads.revolution(mech, w, friction) for w in sorted(set(d.speeds))}
    keys_t, keys_n = list(per_second(ends[d.speeds[0]])), list(per_revolution(ends[d.speeds[0]]))
    total = np.zeros(len(keys_t) + len(keys_n))
    for (t0, a), (t1, b) in zip(zip(d.times, d.speeds), zip(d.times[1:], d.speeds[1:])):
        T = t1 - t0
        if T == 0.0:
            continue
        if a == b:
            total += T * f(a)
            continue
        lo, hi = min(a, b), max(a, b)
        scale = np.maximum(np.abs(f(lo)), np.abs(f(hi)))
        scale = np.where(scale > 0.0, scale, 1.0)
        value, _ = integrate.quad_vec(lambda w: f(w) / scale, lo, hi, epsrel=EXACT_TOL, norm="max",
                                      points=breaks(lo, hi) or None)
        total += T / (hi - lo) * value * scale
    peaks = {k: float(how(e[k] for e in ends.values())) for k, how in PEAKS.items() if k in ends[d.speeds[0]]}
    return duty_figures(dict(zip(keys_t, total[:len(keys_t)])), dict(zip(keys_n, total[len(keys_t):])),
                        d.duration, d.revolutions(), peaks)



__all__ = ["BEARING_KEYS", "EXACT_TOL", "PEAKS", "combine", "duty_figures", "exact", "integrand", "per_revolution",
           "per_second"]
