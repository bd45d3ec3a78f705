"""JSBSimDynamics on one process vs worker processes: the speed-up of ``--workers``.

python benchmarks/bench_workers.py --aircraft 16 --seconds 300 --repeats 3
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_jsbsim_floor import dynamics_run_split, fleet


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
        one.append(dynamics_run_split(types, args.seconds, args.cycle_s, workers=1))
        many.append(dynamics_run_split(types, args.seconds, args.cycle_s, workers=args.workers))
    a = [statistics.median(x[k] for x in one) for k in (0, 1)]
    b = [statistics.median(x[k] for x in many) for k in (0, 1)]
    print(f"{args.aircraft} aircraft, {args.seconds:g} simulated s, cycle {args.cycle_s:g} s,")
    print(f"median of {args.repeats} repeats, wall s (total includes start-up and trim)")
    print(f"{'':<16}{'total':>8}{'stepping':>10}{'sim s/wall s':>14}")
    for name, x in (("workers=1", a), (f"workers={args.workers}", b)):
        print(f"{name:<16}{x[0]:8.3f}{x[1]:10.3f}{args.seconds / x[0]:14.1f}")
    print(f"{'speed-up':<16}{a[0] / b[0]:8.3f}{a[1] / b[1]:10.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
