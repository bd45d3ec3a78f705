"""Closest point of approach (CPA) of two aircraft, the encounter-model sense: the time of
the smallest *horizontal* separation, the horizontal miss distance (HMD) then, and the
vertical miss distance (VMD, absolute) at that time.

Between samples both aircraft are taken to move linearly (the monitor's convention), so
the minimum is found exactly within each interval, not only at the samples.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from acas_fdm.units import FT, NM

F64 = NDArray[np.float64]


@dataclass(frozen=True, slots=True, kw_only=True)
class Cpa:
    time_s: float
    hmd_m: float
    vmd_m: float


def cpa_of_tracks(t_s: F64, a_m: F64, b_m: F64) -> Cpa:
    """CPA of two tracks sampled at the same times ``t_s`` (K,), positions (K, 3) east,
    north, up in metres."""
    t = np.asarray(t_s, dtype=float)
    r = np.asarray(b_m, dtype=float) - np.asarray(a_m, dtype=float)
    if len(t) == 0:
        raise ValueError("empty tracks")
    if len(t) == 1:
        return Cpa(time_s=float(t[0]), hmd_m=float(np.hypot(*r[0, :2])), vmd_m=abs(r[0, 2]))
    r0 = r[:-1, :2]
    dr = r[1:, :2] - r0
    dd = np.einsum("ij,ij->i", dr, dr)
    # Fraction of each interval at which |r0 + f dr| is smallest, clipped to [0, 1].
    f = np.clip(-np.einsum("ij,ij->i", r0, dr) / np.where(dd > 0.0, dd, 1.0), 0.0, 1.0)
    f = np.where(dd > 0.0, f, 0.0)
    h = np.hypot(*(r0 + f[:, None] * dr).T)
    k = int(np.argmin(h))
    dz = r[k, 2] + f[k] * (r[k + 1, 2] - r[k, 2])
    time_s = t[k] + f[k] * (t[k + 1] - t[k])
    return Cpa(time_s=float(time_s), hmd_m=float(h[k]), vmd_m=float(abs(dz)))


def trajectory_cpa(trajectory_csv: str | Path, id_a: str, id_b: str) -> Cpa:
    """CPA of aircraft ``id_a`` and ``id_b`` in a run's ``trajectory.csv``."""
    import pandas as pd

    df = pd.read_csv(trajectory_csv, usecols=["time_s", "aircraft", "x_nm", "y_nm", "alt_ft"])
    a = df[df["aircraft"] == id_a].sort_values("time_s")
    b = df[df["aircraft"] == id_b].sort_values("time_s")
    if a.empty or b.empty:
        raise ValueError(f"{trajectory_csv}: no rows for {id_a if a.empty else id_b}")
    common = np.intersect1d(a["time_s"].to_numpy(), b["time_s"].to_numpy())
    a = a[a["time_s"].isin(common)]
    b = b[b["time_s"].isin(common)]

    def track(d: pd.DataFrame) -> F64:
        return np.column_stack(
            [d["x_nm"].to_numpy() * NM, d["y_nm"].to_numpy() * NM, d["alt_ft"].to_numpy() * FT]
        )

    return cpa_of_tracks(common.astype(float), track(a), track(b))
