"""Traffic generators: scenarios described by a few numbers instead of a list of aircraft.

``polygon`` is the paper's convergence experiment (section 6.2, DESIGN.md section 5): n
aircraft at the vertices of a regular n-gon inscribed in a circle, each flying through the
centre to the opposite vertex. SI units in and out; the scenario file converts at its edge.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from acas_fdm.scenario import AircraftSpec, Equipage, Waypoint
from acas_fdm.units import FPM, FT

ADDRESS_BASE = 0xA00001  # 24-bit addresses of generated aircraft: ADDRESS_BASE + index
LEVEL_PLANNED_VS_MPS = 1500.0 * FPM  # planned rate of an aircraft already at the centre level


def polygon(
    n: int,
    *,
    radius_m: float,
    speed_mps: float,
    alt_choices_m: Sequence[float],
    centre_alt_m: float,
    vs_spread: float,
    seed: int,
    type_name: str,
    equipage: Equipage,
) -> tuple[AircraftSpec, ...]:
    """n aircraft on a regular polygon of circumradius ``radius_m`` around the origin.

    Aircraft k starts at the vertex at bearing ``pi + 2 pi k / n`` from the centre (aircraft
    0 due south of it), heading ``2 pi k / n`` towards the centre. Its route has two
    waypoints: the centre, at ``centre_alt_m``, and the opposite vertex at the same altitude,
    so the plan is ``2 radius_m`` long. The start altitude is drawn from ``alt_choices_m``;
    the planned vertical speed is drawn uniformly in ``[w, vs_spread w]``, where ``w`` is the
    rate that reaches ``centre_alt_m`` exactly at the centre, so the centre altitude is
    reached at or just before the centre. The start vertical speed is the planned one, signed
    towards the centre altitude (an aircraft starting at the centre altitude flies level, with
    a planned rate of 1500 ft/min to recover its level after a vertical avoidance).
    All draws come from ``numpy.random.default_rng(seed)``: the n altitudes first, then n
    uniforms, so the result depends on (n, seed) only.
    """
    if n < 2:
        raise ValueError(f"polygon needs n >= 2, got {n}")
    if radius_m <= 0.0 or speed_mps <= 0.0:
        raise ValueError("polygon needs a positive radius and speed")
    if len(alt_choices_m) == 0:
        raise ValueError("polygon needs at least one altitude choice")
    if vs_spread < 1.0:
        raise ValueError(f"polygon needs vs_spread >= 1, got {vs_spread}")
    rng = np.random.default_rng(seed)
    choices = np.asarray(alt_choices_m, dtype=float)
    start_alts = choices[rng.integers(0, len(choices), size=n)]
    draws = rng.uniform(0.0, 1.0, size=n)
    time_to_centre_s = radius_m / speed_mps
    specs = []
    for k in range(n):
        heading = 2.0 * math.pi * k / n
        east = -radius_m * math.sin(heading) + 0.0  # + 0.0: no negative zero
        north = -radius_m * math.cos(heading) + 0.0
        alt = float(start_alts[k])
        exact_mps = abs(centre_alt_m - alt) / time_to_centre_s
        planned_mps = exact_mps * (1.0 + (vs_spread - 1.0) * float(draws[k]))
        sign = math.copysign(1.0, centre_alt_m - alt) if exact_mps > 0.0 else 0.0
        if exact_mps == 0.0:
            planned_mps = LEVEL_PLANNED_VS_MPS
        specs.append(
            AircraftSpec(
                aircraft_id=f"AC{k + 1:0{len(str(n))}d}",
                type_name=type_name,
                equipage=equipage,
                address=ADDRESS_BASE + k,
                pos_m=(east, north, alt),
                heading_rad=heading,
                speed_mps=speed_mps,
                vs_mps=sign * planned_mps,
                planned_vs_mps=planned_mps,
                route=(
                    Waypoint(east_m=0.0, north_m=0.0, alt_m=centre_alt_m),
                    Waypoint(east_m=-east, north_m=-north, alt_m=centre_alt_m),
                ),
            )
        )
    return tuple(specs)


TRAFFIC_LEVEL_STEP_M = 1000.0 * FT  # flight levels are whole thousands of feet
START_REDRAW_ROUNDS_MAX = 200


def flight_levels_m(
    alt_min_m: float, alt_max_m: float, *, eastbound: bool | None = None
) -> list[float]:
    """The whole-thousand-feet levels in ``[alt_min_m, alt_max_m]`` (m), lowest first; with
    ``eastbound`` given, those of the semicircular rule only: odd thousands of feet (FL290,
    FL310, ...) eastbound, even ones (FL300, FL320, ...) westbound."""
    step_ft = round(TRAFFIC_LEVEL_STEP_M / FT)
    lo_k = math.ceil(alt_min_m / TRAFFIC_LEVEL_STEP_M - 1e-9)
    hi_k = math.floor(alt_max_m / TRAFFIC_LEVEL_STEP_M + 1e-9)
    out = []
    for k in range(lo_k, hi_k + 1):
        if eastbound is None or (k % 2 == 1) == eastbound:
            out.append(k * step_ft * FT)
    return out


def is_eastbound(heading_rad: float | np.ndarray) -> np.ndarray:
    """Semicircular rule's half: true courses 000-179 deg are eastbound (odd levels)."""
    h = np.mod(heading_rad, 2.0 * math.pi)
    return np.asarray(h < math.pi)


def traffic(
    n: int,
    *,
    area_per_aircraft_m2: float,
    duration_s: float,
    route_m: float,
    alt_min_m: float,
    alt_max_m: float,
    semicircular: bool,
    types: Sequence[str],
    type_weights: Sequence[float],
    speed_range_mps: tuple[float, float] | None,
    passive_fraction: float,
    min_start_separation_m: float,
    seed: int,
) -> tuple[tuple[AircraftSpec, ...], float]:
    """n aircraft airborne at once, en route, over a square region at a constant density.

    The region is the square of side ``sqrt(n * area_per_aircraft_m2)`` centred on the
    origin. Each aircraft flies level, straight, at constant speed, on a course drawn
    uniformly in [0, 360) deg; the point it reaches at mid-run (``duration_s / 2``) is
    uniform over the square, so it starts half a run's flight back along its course and the
    traffic stays spread over the region for the whole run (the density at the region's
    centre holds; the cloud spreads past the edges by half a run's flight). Its route is one
    waypoint ``route_m`` ahead of the start (once flown, the course is held).

    Level: a whole thousand of feet in ``[alt_min_m, alt_max_m]`` and at most the type's
    ceiling, uniform among them; with ``semicircular``, only the odd thousands eastbound
    (courses 000-179 deg) and the even ones westbound. Type: drawn with ``type_weights``.
    True airspeed: uniform in ``speed_range_mps`` clipped into the type's band at its level
    (:func:`~acas_fdm.encounters.envelope.tas_range_mps`), or uniform in that band when
    None. Exactly ``round(passive_fraction * n)`` aircraft are passive, the others
    cooperative. No two aircraft start at the same level closer than
    ``min_start_separation_m`` horizontally: the later one's mid-run point is redrawn.

    All draws come from ``numpy.random.default_rng(seed)``, in this order: the n mid-run
    points (n x 2), courses, types, levels, speeds, the passive permutation, then the
    redrawn points round by round; the result depends on the arguments only. Returns the
    aircraft and the region's side (m).
    """
    from scipy.spatial import cKDTree

    from acas_fdm.aircraft import load_type
    from acas_fdm.encounters.envelope import tas_range_mps

    if n < 1:
        raise ValueError(f"traffic needs n >= 1, got {n}")
    if not types or len(types) != len(type_weights):
        raise ValueError("traffic needs as many type weights as types")
    weights = np.asarray(type_weights, dtype=float)
    if (weights < 0.0).any() or weights.sum() <= 0.0:
        raise ValueError("traffic needs non-negative type weights, not all zero")
    side_m = math.sqrt(n * area_per_aircraft_m2)
    rng = np.random.default_rng(seed)
    mid = rng.uniform(-0.5 * side_m, 0.5 * side_m, size=(n, 2))
    heading = rng.uniform(0.0, 2.0 * math.pi, size=n)
    type_idx = np.searchsorted(np.cumsum(weights / weights.sum()), rng.uniform(size=n), "right")
    type_idx = np.minimum(type_idx, len(types) - 1)
    u_level = rng.uniform(size=n)
    u_speed = rng.uniform(size=n)
    passive = np.zeros(n, dtype=bool)
    passive[rng.permutation(n)[: round(passive_fraction * n)]] = True
    east = is_eastbound(heading)

    alt = np.empty(n)
    speed = np.empty(n)
    band: dict[tuple[int, float], tuple[float, float]] = {}
    for k in range(n):
        t = types[int(type_idx[k])]
        ceiling_m = load_type(t).envelope.ceiling_m
        choices = flight_levels_m(
            alt_min_m, min(alt_max_m, ceiling_m), eastbound=bool(east[k]) if semicircular else None
        )
        if not choices:
            side = ("eastbound" if east[k] else "westbound") if semicircular else "any"
            raise ValueError(f"no {side} level between the limits fits the {t}'s ceiling")
        alt[k] = choices[min(int(u_level[k] * len(choices)), len(choices) - 1)]
        key = (int(type_idx[k]), float(alt[k]))
        if key not in band:
            band[key] = tas_range_mps(load_type(t).envelope, [float(alt[k])])
        lo, hi = band[key]
        if speed_range_mps is not None:
            v = speed_range_mps[0] + float(u_speed[k]) * (speed_range_mps[1] - speed_range_mps[0])
            speed[k] = min(max(v, lo), hi)
        else:
            speed[k] = lo + float(u_speed[k]) * (hi - lo)

    direction = np.stack([np.sin(heading), np.cos(heading)], axis=1)
    back = (0.5 * duration_s * speed)[:, None] * direction
    for _ in range(START_REDRAW_ROUNDS_MAX):
        start = mid - back
        pairs = cKDTree(start).query_pairs(min_start_separation_m, output_type="ndarray")
        if len(pairs):
            pairs = pairs[alt[pairs[:, 0]] == alt[pairs[:, 1]]]
        if not len(pairs):
            break
        redraw = np.unique(pairs.max(axis=1))
        mid[redraw] = rng.uniform(-0.5 * side_m, 0.5 * side_m, size=(len(redraw), 2))
    else:
        raise ValueError(
            f"aircraft still start closer than the minimum separation after"
            f" {START_REDRAW_ROUNDS_MAX} redraws (density too high)"
        )
    end = start + route_m * direction

    width = len(str(n))
    specs = []
    for k in range(n):
        specs.append(
            AircraftSpec(
                aircraft_id=f"AC{k + 1:0{width}d}",
                type_name=types[int(type_idx[k])],
                equipage=Equipage.PASSIVE if passive[k] else Equipage.COOPERATIVE,
                address=ADDRESS_BASE + k,
                pos_m=(float(start[k, 0]), float(start[k, 1]), float(alt[k])),
                heading_rad=float(heading[k]),
                speed_mps=float(speed[k]),
                vs_mps=0.0,
                planned_vs_mps=LEVEL_PLANNED_VS_MPS,
                route=(
                    Waypoint(
                        east_m=float(end[k, 0]), north_m=float(end[k, 1]), alt_m=float(alt[k])
                    ),
                ),
            )
        )
    return tuple(specs), side_m
