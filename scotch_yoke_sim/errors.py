"""Errors that cross the package's layers (kept here so that no layer imports another's to catch them)."""

from __future__ import annotations

from pathlib import Path


class RecordingError(RuntimeError):
    """A run folder or a recording file could not be created or written.

    `path` is the file or folder concerned; the message names it and says why.
    The OSError behind it, if any, is the exception's `__cause__`.
    """

    def __init__(self, message: str, path: Path | str | None = None) -> None:
        super().__init__(message)
        self.path = None if path is None else Path(path)
