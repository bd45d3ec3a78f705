"""Aircraft types: the files in ``aircraft_configs/`` (one TOML per type).

Each file gives the JSBSim model name, the envelope the guidance respects (units in the
key names, converted to SI here) and, for the 6-DOF model, the autopilot gains.
"""

from __future__ import annotations

import itertools
import os
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from acas_fdm.dynamics.base import Envelope
from acas_fdm.errors import InputError
from acas_fdm.tomlfile import read_toml
from acas_fdm.units import DEG, FPM, FT, G0, KT

PROJECT_ROOT = Path(__file__).resolve().parent.parent


def config_dir() -> Path:
    """``aircraft_configs/`` of the project (``ACAS_FDM_AIRCRAFT_DIR`` overrides it)."""
    env = os.environ.get("ACAS_FDM_AIRCRAFT_DIR")
    return Path(env) if env else PROJECT_ROOT / "aircraft_configs"


ENVELOPE_KEYS: dict[str, float] = {
    # key -> factor to SI
    "bank_limit_deg": DEG,
    "roll_rate_deg_s": DEG,
    "max_load_factor": 1.0,
    "vs_max_fpm": FPM,
    "vs_min_fpm": FPM,
    "vert_accel_max_g": G0,
    "long_accel_max_kt_s": KT,
    "cas_min_kt": KT,
    "cas_max_kt": KT,
    "mach_max": 1.0,
    "avoid_accel_max_g": G0,
    "ceiling_ft": FT,
}
# Accepted maximum operating altitudes (airliners: about FL250 to FL510).
CEILING_MIN_FT = 10_000.0
CEILING_MAX_FT = 60_000.0
SI_NAMES = {
    "bank_limit_deg": "bank_limit_rad",
    "roll_rate_deg_s": "roll_rate_rad_s",
    "max_load_factor": "max_load_factor",
    "vs_max_fpm": "vs_max_mps",
    "vs_min_fpm": "vs_min_mps",
    "vert_accel_max_g": "vert_accel_max_mps2",
    "long_accel_max_kt_s": "long_accel_max_mps2",
    "cas_min_kt": "cas_min_mps",
    "cas_max_kt": "cas_max_mps",
    "mach_max": "mach_max",
    "avoid_accel_max_g": "avoid_accel_max_mps2",
    "ceiling_ft": "ceiling_m",
}


@dataclass(frozen=True, slots=True, kw_only=True)
class Performance:
    """Steady vertical speeds the type holds by altitude (``[performance]``, SI): what the
    encounter generators may draw. Linear between the tabulated altitudes, constant beyond."""

    alt_m: tuple[float, ...]
    climb_mps: tuple[float, ...]  # largest steady climb rate (>= 0)
    descent_mps: tuple[float, ...]  # largest steady descent rate (>= 0, a magnitude)
    # The lowest calibrated airspeed at which the type still holds a 300 ft/min climb (the
    # residual climb of a jet's maximum altitude), by ``alt_m``; optional. Slower, near its
    # ceiling, an airliner cannot accelerate again: the guidance slows none below it.
    residual_climb_cas_min_mps: tuple[float, ...] | None = None

    def climb_max_mps(self, alt_m: float) -> float:
        import numpy as np

        return float(np.interp(alt_m, self.alt_m, self.climb_mps))

    def descent_max_mps(self, alt_m: float) -> float:
        import numpy as np

        return float(np.interp(alt_m, self.alt_m, self.descent_mps))


PERFORMANCE_KEYS = ("alt_ft", "climb_fpm", "descent_fpm")
PERFORMANCE_OPTIONAL_KEYS = ("residual_climb_cas_min_kt",)


@dataclass(frozen=True, slots=True, kw_only=True)
class AircraftType:
    name: str
    description: str
    jsbsim_model: str
    envelope: Envelope
    autopilot: dict[str, Any] = field(default_factory=dict)
    performance: Performance | None = None
    path: Path = Path()


def available_types() -> list[str]:
    return sorted(p.stem for p in config_dir().glob("*.toml"))


@lru_cache(maxsize=64)
def load_type(name: str) -> AircraftType:
    """Load one type by name; an unknown name is an :class:`InputError` listing the known ones."""
    path = config_dir() / f"{name}.toml"
    if not path.is_file():
        known = ", ".join(available_types()) or "(none)"
        raise InputError(None, None, f"unknown aircraft type {name!r}; available: {known}")
    return parse_type_file(path)


def parse_type_file(path: Path) -> AircraftType:
    data = read_toml(path)
    allowed = {"name", "description", "jsbsim", "envelope", "autopilot", "performance"}
    for key in data:
        if key not in allowed:
            raise InputError(path, key, f"unknown key; expected one of {sorted(allowed)}")
    env_raw = data.get("envelope")
    if not isinstance(env_raw, dict):
        raise InputError(path, "envelope", "missing table [envelope]")
    values: dict[str, float] = {}
    for key in env_raw:
        if key not in ENVELOPE_KEYS:
            raise InputError(
                path, f"envelope.{key}", f"unknown key; expected {sorted(ENVELOPE_KEYS)}"
            )
    for key, factor in ENVELOPE_KEYS.items():
        if key not in env_raw:
            raise InputError(path, f"envelope.{key}", "missing; expected a number")
        v = env_raw[key]
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise InputError(path, f"envelope.{key}", f"expected a number, got {v!r}")
        if key != "vs_min_fpm" and v <= 0:
            raise InputError(path, f"envelope.{key}", f"expected a positive number, got {v!r}")
        if key == "vs_min_fpm" and v >= 0:
            raise InputError(path, f"envelope.{key}", f"expected a negative number, got {v!r}")
        if key == "ceiling_ft" and not CEILING_MIN_FT <= v <= CEILING_MAX_FT:
            raise InputError(
                path,
                f"envelope.{key}",
                f"expected the maximum operating altitude in [{CEILING_MIN_FT:g},"
                f" {CEILING_MAX_FT:g}] ft, got {v!r}",
            )
        values[SI_NAMES[key]] = float(v) * factor
    jsb = data.get("jsbsim", {})
    if not isinstance(jsb, dict) or not isinstance(jsb.get("model", ""), str):
        raise InputError(path, "jsbsim.model", "expected a string naming a JSBSim aircraft")
    autopilot = data.get("autopilot", {})
    if not isinstance(autopilot, dict):
        raise InputError(path, "autopilot", "expected a table")
    performance = _performance(path, data["performance"]) if "performance" in data else None
    return AircraftType(
        name=str(data.get("name", path.stem)),
        description=str(data.get("description", "")),
        jsbsim_model=str(jsb.get("model", path.stem)),
        envelope=Envelope(**values),
        autopilot=dict(autopilot),
        performance=performance,
        path=path,
    )


def _performance(path: Path, raw: Any) -> Performance:
    if not isinstance(raw, dict):
        raise InputError(path, "performance", "expected a table")
    known = PERFORMANCE_KEYS + PERFORMANCE_OPTIONAL_KEYS
    for key in raw:
        if key not in known:
            raise InputError(path, f"performance.{key}", f"unknown key; expected {list(known)}")
    arrays: dict[str, list[float]] = {}
    for key in known:
        if key in PERFORMANCE_OPTIONAL_KEYS and key not in raw:
            continue
        v = raw.get(key)
        if (
            not isinstance(v, list)
            or not v
            or not all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)
        ):
            raise InputError(
                path, f"performance.{key}", f"expected a non-empty array of numbers, got {v!r}"
            )
        if key.endswith("_kt") and any(x <= 0 for x in v):
            raise InputError(path, f"performance.{key}", "expected speeds > 0")
        if key.endswith("_fpm") and any(x < 0 for x in v):
            raise InputError(path, f"performance.{key}", "expected rates >= 0 (magnitudes)")
        arrays[key] = [float(x) for x in v]
    alts = arrays["alt_ft"]
    if any(b <= a for a, b in itertools.pairwise(alts)):
        raise InputError(path, "performance.alt_ft", "expected increasing altitudes")
    for key in ("climb_fpm", "descent_fpm", *PERFORMANCE_OPTIONAL_KEYS):
        if key in arrays and len(arrays[key]) != len(alts):
            raise InputError(
                path, f"performance.{key}", f"expected {len(alts)} values, one per alt_ft"
            )
    return Performance(
        alt_m=tuple(a * FT for a in alts),
        climb_mps=tuple(c * FPM for c in arrays["climb_fpm"]),
        descent_mps=tuple(d * FPM for d in arrays["descent_fpm"]),
        residual_climb_cas_min_mps=(
            tuple(v * KT for v in arrays["residual_climb_cas_min_kt"])
            if "residual_climb_cas_min_kt" in arrays
            else None
        ),
    )
