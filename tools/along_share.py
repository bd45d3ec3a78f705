"""How much of each equipped aircraft's avoidance force lies along its own track (round 45,
docs/experiments.md): fly scenario files (a sweep's ``failures/*.toml``, say) and print, per
loss of separation and cooperative aircraft of its pair, the along-track share of the
horizontal avoidance force over the window before the loss starts (``sum |f_t| / sum |f_h|``
over the cycles where the force is above 0.05 m/s^2) and the aircraft's ground-speed range
in that window (a range of a few knots under a force of metres per second squared: the
aircraft sat at the edge of its speed range).

    python tools/along_share.py reports/variants/mixdev_r45b/failures/sff-best-*.toml \\
        [--window 120] [--out /tmp/along]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd


def shares(run_dir: Path, window_s: float) -> list[dict[str, object]]:
    events = pd.read_csv(run_dir / "events.csv")
    traj = pd.read_csv(run_dir / "trajectory.csv")
    summary = pd.read_csv(run_dir / "summary.csv")
    coop = set(summary[summary["equipage"] == "cooperative"]["aircraft"])
    rows: list[dict[str, object]] = []
    for _, e in events[events["kind"] == "los"].iterrows():
        for ac in (e["aircraft_1"], e["aircraft_2"]):
            if ac not in coop:
                continue
            a = traj[
                (traj["aircraft"] == ac)
                & (traj["time_s"] >= e["start_s"] - window_s)
                & (traj["time_s"] < e["start_s"])
            ]
            hdg = np.radians(a["heading_deg"].to_numpy())
            fe, fn = a["avoid_east_mps2"].to_numpy(), a["avoid_north_mps2"].to_numpy()
            along = fe * np.sin(hdg) + fn * np.cos(hdg)
            across = fe * np.cos(hdg) - fn * np.sin(hdg)
            on = np.hypot(fe, fn) > 0.05
            norm = float(np.hypot(along[on], across[on]).sum())
            rows.append(
                {
                    "run": run_dir.name,
                    "pair": e["pair"],
                    "aircraft": ac,
                    "along_share": round(float(np.abs(along[on]).sum()) / norm, 2)
                    if norm > 0.0
                    else float("nan"),
                    "cycles": int(on.sum()),
                    "min_h_nm": e["min_h_nm"],
                    "min_v_ft": e["min_v_ft"],
                    "gs_min_kt": round(float(a["ground_speed_kt"].min()), 1),
                    "gs_max_kt": round(float(a["ground_speed_kt"].max()), 1),
                }
            )
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="+", type=Path)
    ap.add_argument("--window", type=float, default=120.0, help="seconds before each loss")
    ap.add_argument("--out", type=Path, default=None, help="report folders (default: temp)")
    args = ap.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="along-"))
    rows: list[dict[str, object]] = []
    for path in args.scenarios:
        run_dir = out / path.stem
        if not (run_dir / "events.csv").exists():
            cmd = [sys.executable, "-m", "acas_fdm.cli", "fly", str(path), "--out", str(run_dir)]
            subprocess.run([*cmd, "--quiet"], check=True)
        rows += shares(run_dir, args.window)
    table = pd.DataFrame(rows)
    pd.set_option("display.width", 200)
    print(table.to_string(index=False))
    if len(table):
        print(
            f"\nalong-track share: median {table['along_share'].median():.2f}, "
            f"range {table['along_share'].min():.2f}-{table['along_share'].max():.2f} "
            f"({len(table)} aircraft of {len(args.scenarios)} scenarios)"
        )


if __name__ == "__main__":
    main()
