"""Write an acas-fdm scenario's traffic as a BlueSky (1.1.1) .scn file, for the side-by-side
speed comparison of issue 12 (benchmarks/bench_bluesky.py). BlueSky is a yardstick only: it
is not imported here, and nothing of it is copied into the project.

The .scn sets state-based conflict detection (compiled, CSTATEBASED) and MVP resolution with
the scenario's protected zone (``[logic] h0_nm``, ``v0_ft``) and a 300 s look-ahead, creates
every aircraft where and as the scenario starts it (CRE: type, lat, lon, true heading,
altitude, CAS converted from the scenario's true airspeed with the ISA model of
acas_fdm/atmosphere.py), gives it its route (ADDWPT, each point at the aircraft's CAS there),
LNAV and VNAV on, marks the passive aircraft RESOOFF (they keep their plan; the others still
avoid them, as in acas-fdm), then fast-forwards (FF) and quits at the end of the run::

    PYTHONPATH=. python benchmarks/bluesky_scn.py scenarios/traffic-1000.toml out.scn \\
        [--duration-s 300] [--dt 0.05]

    bluesky --detached --scenfile out.scn      # or the in-process runner, bluesky_run.py

Conventions (BlueSky's units at the edge): lat/lon degrees, heading degrees true, altitude
feet, speed knots CAS, zone radius NM, zone height ft, times HH:MM:SS.hh.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from acas_fdm.atmosphere import tas_to_cas
from acas_fdm.geo import LocalFrame
from acas_fdm.io import load_scenario
from acas_fdm.scenario import Equipage, Scenario

M_PER_NM = 1852.0
M_PER_FT = 0.3048
MPS_PER_KT = 1852.0 / 3600.0
LOOKAHEAD_S = 300.0
# acas-fdm type names -> BlueSky/OpenAP type codes (the rest passed on unchanged).
BLUESKY_TYPES = {"737": "B737", "A320": "A320", "A319": "A319", "A321": "A321"}
HEADING_PROBE_M = 1000.0  # a point this far ahead along the heading fixes its geodetic bearing


def scn_time(t_s: float) -> str:
    """BlueSky's stack time stamp ``HH:MM:SS.hh``."""
    hundredths = round(t_s * 100.0)
    h, rest = divmod(hundredths, 360000)
    m, rest = divmod(rest, 6000)
    s, hh = divmod(rest, 100)
    return f"{h:02d}:{m:02d}:{s:02d}.{hh:02d}"


def initial_bearing_deg(
    lat1_rad: np.ndarray, lon1_rad: np.ndarray, lat2_rad: np.ndarray, lon2_rad: np.ndarray
) -> np.ndarray:
    """Great-circle initial bearing (degrees true, [0, 360)) from point 1 to point 2."""
    dlon = lon2_rad - lon1_rad
    y = np.sin(dlon) * np.cos(lat2_rad)
    x = np.cos(lat1_rad) * np.sin(lat2_rad) - np.sin(lat1_rad) * np.cos(lat2_rad) * np.cos(dlon)
    return np.mod(np.rad2deg(np.arctan2(y, x)), 360.0)


def scn_lines(
    scenario: Scenario, duration_s: float, dt_s: float | None = None, quit_at_end: bool = True
) -> list[str]:
    """The .scn file's lines (without newlines) for ``scenario`` flown ``duration_s``."""
    frame = LocalFrame(scenario.ref_lat_deg, scenario.ref_lon_deg)
    specs = scenario.aircraft
    pos_m = np.array([a.pos_m for a in specs], dtype=float).reshape(-1, 3)
    hdg_rad = np.array([a.heading_rad for a in specs], dtype=float)
    tas_mps = np.array([a.speed_mps for a in specs], dtype=float)
    lat, lon, alt_m = frame.to_geodetic(pos_m)
    # The local frame's heading is grid-true at the reference point; far from it the
    # geodetic bearing differs (meridian convergence): take it from a point just ahead.
    ahead = pos_m.copy()
    ahead[:, 0] += HEADING_PROBE_M * np.sin(hdg_rad)
    ahead[:, 1] += HEADING_PROBE_M * np.cos(hdg_rad)
    lat_a, lon_a, _ = frame.to_geodetic(ahead)
    hdg_deg = initial_bearing_deg(lat, lon, lat_a, lon_a)
    cas_kt = tas_to_cas(tas_mps, alt_m) / MPS_PER_KT

    t0 = scn_time(0.0)
    lines = [
        f"# {scenario.name}: {scenario.n} aircraft, written by benchmarks/bluesky_scn.py",
        f"{t0}>ASAS CSTATEBASED",
        f"{t0}>RESO MVP",
        f"{t0}>ZONER {scenario.logic.h0_m / M_PER_NM:.4f}",
        f"{t0}>ZONEDH {scenario.logic.v0_m / M_PER_FT:.2f}",
        f"{t0}>DTLOOK {LOOKAHEAD_S:.1f}",
    ]
    if dt_s is not None:
        lines.append(f"{t0}>DT {dt_s:g}")
    for k, a in enumerate(specs):
        acid = a.aircraft_id.upper()
        actype = BLUESKY_TYPES.get(a.type_name, a.type_name)
        lines.append(
            f"{t0}>CRE {acid} {actype} {np.rad2deg(lat[k]):.7f} {np.rad2deg(lon[k]):.7f}"
            f" {hdg_deg[k]:.3f} {alt_m[k] / M_PER_FT:.1f} {cas_kt[k]:.2f}"
        )
        if a.route:
            wp_m = np.array([(w.east_m, w.north_m, w.alt_m) for w in a.route], dtype=float)
            wlat, wlon, walt = frame.to_geodetic(wp_m)
            wcas_kt = tas_to_cas(np.full(len(wp_m), a.speed_mps), walt) / MPS_PER_KT
            for j in range(len(wp_m)):
                lines.append(
                    f"{t0}>ADDWPT {acid} {np.rad2deg(wlat[j]):.7f} {np.rad2deg(wlon[j]):.7f}"
                    f" {walt[j] / M_PER_FT:.1f} {wcas_kt[j]:.2f}"
                )
            lines.append(f"{t0}>LNAV {acid} ON")
            lines.append(f"{t0}>VNAV {acid} ON")
        if a.equipage is Equipage.PASSIVE:
            lines.append(f"{t0}>RESOOFF {acid}")
    lines.append(f"{t0}>FF")
    if quit_at_end:
        lines.append(f"{scn_time(duration_s)}>QUIT")
    return lines


def write_scn(
    scenario: Scenario,
    path: Path,
    duration_s: float,
    dt_s: float | None = None,
    quit_at_end: bool = True,
) -> Path:
    path.write_text("\n".join(scn_lines(scenario, duration_s, dt_s, quit_at_end)) + "\n")
    return path


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("scenario", type=Path, help="acas-fdm scenario TOML file")
    parser.add_argument("out", type=Path, help=".scn file to write")
    parser.add_argument(
        "--duration-s",
        type=float,
        default=None,
        help="simulated seconds before QUIT (default: the scenario's)",
    )
    parser.add_argument(
        "--dt",
        type=float,
        default=None,
        help="BlueSky simulation step, s (default: BlueSky's own, 0.05)",
    )
    parser.add_argument("--no-quit", action="store_true", help="no QUIT at the end")
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    duration_s = scenario.duration_s if args.duration_s is None else args.duration_s
    write_scn(scenario, args.out, duration_s, args.dt, not args.no_quit)
    print(f"{args.out}: {scenario.n} aircraft, {duration_s:g} s")


if __name__ == "__main__":
    main()
