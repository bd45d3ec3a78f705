"""LoS risk ratio (and the symmetry counts) of a surveillance sweep along each of its three
axes, the other two held at ordinary ADS-B (issue 10's "a plot of LoS risk ratio against each
axis"): a table and ``surveillance_axes.png`` in the sweep's folder.

    python tools/surveillance_axes.py reports/surveillance-encounters-axes
    python tools/surveillance_axes.py reports/surveillance-polygon      # the 45-cell grid too

The sweep's runs.csv names each run's surveillance as a whole table (the ``surveillance``
column) and, where the sweep varied them over it, ``latency_s`` and ``drop_probability``
(``surveillance.latency_s`` ... in the sweep file). Each run's picture is read as
(accuracy, latency, drops); the accuracy axis is "no errors", then NACp / NACv pairs; the
perfect picture (``{}``: no errors, no latency, no drops) is drawn as a line of its own. Per
picture, over every other cell of the sweep (strata, ranges, seeds): for an encounter sweep
(with ``none`` runs) the LoS risk ratio with its 95 % bootstrap interval
(``acas_fdm.io.risk_file.risk_table``, the strata pooled), the losses, induced losses and
NMACs; for every sweep the runs with a loss, the closest pair and the cooperative pairs with
incompatible manoeuvres per run.
"""

from __future__ import annotations

import argparse
import ast
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from acas_fdm.io.risk_file import risk_table

# Ordinary ADS-B: where the two other axes are held.
CENTRE = {"accuracy": "NACp 8 / NACv 2", "latency_s": 1.0, "drop_probability": 0.1}
ACCURACY_ORDER = ["no errors", "NACp 10 / NACv 4", "NACp 9 / NACv 3", "NACp 8 / NACv 2",
                  "NACp 7 / NACv 1"]  # fmt: skip
PERFECT = "perfect"


def picture(row: pd.Series) -> tuple[str, float, float]:
    """(accuracy, latency s, drop probability) of one run's surveillance, or PERFECT."""
    table: dict[str, Any] = ast.literal_eval(str(row["surveillance"]))
    for key in ("latency_s", "drop_probability"):
        # The sweep's column of a key varied over the tables (runs.csv names it by the key).
        for col in (f"surveillance.{key}", key):
            if col in row.index and pd.notna(row[col]):
                table[key] = float(row[col])
    latency = float(table.get("latency_s", 0.0))
    drops = float(table.get("drop_probability", 0.0))
    if "nacp" in table:
        accuracy = f"NACp {int(table['nacp'])} / NACv {int(table.get('nacv', 0))}"
    else:
        sigmas = [float(v) for k, v in table.items() if k.endswith(("_sigma_m", "_sigma_mps"))]
        accuracy = "no errors" if not any(sigmas) else "explicit sigmas"
    if accuracy == "no errors" and latency == 0.0 and drops == 0.0:
        return PERFECT, 0.0, 0.0
    return accuracy, latency, drops


def summarise(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per picture: the risk columns (encounter sweeps) and the symmetry counts."""
    pics = runs.apply(picture, axis=1, result_type="expand")
    runs = runs.assign(accuracy=pics[0], latency_s=pics[1], drop_probability=pics[2])
    runs = runs.assign(
        picture=runs["accuracy"] + "|" + pics[1].astype(str) + "|" + pics[2].astype(str)
    )
    fixed = {"run_key", "config", "model", "resolver", "seed", "surveillance", "picture",
             "accuracy", "latency_s", "drop_probability", "surveillance.latency_s",
             "surveillance.drop_probability"}  # fmt: skip
    # The other cells (strata, ranges ...) pooled: one encounter per (cell, seed).
    others = [c for c in runs.columns[: list(runs.columns).index("seed")] if c not in fixed]
    pooled = runs.copy()
    pooled["seed"] = pooled[[*others, "seed"]].astype(str).agg("/".join, axis=1)
    rows: list[dict[str, Any]] = []
    for pic, group in pooled.groupby("picture", sort=False):
        acc, lat, drop = pic.split("|")
        rec: dict[str, Any] = {"accuracy": acc, "latency_s": float(lat),
                               "drop_probability": float(drop)}  # fmt: skip
        eq = group[group["resolver"] != "none"]
        rec["runs"] = len(eq)
        rec["runs_with_los"] = int((pd.to_numeric(eq["los"]) > 0).sum())
        rec["nmac"] = int((pd.to_numeric(eq["nmac"]) > 0).sum())
        rec["min_sep_nm"] = float(pd.to_numeric(eq["min_sep_nm"]).min())
        rec["incompatible_pairs_per_run"] = float(pd.to_numeric(eq["incompatible_pairs"]).mean())
        if (group["resolver"] == "none").any():
            risk = risk_table(group, [], {str(c): 4.0 for c in group["config"].unique()})
            r = risk.iloc[0]
            for col in ("encounters", "los_none", "los", "los_risk_ratio",
                        "los_risk_ratio_ci95_low", "los_risk_ratio_ci95_high", "induced_los",
                        "nuisance_pct"):  # fmt: skip
                rec[col] = r[col]
        rows.append(rec)
    return pd.DataFrame(rows)


def axis_rows(table: pd.DataFrame, axis: str) -> pd.DataFrame:
    """The pictures along ``axis`` with the other two at ordinary ADS-B, in axis order."""
    keep = pd.Series(True, index=table.index)
    for other, value in CENTRE.items():
        if other != axis:
            keep &= table[other] == value
    rows = table[keep & (table["accuracy"] != PERFECT)]
    if axis == "accuracy":
        order = {a: k for k, a in enumerate(ACCURACY_ORDER)}
        return rows.assign(_o=rows["accuracy"].map(order)).sort_values("_o").drop(columns="_o")
    return rows.sort_values(axis)


def plot(table: pd.DataFrame, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    has_risk = "los_risk_ratio" in table
    metrics = (
        [("los_risk_ratio", "LoS risk ratio")]
        if has_risk
        else [("min_sep_nm", "closest pair (NM)")]
    )
    metrics.append(("incompatible_pairs_per_run", "incompatible pairs per run"))
    perfect = table[table["accuracy"] == PERFECT]
    fig, axes = plt.subplots(len(metrics), 3, figsize=(12, 3.4 * len(metrics)), squeeze=False)
    labels = {"accuracy": "accuracy (1 s latency, 10 % drops)",
              "latency_s": "latency s (NACp 8 / NACv 2, 10 % drops)",
              "drop_probability": "drop probability (NACp 8 / NACv 2, 1 s)"}  # fmt: skip
    for col, axis in enumerate(("accuracy", "latency_s", "drop_probability")):
        rows = axis_rows(table, axis)
        x = np.arange(len(rows)) if axis == "accuracy" else rows[axis].to_numpy(float)
        for row, (metric, name) in enumerate(metrics):
            ax = axes[row][col]
            y = rows[metric].to_numpy(float)
            if metric == "los_risk_ratio":
                lo = y - rows["los_risk_ratio_ci95_low"].to_numpy(float)
                hi = rows["los_risk_ratio_ci95_high"].to_numpy(float) - y
                ax.errorbar(x, y, yerr=[lo, hi], marker="o", capsize=3, label="sff")
            else:
                ax.plot(x, y, marker="o", label="sff")
            if not perfect.empty and math.isfinite(float(perfect[metric].iloc[0])):
                ax.axhline(
                    float(perfect[metric].iloc[0]), ls="--", c="grey", label="perfect picture"
                )
            if axis == "accuracy":
                ax.set_xticks(x, [a.replace(" / ", "\n") for a in rows["accuracy"]], fontsize=8)
            ax.set_xlabel(labels[axis])
            ax.set_ylabel(name)
            ax.grid(alpha=0.3)
            if row == 0 and col == 0:
                ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep_dir", type=Path)
    args = ap.parse_args(argv)
    runs_csv = args.sweep_dir / "runs.csv"
    if not runs_csv.is_file():
        print(f"surveillance_axes: {runs_csv}: no such file (run the sweep first)", file=sys.stderr)
        return 2
    runs = pd.read_csv(runs_csv, dtype={"surveillance": str})
    if "surveillance" not in runs:
        print(f"surveillance_axes: {runs_csv}: not a surveillance sweep", file=sys.stderr)
        return 2
    runs = runs[runs["status"] == "ok"]
    table = summarise(runs)
    table.to_csv(args.sweep_dir / "surveillance_axes.csv", index=False)
    with pd.option_context("display.width", 200, "display.max_columns", 30):
        print(table.to_string(index=False))
    plot(table, args.sweep_dir / "surveillance_axes.png", args.sweep_dir.name)
    print(f"{args.sweep_dir / 'surveillance_axes.csv'}, {args.sweep_dir / 'surveillance_axes.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
