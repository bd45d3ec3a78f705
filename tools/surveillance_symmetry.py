"""Symmetry under noise by hand (issue 10; docs/surveillance.md): the exact head-on and the
symmetric stars on many seeds with a noisy picture, and the 3-D polygon one error source at a
time. Point mass; each scenario's seeds fly as one batch.

    python tools/surveillance_symmetry.py seeds --seeds 50 headon fig10c fig10d convergence-8
    python tools/surveillance_symmetry.py sources --seeds 4 convergence-8
    python tools/surveillance_symmetry.py seeds --sign-by los_side convergence-8   # a variant

``seeds``: ordinary ADS-B (NACp 8 / NACv 2, 1 s latency, 10 % drops) on seeds 0 .. N-1 of
each scenario: runs with an incompatible horizontal pair, vertical pairs, LoS, closest pair.
``sources``: incompatible horizontal pairs per seed with each error source alone.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

from acas_fdm.io.scenario_file import load_scenario
from acas_fdm.logic.params import FleeBy, SignBy
from acas_fdm.scenario import Model
from acas_fdm.simulation import RunResult, run_batch
from acas_fdm.surveillance import SurveillanceConfig

ADSB = SurveillanceConfig(nacp=8, nacv=2, latency_s=1.0, drop_probability=0.1)
SOURCES = {
    "ADS-B (NACp 8 / NACv 2, 1 s, 10 %)": ADSB,
    "NACp 8 / NACv 2 alone": SurveillanceConfig(nacp=8, nacv=2),
    "... without the vertical errors": SurveillanceConfig(
        nacp=8, nacv=2, altitude_sigma_m=0.0, vertical_rate_sigma_mps=0.0
    ),
    "vertical rate only (NACv 2)": SurveillanceConfig(vertical_rate_sigma_mps=2.33),
    "altitude only (25 ft quantisation)": SurveillanceConfig(altitude_sigma_m=2.2),
    "horizontal position only (NACp 8)": SurveillanceConfig(nacp=8, altitude_sigma_m=0.0),
    "horizontal velocity only (NACv 2)": SurveillanceConfig(nacv=2, vertical_rate_sigma_mps=0.0),
    "latency 1 s only": SurveillanceConfig(latency_s=1.0),
    "drops 10 % only": SurveillanceConfig(drop_probability=0.1),
    "NACp 10 / NACv 4": SurveillanceConfig(nacp=10, nacv=4),
}


def _fly(
    name: str,
    config: SurveillanceConfig,
    seeds: int,
    sign_by: str | None = None,
    flee_by: str | None = None,
) -> list[RunResult]:
    sc = load_scenario(f"scenarios/{name}.toml")
    sc = replace(sc, model=Model.POINTMASS, surveillance=config)
    if sign_by is not None:
        sc = replace(sc, logic=replace(sc.logic, sign_by=SignBy(sign_by)))
    if flee_by is not None:
        sc = replace(sc, logic=replace(sc.logic, flee_by=FleeBy(flee_by)))
    return run_batch([replace(sc, seed=s) for s in range(seeds)])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["seeds", "sources"])
    ap.add_argument("scenarios", nargs="+")
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--sign-by", choices=[s.value for s in SignBy], help="[logic] sign_by")
    ap.add_argument("--flee-by", choices=[f.value for f in FleeBy], help="[logic] flee_by")
    args = ap.parse_args()
    for name in args.scenarios:
        if args.what == "seeds":
            t0 = time.perf_counter()
            rs = _fly(name, ADSB, args.seeds, args.sign_by, args.flee_by)
            h = [r.incompatible_h_pairs for r in rs]
            print(
                f"{name}: n={len(rs[0].aircraft)} seeds={args.seeds} "
                f"runs with an incompatible horizontal pair {sum(x > 0 for x in h)} "
                f"(pairs {sum(h)}, at most {max(h)} a run), "
                f"vertical pairs {sum(r.incompatible_v_pairs for r in rs)}, "
                f"pair-cycles {sum(r.incompatible_cycles for r in rs)}, "
                f"LoS pairs {sum(r.los for r in rs)}, "
                f"closest {min(r.min_sep_nm for r in rs):.2f} NM, "
                f"{time.perf_counter() - t0:.0f} s",
                flush=True,
            )
        else:
            for label, config in SOURCES.items():
                rs = _fly(name, config, args.seeds, args.sign_by, args.flee_by)
                print(f"{name}: {label}: {[r.incompatible_h_pairs for r in rs]}", flush=True)


if __name__ == "__main__":
    main()
