"""JSBSimDynamics on one process vs worker processes: the speed-up of ``--workers``.

python benchmarks/bench_workers.py --aircraft 16 --seconds 300 --repeats 3
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_jsbsim_floor import dynamics_run_detail, fleet


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--aircraft", type=int, default=16)
    parser.add_argument("--seconds", type=float, default=300.0, help="simulated seconds")
    parser.add_argument("--cycle-s", type=float, default=10.0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    types = fleet(args.aircraft)
    one, many = [], []
    for _ in range(args.repeats):
        one.append(dynamics_run_detail(types, args.seconds, args.cycle_s, workers=1))
        many.append(dynamics_run_detail(types, args.seconds, args.cycle_s, args.workers))

    def med(runs: list[dict[str, Any]], key: str) -> float:
        return statistics.median(r[key] for r in runs)

    a = [med(one, "total_s"), med(one, "stepping_s")]
    b = [med(many, "total_s"), med(many, "stepping_s")]
    print(f"{args.aircraft} aircraft, {args.seconds:g} simulated s, cycle {args.cycle_s:g} s,")
    print(f"median of {args.repeats} repeats, wall s (total includes start-up and trim)")
    print(f"{'':<16}{'total':>8}{'stepping':>10}{'sim s/wall s':>14}")
    for name, x in (("workers=1", a), (f"workers={args.workers}", b)):
        print(f"{name:<16}{x[0]:8.3f}{x[1]:10.3f}{args.seconds / x[0]:14.1f}")
    print(f"{'speed-up':<16}{a[0] / b[0]:8.3f}{a[1] / b[1]:10.3f}")
    # On a loaded machine the wall clock says little; CPU seconds do not depend on the load:
    # one process's stepping CPU over the busiest worker's is the stepping speed-up on idle
    # cores (the main process only waits while the workers step).
    one_cpu = med(one, "stepping_cpu_s")
    busiest = statistics.median(max(r["worker_stepping_cpu_s"]) for r in many)
    total_w = statistics.median(sum(r["worker_stepping_cpu_s"]) for r in many)
    print(
        f"stepping CPU: one process {one_cpu:.3f} s; workers {total_w:.3f} s in all,"
        f" busiest {busiest:.3f} s -> speed-up on idle cores {one_cpu / busiest:.2f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
