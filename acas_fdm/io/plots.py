"""``--plot``: horizontal tracks and separation over time, from the run's CSV reports."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def plot_run(out_dir: Path, h0_m: float, v0_m: float, title: str | None = None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from acas_fdm.io.reports import read_table

    name = title or out_dir.name
    traj = read_table(out_dir, "trajectory")  # .parquet or .csv
    fig, ax = plt.subplots(figsize=(7, 7))
    for aid, g in traj.groupby("aircraft", sort=False):
        ax.plot(g["x_nm"], g["y_nm"], label=str(aid), lw=1.2)
        ax.plot(g["x_nm"].iloc[0], g["y_nm"].iloc[0], "o", ms=3, color=ax.lines[-1].get_color())
    ax.set_aspect("equal")
    ax.set_xlabel("east (NM)")
    ax.set_ylabel("north (NM)")
    ax.set_title(f"Horizontal tracks: {name}")
    if traj["aircraft"].nunique() <= 16:
        ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.savefig(out_dir / "tracks.png", dpi=110, bbox_inches="tight")
    plt.close(fig)

    ids = list(dict.fromkeys(traj["aircraft"]))
    t = np.unique(traj["time_s"].to_numpy())
    x = traj.pivot(index="time_s", columns="aircraft", values="x_nm")[ids].to_numpy()
    y = traj.pivot(index="time_s", columns="aircraft", values="y_nm")[ids].to_numpy()
    z = traj.pivot(index="time_s", columns="aircraft", values="alt_ft")[ids].to_numpy()
    fig, ax = plt.subplots(figsize=(9, 4.5))
    h0_nm, v0_ft = h0_m / 1852.0, v0_m / 0.3048
    worst = np.full(len(t), np.inf)
    for i in range(len(ids)):
        for j in range(i + 1, len(ids)):
            h = np.hypot(x[:, i] - x[:, j], y[:, i] - y[:, j])
            v = np.abs(z[:, i] - z[:, j])
            hv = np.where(v < v0_ft, h, np.nan)
            worst = np.fmin(worst, np.where(np.isnan(hv), np.inf, hv))
            if len(ids) <= 8:
                ax.plot(t, h, lw=0.8, alpha=0.6, label=f"{ids[i]}-{ids[j]}")
    ax.plot(t, np.where(np.isfinite(worst), worst, np.nan), "k", lw=2, label="min, within v0")
    ax.axhline(h0_nm, color="r", ls="--", label=f"h0 = {h0_nm:g} NM")
    ax.set_ylim(0, max(4 * h0_nm, 1.0))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("horizontal separation (NM)")
    ax.set_title(f"Separation: {name}")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    fig.savefig(out_dir / "separation.png", dpi=110, bbox_inches="tight")
    plt.close(fig)
