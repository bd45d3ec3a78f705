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


def risk_plot(risk_df: pd.DataFrame, runs: pd.DataFrame, *, path: Path, title: str) -> None:
    """An encounter sweep at a glance: LoS and NMAC risk ratios with their 95 % intervals
    per resolver (and configuration / model), and the distributions (empirical CDFs over
    encounters) of the lateral and vertical burden: the largest distance from the planned
    path and the largest altitude deviation from the planned profile."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8), constrained_layout=True)
    ax = axes[0]
    labels = [
        f"{r.resolver}\n{r.config}, {r.model}" if len(risk_df) > 1 else str(r.resolver)
        for r in risk_df.itertuples()
    ]
    xs = np.arange(len(risk_df))
    for off, kind, color in ((-0.17, "los", "tab:blue"), (0.17, "nmac", "tab:red")):
        val = risk_df[f"{kind}_risk_ratio"].astype(float).to_numpy()
        lo = risk_df[f"{kind}_risk_ratio_ci95_low"].astype(float).to_numpy()
        hi = risk_df[f"{kind}_risk_ratio_ci95_high"].astype(float).to_numpy()
        err = np.vstack([np.nan_to_num(val - lo), np.nan_to_num(hi - val)])
        ax.bar(xs + off, val, width=0.34, color=color, label=f"{kind.upper()} risk ratio")
        ax.errorbar(xs + off, val, yerr=err, fmt="none", ecolor="k", capsize=4)
    ax.axhline(1.0, color="grey", lw=0.8, ls="--")
    ax.set_xticks(xs, labels)
    ax.set_ylabel("risk ratio (equipped / unequipped), 95 % CI")
    ax.legend()
    ax.grid(True, axis="y", alpha=0.3)
    for ax, col, label in (
        (axes[1], "max_xtrack_nm", "largest distance from the planned path (NM)"),
        (axes[2], "max_alt_dev_ft", "largest altitude deviation from the plan (ft)"),
    ):
        ok = runs[runs["status"] == "ok"]
        for key, g in ok.groupby(["config", "model", "resolver"], sort=False):
            v = np.sort(pd.to_numeric(g[col], errors="coerce").dropna().to_numpy())
            if len(v) == 0:
                continue
            name = key[2] if len(risk_df) <= 1 else " ".join(str(k) for k in key)
            ax.step(v, np.arange(1, len(v) + 1) / len(v), where="post", label=name)
        ax.set_xlabel(label)
        ax.set_ylabel("share of encounters")
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.suptitle(title)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
