"""Sweep plots (matplotlib, Agg, PNG): the paper's Figure 11 from cells.csv aggregates."""

from __future__ import annotations

from pathlib import Path

import pandas as pd


def figure11(cells: pd.DataFrame, *, x: str, curve: str | None, path: Path, title: str) -> None:
    """Mean conflicts, mean LoS and mean deviation against ``x``, a curve per ``curve`` value
    (shaded: the 95 % confidence interval over seeds)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = (
        ("conflicts", "mean conflicts (protection-volume entries)"),
        ("los", "mean losses of separation (pairs)"),
        ("mean_deviation_pct", "mean path deviation (%)"),
    )
    fig, axes = plt.subplots(1, len(panels), figsize=(15, 4.5), constrained_layout=True)
    groups = [(None, cells)] if curve is None else list(cells.groupby(curve, sort=True))
    for ax, (col, label) in zip(axes, panels, strict=True):
        for value, g in groups:
            g = g.sort_values(x)
            xs = pd.to_numeric(g[x], errors="coerce")
            mean = g[f"{col}_mean"].astype(float)
            ci = g[f"{col}_ci95"].astype(float).fillna(0.0)
            name = "" if curve is None else f"{curve} = {value}"
            (line,) = ax.plot(xs, mean, marker=".", label=name)
            ax.fill_between(xs, mean - ci, mean + ci, color=line.get_color(), alpha=0.15)
        ax.set_xlabel(x.replace("_nm", " (NM)") if x.endswith("_nm") else x)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        if curve is not None:
            ax.legend()
    fig.suptitle(title)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
