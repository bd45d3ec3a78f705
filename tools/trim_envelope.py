"""Measure, on the JSBSim models, the steady vertical speeds each airliner type can hold
(the largest climb and descent rates that trim) by altitude, over the speeds the encounter
generators draw (the envelope's TAS range less its margins: its lowest, middle and highest
speed). Prints the ``[performance]`` table of each type's ``aircraft_configs/`` file.

    python tools/trim_envelope.py [TYPE ...] [--step-ft 2000] [--resolution-fpm 100]

A rate counts when the trim succeeds at all three speeds; found by bisection between 0
and the type's vertical-speed limit.
"""

from __future__ import annotations

import argparse

import numpy as np

from acas_fdm.aircraft import available_types, load_type
from acas_fdm.dynamics.base import DynamicsError, InitialState
from acas_fdm.dynamics.jsbsim_model import JSBSimDynamics
from acas_fdm.encounters.envelope import tas_range_mps
from acas_fdm.geo import LocalFrame
from acas_fdm.units import FPM, FT


def trims(type_name: str, alt_m: float, tas_mps: float, vs_mps: float) -> bool:
    env = load_type(type_name).envelope
    dyn = JSBSimDynamics(LocalFrame(45.0, 2.0))
    start = InitialState(
        aircraft_id="T",
        type_name=type_name,
        pos_m=(0.0, 0.0, alt_m),
        heading_rad=0.0,
        tas_mps=tas_mps,
        vs_mps=vs_mps,
    )
    try:
        dyn.reset([start], [env])
        return True
    except DynamicsError:
        return False
    finally:
        dyn.close()


def max_rate_fpm(
    type_name: str, alt_m: float, sign: float, limit_fpm: float, res_fpm: float
) -> float:
    env = load_type(type_name).envelope
    lo_tas, hi_tas = tas_range_mps(env, [alt_m])
    speeds = [lo_tas, 0.5 * (lo_tas + hi_tas), hi_tas]

    def ok(rate_fpm: float) -> bool:
        return all(trims(type_name, alt_m, v, sign * rate_fpm * FPM) for v in speeds)

    if ok(limit_fpm):
        return limit_fpm
    lo, hi = 0.0, limit_fpm
    while hi - lo > res_fpm:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("types", nargs="*")
    ap.add_argument("--step-ft", type=float, default=2000.0)
    ap.add_argument("--from-ft", type=float, default=18000.0)
    ap.add_argument("--resolution-fpm", type=float, default=100.0)
    args = ap.parse_args()
    for type_name in args.types or available_types():
        env = load_type(type_name).envelope
        ceiling_ft = env.ceiling_m / FT
        alts_ft = [*np.arange(args.from_ft, ceiling_ft, args.step_ft), ceiling_ft]
        climb, descent = [], []
        for alt_ft in alts_ft:
            climb.append(
                max_rate_fpm(type_name, alt_ft * FT, 1.0, env.vs_max_mps / FPM, args.resolution_fpm)
            )
            descent.append(
                max_rate_fpm(
                    type_name, alt_ft * FT, -1.0, -env.vs_min_mps / FPM, args.resolution_fpm
                )
            )
        print(f"# {type_name}")
        print("[performance]")
        print(f"alt_ft = [{', '.join(f'{a:.0f}.0' for a in alts_ft)}]")
        print(f"climb_fpm = [{', '.join(f'{c:.0f}.0' for c in climb)}]")
        print(f"descent_fpm = [{', '.join(f'{d:.0f}.0' for d in descent)}]", flush=True)


if __name__ == "__main__":
    main()
