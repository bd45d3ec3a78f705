"""The whole ``acas-fdm fly`` process against JSBSim itself (issue 3: ratio <= 1.15).

Side by side, in one run, each repeated and the medians compared:
- **fly**: ``acas-fdm fly SCENARIO --model jsbsim`` as a fresh process (start-up, scenario
  parsing, trim, logic, guidance, stepping, recording, reports);
- **bare**: a fresh process that loads, trims and steps the same stock JSBSim models for
  the same simulated time with ``FGFDMExec.run()`` and nothing else
  (:func:`bench_jsbsim_floor.bare_floor`).

    python benchmarks/bench_fly_overhead.py [--scenario scenarios/convergence-8.toml] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def timed(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "convergence-8.toml")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()

    sys.path.insert(0, str(ROOT))
    from acas_fdm.io import load_scenario

    sc = load_scenario(args.scenario)
    types = [a.type_name for a in sc.aircraft]
    bare_code = (
        f"import sys; sys.path.insert(0, {str(HERE)!r}); "
        f"from bench_jsbsim_floor import bare_floor; bare_floor({types!r}, {sc.duration_s!r})"
    )
    fly_t, bare_t = [], []
    with tempfile.TemporaryDirectory() as tmp:
        fly_cmd = [sys.executable, "-m", "acas_fdm.cli", "fly", str(args.scenario), "--model",
                   "jsbsim", "--out", tmp, "--quiet"]  # fmt: skip
        bare_cmd = [sys.executable, "-c", bare_code]
        for _ in range(args.repeats):  # interleaved, so drifts of the machine hit both
            fly_t.append(timed(fly_cmd))
            bare_t.append(timed(bare_cmd))
    f, b = statistics.median(fly_t), statistics.median(bare_t)
    print(f"scenario {sc.name}: {sc.n} x {types[0]}, {sc.duration_s:g} s simulated, "
          f"cycle {sc.cycle_s:g} s, {args.repeats} repeats")  # fmt: skip
    print(f"{'':>6} {'fly process':>12} {'bare JSBSim':>12} {'ratio':>7}")
    print(f"{'median':>6} {f:11.2f}s {b:11.2f}s {f / b:7.3f}")
    print(f"{'min':>6} {min(fly_t):11.2f}s {min(bare_t):11.2f}s {min(fly_t) / min(bare_t):7.3f}")
    print(f"goal: ratio <= 1.15 -> {'met' if f / b <= 1.15 else 'NOT met'}")


if __name__ == "__main__":
    main()
