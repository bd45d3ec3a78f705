"""JSBSim floor vs JSBSimDynamics: what the dynamics adapter adds to JSBSim itself.

The floor (:func:`bare_floor`) loads the stock models, trims them and runs ``FGFDMExec.run()``
for the simulated time, nothing else. :func:`dynamics_run` does the same flight through
:class:`acas_fdm.dynamics.jsbsim_model.JSBSimDynamics` (generated models with the autopilot
system, trim checks, setpoints written and states read every cycle). Both are timed in this
process, wall clock, and the median of several repeats is printed side by side.

    python benchmarks/bench_jsbsim_floor.py --aircraft 8 --seconds 300 --repeats 5
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("JSBSIM_DEBUG", "0")

import numpy as np

from acas_fdm.aircraft import available_types, load_type
from acas_fdm.dynamics.base import InitialState, Setpoints
from acas_fdm.dynamics.jsbsim_model import JSBSimDynamics, quiet_logger, tas_for_mach
from acas_fdm.geo import LocalFrame
from acas_fdm.units import FT, NM

RATE_HZ = 120.0
MACH = 0.76
RADIUS_M = 90.0 * NM


def convergence(types: list[str]) -> list[InitialState]:
    """Aircraft on a 90 NM circle flying to its centre, alternately at FL260 and FL340."""
    n = len(types)
    out = []
    for i, t in enumerate(types):
        bearing = 2.0 * math.pi * i / n
        alt_m = (26000.0 if i % 2 == 0 else 34000.0) * FT
        out.append(
            InitialState(
                aircraft_id=f"AC{i:03d}",
                type_name=t,
                pos_m=(RADIUS_M * math.sin(bearing), RADIUS_M * math.cos(bearing), alt_m),
                heading_rad=(bearing + math.pi) % (2.0 * math.pi),
                tas_mps=tas_for_mach(MACH, alt_m),
            )
        )
    return out


def bare_floor(types: list[str], seconds: float) -> float:
    """Wall seconds to load, trim and step the stock JSBSim models for ``seconds``."""
    return bare_floor_times(types, seconds)[0]


def bare_floor_times(types: list[str], seconds: float) -> tuple[float, float]:
    """(wall, CPU of this process) seconds of :func:`bare_floor`."""
    import jsbsim

    quiet_logger()
    frame = LocalFrame(45.0, 5.0)
    t0 = time.perf_counter()
    c0 = time.process_time()
    starts = convergence(types)
    lat, lon, _ = frame.to_geodetic(np.array([s.pos_m for s in starts]))
    fdms = []
    for i, s in enumerate(starts):
        fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
        fdm.set_debug_level(0)
        fdm.load_model(load_type(s.type_name).jsbsim_model)
        fdm.disable_input()
        fdm.disable_output()
        fdm.set_dt(1.0 / RATE_HZ)
        fdm["ic/lat-geod-rad"] = float(lat[i])
        fdm["ic/long-gc-rad"] = float(lon[i])
        fdm["ic/h-sl-ft"] = s.pos_m[2] / FT
        fdm["ic/mach"] = MACH
        fdm["ic/psi-true-rad"] = s.heading_rad
        fdm["ic/gamma-rad"] = 0.0
        fdm.run_ic()
        fdm["propulsion/set-running"] = -1
        fdm["gear/gear-cmd-norm"] = 0.0
        fdm.do_trim(1)
        fdms.append(fdm)
    n_steps = round(seconds * RATE_HZ)
    for fdm in fdms:
        run = fdm.run
        for _ in range(n_steps):
            run()
    return time.perf_counter() - t0, time.process_time() - c0


def dynamics_run(
    types: list[str], seconds: float, cycle_s: float = 10.0, workers: int = 1
) -> float:
    """Wall seconds for the same flight through JSBSimDynamics, setpoints every cycle."""
    return dynamics_run_split(types, seconds, cycle_s, workers)[0]


def dynamics_run_split(
    types: list[str], seconds: float, cycle_s: float = 10.0, workers: int = 1
) -> tuple[float, float]:
    """(total, stepping only) wall seconds of :func:`dynamics_run`."""
    return dynamics_run_times(types, seconds, cycle_s, workers)[:2]


def proc_cpu_s(pid: int) -> float:
    """User + system CPU seconds of a process so far (Linux /proc; 0 elsewhere)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def dynamics_run_times(
    types: list[str], seconds: float, cycle_s: float = 10.0, workers: int = 1
) -> tuple[float, float, float]:
    """(total wall, stepping wall, total CPU of this process) seconds of :func:`dynamics_run`."""
    d = dynamics_run_detail(types, seconds, cycle_s, workers)
    return d["total_s"], d["stepping_s"], d["cpu_s"]


def dynamics_run_detail(
    types: list[str], seconds: float, cycle_s: float = 10.0, workers: int = 1
) -> dict[str, Any]:
    """Wall seconds (``total_s``, ``stepping_s``), CPU seconds of this process (``cpu_s``,
    ``stepping_cpu_s``) and of each worker while stepping (``worker_stepping_cpu_s``)."""
    t0 = time.perf_counter()
    c0 = time.process_time()
    starts = convergence(types)
    dyn = JSBSimDynamics(LocalFrame(45.0, 5.0), workers=workers, rate_hz=RATE_HZ)
    try:
        state = dyn.reset(starts, [load_type(t).envelope for t in types])
        tas = np.array([s.tas_mps for s in starts])
        t1 = time.perf_counter()
        w0 = [proc_cpu_s(p) for p in dyn.worker_pids]
        c1 = time.process_time()
        for k in range(round(seconds / cycle_s)):
            # Something to do each cycle: a gentle weave, the setpoints change every cycle.
            bank = np.full(len(types), math.radians(10.0) * math.sin(0.1 * k))
            vs = np.where(state.pos_m[:, 2] < 30000.0 * FT, 2.0, -2.0)
            state = dyn.step(Setpoints(bank_rad=bank, vs_mps=vs, tas_mps=tas), cycle_s)
        t2 = time.perf_counter()
        c2 = time.process_time()
        w_cpu = [proc_cpu_s(p) - c for p, c in zip(dyn.worker_pids, w0, strict=True)]
    finally:
        dyn.close()
    return {
        "total_s": time.perf_counter() - t0,
        "stepping_s": t2 - t1,
        "cpu_s": time.process_time() - c0,
        "stepping_cpu_s": c2 - c1,
        "worker_stepping_cpu_s": w_cpu,
    }


def fleet(n: int) -> list[str]:
    types = available_types()
    return [types[i % len(types)] for i in range(n)]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--aircraft", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=300.0, help="simulated seconds")
    parser.add_argument("--cycle-s", type=float, default=10.0)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    types = fleet(args.aircraft)
    floor: list[tuple[float, float]] = []
    dyn: list[tuple[float, float]] = []
    for _ in range(args.repeats):
        floor.append(bare_floor_times(types, args.seconds))
        wall, _, cpu = dynamics_run_times(types, args.seconds, args.cycle_s)
        dyn.append((wall, cpu))
    f = [statistics.median(x[k] for x in floor) for k in (0, 1)]
    d = [statistics.median(x[k] for x in dyn) for k in (0, 1)]
    print(f"{args.aircraft} aircraft, {args.seconds:g} simulated s, cycle {args.cycle_s:g} s,")
    print(f"median of {args.repeats} repeats, seconds (CPU: this process only)")
    print(f"{'':<24}{'wall':>8}{'cpu':>8}")
    print(f"{'bare JSBSim floor':<24}{f[0]:8.3f}{f[1]:8.3f}")
    print(f"{'JSBSimDynamics':<24}{d[0]:8.3f}{d[1]:8.3f}")
    print(f"{'ratio':<24}{d[0] / f[0]:8.3f}{d[1] / f[1]:8.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
