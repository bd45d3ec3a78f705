"""Reading a TOML input file, every failure an :class:`~acas_fdm.errors.InputError`."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from acas_fdm.errors import InputError


def read_toml(path: Path) -> dict[str, Any]:
    """The parsed document; a missing file, a folder, a syntax error or an unreadable file
    is one line naming the file."""
    if not path.exists():
        raise InputError(path, None, "no such file")
    if not path.is_file():
        raise InputError(path, None, "not a file")
    try:
        with path.open("rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(path, None, f"TOML syntax error: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, None, f"cannot read: {exc}") from None
