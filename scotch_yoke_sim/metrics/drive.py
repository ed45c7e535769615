"""What the drive, the bearings and the frame see: the figures a motor, a bearing and a frame are
chosen by, computed chunk by chunk from the trace over a run's analysed window (a constant-speed
run's last revolution, a closed loop's whole run).

Each sample stands for one timestep dt (the rectangle rule, as the other streamed means):
- the input (motor) torque tau [N m]: its RMS and peak |tau|; the crank speed's peak |phi'|
  (every extreme here refined between the samples, metrics.peaks, as the other figures' peaks);
- the mechanical power P = tau phi' [W]: its mean, its largest (motoring) and smallest value
  (negative: the drive brakes the mechanism and regenerates, as the unbalanced drive does half
  of each revolution), and per revolution the energy int P dt and the regenerated part
  int min(P, 0) dt [J];
- each revolute bearing's equivalent load (ISO 281's basic rating, a purely radial load:
  P = Fr): P = (int |F|^p dN / int dN)^(1/p) [N] with dN = |phi'| dt / 2 pi the revolutions the
  bearing turns (the block does not rotate, so the pin bearing A turns with the crank too), for a
  ball bearing (p = 3) and a roller bearing (p = 10/3); at constant speed this is eq. 20's
  revolution mean of |F(phi)|^p; sizing.bearings turns it into a rating life;
- the slot's and the rail's sliding work per revolution, int |N| |v| dt [J], Archard's measure of
  their wear: the slot's normal force is F23's component across the slot (y), its sliding speed
  the block's l |sin phi| |phi'|; the rail's is the normal load its two bushings carry,
  |F03_x| + 2 |M03| / b (b = rail_guide_spacing, as the rail's friction), at the yoke's |s'|;
- the frame's shaking force [N], the resultant of what the moving parts put on the frame through
  bearing O, the rail and the spring seats, -(F01 + F03 + F_springs) (in-plane magnitude: its
  largest and smallest), and the shaking moment about O [N m] of the same forces and the bearings'
  friction couple, s F03_x - M03 - sum_i x_i F_i,y - M_fr (x_i the springs' arms; the model
  applies both bearings' friction between frame and crank, at O: fric_total; A's would reach the
  frame through the slot and the rail, the same total), whose largest |value| equals the input
  torque's at constant speed (it is tau - dH_O/dt; with the motor's stator on the same frame,
  the total is -dH_O/dt). model.drive_loads has their closed forms.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from ..model.analytic import SIDES
from ..model.params import Params
from ..model.trace import in_plane
from .streaming import Extrema, Moments

BEARING_EXPONENTS = {"ball": 3.0, "roller": 10.0 / 3.0}
"""ISO 281's life exponent p by bearing type."""
_SUMS = ("energy", "regenerated", "turn", "slot_work", "rail_work",
         *(f"{j}_{kind}" for j in ("O", "A") for kind in BEARING_EXPONENTS))


class DriveFigures:
    """Streams a run's rows from `first` on into the drive's figures (module docstring); `result()`.

    params: the mechanism as run; dt: the timestep [s]; spring_arms: the springs' x off the rail
    axis [m] (Plant.spring_arms), SPRING_NAMES order.
    """

    def __init__(self, params: Params, first: int, dt: float, spring_arms: np.ndarray) -> None:
        self.p, self.first, self.dt = params, first, dt
        self.arms = np.asarray(spring_arms, dtype=float)
        self.tau = Moments()
        self.power = Moments()
        self.x = {k: Extrema() for k in ("tau_abs", "speed_abs", "power", "shake", "shake_moment_abs")}
        self.sums = dict.fromkeys(_SUMS, 0.0)

    def update(self, c: Mapping[str, np.ndarray], start: int) -> None:
        """Add a chunk of trace columns whose first row is row `start` of the run."""
        sl = slice(max(0, self.first - start), len(c["t"]))
        t = c["t"][sl]
        if len(t) == 0:
            return
        p, dt = self.p, self.dt
        phi, dphi, tau, s, ds = c["phi"][sl], c["dphi"][sl], c["tau"][sl], c["s"][sl], c["ds"][sl]
        F01, F21, F23, F03, M03 = (c[k][sl] for k in ("F01", "F21", "F23", "F03", "M03"))
        spring_y = -(c["spring_force"][sl] * SIDES).sum(axis=-1)  # on the yoke along y (upper push down)
        power = tau * dphi
        turn = np.abs(dphi) * dt / (2 * math.pi)  # revolutions of each sample [-]
        shake = -(F01[:, :2] + F03[:, :2])
        shake[:, 1] -= spring_y
        moment = (s * F03[:, 0] - M03 - (c["spring_force"][sl] * -SIDES * self.arms).sum(axis=-1)
                  - np.nan_to_num(c["fric_total"][sl]))  # the bearings' friction couple, applied at O
        self.tau.add(tau)
        self.power.add(power)
        for k, v in (("tau_abs", np.abs(tau)), ("speed_abs", np.abs(dphi)), ("power", power),
                     ("shake", np.hypot(shake[:, 0], shake[:, 1])), ("shake_moment_abs", np.abs(moment))):
            self.x[k].add(t, v)
        rail_load = np.abs(F03[:, 0]) + 2 * np.abs(M03) / p.rail_guide_spacing
        sums = {"energy": power.sum() * dt, "regenerated": np.minimum(power, 0.0).sum() * dt, "turn": turn.sum(),
                "slot_work": (np.abs(F23[:, 1]) * p.crank_length * np.abs(np.sin(phi) * dphi)).sum() * dt,
                "rail_work": (rail_load * np.abs(ds)).sum() * dt}
        for j, F in (("O", in_plane(F01)), ("A", in_plane(F21))):
            for kind, exponent in BEARING_EXPONENTS.items():
                sums[f"{j}_{kind}"] = (F**exponent * turn).sum()
        for k, v in sums.items():
            self.sums[k] += float(v)

    def result(self) -> dict[str, float]:
        """The drive's figures (see the module docstring); NaN where the window held no sample."""
        mx = lambda k: float(self.x[k].peak("max"))  # noqa: E731  (refined between samples: metrics.peaks)
        revs = self.sums["turn"]
        per_rev = (lambda v: v / revs) if revs > 0 else (lambda v: math.nan)  # noqa: E731
        out = {
            "input_torque_rms": float(self.tau.rms()),
            "input_torque_peak": mx("tau_abs"),
            "crank_speed_peak": mx("speed_abs"),
            "power_mean": float(self.power.average()),
            "power_peak": mx("power"),
            "power_min": float(self.x["power"].peak("min")),
            "revolutions": revs,
            "energy_per_rev": per_rev(self.sums["energy"]),
            "regenerated_energy_per_rev": per_rev(self.sums["regenerated"]),
            "slot_sliding_work_per_rev": per_rev(self.sums["slot_work"]),
            "rail_sliding_work_per_rev": per_rev(self.sums["rail_work"]),
            "shaking_force_max": mx("shake"),
            "shaking_force_min": float(self.x["shake"].peak("min")),
            "shaking_moment_max": mx("shake_moment_abs"),
        }
        for j in ("O", "A"):
            for kind, exponent in BEARING_EXPONENTS.items():
                out[f"bearing_{j}_load_{kind}"] = per_rev(self.sums[f"{j}_{kind}"]) ** (1 / exponent)
        return out


__all__ = ["BEARING_EXPONENTS", "DriveFigures"]
