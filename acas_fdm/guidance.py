"""Guidance: the logic's acceleration command -> setpoints within each type's envelope.

- bank angle ``atan(a_lat / g)`` (``a_lat`` the command's component to the right of the
  ground track), within the bank limit and the load-factor limit;
- vertical-speed target ``v_z + a_z * lead``, its change per cycle rate-limited by the
  vertical acceleration bound, within the climb and descent limits, and below the
  ceiling: an altitude capture ``v_z <= (ceiling - h) / T`` (``T`` at least the time the
  vertical acceleration bound takes to stop the fastest climb, so the capped target never
  moves faster than that bound: the climb rate shrinks to 0 at the ceiling);
- true-airspeed target ``V + a_long * lead``, its change per cycle limited by the
  longitudinal acceleration bound, within the CAS / Mach range at the current altitude,
  and never below the speed floor of the type's residual climb (``[performance]``
  ``residual_climb_cas_min_kt``: the lowest speed still holding 300 ft/min, which near the
  ceiling is well above the CAS floor) unless the aircraft is already slower: a speed
  reduction an airliner near its ceiling could not recover from (behind the power curve
  it sinks to hold the speed) is not asked for. The floor is the 6-DOF models' (the
  simulation gives it to JSBSim runs only: the point mass has no power curve).

Route following is the same path: the attractive force is part of the command, so an
aircraft flies its plan when nothing threatens it.

In wind, "track", "speed" and ``a_lat`` / ``a_long`` above are taken relative to the *air*
(the ground velocity minus the wind the aircraft's air data measure, ``FleetState.extra``):
a coordinated turn turns the air-relative velocity, the autothrottle holds true airspeed,
and in a wind constant in time the ground-frame command is also the air-relative
acceleration, so the bank and airspeed targets carry the wind-correction (crab) angle.
(Wind shear while climbing adds ``dw/dz v_z``, not compensated: the attraction's velocity
loop absorbs it.) No wind set: the air velocity is the ground velocity, bit for bit.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, fields

import numpy as np
from numpy.typing import NDArray

from acas_fdm.aircraft import Performance
from acas_fdm.atmosphere import cas_to_tas, speed_of_sound
from acas_fdm.dynamics.base import Envelope, FleetState, Setpoints
from acas_fdm.units import G0
from acas_fdm.wind import air_velocity

F64 = NDArray[np.float64]

# Altitude grid of the residual-climb speed floors (every aircraft's table on one grid, so
# that one vectorised lookup serves a fleet of mixed types).
FLOOR_STEP_M = 100.0
FLOOR_GRID_M = np.arange(0.0, 20_000.0 + FLOOR_STEP_M, FLOOR_STEP_M)


def floor_table(perf: Performance | None) -> F64:
    """A type's residual-climb CAS floor on ``FLOOR_GRID_M``: linear between its table's
    altitudes, its last value above them, 0 (no floor beyond the envelope's) below them or
    without a table."""
    if perf is None or perf.residual_climb_cas_min_mps is None:
        return np.zeros(len(FLOOR_GRID_M))
    out = np.interp(FLOOR_GRID_M, perf.alt_m, perf.residual_climb_cas_min_mps)
    out[FLOOR_GRID_M < perf.alt_m[0]] = 0.0
    return out


@dataclass(frozen=True, slots=True)
class EnvelopeArrays:
    """Struct-of-arrays view of the envelopes of all aircraft (SI)."""

    bank_limit_rad: F64
    roll_rate_rad_s: F64
    max_load_factor: F64
    vs_max_mps: F64
    vs_min_mps: F64
    vert_accel_max_mps2: F64
    long_accel_max_mps2: F64
    cas_min_mps: F64
    cas_max_mps: F64
    mach_max: F64
    avoid_accel_max_mps2: F64
    ceiling_m: F64
    # (n, len(FLOOR_GRID_M)) residual-climb CAS floors (``floor_table``), or None: no
    # aircraft has one.
    cas_floor_mps: F64 | None = field(default=None)

    @classmethod
    def of(
        cls, envelopes: list[Envelope], performances: Sequence[Performance | None] | None = None
    ) -> EnvelopeArrays:
        names = [f.name for f in fields(cls) if f.name != "cas_floor_mps"]
        floors = None
        if performances is not None and any(
            p is not None and p.residual_climb_cas_min_mps is not None for p in performances
        ):
            floors = np.stack([floor_table(p) for p in performances])
        return cls(
            **{k: np.array([getattr(e, k) for e in envelopes]) for k in names},
            cas_floor_mps=floors,
        )

    def rows(self, rows: NDArray[np.intp]) -> EnvelopeArrays:
        """The envelopes of the aircraft ``rows`` only."""
        names = [f.name for f in fields(self) if f.name != "cas_floor_mps"]
        floors = self.cas_floor_mps
        return EnvelopeArrays(
            **{k: getattr(self, k)[rows] for k in names},
            cas_floor_mps=None if floors is None else floors[rows],
        )

    def cas_floor(self, alt_m: F64) -> F64 | None:
        """The residual-climb CAS floor of each aircraft at ``alt_m`` (None: none has one).
        ``a + (b - a) w``: a type's constant stretch is its value bit for bit."""
        if self.cas_floor_mps is None:
            return None
        last = len(FLOOR_GRID_M) - 1
        x = np.minimum(np.maximum(alt_m / FLOOR_STEP_M, 0.0), float(last))
        i0 = np.minimum(x.astype(np.intp), last - 1)
        rows = np.arange(len(alt_m))
        a = self.cas_floor_mps[rows, i0]
        return a + (self.cas_floor_mps[rows, i0 + 1] - a) * (x - i0)

    def tas_limits(self, alt_m: F64) -> tuple[F64, F64]:
        # Both CAS limits in one conversion (element-wise the same as two calls).
        n = len(self.cas_min_mps)
        both = cas_to_tas(
            np.concatenate([self.cas_min_mps, self.cas_max_mps]), np.concatenate([alt_m, alt_m])
        )
        tas_min = both[:n]
        tas_max = np.minimum(both[n:], self.mach_max * speed_of_sound(alt_m))
        return tas_min, np.maximum(tas_max, tas_min)


@dataclass(frozen=True, slots=True, kw_only=True)
class GuidanceParams:
    """Lead times turning an acceleration into a speed target: ``target = current +
    a * lead``. With the attractive law's own time constants as leads, route following
    asks for the planned speed and vertical speed directly, so an autopilot's lag does
    not accumulate into a drift."""

    vs_lead_s: float = 10.0
    speed_lead_s: float = 20.0
    # Time constant T of the capture below the ceiling, ``v_z <= (ceiling - h) / T``; at
    # least ``vs_max / vert_accel_max`` of the type (12-13 s for the shipped types).
    ceiling_capture_s: float = 15.0


def setpoints(
    accel_mps2: F64,
    state: FleetState,
    env: EnvelopeArrays,
    cycle_s: float,
    *,
    previous: Setpoints | None = None,
    params: GuidanceParams | None = None,
) -> Setpoints:
    """Setpoints for one cycle. The vertical-speed and speed targets move from their
    ``previous`` values by at most the vertical / longitudinal acceleration bound times
    the cycle."""
    gp = params or GuidanceParams()
    vel = air_velocity(state)
    vh = vel[:, :2]
    speed = np.sqrt(vh[:, 0] * vh[:, 0] + vh[:, 1] * vh[:, 1])
    safe = np.where(speed > 1e-6, speed, 1.0)
    track = vh / safe[:, None]
    right = np.stack([track[:, 1], -track[:, 0]], axis=-1)
    a_h = accel_mps2[:, :2]
    a_lat = np.einsum("ij,ij->i", a_h, right)
    a_long = np.einsum("ij,ij->i", a_h, track)
    bank_load = np.arccos(1.0 / np.maximum(env.max_load_factor, 1.0 + 1e-9))
    bank_max = np.minimum(env.bank_limit_rad, bank_load)
    # _clip: np.clip is slow on small arrays.
    bank = _clip(np.arctan(a_lat / G0), -bank_max, bank_max)
    vs = vel[:, 2] + accel_mps2[:, 2] * gp.vs_lead_s
    tas = speed + a_long * gp.speed_lead_s
    if previous is not None:
        dvz = env.vert_accel_max_mps2 * cycle_s
        vs = _clip(vs, previous.vs_mps - dvz, previous.vs_mps + dvz)
        dv = env.long_accel_max_mps2 * cycle_s
        tas = _clip(tas, previous.tas_mps - dv, previous.tas_mps + dv)
    vs = _clip(vs, env.vs_min_mps, env.vs_max_mps)
    vs = np.minimum(vs, ceiling_vs_limit(state.pos_m[:, 2], env, gp))
    tas_min, tas_max = speed_range(env, state.pos_m[:, 2], speed)
    tas = _clip(tas, tas_min, tas_max)
    return Setpoints(bank_rad=bank, vs_mps=vs, tas_mps=tas)


def speed_range(env: EnvelopeArrays, alt_m: F64, speed_mps: F64) -> tuple[F64, F64]:
    """The true airspeeds the guidance commands between at ``alt_m``: the type's CAS / Mach
    range, and never slower than the residual climb's floor, unless already slower (then
    not slower than now, ``speed_mps``)."""
    tas_min, tas_max = env.tas_limits(alt_m)
    floor = env.cas_floor(alt_m)
    if floor is not None:
        tas_min = np.maximum(tas_min, np.minimum(cas_to_tas(floor, alt_m), speed_mps))
    return tas_min, tas_max


def along_track_room(
    state: FleetState, env: EnvelopeArrays, params: GuidanceParams, authority: bool
) -> F64:
    """(N, 2) the horizontal acceleration along its track each aircraft can fly now,
    forward and backward (``LogicParams.reaim_along``): the avoidance limit, falling
    linearly to 0 over the last ``long_accel_max * speed_lead_s`` of true airspeed before
    the type's fastest (forward) or slowest (backward) speed at its altitude, the residual
    climb's floor included; with ``authority`` never above the longitudinal acceleration
    bound."""
    vel = air_velocity(state)
    speed = np.sqrt(vel[:, 0] * vel[:, 0] + vel[:, 1] * vel[:, 1])
    tas_min, tas_max = speed_range(env, state.pos_m[:, 2], speed)
    margin = np.maximum(env.long_accel_max_mps2 * params.speed_lead_s, 1e-6)
    fwd = np.minimum(np.maximum((tas_max - speed) / margin, 0.0), 1.0)
    bwd = np.minimum(np.maximum((speed - tas_min) / margin, 0.0), 1.0)
    top = env.long_accel_max_mps2 if authority else env.avoid_accel_max_mps2
    return np.stack([fwd * top, bwd * top], axis=-1)


def ceiling_vs_limit(alt_m: F64, env: EnvelopeArrays, params: GuidanceParams) -> F64:
    """The highest vertical speed the guidance commands at ``alt_m``: ``(ceiling - h) / T``
    (negative above the ceiling: back down to it), never below the descent limit.

    With ``T >= vs_max / vert_accel_max`` the limit falls at most at the vertical
    acceleration bound while the aircraft climbs (``d/dt = -v_z / T``), so a target that
    was below it before stays within the rate limit after it."""
    t_s = np.maximum(params.ceiling_capture_s, env.vs_max_mps / env.vert_accel_max_mps2)
    return np.maximum((env.ceiling_m - alt_m) / t_s, env.vs_min_mps)


def _clip(x: F64, lo: F64, hi: F64) -> F64:
    """``np.clip(x, lo, hi)``: the same values, cheaper on small arrays."""
    return np.minimum(np.maximum(x, lo), hi)
