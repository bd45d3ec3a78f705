"""Whole `acas-fdm fly` runs of generated traffic: simulated seconds per wall second and peak
resident memory, side by side for several traffic sizes, in one run.

Each size flies a copy of ``scenarios/traffic-1000.toml`` (or ``traffic-10000.toml`` for
N = 10,000) with ``n`` and ``duration_s`` replaced, in a child process (so that its peak RSS
is its own: ``resource.getrusage(RUSAGE_CHILDREN)`` of a fresh process), reports in a
temporary folder. The rate is the run's own ``simulated_s / wall_s`` from run.csv (the
cycle loop, without start-up) and the whole process's (start-up, generation and writing
included). These machines are shared and noisy: read the ratios between sizes, and the
median of ``--repeats``.

    python benchmarks/bench_traffic.py [--sizes 100,1000,10000] [--duration 300] [--repeats 1]
"""

from __future__ import annotations

import argparse
import csv
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

CHILD = """
import resource, sys
from pathlib import Path
from acas_fdm.io import load_scenario
from acas_fdm.simulation import run
result = run(load_scenario(Path(sys.argv[1])), out_dir=Path(sys.argv[2]))
print("LOOP", result.simulated_s, result.wall_s)
print("PEAK_RSS_KB", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def scenario_copy(n: int, duration_s: float, folder: Path) -> Path:
    base = ROOT / "scenarios" / ("traffic-10000.toml" if n >= 10_000 else "traffic-1000.toml")
    text = base.read_text()
    text = re.sub(r"(?m)^duration_s = .*$", f"duration_s = {duration_s}", text)
    text = re.sub(r"(?m)^n = .*$", f"n = {n}", text)
    text = re.sub(r"(?m)^name = .*$", f'name = "traffic-{n}-bench"', text)
    path = folder / f"traffic-{n}.toml"
    path.write_text(text)
    return path


def fly(n: int, duration_s: float) -> tuple[float, float, float]:
    """(loop sim-s per wall-s, whole-process sim-s per wall-s, peak RSS in MB)."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        path = scenario_copy(n, duration_s, folder)
        out = folder / "out"
        t0 = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, "-c", CHILD, str(path), str(out)],
            capture_output=True,
            text=True,
            check=False,
        )
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            raise SystemExit(f"fly failed (N = {n}): {proc.stderr.strip()[-500:]}")
        rss_kb = float(re.findall(r"PEAK_RSS_KB (\d+)", proc.stdout)[-1])
        sim, loop_wall = (float(x) for x in re.findall(r"LOOP (\S+) (\S+)", proc.stdout)[-1])
        with (out / "run.csv").open() as f:
            status = {row[0]: row[1] for row in csv.reader(f)}["status"]
        if status != "complete":
            raise SystemExit(f"N = {n}: run {status}")
        return sim / loop_wall, sim / wall, rss_kb / 1024.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="100,1000,10000")
    ap.add_argument("--duration", type=float, default=300.0, help="simulated seconds per run")
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args()
    rows = []
    for n in (int(s) for s in args.sizes.split(",")):
        dur = args.duration if n < 10_000 else min(args.duration, 60.0)
        runs = [fly(n, dur) for _ in range(args.repeats)]
        loop = statistics.median(r[0] for r in runs)
        whole = statistics.median(r[1] for r in runs)
        rss = max(r[2] for r in runs)
        rows.append((n, dur, loop, whole, rss))
    print(
        f"{'N':>6} {'sim s':>7} {'loop sim-s/wall-s':>18} {'process sim-s/wall-s':>21} "
        f"{'peak RSS MB':>12} {'loop rate x N vs first':>23}"
    )
    first = rows[0][2] * rows[0][0]
    for n, dur, loop, whole, rss in rows:
        print(
            f"{n:>6} {dur:>7.0f} {loop:>18.2f} {whole:>21.2f} {rss:>12.0f} "
            f"{loop * n / first:>23.2f}"
        )
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} (1 min), {load[1]:.2f} (5 min) on {os.cpu_count()} cores")
    print("goals: N = 1000 >= 20 sim-s per wall-s and peak RSS < 2 GB; N = 10000: an hour, < 8 GB")


if __name__ == "__main__":
    main()
