"""Checks of one controller setting of one variant (`label`: "name" or "name[k]"), each
returning the value in the form the controller keeps, or raising ControllerConfigError naming
the setting and what is allowed (controllers.variants.per_variant applies them per variant)."""

from __future__ import annotations

import math
import numbers
from typing import Any, Callable, Optional

from .design import ControllerConfigError, Design, check_positive

def check_design(label: str, design: Any) -> Design:
    if not isinstance(design, Design):
        raise ControllerConfigError(f"{label}={design!r}: must be a controllers.Design")
    prefix = "" if label == "design" else f"{label}."
    check_positive(prefix + "T_P", design.T_P)
    check_positive(prefix + "T_R", design.T_R)
    return design


def one_of(allowed: tuple[str, ...]) -> Callable[[str, Any], str]:
    def check(label: str, value: Any) -> str:
        if value not in allowed:
            raise ControllerConfigError(f"{label}={value!r}: must be one of {', '.join(allowed)}")
        return value
    return check


def encoder(label: str, counts: Any) -> Optional[int]:
    if counts is None:
        return None
    ok = isinstance(counts, numbers.Integral) or (isinstance(counts, float) and counts.is_integer())
    if isinstance(counts, bool) or not ok or counts < 1:
        raise ControllerConfigError(f"{label}={counts!r}: must be an integer >= 1 or None")
    return int(counts)


def noise(label: str, std: Any) -> float:
    if not (isinstance(std, numbers.Real) and math.isfinite(std) and float(std) >= 0):
        raise ControllerConfigError(f"{label}={std!r}: must be a finite number >= 0 [rad]")
    return float(std)


def limit(label: str, limit: Any) -> float:
    if limit is None:
        return math.inf
    try:
        return check_positive(label, limit)
    except ControllerConfigError:
        raise ControllerConfigError(
            f"{label}={limit!r}: must be a finite number > 0 [N m] or None") from None


def real(label: str, value: Any) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ControllerConfigError(f"{label}={value!r}: must be a number") from None


def optional_real(label: str, value: Any) -> float:
    return math.nan if value is None else real(label, value)  # NaN: not given


def as_is(label: str, value: Any) -> Any:
    return value


__all__ = ["as_is", "check_design", "encoder", "limit", "noise", "one_of", "optional_real", "real"]
