"""Logic cycle cost against traffic size, sparse vs dense pair layouts, side by side.

Random en-route traffic at constant density (one aircraft per 625 NM^2, the traffic
generator's default), headings uniform, flight levels by the semicircular rule between
FL290 and FL410, one aircraft in five climbing or descending, 80 % cooperative; range
40 NM. For each N: the median wall time of one logic cycle (``commands``: attraction and
every avoidance term, the shipped defaults) in the dense layout (where its (N, N, 3)
arrays fit) and in the sparse one (the k-d tree neighbour lists included), their ratio,
and the sparse cost per aircraft relative to N = 1000 (flat within 2x = linear growth).

    python benchmarks/bench_logic_scaling.py [--sizes 16,100,1000,10000] [--repeats 7]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from acas_fdm.aircraft import load_type
from acas_fdm.dynamics.base import FleetState
from acas_fdm.guidance import EnvelopeArrays, GuidanceParams, along_track_room
from acas_fdm.logic.params import LogicParams
from acas_fdm.logic.resolve import Plan, Traffic, commands
from acas_fdm.neighbours import layout_within
from acas_fdm.units import FT, KT, NM

AREA_PER_AIRCRAFT_NM2 = 625.0
DENSE_LIMIT = 2000  # (N, N, 3) float arrays beyond this are gigabytes


def traffic(n: int, seed: int = 0) -> tuple[Traffic, Plan]:
    rng = np.random.default_rng(seed)
    side = np.sqrt(n * AREA_PER_AIRCRAFT_NM2) * NM
    hdg = rng.uniform(0.0, 2.0 * np.pi, n)
    east = np.sin(hdg) > 0.0
    fl = np.where(
        east, rng.choice(np.arange(290, 420, 20), n), rng.choice(np.arange(300, 420, 20), n)
    )
    pos = np.stack([rng.uniform(0, side, n), rng.uniform(0, side, n), fl * 100 * FT], axis=-1)
    spd = rng.uniform(420 * KT, 480 * KT, n)
    vz = np.where(rng.uniform(size=n) < 0.2, rng.choice([-10.0, 10.0], n), 0.0)
    vel = np.stack([spd * np.sin(hdg), spd * np.cos(hdg), vz], axis=-1)
    t = Traffic(
        pos_m=pos,
        vel_mps=vel,
        acc_mps2=np.zeros((n, 3)),
        cooperative=rng.uniform(size=n) < 0.8,
        address=np.arange(n, dtype=np.int64) + 0xA00001,
        # The target altitudes broadcast (where each present climb or descent ends), as
        # the simulation gives them: the defaults' vertical gap reads them (round 44).
        intent_alt_m=pos[:, 2] + vz * 300.0,
        # The along-track room the simulation gives (round 45's re-aim reads it): every
        # aircraft an A320 here, so some fly at the edge of its speed range.
        along_room_mps2=along_track_room(
            FleetState(pos_m=pos, vel_mps=vel, bank_rad=np.zeros(n)),
            EnvelopeArrays.of([load_type("A320").envelope] * n),
            GuidanceParams(),
            authority=False,
        ),
    )
    ahead = pos[:, :2] + 200 * NM * np.stack([np.sin(hdg), np.cos(hdg)], axis=-1)
    p = Plan(
        target_m=np.concatenate([ahead, pos[:, 2:] + vz[:, None] * 300.0], axis=-1),
        has_target=np.ones(n, dtype=bool),
        speed_mps=spd,
        planned_vs_mps=np.full(n, 8.0),
        leg_start_m=pos[:, :2],
        planned_alt_m=pos[:, 2],
        start_alt_m=pos[:, 2],
    )
    return t, p


def cycle_s(t: Traffic, p: Plan, params: LogicParams, sparse: bool, repeats: int) -> float:
    u_max = np.full(len(t.pos_m), 2.5)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        layout = layout_within(t.pos_m, params.range_m) if sparse else None
        commands(t, p, params, u_max, None, layout)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="16,100,1000,10000")
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    params = LogicParams()
    sizes = [int(s) for s in args.sizes.split(",")]
    print(
        f"{'N':>6} {'dense ms':>10} {'sparse ms':>10} {'dense/sparse':>13} "
        f"{'slots K':>8} {'us/aircraft':>12} {'per-ac vs N=1000':>17}"
    )
    per_ac_1000 = None
    rows = []
    for n in sizes:
        t, p = traffic(n)
        reps = max(3, args.repeats if n <= 1000 else 3)
        d = cycle_s(t, p, params, False, reps) if n <= DENSE_LIMIT else float("nan")
        s = cycle_s(t, p, params, True, reps)
        k = layout_within(t.pos_m, params.range_m).k
        per_ac = s / n
        if n == 1000:
            per_ac_1000 = per_ac
        rows.append((n, d, s, k, per_ac))
    for n, d, s, k, per_ac in rows:
        rel = per_ac / per_ac_1000 if per_ac_1000 else float("nan")
        print(
            f"{n:>6} {d * 1e3:>10.2f} {s * 1e3:>10.2f} {d / s:>13.2f} {k:>8} "
            f"{per_ac * 1e6:>12.2f} {rel:>17.2f}"
        )
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} (1 min), {load[1]:.2f} (5 min) on {os.cpu_count()} cores")
    print(
        "goals: 1 ms at N = 100, 100 ms at N = 1000, 1 s at N = 10000; per aircraft flat within 2x"
    )


if __name__ == "__main__":
    main()
