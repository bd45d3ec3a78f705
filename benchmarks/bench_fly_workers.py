"""The whole ``acas-fdm fly`` process on 16 JSBSim airliners, ``--workers 1`` against
``--workers 2`` (issue 3: at least 1.8x).

Side by side, in one run: fresh ``acas-fdm fly scenarios/convergence-16.toml --model jsbsim``
processes (start-up, trim, logic, guidance, stepping, recording, reports), alternating
1, 2, 2, 1, ... so that a drifting load hits both alike; medians of the wall times and
their ratio, and the same for the best (least disturbed) run of each. The reports of both
are compared: they must be byte-identical (``run.csv``, which holds the wall time, aside).

    python benchmarks/bench_fly_workers.py [--scenario scenarios/convergence-16.toml]
        [--repeats 3] [--workers 2] [--ceiling] [--always-spin]

``--ceiling`` (issue 12): also the machine's ceiling for the same work, measured in the same
run: the scenario's aircraft split into ``--workers`` scenarios of as many aircraft each
(``validate --dump``, then the aircraft list cut), flown as that many independent ``fly``
processes at once with one worker each (no communication at all); the ceiling's speed-up is
the one-process time over theirs, and the figure is ours over it (goal >= 0.93: a whole
``fly`` with 2 workers within 7 % of two independent processes).

``--always-spin``: also ``--workers N`` with the barrier waits always spun
(``jsbsim_workers.ADAPTIVE_SPIN = False``, the layout before it), its reports compared too.
Each run's time is printed with the 1-minute load average and the runnable tasks
(``/proc/loadavg``) at its start.
"""

from __future__ import annotations

import argparse
import filecmp
import os
import statistics
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_fly_overhead import timed

from acas_fdm.io.toml_write import dumps

ROOT = Path(__file__).resolve().parent.parent
REPORTS = ("trajectory.csv", "events.csv", "pairs.csv", "summary.csv")


ALWAYS_SPIN = (
    "import sys; from acas_fdm.dynamics import jsbsim_workers as w; w.ADAPTIVE_SPIN = False; "
    "from acas_fdm.cli import main; sys.exit(main())"
)


def fly(scenario: Path, workers: int, out: Path, *, always_spin: bool = False) -> float:
    """Wall seconds of one ``acas-fdm fly`` process on JSBSim with ``workers``."""
    head = ["-c", ALWAYS_SPIN] if always_spin else ["-m", "acas_fdm.cli"]
    return timed([sys.executable, *head, "fly", str(scenario), "--model", "jsbsim",
                  "--workers", str(workers), "--out", str(out), "--quiet"])  # fmt: skip


def load_now() -> str:
    """The 1-minute load average and the runnable tasks, e.g. ``1.52 3r``."""
    try:
        runnable = Path("/proc/loadavg").read_text().split()[3].split("/")[0] + "r"
    except (OSError, IndexError):
        runnable = "?"
    return f"{os.getloadavg()[0]:.2f} {runnable}"


def split(scenario: Path, parts: int, folder: Path) -> list[Path]:
    """The scenario's aircraft (as a generator drew them) in ``parts`` plain scenarios."""
    plain = folder / "plain.toml"
    subprocess.run([sys.executable, "-m", "acas_fdm.cli", "validate", str(scenario), "--dump",
                    str(plain)], check=True, stdout=subprocess.DEVNULL)  # fmt: skip
    doc = tomllib.loads(plain.read_text())
    aircraft = doc.pop("aircraft")
    out = []
    for k in range(parts):
        part = {**doc, "aircraft": aircraft[k::parts]}
        path = folder / f"part-{k}.toml"
        path.write_text(dumps(part))
        out.append(path)
    return out


def fly_together(scenarios: list[Path], folder: Path) -> float:
    """Wall seconds of independent one-worker JSBSim ``fly`` processes run at once."""
    t0 = time.perf_counter()
    procs = []
    for sc in scenarios:
        cmd = [sys.executable, "-m", "acas_fdm.cli", "fly", str(sc), "--model", "jsbsim",
               "--out", str(folder / sc.stem), "--quiet"]  # fmt: skip
        procs.append(subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    if any(p.wait() != 0 for p in procs):
        raise SystemExit("a ceiling process failed")
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "convergence-16.toml")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--ceiling", action="store_true", help="also the independent processes")
    ap.add_argument(
        "--always-spin", action="store_true", help="also --workers N with always-spun waits"
    )
    args = ap.parse_args()
    n = args.workers
    times: dict[int, list[float]] = {1: [], n: []}
    loads: dict[str, list[str]] = {"1": [], str(n): [], "spin": [], "ceiling": []}
    spun: list[float] = []
    ceiling: list[float] = []
    load0 = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        outs = {w: Path(tmp) / f"workers-{w}" for w in times}
        parts = split(args.scenario, n, Path(tmp)) if args.ceiling else []
        for r in range(args.repeats):
            for w in (1, n) if r % 2 == 0 else (n, 1):
                loads[str(w)].append(load_now())
                times[w].append(fly(args.scenario, w, outs[w]))
            if args.always_spin:
                loads["spin"].append(load_now())
                spun.append(fly(args.scenario, n, Path(tmp) / "spin", always_spin=True))
            if parts:
                loads["ceiling"].append(load_now())
                ceiling.append(fly_together(parts, Path(tmp) / "ceiling"))
        same = all(filecmp.cmp(outs[1] / f, outs[n] / f, shallow=False) for f in REPORTS)
        if args.always_spin:
            same_spin = all(
                filecmp.cmp(outs[1] / f, Path(tmp) / "spin" / f, shallow=False) for f in REPORTS
            )
            same = same and same_spin
    load1 = os.getloadavg()
    a, b = statistics.median(times[1]), statistics.median(times[n])
    print(f"{args.scenario.name} on JSBSim, median of {args.repeats} alternating repeats")
    print(f"load average {load0[0]:.2f} before, {load1[0]:.2f} after (cores: {os.cpu_count()})")
    print(f"{'':<14}{'workers=1':>12}{f'workers={n}':>12}{'speed-up':>10}")
    print(f"{'wall s, median':<14}{a:12.2f}{b:12.2f}{a / b:10.3f}")
    lo1, lo2 = min(times[1]), min(times[n])  # the least disturbed run of each
    print(f"{'wall s, best':<14}{lo1:12.2f}{lo2:12.2f}{lo1 / lo2:10.3f}")
    runs = {f"workers={w}": (ts, loads[str(w)]) for w, ts in times.items()}
    if spun:
        runs[f"workers={n} always spun"] = (spun, loads["spin"])
    if ceiling:
        runs["ceiling"] = (ceiling, loads["ceiling"])
    print("each run, s (load, runnable at its start):")
    for name, (ts, ls) in runs.items():
        print(f"  {name}: " + ", ".join(f"{t:.2f} ({x})" for t, x in zip(ts, ls, strict=True)))
    if ceiling:
        c = statistics.median(ceiling)
        print(f"ceiling: {n} independent processes of 1/{n} of the aircraft, median {c:.2f} s "
              f"(speed-up {a / c:.3f}); ours / ceiling {(a / b) / (a / c):.3f} (median), "
              f"{(lo1 / lo2) / (lo1 / min(ceiling)):.3f} (best runs)")  # fmt: skip
        if spun:
            sp = statistics.median(spun)
            print(f"always spun: median {sp:.2f} s, / ceiling {c / sp:.3f} (median), "
                  f"{min(ceiling) / min(spun):.3f} (best runs)")  # fmt: skip
    elif spun:
        print(f"always spun: median {statistics.median(spun):.2f} s")
    print(f"reports identical: {'yes' if same else 'NO'}")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
