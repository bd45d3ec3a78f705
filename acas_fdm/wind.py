"""Wind: the motion of the air mass, uniform or by altitude, and what it does to a plan.

Conventions (written once, tested in tests/test_wind.py):
- a layer's ``from_rad`` is where the wind blows *from* (meteorological), true,
  clockwise from north, in the simulation frame (as the aircraft's headings are);
- :meth:`Wind.velocity_mps` is the velocity of the air, east and north, i.e. the
  direction the air moves *towards*: a wind from 270 deg moves the air east
  (``+east``). JSBSim's ``atmosphere/wind-north-fps`` / ``wind-east-fps`` are the same
  quantity (the air moves towards north for a positive value; the 6-DOF's airspeed is
  ``|v_ground - wind|``), measured in tests/test_wind.py;
- by altitude, the wind *vector* components are interpolated linearly in altitude
  between layers and held constant beyond the lowest and highest layers.

Air data: each dynamics model reports the wind at each aircraft in ``FleetState.extra``
(``wind_east_mps``, ``wind_north_mps``) when a wind is set, as an aircraft's own air
data give it (ground velocity minus air velocity). The guidance and the plan read it
from there: with no wind set the keys are absent and nothing changes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from acas_fdm.dynamics.base import FleetState

F64 = NDArray[np.float64]

WIND_EAST = "wind_east_mps"
WIND_NORTH = "wind_north_mps"


@dataclass(frozen=True, slots=True, kw_only=True)
class WindLayer:
    alt_m: float  # geodetic altitude of the layer (ignored for a uniform wind)
    from_rad: float  # where the wind blows from, true, clockwise from north
    speed_mps: float  # wind speed (>= 0)


@dataclass(frozen=True, slots=True, kw_only=True)
class Wind:
    """The air mass's motion: one layer (``uniform``) or layers sorted by altitude."""

    layers: tuple[WindLayer, ...]
    uniform: bool = True

    @classmethod
    def constant(cls, from_rad: float, speed_mps: float) -> Wind:
        return cls(layers=(WindLayer(alt_m=0.0, from_rad=from_rad, speed_mps=speed_mps),))

    def _components(self) -> tuple[F64, F64, F64]:
        alt = np.array([x.alt_m for x in self.layers], dtype=float)
        frm = np.array([x.from_rad for x in self.layers], dtype=float)
        spd = np.array([x.speed_mps for x in self.layers], dtype=float)
        # ``+ 0.0``: a calm wind is +0.0, never -0.0 (x - 0.0 and x + 0.0 change no x
        # but a signed zero's sign, and no value then differs from a run without wind).
        east = -spd * np.sin(frm) + 0.0
        north = -spd * np.cos(frm) + 0.0
        return alt, east, north

    def velocity_mps(self, alt_m: F64) -> F64:
        """(N, 2) air velocity east, north [m/s] at altitudes ``alt_m`` (N,)."""
        alt, east, north = self._components()
        h = np.asarray(alt_m, dtype=float)
        if self.uniform or len(self.layers) == 1:
            out = np.empty((h.shape[0], 2))
            out[:, 0] = east[0]
            out[:, 1] = north[0]
            return out
        return np.stack([np.interp(h, alt, east), np.interp(h, alt, north)], axis=-1)

    def describe(self) -> str:
        """``60 kt from 225 deg``, or the layers, lowest first."""
        from acas_fdm.units import DEG, FT, KT

        def one(x: WindLayer) -> str:
            return f"{x.speed_mps / KT:g} kt from {x.from_rad / DEG:g} deg"

        if self.uniform:
            return one(self.layers[0])
        return "; ".join(f"{one(x)} at {x.alt_m / FT:g} ft" for x in self.layers)


def air_data_wind(state: FleetState) -> F64 | None:
    """(N, 2) wind east, north at each aircraft as its air data give it, or None when
    the dynamics fly without a wind."""
    east = state.extra.get(WIND_EAST)
    north = state.extra.get(WIND_NORTH)
    if east is None or north is None:
        return None
    return np.stack([east, north], axis=-1)


def air_velocity(state: FleetState) -> F64:
    """(N, 3) velocity relative to the air (the ground velocity when no wind is set)."""
    wind = air_data_wind(state)
    if wind is None:
        return state.vel_mps
    air = state.vel_mps.copy()
    air[:, :2] -= wind
    return air


def ground_speed_for_airspeed(direction: F64, tas_mps: F64, wind_mps: F64) -> F64:
    """(N,) ground speed along the unit ``direction`` (N, 2) of an aircraft flying at
    true airspeed ``tas_mps`` in ``wind_mps`` (N, 2): the wind triangle
    ``|gs d - w| = V``, i.e. ``gs = d.w + sqrt(V^2 - |w|^2 + (d.w)^2)`` (0 when the
    wind is faster than the aircraft across the course). Calm: exactly ``V``."""
    along = direction[:, 0] * wind_mps[:, 0] + direction[:, 1] * wind_mps[:, 1]
    w2 = wind_mps[:, 0] * wind_mps[:, 0] + wind_mps[:, 1] * wind_mps[:, 1]
    disc = tas_mps * tas_mps - w2 + along * along
    return np.maximum(along + np.sqrt(np.maximum(disc, 0.0)), 0.0)
