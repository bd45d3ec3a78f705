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


def _cpu_s() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def timed_sweep(spec_doc: dict[str, Any] | Path, workers: int) -> tuple[float, float, int]:
    """Wall time (s), CPU time (s, this process and its reaped workers) and run count of one
    fresh sweep."""
    if isinstance(spec_doc, Path):
        spec = load_sweep(spec_doc)
    else:
        spec = parse_sweep(spec_doc, ROOT / "scenarios" / "bench.toml")
    with tempfile.TemporaryDirectory() as tmp:
        cpu0_s = _cpu_s()
        t0_s = time.perf_counter()
        runs = run_sweep(spec, out_dir=tmp, workers=workers, progress=False, plot=False)
        wall_s = time.perf_counter() - t0_s
        cpu_s = _cpu_s() - cpu0_s
    failed = int((runs["status"] != "ok").sum())
    if failed:
        print(f"  warning: {failed} failed runs")
    return wall_s, cpu_s, len(runs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--skip-full", action="store_true", help="skip the full Figure 11 grid")
    args = parser.parse_args()
    print(f"cpu_count = {os.cpu_count()}, load average {os.getloadavg()[0]:.2f} at start")
    medians: dict[int, tuple[float, float]] = {}
    runs = 0
    for workers in args.workers:
        walls, cpus = [], []
        for _ in range(args.repeats):
            wall_s, cpu_s, runs = timed_sweep(small_grid(), workers)
            walls.append(wall_s)
            cpus.append(cpu_s)
        medians[workers] = (statistics.median(walls), statistics.median(cpus))
    base = medians[args.workers[0]][0]
    print(f"small grid: {runs} point-mass runs, median of {args.repeats}")
    print(
        f"{'workers':>8} {'wall_s':>8} {'runs/s':>8} {'speed-up':>9} "
        f"{'cpu_s/run':>10} {'cpu/wall':>9}"
    )
    for workers, (wall_s, cpu_s) in medians.items():
        print(
            f"{workers:>8} {wall_s:>8.2f} {runs / wall_s:>8.2f} {base / wall_s:>9.2f} "
            f"{cpu_s / runs:>10.3f} {cpu_s / wall_s:>9.2f}"
        )
    print("(cpu/wall below the worker count: the cores were busy with something else)")
    if not args.skip_full:
        workers = max(args.workers)
        wall_s, cpu_s, n = timed_sweep(ROOT / "scenarios" / "figure11.toml", workers)
        goal = "met" if wall_s < 60.0 else "not met"
        print(
            f"full figure11 grid: {n} runs, {workers} workers: {wall_s:.1f} s wall, "
            f"{cpu_s:.0f} s CPU ({cpu_s / n:.3f} s/run); goal 60 s {goal}; "
            f"load average {os.getloadavg()[0]:.2f} at the end"
        )


if __name__ == "__main__":
    main()
