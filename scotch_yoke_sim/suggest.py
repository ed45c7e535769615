"""Suggestions for mistyped names: "did you mean ...?" from difflib's close matches."""

from __future__ import annotations

import difflib
from typing import Iterable


def did_you_mean(word: str, allowed: Iterable[str]) -> str:
    """' (did you mean "x"?)' for the closest allowed names to `word`, or "" when none is close.

    >>> did_you_mean("yoke_mas", ["yoke_mass", "crank_mass"])
    ' (did you mean "yoke_mass"?)'
    """
    matches = difflib.get_close_matches(str(word), [str(a) for a in allowed], n=2, cutoff=0.6)
    if not matches:
        return ""
    return " (did you mean " + " or ".join(f'"{m}"' for m in matches) + "?)"
