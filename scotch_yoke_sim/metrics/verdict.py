"""What a run's figures say about it: a verdict beside "finished".

Closed loop (speed error e = phi' - phi_R', band relative to |phi_R'|):
- "settled": from some time after the disturbance on, |e| <= band |phi_R'| at every sample to
  the end, and for at least `hold` seconds before the end;
- "oscillating": not settled, and over the last window (the last second, which must start at
  or after the disturbance: a decaying response to it is not an oscillation) e swings by more
  than `oscillation` |phi_R'| (half its peak-to-peak) while changing sign at least twice;
- "not settled": neither;
- "diverged": the run stopped because the state ran away (non-finite, |phi'| above the limit, or
  MuJoCo's bad-acceleration warning).
Constant speed: "held" when the crank speed stays within `speed_tolerance` |w| of the
prescribed w over the analysed revolution, "not held" otherwise, "diverged" as above.
A run that ended early for another reason (Ctrl-C, a fault) is "incomplete".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

from ..errors import Error

CLOSED_LOOP_VERDICTS = ("settled", "not settled", "oscillating", "diverged")
CONSTANT_SPEED_VERDICTS = ("held", "not held", "diverged")
INCOMPLETE = "incomplete"
LEGACY_EXPECTED = {"completes": None, "diverges": "diverged"}
"""Older `expected` words: "completes" means the kind's good verdict, "diverges" diverged."""


class VerdictSettingsError(Error, ValueError):
    """A verdict threshold is out of range."""


@dataclass(frozen=True)
class VerdictSettings:
    """Thresholds of the verdict (the scenario's [verdict] table).

    Attributes:
        band: settling band, relative to |phi_R'| (default 1 %).
        hold: time the speed must have stayed in the band before the end [s].
        oscillation: half peak-to-peak speed swing over the last window, relative to |phi_R'|,
            above which a run that is not settled is oscillating.
        speed_tolerance: constant speed: largest |phi' - w| / |w| for the motion to count as held.
    """

    band: float = 0.01
    hold: float = 1.0
    oscillation: float = 0.01
    speed_tolerance: float = 1e-3

    def __post_init__(self) -> None:
        limits = {"band": (0.0, 1.0), "hold": (0.0, 1e6), "oscillation": (0.0, 10.0),
                  "speed_tolerance": (0.0, 1.0)}
        for name, (lo, hi) in limits.items():
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and lo < v <= hi):
                raise VerdictSettingsError(f"{name} = {v!r} is not allowed: must be a number in ({lo:g}, {hi:g}]")


def settings_from_table(table: dict[str, Any]) -> VerdictSettings:
    """VerdictSettings from a scenario's [verdict] table (unknown keys refused)."""
    allowed = tuple(f.name for f in fields(VerdictSettings))
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise VerdictSettingsError(f"unknown field(s) {', '.join(unknown)}; allowed: {', '.join(allowed)}")
    return VerdictSettings(**table)


def expected_verdict(expected: Any, kind: str) -> str:
    """The verdict a scenario's `expected` asks for; raises ValueError listing what is allowed."""
    allowed = CLOSED_LOOP_VERDICTS if kind == "closed-loop" else CONSTANT_SPEED_VERDICTS
    if not isinstance(expected, str):
        pass
    elif expected in allowed:
        return expected
    elif expected in LEGACY_EXPECTED:
        return LEGACY_EXPECTED[expected] or allowed[0]
    raise ValueError(f"expected = {expected!r} is not allowed: must be one of {', '.join(allowed)} "
                     f"(or completes, diverges)")


def _ended(complete: bool, reason: str | None) -> str | None:
    if complete:
        return None
    return "diverged" if str(reason).startswith("diverged") else INCOMPLETE


def closed_loop_verdict(figures: dict[str, float], s: VerdictSettings, complete: bool,
                        reason: str | None, speed_ref: float) -> str:
    """The verdict of a closed-loop run from its figures (see the module docstring).

    speed_ref: |phi_R'| at the end of the run [rad/s] (the design speed)."""
    ended = _ended(complete, reason)
    if ended:
        return ended
    settle = figures["speed_settle_verdict_band"]
    t_back = figures["t_event"] + settle
    if math.isfinite(settle) and figures["t_end"] - t_back >= s.hold - 1e-9:
        return "settled"
    swing = (figures["speed_error_max_last_s"] - figures["speed_error_min_last_s"]) / 2
    after_event = figures.get("t_last_window", math.inf) >= figures["t_event"]
    if after_event and swing > s.oscillation * abs(speed_ref) and figures["speed_error_crossings_last_s"] >= 2:
        return "oscillating"
    return "not settled"


def constant_speed_verdict(figures: dict[str, float], s: VerdictSettings, complete: bool,
                           reason: str | None, speed: float) -> str:
    """The verdict of a constant-speed run: the prescribed motion at `speed` [rad/s] held."""
    ended = _ended(complete, reason)
    if ended:
        return ended
    dev = figures["speed_max_deviation"]
    return "held" if dev <= s.speed_tolerance * abs(speed) else "not held"
