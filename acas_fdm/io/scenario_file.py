"""Scenario files: TOML in, a validated :class:`~acas_fdm.scenario.Scenario` (SI) out.

Units are in the key names at this edge (NM, ft, kt, ft/min, s, deg) and converted to SI
here. Every problem is one :class:`~acas_fdm.errors.InputError` naming the file, the key
path (``aircraft[1].speed_kt``, ``logic.range_nm``, ``aircraft[0].route[2].alt_ft``) and
what was expected; an altitude above the type's ceiling (``ceiling_ft`` of its
``aircraft_configs/`` file, its maximum operating altitude) is one too. The format::

    name = "headon"          # optional, default: the file stem
    description = "..."
    duration_s = 900.0       # default 1200
    cycle_s = 1.0            # default 1
    seed = 1                 # default 0
    model = "jsbsim"         # "jsbsim" (default) | "pointmass"
    resolver = "sff"         # "sff" (default) | "repulsive" | "mvp" | "vo" | "none"
    weight = 1.0             # the encounter's weight in a set (default 1)
    notes = "..."            # what a generator drew (written by --dump)
    [reference]              # optional: lat_deg, lon_deg of the frame origin
    [logic]                  # every LogicParams field, unit suffix at the edge (LOGIC_KEYS)
    [[aircraft]]             # id, type, equipage, address, x_nm, y_nm, alt_ft, heading_deg,
                             # speed_kt, vs_fpm, planned_vs_fpm, route = [{x_nm, y_nm, alt_ft}]
    [generator]              # instead of [[aircraft]]: kind = "polygon", n, radius_nm, ...
    [surveillance]           # optional (SURVEILLANCE_KEYS): nacp, nacv, latency_s, ...; each
                             # [[aircraft]] may carry its own surveillance table
    [wind]                   # optional: from_deg, speed_kt (uniform), or
                             # layers = [{ alt_ft, from_deg, speed_kt }, ...] (by altitude)
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields, replace
from enum import Enum
from pathlib import Path
from typing import Any, TypeVar

from acas_fdm import generators
from acas_fdm.aircraft import available_types, load_type
from acas_fdm.encounters.parametric import END_MARGIN_S, Dist, EncounterParams, encounter
from acas_fdm.errors import InputError
from acas_fdm.logic.params import LogicParams, Resolver
from acas_fdm.scenario import (
    AircraftSpec,
    Equipage,
    Model,
    OutputOptions,
    ReportFormat,
    Scenario,
    Waypoint,
)
from acas_fdm.surveillance import OwnSource, SurveillanceConfig
from acas_fdm.tomlfile import read_toml
from acas_fdm.units import DEG, FPM, FT, KT, NM
from acas_fdm.wind import Wind, WindLayer

E = TypeVar("E", bound=Enum)

_DEFAULTS: dict[str, Any] = {f.name: f.default for f in fields(Scenario)}

# Limits of the values a scenario may hold (at the edge, in the key's unit).
SPEED_MAX_KT = 700.0
ALT_MAX_FT = 60_000.0
VS_MAX_FPM = 10_000.0
COORD_MAX_NM = 2_000.0
CYCLE_MAX_S = 60.0
ADDRESS_MAX = 0xFFFFFF
POLYGON_N_MAX = 10_000
DEFAULT_PLANNED_VS_FPM = 1500.0


@dataclass(frozen=True, slots=True)
class _Range:
    """An interval of accepted values; None is unbounded."""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False

    def contains(self, v: float) -> bool:
        if self.lo is not None and (v < self.lo or (self.lo_open and v == self.lo)):
            return False
        return not (self.hi is not None and (v > self.hi or (self.hi_open and v == self.hi)))

    def describe(self) -> str:
        if self.lo is None and self.hi is None:
            return "a finite number"
        if self.hi is None:
            return f"a number {'>' if self.lo_open else '>='} {_fmt(self.lo)}"
        if self.lo is None:
            return f"a number {'<' if self.hi_open else '<='} {_fmt(self.hi)}"
        left = "(" if self.lo_open else "["
        right = ")" if self.hi_open else "]"
        return f"a number in {left}{_fmt(self.lo)}, {_fmt(self.hi)}{right}"


def _fmt(v: float | None) -> str:
    if v is None:
        return ""
    return f"{v:g}" if v != int(v) or abs(v) < 1e6 else f"{int(v):_}"


ANY = _Range()
POSITIVE = _Range(0.0, None, lo_open=True)
NON_NEGATIVE = _Range(0.0, None)
SPEED_KT = _Range(0.0, SPEED_MAX_KT, lo_open=True)
ALT_FT = _Range(0.0, ALT_MAX_FT)
COORD_NM = _Range(-COORD_MAX_NM, COORD_MAX_NM)
COURSE_DEG = _Range(0.0, 180.0, lo_open=True)

# [logic] numbers: key at the edge -> (LogicParams field, factor to SI, accepted range, unit).
LOGIC_NUMBERS: dict[str, tuple[str, float, _Range, str]] = {
    "tau0_s": ("tau0_s", 1.0, POSITIVE, "s"),
    "s0_s": ("s0_s", 1.0, POSITIVE, "s"),
    "h0_nm": ("h0_m", NM, POSITIVE, "NM"),
    "v0_ft": ("v0_m", FT, POSITIVE, "ft"),
    "range_nm": ("range_m", NM, NON_NEGATIVE, "NM"),
    "ratio_k": ("ratio_k", 1.0, _Range(1.0, None, lo_open=True), ""),
    "vmax_kt": ("vmax_mps", KT, POSITIVE, "kt"),
    "eta_tau_mps2": ("eta_tau_mps2", 1.0, NON_NEGATIVE, "m/s^2"),
    "eta_s_mps2": ("eta_s_mps2", 1.0, NON_NEGATIVE, "m/s^2"),
    "eta_d_mps2": ("eta_d_mps2", 1.0, NON_NEGATIVE, "m/s^2"),
    "passive_factor": ("passive_factor", 1.0, POSITIVE, ""),
    "tie_tolerance": ("tie_tolerance", 1.0, _Range(0.0, 1.0, hi_open=True), ""),
    "vs_threshold_fpm": ("vs_threshold_mps", FPM, NON_NEGATIVE, "ft/min"),
    "att_time_constant_s": ("att_time_constant_s", 1.0, POSITIVE, "s"),
    "att_alt_gain_per_s": ("att_alt_gain_per_s", 1.0, POSITIVE, "1/s"),
    "att_vs_time_constant_s": ("att_vs_time_constant_s", 1.0, POSITIVE, "s"),
    "att_accel_max_mps2": ("att_accel_max_mps2", 1.0, POSITIVE, "m/s^2"),
    "grad_guard": ("grad_guard", 1.0, NON_NEGATIVE, ""),
    "vertical_band_ft": ("vertical_band_m", FT, NON_NEGATIVE, "ft"),
    "vertical_band_seen_ft": ("vertical_band_seen_m", FT, NON_NEGATIVE, "ft"),
    "vertical_band_crowd_ft": ("vertical_band_crowd_m", FT, NON_NEGATIVE, "ft"),
    "split_room_ft": ("split_room_m", FT, NON_NEGATIVE, "ft"),
    "release_gap_capture_ft": ("release_gap_capture_m", FT, NON_NEGATIVE, "ft"),
    "hold_level_closure_fpm": ("hold_level_closure_mps", FPM, NON_NEGATIVE, "ft/min"),
    "att_course_error_max_deg": ("att_course_error_max_rad", DEG, COURSE_DEG, "deg"),
}
_LOGIC_TOP_LEVEL = {"resolver"}  # LogicParams fields set from top-level keys


def _logic_generic_fields() -> dict[str, Any]:
    """LogicParams fields with no entry above: key = field name (SI), kind from the default.

    New logic options (enums, booleans, SI numbers) are readable without touching this file.
    """
    mapped = {spec[0] for spec in LOGIC_NUMBERS.values()} | _LOGIC_TOP_LEVEL
    defaults = LogicParams()
    return {
        f.name: getattr(defaults, f.name)
        for f in fields(LogicParams)
        if f.name not in mapped and not f.name.startswith("_")
    }


def logic_keys() -> list[str]:
    """Every key [logic] accepts."""
    return sorted(set(LOGIC_NUMBERS) | set(_logic_generic_fields()))


TOP_KEYS = (
    "name",
    "description",
    "duration_s",
    "cycle_s",
    "seed",
    "model",
    "resolver",
    "weight",
    "notes",
    "reference",
    "logic",
    "surveillance",
    "aircraft",
    "generator",
    "output",
    "wind",
)
WIND_KEYS = ("from_deg", "speed_kt", "layers")
WIND_LAYER_KEYS = ("alt_ft", "from_deg", "speed_kt")
WIND_SPEED_MAX_KT = 300.0
OUTPUT_KEYS = ("trajectory_every_s", "format")
REFERENCE_KEYS = ("lat_deg", "lon_deg")
AIRCRAFT_KEYS = (
    "id",
    "type",
    "equipage",
    "address",
    "x_nm",
    "y_nm",
    "alt_ft",
    "heading_deg",
    "speed_kt",
    "vs_fpm",
    "planned_vs_fpm",
    "route",
    "surveillance",
)
WAYPOINT_KEYS = ("x_nm", "y_nm", "alt_ft")
POLYGON_KEYS = (
    "kind",
    "n",
    "radius_nm",
    "speed_kt",
    "alt_choices_ft",
    "centre_alt_ft",
    "vs_spread",
    "type",
    "equipage",
)
ENCOUNTER_KEYS = (
    "kind",
    "intruders",
    "types",
    "alt_ft",
    "crossing_deg",
    "hmd_nm",
    "vmd_ft",
    "tcpa_s",
    "speed_kt",
    "vs_fpm",
    "level_fraction",
    "passive_fraction",
    "after_s",
    "vertical_after_s",
    "alt_min_ft",
    "min_start_separation_nm",
    "max_draws",
)
LINCOLN_KEYS = (
    "kind",
    "types",
    "passive_fraction",
    "layers",
    "lead_s",
    "after_s",
    "max_draws",
)
TRAFFIC_KEYS = (
    "kind",
    "n",
    "area_per_aircraft_nm2",
    "route_nm",
    "levels",
    "fl_min",
    "fl_max",
    "types",
    "type_weights",
    "speed_kt",
    "passive_fraction",
    "min_start_separation_nm",
)
TRAFFIC_LEVELS = ("random", "semicircular")
TRAFFIC_N_MAX = 100_000
TRAFFIC_AREA_NM2 = 625.0  # default area per aircraft: one aircraft per 25 NM x 25 NM
# Generator kinds and the keys of each (sweeps may vary any of them but ``kind``).
GENERATOR_KEYS: dict[str, tuple[str, ...]] = {
    "polygon": POLYGON_KEYS,
    "encounter": ENCOUNTER_KEYS,
    "lincoln": LINCOLN_KEYS,
    "traffic": TRAFFIC_KEYS,
}
GENERATOR_KINDS = tuple(GENERATOR_KEYS)
DIST_KEYS = ("min", "max")
INTRUDERS_MAX = 16
MAX_DRAWS_MAX = 1_000_000


@dataclass(frozen=True, slots=True, kw_only=True)
class Generated:
    """What a generator gives: the aircraft, and what the scenario takes from it when the
    file does not say (its duration), its weight and a description of the draw."""

    aircraft: tuple[AircraftSpec, ...]
    duration_s: float | None = None
    weight: float = 1.0
    notes: str = ""


@dataclass(frozen=True, slots=True)
class _Table:
    """A TOML table with its key path, for reading values with one-line errors."""

    source: Path
    data: Mapping[str, Any]
    prefix: str = ""

    def path(self, key: str) -> str:
        return f"{self.prefix}.{key}" if self.prefix else key

    def error(self, key: str | None, message: str) -> InputError:
        where = self.prefix if key is None else self.path(key)
        return InputError(self.source, where or None, message)

    def check_keys(self, allowed: Iterable[str]) -> None:
        allowed = list(allowed)
        for key in self.data:
            if key not in allowed:
                raise self.error(key, f"unknown key; expected one of {', '.join(allowed)}")

    def sub(self, key: str, index: int | None = None) -> _Table:
        """The table at ``key`` (or ``key[index]`` inside the array at ``key``)."""
        if index is None:
            value = self.data[key]
            where = self.path(key)
        else:
            value = self.data[key][index]
            where = f"{self.path(key)}[{index}]"
        if not isinstance(value, dict):
            raise InputError(self.source, where, f"expected a table, got {value!r}")
        return _Table(self.source, value, where)

    def number(
        self, key: str, default: float | None = None, *, ok: _Range = ANY, unit: str = ""
    ) -> float:
        expected = ok.describe() + (f" {unit}" if unit else "")
        if key not in self.data:
            if default is None:
                raise self.error(key, f"missing; expected {expected}")
            return default
        v = self.data[key]
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.error(key, f"expected {expected}, got {v!r}")
        v = float(v)
        if not math.isfinite(v) or not ok.contains(v):
            raise self.error(key, f"expected {expected}, got {v:g}")
        return v

    def integer(self, key: str, default: int, *, lo: int, hi: int | None = None) -> int:
        expected = f"an integer >= {lo}" if hi is None else f"an integer in [{lo}, {hi}]"
        if key not in self.data:
            return default
        v = self.data[key]
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.error(key, f"expected {expected}, got {v!r}")
        if v < lo or (hi is not None and v > hi):
            raise self.error(key, f"expected {expected}, got {v}")
        return v

    def string(self, key: str, default: str | None = None) -> str:
        if key not in self.data:
            if default is None:
                raise self.error(key, "missing; expected a string")
            return default
        v = self.data[key]
        if not isinstance(v, str):
            raise self.error(key, f"expected a string, got {v!r}")
        return v

    def boolean(self, key: str, default: bool) -> bool:
        if key not in self.data:
            return default
        v = self.data[key]
        if not isinstance(v, bool):
            raise self.error(key, f"expected true or false, got {v!r}")
        return v

    def enum(self, key: str, cls: type[E], default: E) -> E:
        allowed = ", ".join(repr(m.value) for m in cls)
        if key not in self.data:
            return default
        v = self.data[key]
        for member in cls:
            if v == member.value and isinstance(v, type(member.value)):
                return member
        raise self.error(key, f"unknown value {v!r}; expected one of {allowed}")

    def array(self, key: str) -> list[Any]:
        if key not in self.data:
            raise self.error(key, "missing; expected an array")
        v = self.data[key]
        if not isinstance(v, list):
            raise self.error(key, f"expected an array, got {v!r}")
        return v


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate one scenario file (TOML)."""
    path = Path(path)
    data = read_toml(path)
    return parse_scenario(data, path, path.stem)


def parse_scenario(data: Mapping[str, Any], source: Path, name_default: str) -> Scenario:
    """Validate a scenario given as a parsed TOML document (e.g. a sweep's modified copy).

    ``source`` names the file in error messages; ``name_default`` is the name when the
    document has no ``name`` key.
    """
    top = _Table(Path(source), data)
    top.check_keys(TOP_KEYS)
    name = top.string("name", name_default)
    if not name.strip() or any(c in name for c in "/\\") or name in {".", ".."}:
        raise top.error("name", f"expected a non-empty name usable as a folder, got {name!r}")
    description = top.string("description", "")
    duration_s = top.number("duration_s", _DEFAULTS["duration_s"], ok=POSITIVE, unit="s")
    cycle_s = top.number(
        "cycle_s", _DEFAULTS["cycle_s"], ok=_Range(0.0, CYCLE_MAX_S, lo_open=True), unit="s"
    )
    if cycle_s > duration_s:
        raise top.error("cycle_s", f"expected at most duration_s ({duration_s:g} s)")
    seed = top.integer("seed", 0, lo=0)
    model = top.enum("model", Model, Model.JSBSIM)
    resolver = top.enum("resolver", Resolver, Resolver.SFF)
    weight = top.number("weight", 1.0, ok=POSITIVE)
    notes = top.string("notes", "")

    ref_lat_deg, ref_lon_deg = _DEFAULTS["ref_lat_deg"], _DEFAULTS["ref_lon_deg"]
    if "reference" in data:
        ref = top.sub("reference")
        ref.check_keys(REFERENCE_KEYS)
        ref_lat_deg = ref.number("lat_deg", ref_lat_deg, ok=_Range(-89.0, 89.0), unit="deg")
        ref_lon_deg = ref.number("lon_deg", ref_lon_deg, ok=_Range(-180.0, 180.0), unit="deg")

    logic = _parse_logic(top.sub("logic") if "logic" in data else _Table(top.source, {}, "logic"))
    output = _parse_output(top.sub("output"), cycle_s) if "output" in data else OutputOptions()
    logic = replace(logic, resolver=resolver)
    surveillance_raw: dict[str, Any] = {}
    surveillance: SurveillanceConfig | None = None
    if "surveillance" in data:
        surveillance_raw = _surveillance_values(top.sub("surveillance"), {})
        surveillance = _surveillance_config(top.sub("surveillance"), surveillance_raw)
    wind = _parse_wind(top.sub("wind")) if "wind" in data else None

    has_aircraft, has_generator = "aircraft" in data, "generator" in data
    if has_aircraft == has_generator:
        which = "both" if has_aircraft else "neither"
        raise InputError(
            top.source,
            None,
            f"{which} of [[aircraft]] and [generator] given; expected exactly one of them",
        )
    types = available_types()
    generated = Generated(aircraft=())
    if has_aircraft:
        aircraft = _parse_aircraft_list(top, types)
    else:
        generated = _parse_generator(top.sub("generator"), seed, types, duration_s)
        aircraft = generated.aircraft
        if "duration_s" not in data and generated.duration_s is not None:
            duration_s = generated.duration_s
            if cycle_s > duration_s:
                raise top.error(
                    "cycle_s", f"expected at most the generated duration_s ({duration_s:g} s)"
                )

    if has_aircraft:
        aircraft = _aircraft_surveillance(top, aircraft, surveillance_raw)
    return Scenario(
        name=name,
        description=description,
        source=Path(source),
        ref_lat_deg=ref_lat_deg,
        ref_lon_deg=ref_lon_deg,
        duration_s=duration_s,
        cycle_s=cycle_s,
        seed=seed,
        model=model,
        logic=logic,
        aircraft=aircraft,
        weight=generated.weight if has_generator else weight,
        notes=generated.notes if has_generator else notes,
        surveillance=surveillance,
        output=output,
        wind=wind,
    )


def _parse_wind(t: _Table) -> Wind:
    """``[wind]``: uniform (``from_deg``, ``speed_kt``) or ``layers`` by altitude (strictly
    increasing ``alt_ft``; the wind vector is interpolated between them, constant beyond)."""
    t.check_keys(WIND_KEYS)
    direction = _Range(0.0, 360.0)
    speed = _Range(0.0, WIND_SPEED_MAX_KT)
    if "layers" in t.data:
        for key in ("from_deg", "speed_kt"):
            if key in t.data:
                raise t.error(key, "expected either from_deg and speed_kt, or layers, not both")
        raw = t.array("layers")
        if not raw:
            raise t.error("layers", "empty array; expected [{ alt_ft, from_deg, speed_kt }, ...]")
        layers: list[WindLayer] = []
        for i in range(len(raw)):
            lt = t.sub("layers", i)
            lt.check_keys(WIND_LAYER_KEYS)
            alt_ft = lt.number("alt_ft", ok=ALT_FT, unit="ft")
            if layers and alt_ft * FT <= layers[-1].alt_m:
                prev_ft = layers[-1].alt_m / FT
                raise lt.error("alt_ft", f"expected above the layer before ({prev_ft:g} ft)")
            layers.append(
                WindLayer(
                    alt_m=alt_ft * FT,
                    from_rad=lt.number("from_deg", ok=direction, unit="deg") * DEG,
                    speed_mps=lt.number("speed_kt", ok=speed, unit="kt") * KT,
                )
            )
        return Wind(layers=tuple(layers), uniform=False)
    speed_kt = t.number("speed_kt", ok=speed, unit="kt")
    from_deg = t.number("from_deg", 0.0 if speed_kt == 0.0 else None, ok=direction, unit="deg")
    return Wind.constant(from_deg * DEG, speed_kt * KT)


def _wind_to_dict(wind: Wind) -> dict[str, Any]:
    if wind.uniform:
        (layer,) = wind.layers
        return {"from_deg": layer.from_rad / DEG, "speed_kt": layer.speed_mps / KT}
    return {
        "layers": [
            {"alt_ft": x.alt_m / FT, "from_deg": x.from_rad / DEG, "speed_kt": x.speed_mps / KT}
            for x in wind.layers
        ]
    }


def _parse_output(t: _Table, cycle_s: float) -> OutputOptions:
    t.check_keys(OUTPUT_KEYS)
    every_s: float | None = None
    if "trajectory_every_s" in t.data:
        every_s = t.number("trajectory_every_s", ok=POSITIVE, unit="s")
        ratio = every_s / cycle_s
        if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise t.error(
                "trajectory_every_s",
                f"expected a whole multiple of cycle_s ({cycle_s:g} s), got {every_s:g}",
            )
    return OutputOptions(
        trajectory_every_s=every_s,
        format=t.enum("format", ReportFormat, ReportFormat.CSV),
    )


def _parse_logic(t: _Table) -> LogicParams:
    generic = _logic_generic_fields()
    t.check_keys(logic_keys())
    defaults = LogicParams()
    values: dict[str, Any] = {}
    for key, (field_name, factor, ok, unit) in LOGIC_NUMBERS.items():
        if key in t.data:
            values[field_name] = t.number(key, ok=ok, unit=unit) * factor
    for key, default in generic.items():
        if key not in t.data:
            continue
        if isinstance(default, Enum):
            values[key] = t.enum(key, type(default), default)
        elif isinstance(default, bool):
            values[key] = t.boolean(key, default)
        elif isinstance(default, int):
            values[key] = t.integer(key, default, lo=-(2**63))
        elif isinstance(default, float):
            values[key] = t.number(key)
        elif isinstance(default, str):
            values[key] = t.string(key)
        else:  # pragma: no cover - a field type this reader does not know yet
            raise t.error(key, "this logic option cannot be set from a scenario file")
    return replace(defaults, **values)


# [surveillance] numbers: key at the edge -> (SurveillanceConfig field, factor to SI, range,
# unit); nacp and nacv are integers, own_source a string. acas_fdm/surveillance.py says which
# keys belong to the transmitter, the receiver and the own navigation.
SURVEILLANCE_NUMBERS: dict[str, tuple[str, float, _Range, str]] = {
    "position_sigma_m": ("position_sigma_m", 1.0, NON_NEGATIVE, "m"),
    "velocity_sigma_mps": ("velocity_sigma_mps", 1.0, NON_NEGATIVE, "m/s"),
    "altitude_sigma_m": ("altitude_sigma_m", 1.0, NON_NEGATIVE, "m"),
    "vertical_rate_sigma_mps": ("vertical_rate_sigma_mps", 1.0, NON_NEGATIVE, "m/s"),
    "correlation_s": ("correlation_s", 1.0, NON_NEGATIVE, "s"),
    "update_s": ("update_s", 1.0, _Range(0.0, 60.0, lo_open=True), "s"),
    "latency_s": ("latency_s", 1.0, _Range(0.0, 60.0), "s"),
    "drop_probability": ("drop_probability", 1.0, _Range(0.0, 1.0), ""),
    "range_nm": ("range_m", NM, POSITIVE, "NM"),
    "coast_s": ("coast_s", 1.0, _Range(0.0, 600.0), "s"),
    "warmup_s": ("warmup_s", 1.0, _Range(0.0, 3600.0), "s"),
    "track_accel_psd_m2ps3": ("track_accel_psd_m2ps3", 1.0, NON_NEGATIVE, "m^2/s^3"),
    "own_position_sigma_m": ("own_position_sigma_m", 1.0, NON_NEGATIVE, "m"),
    "own_velocity_sigma_mps": ("own_velocity_sigma_mps", 1.0, NON_NEGATIVE, "m/s"),
    "own_altitude_sigma_m": ("own_altitude_sigma_m", 1.0, NON_NEGATIVE, "m"),
    "own_vertical_rate_sigma_mps": ("own_vertical_rate_sigma_mps", 1.0, NON_NEGATIVE, "m/s"),
}
SURVEILLANCE_INTEGERS: dict[str, tuple[int, int]] = {"nacp": (1, 11), "nacv": (1, 4)}
SURVEILLANCE_KEYS = (*SURVEILLANCE_INTEGERS, *SURVEILLANCE_NUMBERS, "own_source")
# One table gives one key of each pair; a table naming either replaces the inherited one.
SURVEILLANCE_EXCLUSIVE = (("nacp", "position_sigma_m"), ("nacv", "velocity_sigma_mps"))


def _surveillance_values(t: _Table, inherited: Mapping[str, Any]) -> dict[str, Any]:
    """The SurveillanceConfig fields ``t`` gives, over ``inherited`` (an aircraft's table
    over the scenario's)."""
    t.check_keys(SURVEILLANCE_KEYS)
    values = dict(inherited)
    for pair in SURVEILLANCE_EXCLUSIVE:
        given = [k for k in pair if k in t.data]
        if len(given) == 2:
            raise t.error(pair[1], f"expected {pair[0]} or {pair[1]}, not both")
        if given:
            for k in pair:
                values.pop(k, None)
    for key, (lo, hi) in SURVEILLANCE_INTEGERS.items():
        if key in t.data:
            values[key] = t.integer(key, 0, lo=lo, hi=hi)
    for key, (name, factor, ok, unit) in SURVEILLANCE_NUMBERS.items():
        if key in t.data:
            values[name] = t.number(key, ok=ok, unit=unit) * factor
    if "own_source" in t.data:
        values["own_source"] = t.enum("own_source", OwnSource, OwnSource.INDEPENDENT)
    return values


def _surveillance_config(t: _Table, values: Mapping[str, Any]) -> SurveillanceConfig:
    try:
        return SurveillanceConfig(**values)
    except ValueError as exc:
        raise t.error(None, f"expected a consistent surveillance table: {exc}") from None


def _aircraft_surveillance(
    top: _Table, aircraft: tuple[AircraftSpec, ...], base: Mapping[str, Any]
) -> tuple[AircraftSpec, ...]:
    """Each [[aircraft]]'s own ``surveillance`` table, merged over the scenario's."""
    out = []
    for i, spec in enumerate(aircraft):
        t = top.sub("aircraft", i)
        if "surveillance" in t.data:
            st = t.sub("surveillance")
            config = _surveillance_config(st, _surveillance_values(st, base))
            spec = replace(spec, surveillance=config)
        out.append(spec)
    return tuple(out)


def _surveillance_doc(
    config: SurveillanceConfig | None, base: SurveillanceConfig | None
) -> dict[str, Any]:
    """``{"surveillance": table}`` for :func:`scenario_to_dict` (``{}`` for None): the
    scenario's fields not at their defaults, or an aircraft's that differ from ``base``, the
    scenario's (an aircraft's nacp replaces the inherited position_sigma_m and the other way
    round, so writing the one it has is enough)."""
    if config is None:
        return {}
    ref = base if base is not None else SurveillanceConfig()
    table: dict[str, Any] = {}
    for key in SURVEILLANCE_INTEGERS:
        v = getattr(config, key)
        if v is not None and v != getattr(ref, key):
            table[key] = v
    for key, (name, factor, _, _) in SURVEILLANCE_NUMBERS.items():
        v = getattr(config, name)
        if v is not None and v != getattr(ref, name) and math.isfinite(v):
            table[key] = v / factor
    if config.own_source is not ref.own_source:
        table["own_source"] = config.own_source.value
    return {"surveillance": table}


def _aircraft_type(t: _Table, key: str, types: list[str], default: str | None = None) -> str:
    name = t.string(key, default)
    if name not in types:
        known = ", ".join(types) or "(none)"
        raise t.error(key, f"unknown aircraft type {name!r}; expected one of {known}")
    return name


def _check_ceiling(t: _Table, key: str, alt_ft: float, type_name: str) -> None:
    """An altitude above the type's maximum operating altitude is an error at ``key``."""
    ceiling_ft = round(load_type(type_name).envelope.ceiling_m / FT, 6)
    if alt_ft > ceiling_ft:
        raise t.error(
            key,
            f"expected at most {ceiling_ft:g} ft (the {type_name} ceiling, its maximum"
            f" operating altitude), got {alt_ft:g}",
        )


def _parse_aircraft_list(top: _Table, types: list[str]) -> tuple[AircraftSpec, ...]:
    raw = top.data["aircraft"]
    if not isinstance(raw, list) or not raw:
        raise top.error("aircraft", "expected one or more [[aircraft]] tables")
    parsed: list[tuple[AircraftSpec, int | None]] = []
    seen_ids: dict[str, int] = {}
    seen_addresses: dict[int, int] = {}
    for i in range(len(raw)):
        t = top.sub("aircraft", i)
        spec, address = _parse_aircraft(t, types)
        if spec.aircraft_id in seen_ids:
            raise t.error(
                "id",
                f"duplicate id {spec.aircraft_id!r} (also aircraft[{seen_ids[spec.aircraft_id]}]);"
                " expected unique ids",
            )
        seen_ids[spec.aircraft_id] = i
        if address is not None:
            if address in seen_addresses:
                raise t.error(
                    "address",
                    f"duplicate address 0x{address:06X} (also aircraft[{seen_addresses[address]}]);"
                    " expected unique 24-bit addresses",
                )
            seen_addresses[address] = i
        parsed.append((spec, address))
    # Aircraft without an address get ADDRESS_BASE + index, skipping the ones taken.
    taken = set(seen_addresses)
    out = []
    for i, (spec, address) in enumerate(parsed):
        if address is None:
            address = (generators.ADDRESS_BASE + i) & ADDRESS_MAX
            while address in taken:
                address = (address + 1) & ADDRESS_MAX
            taken.add(address)
        out.append(replace(spec, address=address))
    return tuple(out)


def _parse_aircraft(t: _Table, types: list[str]) -> tuple[AircraftSpec, int | None]:
    t.check_keys(AIRCRAFT_KEYS)
    aircraft_id = t.string("id")
    if not aircraft_id.strip() or aircraft_id != aircraft_id.strip() or "," in aircraft_id:
        raise t.error(
            "id", f"expected a non-empty id without commas or outer spaces, got {aircraft_id!r}"
        )
    type_name = _aircraft_type(t, "type", types)
    equipage = t.enum("equipage", Equipage, Equipage.COOPERATIVE)
    address: int | None = None
    if "address" in t.data:
        address = t.integer("address", 0, lo=0, hi=ADDRESS_MAX)
    x_nm = t.number("x_nm", ok=COORD_NM, unit="NM")
    y_nm = t.number("y_nm", ok=COORD_NM, unit="NM")
    alt_ft = t.number("alt_ft", ok=ALT_FT, unit="ft")
    _check_ceiling(t, "alt_ft", alt_ft, type_name)
    speed_kt = t.number("speed_kt", ok=SPEED_KT, unit="kt")
    vs_fpm = t.number("vs_fpm", 0.0, ok=_Range(-VS_MAX_FPM, VS_MAX_FPM), unit="ft/min")
    planned_vs_fpm = t.number(
        "planned_vs_fpm",
        max(abs(vs_fpm), DEFAULT_PLANNED_VS_FPM),
        ok=_Range(0.0, VS_MAX_FPM, lo_open=True),
        unit="ft/min",
    )
    route = _parse_route(t, alt_ft, type_name)
    pos_m = (x_nm * NM, y_nm * NM, alt_ft * FT)
    if "heading_deg" in t.data:
        heading_rad = t.number("heading_deg", ok=_Range(0.0, 360.0), unit="deg") * DEG
        heading_rad = math.fmod(heading_rad, 2.0 * math.pi)
    else:
        de, dn = route[0].east_m - pos_m[0], route[0].north_m - pos_m[1]
        if math.hypot(de, dn) < 1.0:
            raise t.error(
                "heading_deg",
                "missing; expected a heading when the first waypoint is at the start position",
            )
        heading_rad = math.atan2(de, dn) % (2.0 * math.pi)
    spec = AircraftSpec(
        aircraft_id=aircraft_id,
        type_name=type_name,
        equipage=equipage,
        address=0 if address is None else address,
        pos_m=pos_m,
        heading_rad=heading_rad,
        speed_mps=speed_kt * KT,
        vs_mps=vs_fpm * FPM,
        planned_vs_mps=planned_vs_fpm * FPM,
        route=route,
    )
    return spec, address


def _parse_route(t: _Table, start_alt_ft: float, type_name: str) -> tuple[Waypoint, ...]:
    raw = t.array("route")
    if not raw:
        raise t.error("route", "empty route; expected at least one waypoint {x_nm, y_nm}")
    waypoints = []
    alt_ft = start_alt_ft
    for j in range(len(raw)):
        w = t.sub("route", j)
        w.check_keys(WAYPOINT_KEYS)
        x_nm = w.number("x_nm", ok=COORD_NM, unit="NM")
        y_nm = w.number("y_nm", ok=COORD_NM, unit="NM")
        alt_ft = w.number("alt_ft", alt_ft, ok=ALT_FT, unit="ft")
        _check_ceiling(w, "alt_ft", alt_ft, type_name)
        waypoints.append(Waypoint(east_m=x_nm * NM, north_m=y_nm * NM, alt_m=alt_ft * FT))
    return tuple(waypoints)


def _parse_generator(t: _Table, seed: int, types: list[str], duration_s: float) -> Generated:
    kind = t.string("kind")
    if kind not in GENERATOR_KINDS:
        allowed = ", ".join(repr(k) for k in GENERATOR_KINDS)
        raise t.error("kind", f"unknown generator {kind!r}; expected one of {allowed}")
    t.check_keys(GENERATOR_KEYS[kind])
    if kind == "encounter":
        return _parse_encounter(t, seed, types)
    if kind == "lincoln":
        return _parse_lincoln(t, seed, types)
    if kind == "traffic":
        return _parse_traffic(t, seed, types, duration_s)
    return Generated(aircraft=_parse_polygon(t, seed, types))


def _parse_polygon(t: _Table, seed: int, types: list[str]) -> tuple[AircraftSpec, ...]:
    if "n" not in t.data:
        raise t.error("n", f"missing; expected an integer in [2, {POLYGON_N_MAX}]")
    n = t.integer("n", 0, lo=2, hi=POLYGON_N_MAX)
    radius_nm = t.number("radius_nm", 90.0, ok=_Range(0.0, COORD_MAX_NM, lo_open=True), unit="NM")
    speed_kt = t.number("speed_kt", 420.0, ok=SPEED_KT, unit="kt")
    if "alt_choices_ft" in t.data:
        raw = t.array("alt_choices_ft")
        if not raw:
            raise t.error("alt_choices_ft", "expected at least one altitude")
        choices = _Table(t.source, {str(j): v for j, v in enumerate(raw)}, "")
        alt_choices_ft = []
        for j in range(len(raw)):
            try:
                alt_choices_ft.append(choices.number(str(j), ok=ALT_FT, unit="ft"))
            except InputError as exc:
                raise t.error(f"alt_choices_ft[{j}]", exc.message) from None
    else:
        alt_choices_ft = [26_000.0, 34_000.0]
    centre_alt_ft = t.number("centre_alt_ft", 30_000.0, ok=ALT_FT, unit="ft")
    vs_spread = t.number("vs_spread", 1.6, ok=_Range(1.0, 100.0))
    type_name = _aircraft_type(t, "type", types, "A320")
    for j, alt_ft in enumerate(alt_choices_ft):
        _check_ceiling(t, f"alt_choices_ft[{j}]", alt_ft, type_name)
    _check_ceiling(t, "centre_alt_ft", centre_alt_ft, type_name)
    equipage = t.enum("equipage", Equipage, Equipage.COOPERATIVE)
    return generators.polygon(
        n,
        radius_m=radius_nm * NM,
        speed_mps=speed_kt * KT,
        alt_choices_m=[a * FT for a in alt_choices_ft],
        centre_alt_m=centre_alt_ft * FT,
        vs_spread=vs_spread,
        seed=seed,
        type_name=type_name,
        equipage=equipage,
    )


def _parse_traffic(t: _Table, seed: int, types: list[str], duration_s: float) -> Generated:
    if "n" not in t.data:
        raise t.error("n", f"missing; expected an integer in [1, {TRAFFIC_N_MAX}]")
    n = t.integer("n", 0, lo=1, hi=TRAFFIC_N_MAX)
    area_nm2 = t.number("area_per_aircraft_nm2", TRAFFIC_AREA_NM2, ok=POSITIVE, unit="NM^2")
    route_nm = t.number("route_nm", 500.0, ok=_Range(0.0, COORD_MAX_NM, lo_open=True), unit="NM")
    levels = t.string("levels", "semicircular")
    if levels not in TRAFFIC_LEVELS:
        allowed = ", ".join(repr(v) for v in TRAFFIC_LEVELS)
        raise t.error("levels", f"unknown value {levels!r}; expected one of {allowed}")
    fl_max_all = int(ALT_MAX_FT / 100)
    fl_min = t.integer("fl_min", 290, lo=0, hi=fl_max_all)
    fl_max = t.integer("fl_max", 390, lo=0, hi=fl_max_all)
    if fl_max < fl_min:
        raise t.error("fl_max", f"expected at least fl_min ({fl_min}), got {fl_max}")
    type_names = _type_list(t, "types", types, ("A320",))
    if "type_weights" in t.data:
        raw = t.array("type_weights")
        if len(raw) != len(type_names):
            raise t.error(
                "type_weights",
                f"expected {len(type_names)} weights (one per entry of types), got {len(raw)}",
            )
        items = _Table(t.source, {str(j): x for j, x in enumerate(raw)}, "")
        weights = []
        for j in range(len(raw)):
            try:
                weights.append(items.number(str(j), ok=NON_NEGATIVE))
            except InputError as exc:
                raise t.error(f"type_weights[{j}]", exc.message) from None
        if sum(weights) <= 0.0:
            raise t.error("type_weights", "expected at least one positive weight")
    else:
        weights = [1.0] * len(type_names)
    speed: tuple[float, float] | None = None
    if "speed_kt" in t.data:
        if isinstance(t.data["speed_kt"], list):
            raise t.error("speed_kt", "expected a number or { min, max } in kt, got an array")
        d = _dist(t, "speed_kt", Dist.fixed(0.0), ok=SPEED_KT, unit="kt", factor=KT)
        speed = (d.lo, d.hi)
    passive_fraction = _fraction(t, "passive_fraction", 0.0)
    min_sep_nm = t.number("min_start_separation_nm", 5.0, ok=_Range(0.0, 100.0), unit="NM")
    sides: tuple[bool | None, ...] = (True, False) if levels == "semicircular" else (None,)
    for name in type_names:
        top_m = min(fl_max * 100 * FT, load_type(name).envelope.ceiling_m)
        for east in sides:
            if not generators.flight_levels_m(fl_min * 100 * FT, top_m, eastbound=east):
                which = {True: "an eastbound (odd)", False: "a westbound (even)", None: "a"}[east]
                raise t.error(
                    "fl_max",
                    f"expected {which} level (whole thousands of ft) from FL{fl_min:03d} to"
                    f" FL{fl_max:03d} that the {name} can fly (ceiling"
                    f" {load_type(name).envelope.ceiling_m / FT:.0f} ft)",
                )
    half_side_nm = 0.5 * math.sqrt(n * area_nm2)
    if half_side_nm > COORD_MAX_NM:
        raise t.error(
            None,
            f"the region reaches {half_side_nm:.0f} NM from the reference; expected at most"
            f" {COORD_MAX_NM:g} NM (fewer aircraft or a smaller area per aircraft)",
        )
    try:
        aircraft, side_m = generators.traffic(
            n,
            area_per_aircraft_m2=area_nm2 * NM * NM,
            duration_s=duration_s,
            route_m=route_nm * NM,
            alt_min_m=fl_min * 100 * FT,
            alt_max_m=fl_max * 100 * FT,
            semicircular=levels == "semicircular",
            types=type_names,
            type_weights=weights,
            speed_range_mps=speed,
            passive_fraction=passive_fraction,
            min_start_separation_m=min_sep_nm * NM,
            seed=seed,
        )
    except ValueError as exc:
        raise t.error(None, f"seed {seed}: {exc}") from None
    reach_m = max(
        max(abs(c) for c in (*a.pos_m[:2], a.route[0].east_m, a.route[0].north_m)) for a in aircraft
    )
    if reach_m > COORD_MAX_NM * NM:
        raise t.error(
            None,
            f"the traffic reaches {reach_m / NM:.0f} NM from the reference; expected at most"
            f" {COORD_MAX_NM:g} NM (fewer aircraft, a smaller area or shorter routes)",
        )
    n_passive = sum(a.equipage is Equipage.PASSIVE for a in aircraft)
    return Generated(
        aircraft=aircraft,
        notes=(
            f"seed {seed}: {n} aircraft over a {side_m / NM:.0f} NM square"
            f" (one per {area_nm2:g} NM^2), FL{fl_min:03d}-FL{fl_max:03d} {levels},"
            f" routes {route_nm:g} NM, {n_passive} passive"
        ),
    )


def _dist(t: _Table, key: str, default: Dist, *, ok: _Range, unit: str, factor: float) -> Dist:
    """A distribution at ``key``: a number (fixed), an array (a uniform choice among its
    values) or ``{ min, max }`` (uniform), in the key's unit; returned in SI."""
    if key not in t.data:
        return default
    v = t.data[key]
    expected = f"a number, an array of numbers or {{ min, max }} ({ok.describe()} {unit})"
    if isinstance(v, dict):
        sub = t.sub(key)
        sub.check_keys(DIST_KEYS)
        lo = sub.number("min", ok=ok, unit=unit)
        hi = sub.number("max", ok=ok, unit=unit)
        if hi < lo:
            raise sub.error("max", f"expected at least min ({lo:g}), got {hi:g}")
        return Dist(lo * factor, hi * factor)
    if isinstance(v, list):
        if not v:
            raise t.error(key, f"empty array; expected {expected}")
        items = _Table(t.source, {str(j): x for j, x in enumerate(v)}, "")
        values = []
        for j in range(len(v)):
            try:
                values.append(items.number(str(j), ok=ok, unit=unit) * factor)
            except InputError as exc:
                raise t.error(f"{key}[{j}]", exc.message) from None
        return Dist.of(values)
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise t.error(key, f"expected {expected}, got {v!r}")
    return Dist.fixed(t.number(key, ok=ok, unit=unit) * factor)


def _type_list(t: _Table, key: str, types: list[str], default: tuple[str, ...]) -> tuple[str, ...]:
    if key not in t.data:
        return default
    raw = t.data[key]
    if isinstance(raw, str):
        raw = [raw]
    if not isinstance(raw, list) or not raw:
        raise t.error(key, f"expected a type name or a non-empty array of them, got {raw!r}")
    items = _Table(t.source, {str(j): x for j, x in enumerate(raw)}, "")
    out = []
    for j in range(len(raw)):
        try:
            out.append(_aircraft_type(items, str(j), types))
        except InputError as exc:
            raise t.error(f"{key}[{j}]", exc.message) from None
    return tuple(out)


def _fraction(t: _Table, key: str, default: float) -> float:
    return t.number(key, default, ok=_Range(0.0, 1.0))


def encounter_params(generator: Mapping[str, Any], source: Path) -> EncounterParams:
    """The parameters of an ``encounter`` generator table (as the scenario reads them)."""
    t = _Table(Path(source), generator, "generator")
    t.check_keys(ENCOUNTER_KEYS)
    return _encounter_params(t, available_types())


def _parse_encounter(t: _Table, seed: int, types: list[str]) -> Generated:
    params = _encounter_params(t, types)
    try:
        enc = encounter(params, seed)
    except ValueError as exc:
        raise t.error(None, f"seed {seed}: {exc}") from None
    return Generated(
        aircraft=enc.aircraft,
        duration_s=enc.duration_s,
        weight=enc.weight,
        notes=f"seed {seed}, draw {enc.draws}: {enc.describe()}",
    )


def _encounter_params(t: _Table, types: list[str]) -> EncounterParams:
    d = EncounterParams()
    alt = _Range(0.0, ALT_MAX_FT)
    return EncounterParams(
        intruders=t.integer("intruders", d.intruders, lo=1, hi=INTRUDERS_MAX),
        types=_type_list(t, "types", types, d.types),
        alt_m=_dist(t, "alt_ft", d.alt_m, ok=alt, unit="ft", factor=FT),
        crossing_rad=_dist(
            t, "crossing_deg", d.crossing_rad, ok=_Range(0.0, 180.0), unit="deg", factor=DEG
        ),
        hmd_m=_dist(t, "hmd_nm", d.hmd_m, ok=_Range(0.0, 100.0), unit="NM", factor=NM),
        vmd_m=_dist(t, "vmd_ft", d.vmd_m, ok=_Range(0.0, 20_000.0), unit="ft", factor=FT),
        tcpa_s=_dist(
            t, "tcpa_s", d.tcpa_s, ok=_Range(0.0, 7200.0, lo_open=True), unit="s", factor=1.0
        ),
        speed_mps=_dist(t, "speed_kt", d.speed_mps, ok=SPEED_KT, unit="kt", factor=KT),
        vs_mps=_dist(
            t,
            "vs_fpm",
            d.vs_mps,
            ok=_Range(0.0, VS_MAX_FPM, lo_open=True),
            unit="ft/min",
            factor=FPM,
        ),
        level_fraction=_fraction(t, "level_fraction", d.level_fraction),
        passive_fraction=_fraction(t, "passive_fraction", d.passive_fraction),
        after_s=t.number("after_s", d.after_s, ok=POSITIVE, unit="s"),
        vertical_after_s=t.number(
            "vertical_after_s", d.vertical_after_s, ok=NON_NEGATIVE, unit="s"
        ),
        alt_min_m=t.number("alt_min_ft", d.alt_min_m / FT, ok=alt, unit="ft") * FT,
        min_start_separation_m=t.number(
            "min_start_separation_nm", d.min_start_separation_m / NM, ok=NON_NEGATIVE, unit="NM"
        )
        * NM,
        max_draws=t.integer("max_draws", d.max_draws, lo=1, hi=MAX_DRAWS_MAX),
    )


def _parse_lincoln(t: _Table, seed: int, types: list[str]) -> Generated:
    from acas_fdm.encounters import lincoln

    kwargs: dict[str, Any] = {}
    if "layers" in t.data:
        raw = t.array("layers")
        if not raw or not all(isinstance(v, int) and not isinstance(v, bool) for v in raw):
            raise t.error("layers", f"expected a non-empty array of layer numbers, got {raw!r}")
        kwargs["layers"] = tuple(raw)
    if "lead_s" in t.data:
        kwargs["lead_s"] = t.number("lead_s", ok=NON_NEGATIVE, unit="s")
    try:
        enc = lincoln.lincoln_encounter(
            seed=seed,
            types=_type_list(t, "types", types, ("A320",)),
            passive_fraction=_fraction(t, "passive_fraction", 0.0),
            after_s=t.number("after_s", 300.0, ok=POSITIVE, unit="s"),
            max_draws=t.integer("max_draws", 1000, lo=1, hi=MAX_DRAWS_MAX),
            **kwargs,
        )
    except ValueError as exc:
        raise t.error(None, f"seed {seed}: {exc}") from None
    return Generated(
        aircraft=tuple(enc.aircraft),
        duration_s=enc.tca_s + t.number("after_s", 300.0, ok=POSITIVE, unit="s") + END_MARGIN_S,
        weight=enc.weight,
        notes=(
            f"seed {seed}, draw {enc.draws}: Lincoln encounter, CPA at {enc.tca_s:.1f} s,"
            f" HMD {enc.hmd_m / NM:.3f} NM, VMD {enc.vmd_m / FT:.0f} ft"
        ),
    )


def scenario_to_dict(scenario: Scenario) -> dict[str, Any]:
    """The TOML document (as a dict) that :func:`parse_scenario` reads back as ``scenario``.

    Generated traffic comes out as its [[aircraft]] list. Values are converted back to the
    edge units, so a round trip is exact up to floating-point rounding.
    """
    logic: dict[str, Any] = {}
    for key, (field_name, factor, _, _) in LOGIC_NUMBERS.items():
        logic[key] = getattr(scenario.logic, field_name) / factor
    for key in _logic_generic_fields():
        v = getattr(scenario.logic, key)
        logic[key] = v.value if isinstance(v, Enum) else v
    output: dict[str, Any] = {}  # [output] only when not the defaults
    if scenario.output.format is not ReportFormat.CSV:
        output["format"] = scenario.output.format.value
    if scenario.output.trajectory_every_s is not None:
        output["trajectory_every_s"] = scenario.output.trajectory_every_s
    aircraft = []
    for a in scenario.aircraft:
        aircraft.append(
            {
                "id": a.aircraft_id,
                "type": a.type_name,
                "equipage": a.equipage.value,
                "address": a.address,
                "x_nm": a.pos_m[0] / NM,
                "y_nm": a.pos_m[1] / NM,
                "alt_ft": a.pos_m[2] / FT,
                "heading_deg": a.heading_rad / DEG,
                "speed_kt": a.speed_mps / KT,
                "vs_fpm": a.vs_mps / FPM,
                "planned_vs_fpm": a.planned_vs_mps / FPM,
                **_surveillance_doc(a.surveillance, scenario.surveillance),
                "route": [
                    {"x_nm": w.east_m / NM, "y_nm": w.north_m / NM, "alt_ft": w.alt_m / FT}
                    for w in a.route
                ],
            }
        )
    doc: dict[str, Any] = {
        "name": scenario.name,
        "description": scenario.description,
        "duration_s": scenario.duration_s,
        "cycle_s": scenario.cycle_s,
        "seed": scenario.seed,
        "model": scenario.model.value,
        "resolver": scenario.logic.resolver.value,
        "weight": scenario.weight,
        "notes": scenario.notes,
        "reference": {"lat_deg": scenario.ref_lat_deg, "lon_deg": scenario.ref_lon_deg},
        "logic": logic,
        **_surveillance_doc(scenario.surveillance, None),
        "output": output,
        "aircraft": aircraft,
    }
    if not output:
        del doc["output"]
    if scenario.wind is not None:
        doc["wind"] = _wind_to_dict(scenario.wind)
    return doc


def dump_scenario(scenario: Scenario, path: str | Path) -> Path:
    """Write ``scenario`` as a plain scenario file (generated traffic as its [[aircraft]]
    list), which :func:`load_scenario` reads back as the same aircraft: how a drawn
    encounter is kept, replayed and turned into a regression test."""
    from acas_fdm.io.toml_write import dumps

    path = Path(path)
    doc = scenario_to_dict(scenario)
    source = scenario.source if scenario.source is not None else "(no file)"
    header = f"Written by acas-fdm from {source}"
    if scenario.notes:
        header += f"\n{scenario.notes}"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(dumps(doc, header), encoding="utf-8")
    except OSError as exc:
        raise InputError(path, None, f"cannot write the scenario file: {exc}") from None
    return path
