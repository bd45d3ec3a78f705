"""User-facing input errors: one line naming the file, the key path and what was expected.

The CLI turns any :class:`InputError` into that line on stderr and exit status 2.
"""

from __future__ import annotations

from pathlib import Path


class InputError(Exception):
    """Bad user input (scenario, sweep, aircraft config, command-line value)."""

    def __init__(self, file: str | Path | None, key: str | None, message: str) -> None:
        self.file = None if file is None else str(file)
        self.key = key
        self.message = message
        super().__init__(self.line())

    def line(self) -> str:
        parts = []
        if self.file:
            parts.append(self.file)
        if self.key:
            parts.append(self.key)
        parts.append(self.message)
        return ": ".join(parts)
