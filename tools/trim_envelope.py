"""Measure, on the JSBSim models, the steady vertical speeds each airliner type can hold
(the largest climb and descent rates that trim) by altitude, over the speeds the encounter
generators draw (the envelope's TAS range less its margins: its lowest, middle and highest
speed). Prints the ``[performance]`` table of each type's ``aircraft_configs/`` file.

    python tools/trim_envelope.py [TYPE ...] [--step-ft 2000] [--resolution-fpm 100]

A rate counts when the trim succeeds at all three speeds; found by bisection between 0
and the type's vertical-speed limit.

``residual_climb_cas_min_kt``: the lowest calibrated airspeed of the envelope (its CAS /
Mach range, no margin) at which the trim holds a climb of ``RESIDUAL_CLIMB_FPM`` (the
residual climb that defines a jet's maximum altitude), found by bisection on the true
airspeed to ``--resolution-kt`` and rounded up; exactly the envelope's CAS floor where that
holds it, its highest speed where no speed does. The guidance slows no aircraft below
it (acas_fdm/guidance.py): behind it an airliner near its ceiling cannot accelerate again.
"""

from __future__ import annotations

import argparse

import numpy as np

from acas_fdm.aircraft import available_types, load_type
from acas_fdm.atmosphere import cas_to_tas, speed_of_sound, tas_to_cas
from acas_fdm.dynamics.base import DynamicsError, InitialState
from acas_fdm.dynamics.jsbsim_model import JSBSimDynamics
from acas_fdm.encounters.envelope import tas_range_mps
from acas_fdm.geo import LocalFrame
from acas_fdm.units import FPM, FT, KT

RESIDUAL_CLIMB_FPM = 300.0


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


def residual_climb_cas_min_kt(type_name: str, alt_m: float, res_kt: float) -> float:
    env = load_type(type_name).envelope
    lo = float(cas_to_tas(env.cas_min_mps, alt_m))
    hi = min(float(cas_to_tas(env.cas_max_mps, alt_m)), env.mach_max * float(speed_of_sound(alt_m)))
    vs_mps = RESIDUAL_CLIMB_FPM * FPM
    if trims(type_name, alt_m, lo, vs_mps):
        return env.cas_min_mps / KT
    if trims(type_name, alt_m, hi, vs_mps):
        while hi - lo > res_kt * KT:
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if trims(type_name, alt_m, mid, vs_mps) else (mid, hi)
    return float(np.ceil(float(tas_to_cas(hi, alt_m)) / KT))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("types", nargs="*")
    ap.add_argument("--step-ft", type=float, default=2000.0)
    ap.add_argument("--from-ft", type=float, default=18000.0)
    ap.add_argument("--resolution-fpm", type=float, default=100.0)
    ap.add_argument("--resolution-kt", type=float, default=1.0)
    args = ap.parse_args()
    for type_name in args.types or available_types():
        env = load_type(type_name).envelope
        ceiling_ft = env.ceiling_m / FT
        alts_ft = [*np.arange(args.from_ft, ceiling_ft, args.step_ft), ceiling_ft]
        climb, descent, floor = [], [], []
        for alt_ft in alts_ft:
            climb.append(
                max_rate_fpm(type_name, alt_ft * FT, 1.0, env.vs_max_mps / FPM, args.resolution_fpm)
            )
            descent.append(
                max_rate_fpm(
                    type_name, alt_ft * FT, -1.0, -env.vs_min_mps / FPM, args.resolution_fpm
                )
            )
            floor.append(residual_climb_cas_min_kt(type_name, alt_ft * FT, args.resolution_kt))
        print(f"# {type_name}")
        print("[performance]")
        print(f"alt_ft = [{', '.join(f'{a:.0f}.0' for a in alts_ft)}]")
        print(f"climb_fpm = [{', '.join(f'{c:.0f}.0' for c in climb)}]")
        print(f"descent_fpm = [{', '.join(f'{d:.0f}.0' for d in descent)}]")
        print(f"residual_climb_cas_min_kt = [{', '.join(f'{v:.1f}' for v in floor)}]", flush=True)


if __name__ == "__main__":
    main()
