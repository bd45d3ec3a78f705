"""International Standard Atmosphere (troposphere and lower stratosphere) and airspeed
conversions, SI. Enough to turn the envelope's CAS/Mach limits into true airspeeds."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

F64 = NDArray[np.float64]

T0_K = 288.15
P0_PA = 101325.0
RHO0 = 1.225
LAPSE_K_M = -0.0065
R_AIR = 287.05287
GAMMA = 1.4
G0 = 9.80665
H_TROPO_M = 11000.0
A0_MPS = float(np.sqrt(GAMMA * R_AIR * T0_K))


def isa(alt_m: ArrayLike) -> tuple[F64, F64, F64]:
    """(temperature K, pressure Pa, density kg/m^3) at geopotential altitude ``alt_m``."""
    h = np.clip(np.asarray(alt_m, dtype=float), -500.0, 20000.0)
    t_tropo = T0_K + LAPSE_K_M * h
    p_tropo = P0_PA * (t_tropo / T0_K) ** (-G0 / (LAPSE_K_M * R_AIR))
    t11 = T0_K + LAPSE_K_M * H_TROPO_M
    p11 = P0_PA * (t11 / T0_K) ** (-G0 / (LAPSE_K_M * R_AIR))
    p_strat = p11 * np.exp(-G0 * (h - H_TROPO_M) / (R_AIR * t11))
    t = np.where(h <= H_TROPO_M, t_tropo, t11)
    p = np.where(h <= H_TROPO_M, p_tropo, p_strat)
    return t, p, p / (R_AIR * t)


def speed_of_sound(alt_m: ArrayLike) -> F64:
    t, _, _ = isa(alt_m)
    return np.sqrt(GAMMA * R_AIR * t)


def cas_to_tas(cas_mps: ArrayLike, alt_m: ArrayLike) -> F64:
    """Calibrated to true airspeed (compressible, subsonic)."""
    _, p, rho = isa(alt_m)
    cas = np.asarray(cas_mps, dtype=float)
    qc = P0_PA * ((1.0 + 0.2 * (cas / A0_MPS) ** 2) ** 3.5 - 1.0)
    return np.sqrt(7.0 * p / rho * ((qc / p + 1.0) ** (1.0 / 3.5) - 1.0))


def tas_to_cas(tas_mps: ArrayLike, alt_m: ArrayLike) -> F64:
    _, p, rho = isa(alt_m)
    tas = np.asarray(tas_mps, dtype=float)
    qc = p * ((1.0 + rho * tas**2 / (7.0 * p)) ** 3.5 - 1.0)
    return A0_MPS * np.sqrt(5.0 * ((qc / P0_PA + 1.0) ** (1.0 / 3.5) - 1.0))
