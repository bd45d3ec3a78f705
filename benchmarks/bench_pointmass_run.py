"""CPU time of one point-mass run of the Figure 11 grid (scenarios/figure11.toml), per n, and
the projected time of the whole grid (2480 runs, 620 per n) on 2 workers.

For each n, a sample of grid tasks (both logic configurations, a spread of ranges, seed 0)
is run ``--repeats`` times with ``out_dir=None`` as the sweep does; a task's cost is the
median of its CPU times (time.process_time), the cost at n the mean over the sample.

    PYTHONPATH=. python benchmarks/bench_pointmass_run.py [--repeats 5]
        [--save-json before.json] [--baseline-json before.json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

from acas_fdm.io.scenario_file import parse_scenario
from acas_fdm.io.sweep_file import load_sweep
from acas_fdm.scenario import Scenario
from acas_fdm.simulation import run

ROOT = Path(__file__).resolve().parent.parent
NS = (2, 4, 8, 16)
RANGES_NM = (0, 16, 30, 44, 60)
WORKERS = 2


def sample(n: int) -> list[Scenario]:
    """Grid tasks at this n: every configuration, the sample ranges, seed 0."""
    tasks = load_sweep(ROOT / "scenarios" / "figure11.toml").tasks()
    out = []
    for t in tasks:
        p = dict(t.params)
        if p["n"] == n and p["range_nm"] in RANGES_NM and t.seed == 0:
            out.append(parse_scenario(t.document, Path(t.source), t.name))
    return out


def cpu_per_run(scenarios: list[Scenario], repeats: int) -> float:
    medians = []
    for sc in scenarios:
        times = []
        for _ in range(repeats):
            t0 = time.process_time()
            run(sc, out_dir=None)
            times.append(time.process_time() - t0)
        medians.append(statistics.median(times))
    return statistics.fmean(medians)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--save-json", type=Path, help="write the per-n CPU times here")
    parser.add_argument("--baseline-json", type=Path, help="compare with a saved run")
    args = parser.parse_args()
    base: dict[str, float] = {}
    if args.baseline_json is not None:
        base = json.loads(args.baseline_json.read_text())
    tasks = load_sweep(ROOT / "scenarios" / "figure11.toml").tasks()
    per_n_runs = {n: sum(dict(t.params)["n"] == n for t in tasks) for n in NS}
    run(sample(2)[0], out_dir=None)  # warm-up (imports, aircraft types)
    result: dict[str, float] = {}
    print(f"{'n':>3} {'runs':>5} {'cpu_s/run':>10}", end="")
    print(f" {'before':>10} {'ratio':>7}" if base else "")
    for n in NS:
        cpu = cpu_per_run(sample(n), args.repeats)
        result[str(n)] = cpu
        print(f"{n:>3} {per_n_runs[n]:>5} {cpu:>10.4f}", end="")
        if str(n) in base:
            print(f" {base[str(n)]:>10.4f} {base[str(n)] / cpu:>6.2f}x")
        else:
            print()
    grid = sum(per_n_runs[n] * result[str(n)] for n in NS) / WORKERS
    result["grid_s"] = grid
    print(f"projected grid ({len(tasks)} runs, {WORKERS} workers): {grid:.1f} s CPU", end="")
    if "grid_s" in base:
        print(f" (before {base['grid_s']:.1f} s, {base['grid_s'] / grid:.2f}x)")
    else:
        print()
    if args.save_json is not None:
        args.save_json.write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
