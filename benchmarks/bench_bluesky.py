"""acas-fdm's point-mass ``fly`` and BlueSky 1.1.1 (compiled state-based detection + MVP) on
the same random traffic (issue 12), side by side in one run: simulated seconds per wall
second of each, and their ratio, median of ``--repeats`` (the two interleaved, so that both
see the same load; the machine is shared and noisy, so read the ratios, not the absolutes).

acas-fdm: a temporary copy of the scenario (``duration_s`` = D, ``[generator] n`` = --n)
flown by ``acas-fdm fly <copy> --model pointmass --quiet --out /tmp/...``, the whole process
timed (wall and CPU); its run.csv's ``simulated_s`` checked to be D. A copy of one cycle is
flown too, so that the start-up (imports, generator, set-up, reports) can be taken off and
the loop alone estimated: (D - cycle) / (wall_D - wall_cycle).

BlueSky: the same traffic written as a .scn by benchmarks/bluesky_scn.py, flown detached
by benchmarks/bluesky_run.py in BlueSky's own environment (--bluesky-python), its default
step (0.05 s) unless --dt; its initialisation (navigation database, performance models) and
the scenario's load are timed apart from the stepping. The headline ratio sets acas-fdm's
whole process against BlueSky's stepping alone (the comparison least favourable to acas-fdm).

BlueSky is a yardstick only, in its own virtual environment, never a dependency::

    python -m venv /tmp/bluesky-venv
    /tmp/bluesky-venv/bin/pip install bluesky-simulator==1.1.1   # headless: no extras

    PYTHONPATH=. nice -n 5 python benchmarks/bench_bluesky.py [--n 1000] [--duration-s 300] \\
        [--repeats 3] [--bluesky-python /tmp/bluesky-venv/bin/python]
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from acas_fdm.io import load_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bluesky_scn import write_scn

ROOT = Path(__file__).resolve().parent.parent
HERE = Path(__file__).resolve().parent
DEFAULT_SCENARIO = ROOT / "scenarios" / "traffic-1000.toml"
SCENARIO_RESOLVER = "the scenario's"
DEFAULT_BLUESKY_PYTHON = os.environ.get("BLUESKY_PYTHON", "/tmp/bluesky-venv/bin/python")


@dataclass(frozen=True, slots=True, kw_only=True)
class Timing:
    sim_s: float
    wall_s: float
    cpu_s: float

    @property
    def rate(self) -> float:
        """Simulated seconds per wall second."""
        return self.sim_s / self.wall_s

    @property
    def cpu_rate(self) -> float:
        """Simulated seconds per CPU second."""
        return self.sim_s / self.cpu_s


def scenario_copy(src: Path, dst: Path, duration_s: float, n: int | None) -> Path:
    """``src`` with its ``duration_s`` (and ``[generator] n``) replaced, written to ``dst``."""
    text = src.read_text()
    text, k = re.subn(r"(?m)^duration_s\s*=.*$", f"duration_s = {duration_s!r}", text)
    if k != 1:
        raise SystemExit(f"{src}: no single top-level duration_s line to replace")
    if n is not None:
        head, sep, gen = text.partition("[generator]")
        gen, k = re.subn(r"(?m)^n\s*=.*$", f"n = {n}", gen, count=1)
        if not sep or k != 1:
            raise SystemExit(f"{src}: no [generator] n line to replace")
        text = head + sep + gen
    dst.write_text(text)
    return dst


def children_cpu_s() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def fly_acas(scenario: Path, out: Path, resolver: str | None = None) -> Timing:
    """One whole ``acas-fdm fly`` process, point mass; its simulated seconds from run.csv."""
    if out.exists():
        shutil.rmtree(out)
    cmd = ["acas-fdm", "fly", str(scenario), "--model", "pointmass", "--quiet", "--out", str(out)]
    if resolver is not None:
        cmd += ["--resolver", resolver]
    cpu0, t0 = children_cpu_s(), time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall, cpu = time.perf_counter() - t0, children_cpu_s() - cpu0
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr}")
    with (out / "run.csv").open() as f:
        row = {r["key"]: r["value"] for r in csv.DictReader(f)}
    if row.get("status") != "complete":
        raise SystemExit(f"{out / 'run.csv'}: status {row.get('status')}")
    return Timing(sim_s=float(row["simulated_s"]), wall_s=wall, cpu_s=cpu)


@dataclass(frozen=True, slots=True, kw_only=True)
class BlueskyTiming:
    whole: Timing  # the process: start, init, load, steps
    steps: Timing  # the stepping alone (in-process clocks)
    info: dict[str, object]


def fly_bluesky(python: str, scn: Path, duration_s: float) -> BlueskyTiming:
    cmd = [python, str(HERE / "bluesky_run.py"), str(scn), "--duration-s", f"{duration_s!r}"]
    cpu0, t0 = children_cpu_s(), time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=tempfile.gettempdir())
    wall, cpu = time.perf_counter() - t0, children_cpu_s() - cpu0
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("BLUESKY_RESULT ")]
    if proc.returncode != 0 or not lines:
        raise SystemExit(
            f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}"
        )
    info = json.loads(lines[-1].removeprefix("BLUESKY_RESULT "))
    return BlueskyTiming(
        whole=Timing(sim_s=info["simt_s"], wall_s=wall, cpu_s=cpu),
        steps=Timing(
            sim_s=info["step_sim_s"], wall_s=info["step_wall_s"], cpu_s=info["step_cpu_s"]
        ),
        info=info,
    )


def git_describe() -> str:
    """The commit flown, and whether acas_fdm/ differs from it (a shared working tree)."""

    def git(*a: str) -> str:
        return subprocess.run(["git", *a], cwd=ROOT, capture_output=True, text=True).stdout

    head = git("rev-parse", "--short", "HEAD").strip()
    dirty = git("status", "--porcelain", "--", "acas_fdm").strip()
    return head + (" + uncommitted changes in acas_fdm/" if dirty else "")


def med(values: list[float]) -> float:
    return statistics.median(values)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", type=Path, default=DEFAULT_SCENARIO)
    parser.add_argument("--n", type=int, default=None, help="aircraft (default: the scenario's)")
    parser.add_argument("--duration-s", type=float, default=300.0, help="simulated s (D)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--dt", type=float, default=None, help="BlueSky step, s (its default)")
    parser.add_argument("--bluesky-python", default=DEFAULT_BLUESKY_PYTHON)
    parser.add_argument(
        "--resolver", default=None, help="acas-fdm fly --resolver (default: the scenario's)"
    )
    parser.add_argument(
        "--no-startup-run",
        action="store_true",
        help="skip the one-cycle acas-fdm run (no loop-only estimate)",
    )
    args = parser.parse_args()

    work = Path(tempfile.mkdtemp(prefix="bench-bluesky-"))
    d = args.duration_s
    toml = scenario_copy(args.scenario, work / "traffic.toml", d, args.n)
    scenario = load_scenario(toml)
    cycle = scenario.cycle_s
    short = scenario_copy(args.scenario, work / "traffic-short.toml", cycle, args.n)
    scn = write_scn(scenario, work / "traffic.scn", d, args.dt)
    h0_nm, v0_ft = scenario.logic.h0_m / 1852.0, scenario.logic.v0_m / 0.3048
    print(
        f"{scenario.name}: N = {scenario.n}, D = {d:g} s simulated, acas-fdm point mass"
        f" {cycle:g} s cycle (zone {h0_nm:g} NM / {v0_ft:g} ft),"
        f" BlueSky 1.1.1 CSTATEBASED + MVP, step {args.dt or 0.05:g} s, look-ahead 300 s;"
        f" {args.repeats} repeats, interleaved; work files in {work}",
        flush=True,
    )
    print(
        f"acas-fdm resolver: {args.resolver or SCENARIO_RESOLVER}; acas-fdm at {git_describe()}",
        flush=True,
    )
    print(
        f"load average at start: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores"
        " (shared machine: absolute numbers are noisy, ratios less so)",
        flush=True,
    )

    acas: list[Timing] = []
    acas_short: list[Timing] = []
    blue: list[BlueskyTiming] = []
    for k in range(args.repeats):
        a = fly_acas(toml, work / "out", args.resolver)
        if abs(a.sim_s - d) > 1e-6:
            raise SystemExit(f"acas-fdm simulated {a.sim_s} s, not {d} s")
        acas.append(a)
        if not args.no_startup_run:
            acas_short.append(fly_acas(short, work / "out-short", args.resolver))
        b = fly_bluesky(args.bluesky_python, scn, d)
        if b.info["ntraf"] != scenario.n or b.info["cd"] != "CStateBased" or b.info["cr"] != "MVP":
            raise SystemExit(f"BlueSky did not fly the scenario as written: {b.info}")
        blue.append(b)
        s = acas_short[-1].wall_s if acas_short else float("nan")
        print(
            f"  repeat {k + 1}: acas-fdm {a.wall_s:7.2f} s wall ({a.cpu_s:7.2f} s cpu;"
            f" one-cycle run {s:.2f} s)  BlueSky {b.whole.wall_s:7.2f} s wall"
            f" (init {b.info['init_wall_s']:.2f}, load {b.info['load_wall_s']:.2f},"
            f" steps {b.steps.wall_s:.2f} wall / {b.steps.cpu_s:.2f} cpu;"
            f" conflicts seen {b.info['conf_pairs_all']}, LoS {b.info['los_pairs_all']})",
            flush=True,
        )

    print_results(scenario.n, acas, acas_short, blue)


def print_results(
    n: int, acas: list[Timing], acas_short: list[Timing], blue: list[BlueskyTiming]
) -> None:
    """The medians side by side, and the ratios acas-fdm / BlueSky."""
    acas_wall = med([t.rate for t in acas])
    acas_cpu = med([t.cpu_rate for t in acas])
    steps_wall = med([t.steps.rate for t in blue])
    steps_cpu = med([t.steps.cpu_rate for t in blue])
    whole_wall = med([t.whole.rate for t in blue])
    rows = [
        ("acas-fdm fly, whole process (wall)", acas_wall),
        ("acas-fdm fly, whole process (cpu)", acas_cpu),
    ]
    ratios = [
        ("acas-fdm whole process / BlueSky steps only (wall)", acas_wall / steps_wall),
        ("acas-fdm whole process / BlueSky steps only (cpu)", acas_cpu / steps_cpu),
    ]
    if acas_short:
        pairs = list(zip(acas, acas_short, strict=True))
        loop_wall = med([(a.sim_s - s.sim_s) / (a.wall_s - s.wall_s) for a, s in pairs])
        loop_cpu = med([(a.sim_s - s.sim_s) / (a.cpu_s - s.cpu_s) for a, s in pairs])
        rows += [
            ("acas-fdm loop only, est. (wall)", loop_wall),
            ("acas-fdm loop only, est. (cpu)", loop_cpu),
        ]
        ratios += [
            ("acas-fdm loop only / BlueSky steps only (wall)", loop_wall / steps_wall),
            ("acas-fdm loop only / BlueSky steps only (cpu)", loop_cpu / steps_cpu),
        ]
    rows += [
        ("BlueSky steps only (wall)", steps_wall),
        ("BlueSky steps only (cpu)", steps_cpu),
        ("BlueSky whole process (wall)", whole_wall),
    ]
    ratios.append(("acas-fdm whole process / BlueSky whole process (wall)", acas_wall / whole_wall))
    print(f"\n{'median sim-s per s':<40} {'N = ' + str(n):>10}")
    for name, value in rows:
        print(f"{name:<40} {value:>10.2f}")
    print()
    for name, value in ratios:
        print(f"ratio {name:<56} {value:>6.2f}x")
    print(f"goal (issue 12, N = 1000): >= 2x; load average at end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
