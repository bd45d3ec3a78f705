"""``[generator] kind = "encounter"``: an own aircraft and ``intruders`` intruders meeting at
drawn closest points of approach (CPA).

Each draw (SI, ``numpy.random.default_rng(seed)``, so the encounter depends on the seed and
the parameters only):

- own aircraft: type (uniform among ``types``), CPA altitude, true airspeed (uniform in the
  drawn range intersected with what the type can fly at every altitude of its profile,
  :func:`~acas_fdm.encounters.envelope.tas_range_mps`), vertical speed (0 with probability
  ``level_fraction``, else climbing or descending with equal probability at a rate drawn
  from ``vs_mps``, a magnitude), a course uniform in [0, 2 pi);
- each intruder k: type, crossing angle (between the two courses: 0 is same direction,
  pi head-on; crossing from the left or the right with equal probability), time of CPA
  ``t_k``, horizontal miss distance (on the left or right of the own aircraft's relative
  track, equal probability), vertical miss distance (above or below, equal probability),
  airspeed, vertical speed, equipage (passive with probability ``passive_fraction``).

Geometry: every aircraft flies a straight track at constant speed and constant vertical
speed, so the CPA of own aircraft and intruder k is exactly the drawn one when nobody
avoids. Own aircraft is at the frame's origin at the first intruder's CPA time. The
intruder's position at ``t_k`` is own position then plus the miss distance perpendicular
to the relative velocity; its start is that point flown back ``t_k`` seconds. Each route is
one waypoint ``after_s`` beyond the aircraft's last CPA (the run lasts ``END_MARGIN_S``
longer, so that a delayed aircraft still arrives), at the altitude its climb or
descent reaches ``vertical_after_s`` after that CPA (the planned vertical speed is the
drawn one, so the plan's altitude profile is the straight climb, levelled off after the
encounter; the capture law's slow-down starts after the CPA as long as
``vertical_after_s > 1 / att_alt_gain_per_s``).

Rejected and drawn again (up to ``max_draws``): a pair starting closer than
``min_start_separation_m`` horizontally (with less than 2 v0 vertically: it would start in
conflict), an altitude below ``alt_min_m`` or above a type's ceiling (less
``ceiling_margin_m``), a vertical speed the type cannot hold steadily at the altitudes
it flies (90 % of its ``[performance]`` table, measured on JSBSim by
``tools/trim_envelope.py``: so every draw also trims), a relative velocity below 1 m/s (no
CPA), no speed inside the envelope. The acceptance ratio conditions the distribution:
:attr:`Encounter.draws` says how many draws it took.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from acas_fdm.aircraft import load_type
from acas_fdm.encounters.envelope import tas_range_mps
from acas_fdm.scenario import AircraftSpec, Equipage, Waypoint
from acas_fdm.units import FPM, FT, NM

ADDRESS_BASE = 0xA00001  # as acas_fdm.generators.ADDRESS_BASE
LEVEL_PLANNED_VS_MPS = 1500.0 * FPM  # planned rate of a level aircraft (its recovery rate)
MIN_RELATIVE_SPEED_MPS = 1.0
# The run goes on this long after the time at which each aircraft, flying its plan, reaches
# its destination: an avoidance that slows it down or takes it round a detour (a few % of
# the route) still arrives within the run.
END_MARGIN_S = 120.0


@dataclass(frozen=True, slots=True)
class Dist:
    """A distribution of one number: uniform in [lo, hi] (lo == hi: fixed), or a uniform
    choice among ``choices`` when given."""

    lo: float
    hi: float
    choices: tuple[float, ...] = ()

    @classmethod
    def fixed(cls, v: float) -> Dist:
        return cls(v, v)

    @classmethod
    def of(cls, choices: Sequence[float]) -> Dist:
        return cls(min(choices), max(choices), tuple(choices))

    def sample(self, rng: np.random.Generator) -> float:
        if self.choices:
            return self.choices[int(rng.integers(0, len(self.choices)))]
        return float(rng.uniform(self.lo, self.hi)) if self.hi > self.lo else self.lo

    def scaled(self, factor: float) -> Dist:
        return Dist(self.lo * factor, self.hi * factor, tuple(c * factor for c in self.choices))


@dataclass(frozen=True, slots=True, kw_only=True)
class EncounterParams:
    """Parameters of the generator, SI (the scenario file converts at its edge)."""

    intruders: int = 1
    types: tuple[str, ...] = ("A320",)
    alt_m: Dist = Dist(25_000.0 * FT, 35_000.0 * FT)
    crossing_rad: Dist = Dist(0.0, math.pi)
    hmd_m: Dist = Dist(0.0, 3.0 * NM)
    vmd_m: Dist = Dist(0.0, 900.0 * FT)
    tcpa_s: Dist = Dist(240.0, 300.0)
    speed_mps: Dist = Dist(380.0 * NM / 3600.0, 480.0 * NM / 3600.0)
    vs_mps: Dist = Dist(500.0 * FPM, 2500.0 * FPM)  # magnitude; climb or descent 50/50
    level_fraction: float = 0.5
    passive_fraction: float = 0.2
    after_s: float = 300.0
    vertical_after_s: float = 60.0
    alt_min_m: float = 18_000.0 * FT
    ceiling_margin_m: float = 500.0 * FT
    min_start_separation_m: float = 8.0 * NM
    min_start_vertical_m: float = 2000.0 * FT
    max_draws: int = 1000


@dataclass(frozen=True, slots=True, kw_only=True)
class DrawnCpa:
    """The CPA of own aircraft (index 0) and an intruder, as drawn."""

    intruder: int  # aircraft index
    time_s: float
    hmd_m: float
    vmd_m: float  # absolute
    crossing_rad: float


@dataclass(frozen=True, slots=True, kw_only=True)
class Encounter:
    aircraft: tuple[AircraftSpec, ...]
    cpas: tuple[DrawnCpa, ...]
    duration_s: float  # the last CPA plus ``after_s`` plus END_MARGIN_S
    draws: int  # draws made until this one was accepted
    weight: float = 1.0

    def describe(self) -> str:
        return "; ".join(
            f"{self.aircraft[c.intruder].aircraft_id} ({self.aircraft[c.intruder].equipage.value})"
            f" CPA at {c.time_s:.1f} s, HMD {c.hmd_m / NM:.3f} NM, VMD {c.vmd_m / FT:.0f} ft,"
            f" crossing {math.degrees(c.crossing_rad):.1f} deg"
            for c in self.cpas
        )


class RejectedError(ValueError):
    """No acceptable encounter within the draw budget."""


def encounter(params: EncounterParams, seed: int) -> Encounter:
    """Draw one encounter (see the module docstring)."""
    if params.intruders < 1:
        raise ValueError(f"intruders: expected at least 1, got {params.intruders}")
    if not params.types:
        raise ValueError("types: expected at least one aircraft type")
    rng = np.random.default_rng(seed)
    last_reason = ""
    for draw in range(1, params.max_draws + 1):
        result = _draw(params, rng)
        if isinstance(result, str):
            last_reason = result
            continue
        aircraft, cpas, duration_s = result
        return Encounter(aircraft=aircraft, cpas=cpas, duration_s=duration_s, draws=draw)
    raise RejectedError(
        f"no acceptable encounter in {params.max_draws} draws (last rejection: {last_reason});"
        " widen the distributions"
    )


@dataclass(slots=True)
class _Track:
    type_name: str
    t_ref_s: float  # the time at which the aircraft is at p_ref
    p_ref: tuple[float, float, float]
    course_rad: float
    speed_mps: float
    vs_mps: float
    equipage: Equipage

    def at(self, t_s: float) -> tuple[float, float, float]:
        dt = t_s - self.t_ref_s
        return (
            self.p_ref[0] + self.speed_mps * math.sin(self.course_rad) * dt,
            self.p_ref[1] + self.speed_mps * math.cos(self.course_rad) * dt,
            self.p_ref[2] + self.vs_mps * dt,
        )


def _speed(
    d: Dist, type_name: str, alts_m: Sequence[float], u: float, rng: np.random.Generator
) -> float | None:
    """A speed of ``d`` the type can fly at every altitude of ``alts_m``, or None."""
    lo, hi = tas_range_mps(load_type(type_name).envelope, alts_m)
    if d.choices:
        v = d.sample(rng)
        return v if lo <= v <= hi else None
    lo, hi = max(lo, d.lo), min(hi, d.hi)
    if lo > hi:
        return None
    return lo + u * (hi - lo)


def _vs(params: EncounterParams, rng: np.random.Generator) -> float:
    level = rng.uniform() < params.level_fraction
    vs = params.vs_mps.sample(rng) * (1.0 if rng.uniform() < 0.5 else -1.0)
    return 0.0 if level else vs


PERFORMANCE_MARGIN = 0.9  # share of the type's tabulated steady vertical speed drawn at most


def vs_ok(type_name: str, vs_mps: float, alt_lo_m: float, alt_hi_m: float) -> bool:
    """Whether the type holds ``vs_mps`` steadily at every altitude between the two (its
    ``[performance]`` table, 90 % of it; the envelope's limits without a table)."""
    t = load_type(type_name)
    env = t.envelope
    if not env.vs_min_mps <= vs_mps <= env.vs_max_mps:
        return False
    if vs_mps == 0.0 or t.performance is None:
        return True
    perf = t.performance
    for alt in np.linspace(alt_lo_m, alt_hi_m, 9):
        limit = perf.climb_max_mps(alt) if vs_mps > 0.0 else perf.descent_max_mps(alt)
        if abs(vs_mps) > PERFORMANCE_MARGIN * limit:
            return False
    return True


def _alt_ok(params: EncounterParams, type_name: str, alts_m: Sequence[float]) -> bool:
    ceiling = load_type(type_name).envelope.ceiling_m - params.ceiling_margin_m
    return all(params.alt_min_m <= a <= ceiling for a in alts_m)


def _draw(
    params: EncounterParams, rng: np.random.Generator
) -> tuple[tuple[AircraftSpec, ...], tuple[DrawnCpa, ...], float] | str:
    """One draw; a string saying why when it is rejected."""
    p = params
    k = p.intruders
    types = [p.types[int(rng.integers(0, len(p.types)))] for _ in range(k + 1)]
    alt0 = p.alt_m.sample(rng)
    u_speed = rng.uniform(size=k + 1)
    vs = [_vs(p, rng) for _ in range(k + 1)]
    course0 = float(rng.uniform(0.0, 2.0 * math.pi))
    crossing = [p.crossing_rad.sample(rng) for _ in range(k)]
    cross_side = [float(x) for x in rng.choice([-1.0, 1.0], size=k)]
    tcpa = [p.tcpa_s.sample(rng) for _ in range(k)]
    hmd = [p.hmd_m.sample(rng) for _ in range(k)]
    hmd_side = [float(x) for x in rng.choice([-1.0, 1.0], size=k)]
    vmd = [p.vmd_m.sample(rng) for _ in range(k)]
    vmd_side = [float(x) for x in rng.choice([-1.0, 1.0], size=k)]
    passive = [bool(x < p.passive_fraction) for x in rng.uniform(size=k)]

    t_ref = tcpa[0]
    t_last = max(tcpa)
    t_end = t_last + p.vertical_after_s
    # Own aircraft: at the origin at t_ref.
    own_alts = [alt0 - vs[0] * t_ref, alt0, alt0 + vs[0] * (t_end - t_ref)]
    if not _alt_ok(p, types[0], own_alts):
        return "own altitude out of range"
    if not vs_ok(types[0], vs[0], min(own_alts), max(own_alts)):
        return f"the {types[0]} cannot hold that vertical speed"
    v0 = _speed(p.speed_mps, types[0], own_alts, float(u_speed[0]), rng)
    if v0 is None:
        return f"no speed of the range inside the {types[0]} envelope"
    own = _Track(types[0], t_ref, (0.0, 0.0, alt0), course0, v0, vs[0], Equipage.COOPERATIVE)
    tracks = [own]
    cpas = []
    for j in range(k):
        q = own.at(tcpa[j])
        alt_c = q[2] + vmd_side[j] * vmd[j]
        alts = [alt_c - vs[j + 1] * tcpa[j], alt_c, alt_c + vs[j + 1] * (t_end - tcpa[j])]
        if not _alt_ok(p, types[j + 1], alts):
            return "intruder altitude out of range"
        if not vs_ok(types[j + 1], vs[j + 1], min(alts), max(alts)):
            return f"the {types[j + 1]} cannot hold that vertical speed"
        vj = _speed(p.speed_mps, types[j + 1], alts, float(u_speed[j + 1]), rng)
        if vj is None:
            return f"no speed of the range inside the {types[j + 1]} envelope"
        course = (course0 + cross_side[j] * crossing[j]) % (2.0 * math.pi)
        w = (
            vj * math.sin(course) - v0 * math.sin(course0),
            vj * math.cos(course) - v0 * math.cos(course0),
        )
        wn = math.hypot(*w)
        if wn < MIN_RELATIVE_SPEED_MPS:
            return "no relative motion"
        # Unit normal to the relative velocity (to its right for side +1).
        nx, ny = w[1] / wn, -w[0] / wn
        r = hmd_side[j] * hmd[j]
        cpa_point = (q[0] + r * nx, q[1] + r * ny, alt_c)
        equipage = Equipage.PASSIVE if passive[j] else Equipage.COOPERATIVE
        tracks.append(_Track(types[j + 1], tcpa[j], cpa_point, course, vj, vs[j + 1], equipage))
        cpas.append(
            DrawnCpa(
                intruder=j + 1, time_s=tcpa[j], hmd_m=hmd[j], vmd_m=vmd[j], crossing_rad=crossing[j]
            )
        )
    starts = [tr.at(0.0) for tr in tracks]
    for a in range(len(tracks)):
        for b in range(a + 1, len(tracks)):
            dh = math.hypot(starts[b][0] - starts[a][0], starts[b][1] - starts[a][1])
            dv = abs(starts[b][2] - starts[a][2])
            if dh < p.min_start_separation_m and dv < p.min_start_vertical_m:
                return "starts too close"
    width = len(str(k + 1))
    specs = []
    for i, tr in enumerate(tracks):
        start = starts[i]
        end_h = tr.at(t_last + p.after_s)
        end_alt = tr.at(t_end)[2]
        specs.append(
            AircraftSpec(
                aircraft_id=f"AC{i + 1:0{width}d}",
                type_name=tr.type_name,
                equipage=tr.equipage,
                address=ADDRESS_BASE + i,
                pos_m=start,
                heading_rad=tr.course_rad,
                speed_mps=tr.speed_mps,
                vs_mps=tr.vs_mps,
                planned_vs_mps=abs(tr.vs_mps) if tr.vs_mps != 0.0 else LEVEL_PLANNED_VS_MPS,
                route=(Waypoint(east_m=end_h[0], north_m=end_h[1], alt_m=end_alt),),
            )
        )
    return tuple(specs), tuple(cpas), t_last + p.after_s + END_MARGIN_S
