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
from acas_fdm.units import FPM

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
