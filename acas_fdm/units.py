"""Unit conversions, used only at the edges (scenario input, JSBSim adapter, reports).

Heading convention, written once: true heading, clockwise from north, radians inside.
In the East-North-Up frame a heading ``psi`` and ground speed ``V`` give
``v_east = V sin(psi)``, ``v_north = V cos(psi)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

NM = 1852.0  # metres per nautical mile
FT = 0.3048  # metres per foot
KT = NM / 3600.0  # metres per second per knot
FPM = FT / 60.0  # metres per second per foot-per-minute
G0 = 9.80665  # standard gravity, m/s^2
DEG = np.pi / 180.0


def heading_from_velocity(v_east: ArrayLike, v_north: ArrayLike) -> NDArray[np.float64]:
    """True heading in radians in [0, 2 pi), clockwise from north."""
    return np.mod(np.arctan2(v_east, v_north), 2.0 * np.pi)


def velocity_from_heading(
    heading_rad: ArrayLike, speed_mps: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(v_east, v_north) for a true heading (rad) and a ground speed (m/s)."""
    h = np.asarray(heading_rad, dtype=float)
    s = np.asarray(speed_mps, dtype=float)
    return s * np.sin(h), s * np.cos(h)
