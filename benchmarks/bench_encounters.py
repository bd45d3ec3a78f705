"""Encounters per second on point masses, for the shipped encounter sets
(scenarios/safety-encounters.toml, and scenarios/safety-lincoln.toml when present): the same
encounters flown one run at a time and in one batch (as the sweep flies them: the three
resolvers of each encounter, batches of up to 512 runs), side by side in one run, with the
projected wall time of the whole set on 2 workers each way.

Costs are CPU seconds (time.process_time), medians of ``--repeats``; a batch's cost per run
is its median divided by its size. The runs alone are a sample (every ``--alone-every``-th).

    PYTHONPATH=. python benchmarks/bench_encounters.py [--repeats 3] [--batch 512]
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

from acas_fdm.io.scenario_file import parse_scenario
from acas_fdm.io.sweep_file import load_sweep
from acas_fdm.scenario import Scenario
from acas_fdm.simulation import batch_key, run, run_batch
from acas_fdm.sweep import MAX_BATCH

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))
from bench_pointmass_run import median_cpu  # noqa: E402 (the same CPU median as there)

SETS = ("safety-encounters", "safety-lincoln")
WORKERS = 2


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--batch", type=int, default=MAX_BATCH, help="runs per batch")
    parser.add_argument("--alone-every", type=int, default=32, help="sample of runs flown alone")
    args = parser.parse_args()
    print(
        f"{'set':<18} {'runs':>5} {'encounters':>10} {'alone enc/s':>12} {'batched enc/s':>14}"
        f" {'ratio':>7} {'set alone (s)':>14} {'set batched (s)':>16}"
    )
    for name in SETS:
        path = ROOT / "scenarios" / f"{name}.toml"
        if not path.exists():
            print(f"{name:<18} (no {path.name})")
            continue
        spec = load_sweep(path)
        tasks = spec.tasks()
        encounters = len(tasks) // len(spec.resolvers)
        # A batch per resolver, spread over the set, as the sweep's batches are.
        costs_alone, costs_batched = [], []
        for resolver in spec.resolvers:
            group = [t for t in tasks if t.resolver == resolver]
            size = min(args.batch, len(group))
            picked = [group[round(k * len(group) / size)] for k in range(size)]
            scenarios = [parse_scenario(t.document, Path(t.source), t.name) for t in picked]
            keys: dict[object, list[Scenario]] = {}
            for sc in scenarios:
                keys.setdefault(batch_key(sc), []).append(sc)
            total = 0.0
            for batch in keys.values():
                total += median_cpu(lambda b=batch: run_batch(b), args.repeats)
            costs_batched.append(total / len(scenarios))
            for sc in scenarios[:: args.alone_every]:
                costs_alone.append(median_cpu(lambda sc=sc: run(sc), args.repeats))
        per_enc_alone = statistics.fmean(costs_alone) * len(spec.resolvers)
        per_enc_batched = statistics.fmean(costs_batched) * len(spec.resolvers)
        print(
            f"{name:<18} {len(tasks):>5} {encounters:>10} {1.0 / per_enc_alone:>12.2f}"
            f" {1.0 / per_enc_batched:>14.2f} {per_enc_alone / per_enc_batched:>6.2f}x"
            f" {encounters * per_enc_alone / WORKERS:>14.1f}"
            f" {encounters * per_enc_batched / WORKERS:>16.1f}",
            flush=True,
        )


if __name__ == "__main__":
    main()
