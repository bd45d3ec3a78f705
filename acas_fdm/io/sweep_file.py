"""Sweep files (TOML): a base scenario, the parameters to vary, seeds, models, resolvers and
named logic configurations; validated into a :class:`SweepSpec` with one :class:`RunTask` per
run.

Format (every key of ``[sweep]`` but ``base``/the inline scenario is optional)::

    [sweep]
    name = "figure11"            # default: the file stem
    base = "convergence-8.toml"  # a scenario file, relative to this file; without it the
                                 # rest of this file (outside [sweep]) is the base scenario
    out = "reports/figure11"     # relative to the current directory; default reports/<name>
    seeds = 10                   # a count (seeds 0 .. 9), a list of integers >= 0 or
                                 # { start = 100, stop = 199, step = 1 }
    models = ["pointmass"]       # a string or a list; default: the base scenario's model
    resolvers = ["sff"]          # a string or a list; default: the base scenario's resolver
    plot = true                  # write the Figure 11 plots (the CLI's --no-plot overrides)

    [sweep.vary]                 # key paths into the scenario document
    "generator.n" = [2, 4, 8, 16]                         # a list of values, or
    "logic.range_nm" = { start = 0, stop = 60, step = 2 } # a range, stop included

    [sweep.configs.faithful]     # named logic configurations: [logic] keys; default: one
    threshold_rule = "lookahead" # configuration "base" with no override
    [sweep.configs.best]

Unquoted dotted keys (``generator.n = [...]``) mean the same as quoted ones. Varied key paths:
``duration_s``, ``cycle_s``, ``reference.<key>``, ``generator.<key>`` (not ``kind``) and
``logic.<key>`` (any key ``[logic]`` accepts), ``wind.from_deg`` and ``wind.speed_kt``
(when the base has a uniform ``[wind]``), ``surveillance.<key>`` (any key ``[surveillance]``
accepts) and ``surveillance`` itself, whose values are whole ``[surveillance]`` tables
replacing the base's (``{}`` is perfect): surveillance quality is an axis of paired values
(NACp 8 with NACv 2, no errors at all), and ``surveillance.latency_s`` or
``surveillance.drop_probability`` varied beside it apply over each table (scenarios/
surveillance-encounters.toml); a generator key's values may be
distribution tables (``"generator.hmd_nm" = [{ min = 0.0, max = 0.5 }, { min = 0.0, max = 3.0 }]``).
Every value is checked by the scenario
validator; errors name the sweep file and the key path (``sweep.vary."logic.range_nm"[3]``).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from acas_fdm.errors import InputError
from acas_fdm.io.scenario_file import (
    GENERATOR_KEYS,
    SURVEILLANCE_KEYS,
    logic_keys,
    parse_scenario,
)
from acas_fdm.logic.params import Resolver
from acas_fdm.scenario import Model
from acas_fdm.tomlfile import read_toml

SWEEP_KEYS = ("name", "description", "base", "out", "seeds", "models", "resolvers", "plot")
SWEEP_TABLES = ("vary", "configs")
RANGE_KEYS = ("start", "stop", "step")
RANGE_MAX_VALUES = 100_000
# Columns of runs.csv that a varied parameter's column name must not take.
# runs.csv: these, then the varied parameters, then these, then the metrics.
LEADING_COLUMNS = ("run_key", "config", "model", "resolver")
TRAILING_COLUMNS = ("seed", "status", "reason")
FIXED_COLUMNS = LEADING_COLUMNS + TRAILING_COLUMNS

# A varied value: a single value, or (generator keys only) a distribution table such as
# ``{ min = 0.0, max = 3.0 }`` (written ``0.0..3.0`` in run keys and runs.csv).
Value = int | float | str | bool | dict[str, Any]


@dataclass(frozen=True, slots=True)
class Param:
    """One varied parameter: its key path in the scenario document, column name, values."""

    path: str  # e.g. "logic.range_nm"
    column: str  # e.g. "range_nm"
    values: tuple[Value, ...]


@dataclass(frozen=True, slots=True)
class RunTask:
    """Everything a worker needs for one run (picklable: plain data only)."""

    index: int  # position in the grid order
    key: str  # deterministic run key
    config: str
    model: str
    resolver: str
    seed: int
    params: tuple[tuple[str, Value], ...]  # (column, value) of every varied parameter
    document: dict[str, Any]  # the scenario document, every override applied
    source: str  # file named in error messages
    name: str  # scenario name default


@dataclass(frozen=True, slots=True)
class SweepSpec:
    name: str
    description: str
    source: Path
    out_dir: Path
    seeds: tuple[int, ...]
    models: tuple[str, ...]
    resolvers: tuple[str, ...]
    params: tuple[Param, ...]
    configs: tuple[tuple[str, dict[str, Any]], ...]
    plot: bool
    base: dict[str, Any] = field(repr=False)

    @property
    def columns(self) -> list[str]:
        return [p.column for p in self.params]

    def tasks(self) -> list[RunTask]:
        """Every run of the grid, in grid order: config, model, resolver, params, seed."""
        out: list[RunTask] = []
        combos: list[tuple[Value, ...]] = [()]
        for p in self.params:
            combos = [(*c, v) for c in combos for v in p.values]
        for config, overrides in self.configs:
            for model in self.models:
                for resolver in self.resolvers:
                    for combo in combos:
                        for seed in self.seeds:
                            doc = _apply(self.base, self.params, combo, overrides)
                            doc["seed"] = seed
                            doc["model"] = model
                            doc["resolver"] = resolver
                            pairs = tuple(
                                (p.column, v) for p, v in zip(self.params, combo, strict=True)
                            )
                            out.append(
                                RunTask(
                                    index=len(out),
                                    key=run_key(config, model, resolver, pairs, seed),
                                    config=config,
                                    model=model,
                                    resolver=resolver,
                                    seed=seed,
                                    params=pairs,
                                    document=doc,
                                    source=str(self.source),
                                    name=self.name,
                                )
                            )
        return out


def format_value(v: Value) -> str:
    """A value as written in run keys and runs.csv (exact, deterministic)."""
    if isinstance(v, dict):
        return "..".join(format_value(v[k]) for k in ("min", "max") if k in v) or repr(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def run_key(
    config: str, model: str, resolver: str, params: Sequence[tuple[str, Value]], seed: int
) -> str:
    parts = [config, model, resolver, *(f"{c}={format_value(v)}" for c, v in params)]
    parts.append(f"seed={seed}")
    return "/".join(parts)


def _set_path(doc: dict[str, Any], path: str, value: Any) -> None:
    head, _, leaf = path.rpartition(".")
    table = doc
    if head:
        for part in head.split("."):
            table = table.setdefault(part, {})
    table[leaf] = value


def _apply(
    base: Mapping[str, Any],
    params: Sequence[Param],
    combo: Sequence[Value],
    overrides: Mapping[str, Any],
) -> dict[str, Any]:
    doc = copy.deepcopy(dict(base))
    for key, value in overrides.items():
        _set_path(doc, f"logic.{key}", value)
    # Whole tables first (``surveillance``), then the keys within them; values copied, so
    # that a key set over a table never changes the table of another run.
    order = sorted(range(len(params)), key=lambda k: params[k].path.count("."))
    for k in order:
        _set_path(doc, params[k].path, copy.deepcopy(combo[k]))
    return doc


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep file."""
    path = Path(path)
    return parse_sweep(read_toml(path), path)


def _quote(path: str) -> str:
    return f'"{path}"' if "." in path else path


def _flatten(source: Path, table: Mapping[str, Any], prefix: str) -> dict[str, Any]:
    """Nested tables (TOML dotted keys) to dotted key paths; range tables are leaves."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        path = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict) and not any(k in RANGE_KEYS for k in value):
            if not value:
                raise InputError(source, f"sweep.vary.{_quote(path)}", "expected values")
            out.update(_flatten(source, value, path))
        else:
            out[path] = value
    return out


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _range_values(source: Path, where: str, spec: Mapping[str, Any]) -> list[Value]:
    for key in spec:
        if key not in RANGE_KEYS:
            raise InputError(
                source, f"{where}.{key}", f"unknown key; expected one of {', '.join(RANGE_KEYS)}"
            )
    for key in RANGE_KEYS:
        if key not in spec:
            raise InputError(source, f"{where}.{key}", "missing; expected a number")
        v = spec[key]
        if not _is_number(v) or not math.isfinite(v):
            raise InputError(source, f"{where}.{key}", f"expected a number, got {v!r}")
    start, stop, step = spec["start"], spec["stop"], spec["step"]
    if step <= 0:
        raise InputError(source, f"{where}.step", f"expected a number > 0, got {step!r}")
    if stop < start:
        raise InputError(source, f"{where}.stop", f"expected at least start ({start!r})")
    count = math.floor((stop - start) / step + 1e-9) + 1
    if count > RANGE_MAX_VALUES:
        raise InputError(source, where, f"{count} values; expected at most {RANGE_MAX_VALUES}")
    if all(isinstance(spec[k], int) for k in RANGE_KEYS):
        return list(range(start, start + count * step, step))
    return [float(f"{start + i * step:.12g}") for i in range(count)]


def _allowed_paths(base: Mapping[str, Any]) -> list[str]:
    paths = ["duration_s", "cycle_s", "reference.lat_deg", "reference.lon_deg"]
    gen = base.get("generator")
    if isinstance(gen, dict):
        keys = GENERATOR_KEYS.get(str(gen.get("kind")), ())
        paths += [f"generator.{k}" for k in keys if k != "kind"]
    paths += [f"logic.{k}" for k in logic_keys()]
    wind = base.get("wind")
    if isinstance(wind, dict) and "layers" not in wind:
        paths += ["wind.from_deg", "wind.speed_kt"]  # the base's uniform wind
    paths += ["surveillance", *(f"surveillance.{k}" for k in SURVEILLANCE_KEYS)]
    return paths


def _string_list(source: Path, key: str, value: Any, allowed: Sequence[str]) -> tuple[str, ...]:
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, list) or not items:
        raise InputError(source, key, f"expected a string or a non-empty array, got {value!r}")
    for i, item in enumerate(items):
        if item not in allowed:
            raise InputError(
                source,
                f"{key}[{i}]",
                f"unknown value {item!r}; expected one of {', '.join(map(repr, allowed))}",
            )
    if len(set(items)) != len(items):
        raise InputError(source, key, "duplicate values")
    return tuple(items)


def _check_name(source: Path, key: str, name: Any) -> str:
    if (
        not isinstance(name, str)
        or not name.strip()
        or any(c in name for c in "/\\,\n")
        or name in {".", ".."}
    ):
        raise InputError(source, key, f"expected a non-empty name usable as a folder, got {name!r}")
    return name


def _scenario_error(exc: InputError, source: Path, key: str) -> InputError:
    return InputError(source, key, exc.message if exc.key is None else f"{exc.key}: {exc.message}")


def parse_sweep(data: Mapping[str, Any], source: Path, base_dir: Path | None = None) -> SweepSpec:
    """Validate a sweep given as a parsed TOML document.

    ``source`` names the file in errors; ``base`` paths are relative to ``base_dir``
    (default: the folder of ``source``).
    """
    source = Path(source)
    base_dir = source.parent if base_dir is None else base_dir
    if "sweep" not in data or not isinstance(data["sweep"], dict):
        raise InputError(source, "sweep", "missing; expected a [sweep] table")
    sw: dict[str, Any] = data["sweep"]
    for key in sw:
        if key not in SWEEP_KEYS + SWEEP_TABLES:
            raise InputError(
                source,
                f"sweep.{key}",
                f"unknown key; expected one of {', '.join(SWEEP_KEYS + SWEEP_TABLES)}",
            )
    inline = {k: v for k, v in data.items() if k != "sweep"}

    # The base scenario.
    if "base" in sw:
        if inline:
            raise InputError(
                source,
                "sweep.base",
                f"given with an inline scenario ({', '.join(inline)}); expected one of them",
            )
        if not isinstance(sw["base"], str) or not sw["base"]:
            raise InputError(source, "sweep.base", f"expected a file name, got {sw['base']!r}")
        base_path = base_dir / sw["base"]
        base = read_toml(base_path)
        if "sweep" in base:
            raise InputError(source, "sweep.base", f"{base_path} is a sweep file, not a scenario")
        base_source = base_path
    else:
        if not inline:
            raise InputError(
                source, "sweep.base", "missing; expected a scenario file or an inline scenario"
            )
        base = inline
        base_source = source
    name = _check_name(source, "sweep.name", sw.get("name", source.stem))
    base_scenario = parse_scenario(base, base_source, name)  # errors name the base's keys
    description = sw.get("description", "")
    if not isinstance(description, str):
        raise InputError(source, "sweep.description", f"expected a string, got {description!r}")

    out = sw.get("out", f"reports/{name}")
    if not isinstance(out, str) or not out:
        raise InputError(source, "sweep.out", f"expected a folder name, got {out!r}")

    # Seeds.
    seeds_raw = sw.get("seeds", 1)
    if isinstance(seeds_raw, int) and not isinstance(seeds_raw, bool):
        if not 1 <= seeds_raw <= RANGE_MAX_VALUES:
            raise InputError(
                source, "sweep.seeds", f"expected a count in [1, {RANGE_MAX_VALUES}] or a list"
            )
        seeds = tuple(range(seeds_raw))
    elif isinstance(seeds_raw, dict):
        # { start, stop, step } of integers: seeds start, start + step, ... <= stop.
        values = _range_values(source, "sweep.seeds", seeds_raw)
        if not all(isinstance(v, int) and v >= 0 for v in values):
            raise InputError(
                source, "sweep.seeds", "expected integers >= 0 for start, stop and step"
            )
        seeds = tuple(v for v in values if isinstance(v, int))
    elif isinstance(seeds_raw, list) and seeds_raw:
        for i, s in enumerate(seeds_raw):
            if isinstance(s, bool) or not isinstance(s, int) or s < 0:
                raise InputError(
                    source, f"sweep.seeds[{i}]", f"expected an integer >= 0, got {s!r}"
                )
        if len(set(seeds_raw)) != len(seeds_raw):
            raise InputError(source, "sweep.seeds", "duplicate seeds")
        seeds = tuple(seeds_raw)
    else:
        raise InputError(
            source,
            "sweep.seeds",
            f"expected a count, a non-empty list or {{ start, stop, step }}, got {seeds_raw!r}",
        )

    models = _string_list(
        source,
        "sweep.models",
        sw.get("models", base_scenario.model.value),
        [m.value for m in Model],
    )
    resolvers = _string_list(
        source,
        "sweep.resolvers",
        sw.get("resolvers", base_scenario.logic.resolver.value),
        [r.value for r in Resolver],
    )
    plot = sw.get("plot", True)
    if not isinstance(plot, bool):
        raise InputError(source, "sweep.plot", f"expected true or false, got {plot!r}")

    # Varied parameters.
    vary_raw = sw.get("vary", {})
    if not isinstance(vary_raw, dict):
        raise InputError(source, "sweep.vary", f"expected a table, got {vary_raw!r}")
    allowed = _allowed_paths(base)
    params: list[Param] = []
    for path, raw in _flatten(source, vary_raw, "").items():
        where = f"sweep.vary.{_quote(path)}"
        if path in ("seed", "model", "resolver"):
            raise InputError(source, where, f"not varied here; use sweep.{path}s")
        if path not in allowed:
            if path.startswith("generator.") and "generator" not in base:
                raise InputError(source, where, "the base scenario has no [generator]")
            raise InputError(
                source, where, f"unknown key path; expected one of {', '.join(allowed)}"
            )
        if isinstance(raw, dict):
            values = _range_values(source, where, raw)
        elif isinstance(raw, list) and raw:
            values = list(raw)
        else:
            raise InputError(
                source, where, f"expected a non-empty array or {{start, stop, step}}, got {raw!r}"
            )
        if len({format_value(v) for v in values}) != len(values):
            raise InputError(source, where, "duplicate values")
        for i, v in enumerate(values):
            table_ok = isinstance(v, dict) and (
                path.startswith("generator.") or path == "surveillance"
            )
            if not isinstance(v, int | float | str | bool) and not table_ok:
                raise InputError(source, f"{where}[{i}]", f"expected a single value, got {v!r}")
            try:
                parse_scenario(_apply(base, [Param(path, "", (v,))], [v], {}), base_source, name)
            except InputError as exc:
                raise _scenario_error(exc, source, f"{where}[{i}]") from None
        params.append(Param(path, path.rpartition(".")[2], tuple(values)))
    # Column names: the leaf key unless two parameters share it (then the whole path).
    leaves = [p.column for p in params]
    params = [
        p
        if leaves.count(p.column) == 1 and p.column not in FIXED_COLUMNS
        else Param(p.path, p.path.replace(".", "_"), p.values)
        for p in params
    ]

    # Named logic configurations.
    configs_raw = sw.get("configs", {"base": {}})
    if not isinstance(configs_raw, dict) or not configs_raw:
        raise InputError(
            source, "sweep.configs", f"expected tables of [logic] keys, got {configs_raw!r}"
        )
    varied_logic = {p.path.removeprefix("logic.") for p in params if p.path.startswith("logic.")}
    configs: list[tuple[str, dict[str, Any]]] = []
    for cname, overrides in configs_raw.items():
        where = f"sweep.configs.{cname}"
        _check_name(source, where, cname)
        if not isinstance(overrides, dict):
            raise InputError(source, where, f"expected a table of [logic] keys, got {overrides!r}")
        for key in overrides:
            if key in varied_logic:
                raise InputError(source, f"{where}.{key}", "also varied in sweep.vary")
        try:
            parse_scenario(_apply(base, [], [], overrides), base_source, name)
        except InputError as exc:
            key = exc.key or ""
            key = key.removeprefix("logic.") if key.startswith("logic.") else key
            raise InputError(source, f"{where}.{key}" if key else where, exc.message) from None
        configs.append((cname, dict(overrides)))

    return SweepSpec(
        name=name,
        description=description,
        source=source,
        out_dir=Path(out),
        seeds=seeds,
        models=models,
        resolvers=resolvers,
        params=tuple(params),
        configs=tuple(configs),
        plot=plot,
        base=dict(base),
    )
