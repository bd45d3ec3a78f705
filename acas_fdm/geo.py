"""WGS84 geodetic, ECEF and local East-North-Up conversions (exact, no flat-earth shortcut)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

WGS84_A = 6378137.0
WGS84_F = 1.0 / 298.257223563
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)
WGS84_B = WGS84_A * (1.0 - WGS84_F)
WGS84_EP2 = (WGS84_A**2 - WGS84_B**2) / WGS84_B**2

F64 = NDArray[np.float64]


def geodetic_to_ecef(lat_rad: ArrayLike, lon_rad: ArrayLike, h_m: ArrayLike) -> F64:
    """Geodetic latitude, longitude (rad) and height above the ellipsoid (m) -> ECEF (..., 3) m."""
    lat = np.asarray(lat_rad, dtype=float)
    lon = np.asarray(lon_rad, dtype=float)
    h = np.asarray(h_m, dtype=float)
    n = WGS84_A / np.sqrt(1.0 - WGS84_E2 * np.sin(lat) ** 2)
    x = (n + h) * np.cos(lat) * np.cos(lon)
    y = (n + h) * np.cos(lat) * np.sin(lon)
    z = (n * (1.0 - WGS84_E2) + h) * np.sin(lat)
    return np.stack([x, y, z], axis=-1)


def ecef_to_geodetic(xyz_m: ArrayLike) -> tuple[F64, F64, F64]:
    """ECEF (..., 3) m -> (lat rad, lon rad, height m), Bowring's method refined twice."""
    p_xyz = np.asarray(xyz_m, dtype=float)
    x, y, z = p_xyz[..., 0], p_xyz[..., 1], p_xyz[..., 2]
    lon = np.arctan2(y, x)
    p = np.hypot(x, y)
    theta = np.arctan2(z * WGS84_A, p * WGS84_B)
    lat = np.arctan2(
        z + WGS84_EP2 * WGS84_B * np.sin(theta) ** 3,
        p - WGS84_E2 * WGS84_A * np.cos(theta) ** 3,
    )
    for _ in range(2):
        n = WGS84_A / np.sqrt(1.0 - WGS84_E2 * np.sin(lat) ** 2)
        h = p / np.cos(lat) - n
        lat = np.arctan2(z, p * (1.0 - WGS84_E2 * n / (n + h)))
    n = WGS84_A / np.sqrt(1.0 - WGS84_E2 * np.sin(lat) ** 2)
    h = p / np.cos(lat) - n
    return lat, lon, h


def enu_rotation(lat0_rad: float, lon0_rad: float) -> F64:
    """Rotation matrix whose rows are the East, North, Up unit vectors in ECEF."""
    sl, cl = np.sin(lat0_rad), np.cos(lat0_rad)
    so, co = np.sin(lon0_rad), np.cos(lon0_rad)
    return np.array(
        [
            [-so, co, 0.0],
            [-sl * co, -sl * so, cl],
            [cl * co, cl * so, sl],
        ]
    )


class LocalFrame:
    """East-North-Up frame (metres) tangent to the ellipsoid at a reference point.

    ``up`` of the ENU frame is height above the reference point along its normal; the
    simulation uses geodetic altitude for the vertical axis instead (see ``to_enu``),
    so vertical separation is always the difference of altitudes, as ATC measures it.
    """

    def __init__(self, lat0_deg: float, lon0_deg: float) -> None:
        self.lat0_rad = float(np.deg2rad(lat0_deg))
        self.lon0_rad = float(np.deg2rad(lon0_deg))
        self.rot = enu_rotation(self.lat0_rad, self.lon0_rad)
        self.origin_ecef = geodetic_to_ecef(self.lat0_rad, self.lon0_rad, 0.0)

    def ecef_to_enu(self, xyz_m: ArrayLike) -> F64:
        d = np.asarray(xyz_m, dtype=float) - self.origin_ecef
        return d @ self.rot.T

    def ecef_vel_to_enu(self, v_xyz_mps: ArrayLike) -> F64:
        return np.asarray(v_xyz_mps, dtype=float) @ self.rot.T

    def enu_to_ecef(self, enu_m: ArrayLike) -> F64:
        return np.asarray(enu_m, dtype=float) @ self.rot + self.origin_ecef

    def to_enu(self, lat_rad: ArrayLike, lon_rad: ArrayLike, alt_m: ArrayLike) -> F64:
        """Geodetic -> simulation frame: horizontal ENU east/north of the point on the
        ellipsoid, vertical = geodetic altitude."""
        ground = geodetic_to_ecef(lat_rad, lon_rad, np.zeros_like(np.asarray(alt_m, float)))
        enu = self.ecef_to_enu(ground)
        enu[..., 2] = np.asarray(alt_m, dtype=float)
        return enu

    def to_geodetic(self, enu_m: ArrayLike) -> tuple[F64, F64, F64]:
        """Simulation frame -> (lat rad, lon rad, alt m). Inverse of ``to_enu`` for the
        horizontal part (one fixed-point refinement on the ground point)."""
        e = np.asarray(enu_m, dtype=float)
        alt = e[..., 2].copy()
        flat = e.copy()
        flat[..., 2] = 0.0
        lat, lon, _ = ecef_to_geodetic(self.enu_to_ecef(flat))
        for _ in range(4):
            back = self.to_enu(lat, lon, np.zeros_like(alt))
            d_east = e[..., 0] - back[..., 0]
            d_north = e[..., 1] - back[..., 1]
            # Newton step in the local metric: d(north) ~ M dlat, d(east) ~ N cos(lat) dlon.
            s2 = np.sin(lat) ** 2
            n = WGS84_A / np.sqrt(1.0 - WGS84_E2 * s2)
            m = n * (1.0 - WGS84_E2) / (1.0 - WGS84_E2 * s2)
            lat = lat + d_north / m
            lon = lon + d_east / (n * np.cos(lat))
        return lat, lon, alt
