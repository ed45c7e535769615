"""The package's extension points keep what users add by name: a `Registry` each (friction
models in model.friction, controllers in config.controllers, recorders in recording.registry,
figures in metrics.catalogue; commands are listed in cli.main). Foundation layer: imports
nothing of the package."""

from __future__ import annotations

from typing import Generic, Iterator, TypeVar

from .errors import did_you_mean

T = TypeVar("T")


class Registry(Generic[T]):
    """Names -> entries of one kind (`what`, e.g. "friction model"), in registration order. A
    name is registered once; the entries in `fixed` (the built-in ones) cannot be taken out."""

    def __init__(self, what: str) -> None:
        self.what = what
        self._entries: dict[str, T] = {}
        self._fixed: set[str] = set()

    def register(self, name: str, entry: T, fixed: bool = False) -> None:
        """Add `entry` as `name` (ValueError for a name that is empty or registered already)."""
        if not isinstance(name, str) or not name:
            raise ValueError(f"{self.what} name = {name!r} is not allowed: must be a non-empty string")
        if name in self._entries:
            raise ValueError(f"a {self.what} named {name!r} is registered already: {self.names()}")
        self._entries[name] = entry
        if fixed:
            self._fixed.add(name)

    def unregister(self, name: str) -> None:
        """Take `name` out again (KeyError if it is not there or is built in)."""
        if name not in self._entries or name in self._fixed:
            raise KeyError(f"no {self.what} {name!r} to take out: registered are {self.names()} "
                           f"(built in: {sorted(self._fixed)})")
        del self._entries[name]

    def get(self, name: str) -> T:
        """The entry registered as `name` (KeyError naming the registered ones)."""
        try:
            return self._entries[name]
        except (KeyError, TypeError):
            raise KeyError(f"{name!r} is not allowed: must be one of {', '.join(self.names())}"
                           f"{did_you_mean(str(name), self._entries)}") from None

    def names(self) -> list[str]:
        return list(self._entries)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[T]:
        return iter(list(self._entries.values()))


__all__ = ["Registry"]
