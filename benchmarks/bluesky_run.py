"""Fly a .scn in BlueSky, detached (no networking, no GUI), in this process, and print its
timings as one JSON line. Run with the Python that has BlueSky installed (its own virtual
environment: BlueSky is a yardstick, not a dependency of acas-fdm; see bench_bluesky.py)::

    /tmp/bluesky-venv/bin/python benchmarks/bluesky_run.py out.scn --duration-s 300

It does what ``bluesky --detached --scenfile out.scn`` does, with a clock around the steps:
``bluesky.init(mode="sim", detached=True)``, ``IC out.scn``, then ``bs.sim.step()`` (no
real-time sleeping) until the simulated time reaches ``--duration-s``. The load (stack
processing of the CRE/ADDWPT commands in the first step) is timed apart from the stepping.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("scn", type=Path)
    parser.add_argument("--duration-s", type=float, required=True)
    parser.add_argument(
        "--workdir",
        type=Path,
        default=Path(tempfile.gettempdir()) / "bluesky-work",
        help="BlueSky's working directory (settings, navdata cache; kept between runs)",
    )
    args = parser.parse_args()
    t_start = time.perf_counter()
    import bluesky as bs  # only in BlueSky's environment

    args.workdir.mkdir(parents=True, exist_ok=True)
    bs.init(mode="sim", detached=True, workdir=str(args.workdir))
    # Detached, BlueSky's stack replies (ECHO, errors included) go to a no-op network
    # node: keep them, to show that every command of the .scn was accepted.
    echoes: list[str] = []
    send = bs.net.send

    def keep_echo(topic: object, data: object = "", to_group: bytes = b"") -> None:
        if topic in ("ECHO", b"ECHO") and isinstance(data, dict):
            echoes.append(str(data.get("text", "")))
        send(topic, data, to_group)

    bs.net.send = keep_echo
    t_init = time.perf_counter()
    bs.stack.stack(f"IC {args.scn.resolve()}")
    # The first steps process the scenario's t = 0 commands (create, routes, settings).
    while bs.traf.ntraf == 0 or bs.sim.simt <= 0.0:
        bs.sim.step()
    t_loaded = time.perf_counter()
    cpu_loaded = time.process_time()
    simt_loaded = float(bs.sim.simt)
    steps = 0
    while bs.sim.simt < args.duration_s - 1e-9:
        bs.sim.step()
        steps += 1
    t_end = time.perf_counter()
    cpu_end = time.process_time()
    from bluesky.traffic.asas import ConflictDetection, ConflictResolution

    cd = ConflictDetection.selected().__name__
    cr = ConflictResolution.selected().__name__
    result = {
        "ntraf": int(bs.traf.ntraf),
        "cd": cd,
        "cr": cr,
        "simdt_s": float(bs.sim.simdt),
        "simt_s": float(bs.sim.simt),
        "steps": steps,
        "init_wall_s": t_init - t_start,
        "load_wall_s": t_loaded - t_init,
        "step_wall_s": t_end - t_loaded,
        "step_cpu_s": cpu_end - cpu_loaded,
        "step_sim_s": float(bs.sim.simt) - simt_loaded,
        "total_wall_s": t_end - t_start,
        "conf_pairs_now": len(bs.traf.cd.confpairs),
        "conf_pairs_all": len(bs.traf.cd.confpairs_all),
        "los_pairs_all": len(bs.traf.cd.lospairs_all),
        "rpz_nm": float(bs.traf.cd.rpz_def / 1852.0),
        "hpz_ft": float(bs.traf.cd.hpz_def / 0.3048),
        "dtlookahead_s": float(bs.traf.cd.dtlookahead_def),
        "resooff": int(bs.traf.cr.resooffac.sum()),
        "route_points": int(sum(r.nwp for r in bs.traf.ap.route)),
        "tas_kt_mean": float(bs.traf.tas.mean() / 0.514444),
        "alt_ft_mean": float(bs.traf.alt.mean() / 0.3048),
        "echoes": echoes[:20],
        "n_echoes": len(echoes),
        "pid": os.getpid(),
    }
    sys.stdout.flush()
    print("BLUESKY_RESULT " + json.dumps(result), flush=True)


if __name__ == "__main__":
    main()
