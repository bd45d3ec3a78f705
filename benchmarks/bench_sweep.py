"""Sweep throughput with 1 and 2 local workers on one small grid (medians of a few repeats),
and the wall time of the full point-mass Figure 11 grid (scenarios/figure11.toml).

    PYTHONPATH=. python benchmarks/bench_sweep.py [--repeats 3] [--skip-full] [--workers 1 2]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from acas_fdm.io.sweep_file import load_sweep, parse_sweep
from acas_fdm.sweep import run_sweep

ROOT = Path(__file__).resolve().parent.parent


def small_grid() -> dict[str, Any]:
    """16 point-mass runs: n = 4, 8; ranges 20, 40; 4 seeds (convergence-8 geometry)."""
    return {
        "sweep": {
            "name": "bench",
            "base": "convergence-8.toml",
            "seeds": 4,
            "models": "pointmass",
            "vary": {"generator.n": [4, 8], "logic.range_nm": [20, 40]},
        }
    }


def timed_sweep(spec_doc: dict[str, Any] | Path, workers: int) -> tuple[float, int]:
    """Wall time (s) and run count of one fresh sweep."""
    if isinstance(spec_doc, Path):
        spec = load_sweep(spec_doc)
    else:
        spec = parse_sweep(spec_doc, ROOT / "scenarios" / "bench.toml")
    with tempfile.TemporaryDirectory() as tmp:
        t0_s = time.perf_counter()
        runs = run_sweep(spec, out_dir=tmp, workers=workers, progress=False, plot=False)
        wall_s = time.perf_counter() - t0_s
    failed = int((runs["status"] != "ok").sum())
    if failed:
        print(f"  warning: {failed} failed runs")
    return wall_s, len(runs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--skip-full", action="store_true", help="skip the full Figure 11 grid")
    args = parser.parse_args()
    print(f"cpu_count = {os.cpu_count()}")
    medians: dict[int, float] = {}
    runs = 0
    for workers in args.workers:
        times = []
        for _ in range(args.repeats):
            wall_s, runs = timed_sweep(small_grid(), workers)
            times.append(wall_s)
        medians[workers] = statistics.median(times)
    base = medians[args.workers[0]]
    print(f"small grid: {runs} point-mass runs, median of {args.repeats}")
    print(f"{'workers':>8} {'wall_s':>8} {'runs/s':>8} {'speed-up':>9}")
    for workers, wall_s in medians.items():
        print(f"{workers:>8} {wall_s:>8.2f} {runs / wall_s:>8.2f} {base / wall_s:>9.2f}")
    if not args.skip_full:
        workers = max(args.workers)
        wall_s, n = timed_sweep(ROOT / "scenarios" / "figure11.toml", workers)
        goal = "met" if wall_s < 60.0 else "not met"
        print(
            f"full figure11 grid: {n} runs, {workers} workers: {wall_s:.1f} s "
            f"({n / wall_s:.1f} runs/s; goal 60 s {goal})"
        )


if __name__ == "__main__":
    main()
