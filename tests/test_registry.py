"""registry.Registry, the mechanism behind the friction-model, controller and recorder registries."""

from __future__ import annotations

import pytest

from scotch_yoke_sim.registry import Registry


def test_a_registry_keeps_names_once_and_its_built_in_entries() -> None:
    r: Registry[int] = Registry("thing")
    r.register("a", 1, fixed=True)
    r.register("b", 2)
    assert r.names() == ["a", "b"] and list(r) == [1, 2] and "b" in r and r.get("b") == 2
    with pytest.raises(ValueError, match="registered already"):
        r.register("b", 3)
    with pytest.raises(ValueError, match="non-empty string"):
        r.register("", 3)
    with pytest.raises(KeyError, match=r"'c' is not allowed: must be one of a, b"):
        r.get("c")
    with pytest.raises(KeyError, match="built in"):
        r.unregister("a")
    r.unregister("b")
    assert r.names() == ["a"]
