"""The controller package's error for a setting out of range, and its check of a positive number."""

from __future__ import annotations

import math


class ControllerConfigError(ValueError):
    """A controller setting is out of range; the message names field, value and what is allowed."""


def check_positive(name: str, value: float) -> float:
    """Return ``value`` as float if it is finite and > 0, else raise ControllerConfigError."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ControllerConfigError(f"{name}={value!r}: must be a finite number > 0") from None
    if not (math.isfinite(v) and v > 0.0):
        raise ControllerConfigError(f"{name}={value!r}: must be a finite number > 0")
    return v


__all__ = ["ControllerConfigError", "check_positive"]
