"""A small TOML writer for the documents this project writes back (scenario files from
:func:`~acas_fdm.io.scenario_file.scenario_to_dict`): tables, arrays of tables, inline
tables inside arrays, strings, booleans, integers and floats (``repr``: exact)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any


def _key(k: str) -> str:
    bare = k.replace("_", "").replace("-", "").isalnum() and k.isascii()
    return k if bare else _string(k)


def _string(s: str) -> str:
    out = s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n").replace("\t", "\\t")
    return f'"{out}"'


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, Mapping):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def _is_table_array(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, Mapping) for x in v)


def dumps(doc: Mapping[str, Any], header: str = "") -> str:
    """The TOML text of ``doc``; ``header`` lines are written first as comments."""
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    _table(doc, "", lines)
    return "\n".join(lines).strip("\n") + "\n"


def _table(doc: Mapping[str, Any], prefix: str, lines: list[str]) -> None:
    subtables = []
    for k, v in doc.items():
        if isinstance(v, Mapping) or _is_table_array(v):
            subtables.append((k, v))
        else:
            lines.append(f"{_key(k)} = {_value(v)}")
    for k, v in subtables:
        name = f"{prefix}.{_key(k)}" if prefix else _key(k)
        if isinstance(v, Mapping):
            lines += ["", f"[{name}]"]
            _table(v, name, lines)
        else:
            for item in v:
                lines += ["", f"[[{name}]]"]
                _table(item, name, lines)
