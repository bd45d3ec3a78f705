"""Stability margins of the autopilot loops on the JSBSim linearisation (python-control).

At a trimmed flight condition ``jsbsim.FGLinearization`` gives the aircraft's A, B, C, D
(states Vt, alpha, theta, q, beta, phi, p, psi, r, lat, lon, alt; inputs throttle, aileron,
elevator, rudder). The controller of ``autopilot/acas_autopilot.xml`` is rebuilt here from the
type's gains with the same laws and signs, plus the sampling delay of every channel (one model
step and half the channel's execrate period) and a first-order engine lag on the throttle
(the linearisation has no engine states).

Each loop is broken in turn at its actuator input, *with the other loops closed*
(loop-at-a-time margins), and its gain and phase margins are read from the frequency response.

    acas-fdm autopilot-margins 737 --alt-ft 26000 34000 --mach 0.72 0.78
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass

import numpy as np

from acas_fdm.dynamics.base import F64, DynamicsError
from acas_fdm.dynamics.jsbsim_model import EXECRATE_ATTITUDE, EXECRATE_SPEED
from acas_fdm.units import FT, KT

LOOPS = ("roll", "vertical-speed", "autothrottle")
# Actuator input (plant input index) at which each loop is broken.
LOOP_INPUT = {"roll": 1, "vertical-speed": 2, "autothrottle": 0}
# First-order lag from throttle command to thrust. The JSBSim turbines follow a 5 % throttle
# step within one model step at FL300 M0.76 (measured on all five types); the analysis keeps
# a 1 s lag anyway, a conservative stand-in for real engine spool-up.
ENGINE_LAG_S = 1.0
FTS_TO_KT = 0.3048 / KT
OMEGA_RAD_S = np.logspace(-3.0, 2.5, 6000)


@dataclass(frozen=True, slots=True, kw_only=True)
class LinearPlant:
    """JSBSim linearisation at one trimmed point (JSBSim units, see the module docstring)."""

    type_name: str
    alt_ft: float
    mach: float
    a: F64
    b: F64
    x_names: tuple[str, ...]
    u_names: tuple[str, ...]
    rate_hz: float


@dataclass(frozen=True, slots=True, kw_only=True)
class LoopMargin:
    loop: str
    gain_margin_db: float  # gain increase to instability; inf when none
    gain_reduction_db: float  # gain decrease to instability (< 0); -inf when none
    phase_margin_deg: float  # inf when the gain never crosses 1
    crossover_rad_s: float  # gain crossover (nan when none)


def linearise(type_name: str, alt_ft: float, mach: float, rate_hz: float = 120.0) -> LinearPlant:
    """Trim ``type_name`` in level flight at ``alt_ft``, ``mach`` and linearise it."""
    import jsbsim

    from acas_fdm.aircraft import load_type
    from acas_fdm.dynamics.jsbsim_model import (
        AircraftStart,
        JSBSimAircraft,
        ModelFolder,
        tas_for_mach,
    )

    folder = ModelFolder()
    try:
        start = AircraftStart(
            aircraft_id=type_name,
            type_name=type_name,
            lat_rad=math.radians(45.0),
            lon_rad=0.0,
            alt_m=alt_ft * FT,
            heading_rad=0.0,
            tas_mps=tas_for_mach(mach, alt_ft * FT),
            vs_mps=0.0,
        )
        # The bare aircraft (the plant): the loops are closed below, not inside JSBSim.
        ac = JSBSimAircraft(start, load_type(type_name).envelope, folder, rate_hz, autopilot=False)
        ac.reset()
        lin = jsbsim.FGLinearization(ac.fdm)
        return LinearPlant(
            type_name=type_name,
            alt_ft=alt_ft,
            mach=mach,
            a=np.array(lin.system_matrix, dtype=np.float64),
            b=np.array(lin.input_matrix, dtype=np.float64),
            x_names=tuple(lin.x_names),
            u_names=tuple(lin.u_names),
            rate_hz=rate_hz,
        )
    finally:
        folder.remove()


def _measurement_matrices(plant: LinearPlant) -> tuple[F64, F64]:
    """C, D of the measured outputs [phi rad, p rad/s, hdot ft/s, q rad/s, vt kt]."""
    ix = {n: i for i, n in enumerate(plant.x_names)}
    n_x, n_u = plant.a.shape[0], plant.b.shape[1]
    c = np.zeros((5, n_x))
    d = np.zeros((5, n_u))
    c[0, ix["Phi"]] = 1.0
    c[1, ix["P"]] = 1.0
    c[2] = plant.a[ix["Alt"]]  # hdot = d(alt)/dt
    d[2] = plant.b[ix["Alt"]]
    c[3, ix["Q"]] = 1.0
    c[4, ix["Vt"]] = FTS_TO_KT
    return c, d


def controller_response(gains: dict[str, float], s: complex, rate_hz: float) -> F64:
    """K(s), 4 x 5, with u = K y (u: throttle, aileron, elevator, rudder; y as above)."""
    g = gains
    k = np.zeros((4, 5), dtype=complex)
    k[1, 0] = -g["roll_kp_norm_per_rad"]
    k[1, 1] = -g["roll_kd_norm_per_rad_per_s"]
    k[2, 2] = g["vs_kp_norm_per_fps"] + g["vs_ki_norm_per_ft"] / s
    k[2, 3] = g["pitch_kd_norm_per_rad_per_s"]
    k[0, 4] = -(g["speed_kp_norm_per_kt"] + g["speed_ki_norm_per_kt_s"] / s)
    # One model step (the systems read the previous step's state) plus the zero-order hold of
    # the channel's execrate, half a sample on average.
    delay_att_s = (1.0 + 0.5 * EXECRATE_ATTITUDE) / rate_hz
    delay_speed_s = (1.0 + 0.5 * EXECRATE_SPEED) / rate_hz
    k[1:] *= np.exp(-s * delay_att_s)
    k[0] *= np.exp(-s * delay_speed_s)
    k[0] /= ENGINE_LAG_S * s + 1.0
    return k


def loop_responses(
    plant: LinearPlant, gains: dict[str, float], omega_rad_s: F64 = OMEGA_RAD_S
) -> dict[str, F64]:
    """Loop transfer L_i(j omega) of every loop broken at its input, the others closed.

    Convention: negative feedback, closed loop 1 / (1 + L)."""
    c, d = _measurement_matrices(plant)
    n_x = plant.a.shape[0]
    eye = np.eye(n_x)
    out = {name: np.zeros(omega_rad_s.shape, dtype=complex) for name in LOOPS}
    for j, w in enumerate(omega_rad_s):
        s = 1j * w
        g = c @ np.linalg.solve(s * eye - plant.a, plant.b) + d  # 5 x 4
        m = controller_response(gains, s, plant.rate_hz) @ g  # 4 x 4, u_out = M u_in
        for name in LOOPS:
            i = LOOP_INPUT[name]
            others = [k for k in range(3) if k != i]  # rudder (3) stays open
            m_oo = m[np.ix_(others, others)]
            m_oi = m[others, i]
            m_io = m[i, others]
            u_o = np.linalg.solve(np.eye(len(others)) - m_oo, m_oi)
            out[name][j] = -(m[i, i] + m_io @ u_o)
    return out


def margins_from_response(name: str, resp: F64, omega_rad_s: F64 = OMEGA_RAD_S) -> LoopMargin:
    mag = np.abs(resp)
    phase = np.unwrap(np.angle(resp))
    pms: list[float] = []
    wcs: list[float] = []
    above = mag >= 1.0
    for k in np.nonzero(above[:-1] != above[1:])[0]:
        f = (1.0 - mag[k]) / (mag[k + 1] - mag[k])
        ph = phase[k] + f * (phase[k + 1] - phase[k])
        pm = math.degrees(ph) + 180.0
        pms.append(float((pm + 180.0) % 360.0 - 180.0))
        wcs.append(float(omega_rad_s[k] + f * (omega_rad_s[k + 1] - omega_rad_s[k])))
    gms: list[float] = []
    wrapped = (phase + np.pi) / (2.0 * np.pi)  # integer crossings = -180 deg (mod 360)
    cell = np.floor(wrapped)
    for k in np.nonzero(cell[:-1] != cell[1:])[0]:
        f = (max(cell[k], cell[k + 1]) - wrapped[k]) / (wrapped[k + 1] - wrapped[k])
        m = mag[k] + f * (mag[k + 1] - mag[k])
        gms.append(float(-20.0 * math.log10(max(m, 1e-300))))
    if pms:
        i = int(np.argmin(np.abs(pms)))
        pm, wc = pms[i], wcs[i]
    else:
        pm, wc = math.inf, math.nan
    gm_up = min((g for g in gms if g > 0.0), default=math.inf)
    gm_down = max((g for g in gms if g <= 0.0), default=-math.inf)
    return LoopMargin(
        loop=name,
        gain_margin_db=gm_up,
        gain_reduction_db=gm_down,
        phase_margin_deg=pm,
        crossover_rad_s=wc,
    )


def closed_loop_stable(plant: LinearPlant, gains: dict[str, float]) -> bool:
    """All loops closed (no delay, no engine lag): no eigenvalue in the right half-plane.

    The states no loop feeds back (latitude, longitude, heading, altitude) stay at zero."""
    g = gains
    c, d = _measurement_matrices(plant)
    # Controller states: integrators of hdot, vt. u = Kp y + Ki z, z' = y (selected).
    kp = np.zeros((4, 5))
    kp[1, 0] = -g["roll_kp_norm_per_rad"]
    kp[1, 1] = -g["roll_kd_norm_per_rad_per_s"]
    kp[2, 2] = g["vs_kp_norm_per_fps"]
    kp[2, 3] = g["pitch_kd_norm_per_rad_per_s"]
    kp[0, 4] = -g["speed_kp_norm_per_kt"]
    ki = np.zeros((4, 2))
    ki[2, 0] = g["vs_ki_norm_per_ft"]
    ki[0, 1] = -g["speed_ki_norm_per_kt_s"]
    sel = np.zeros((2, 5))
    sel[0, 2] = sel[1, 4] = 1.0
    # y = C x + D u, u = Kp y + Ki z  =>  u = (I - Kp D)^-1 (Kp C x + Ki z)
    inv = np.linalg.inv(np.eye(4) - kp @ d)
    u_x = inv @ kp @ c
    u_z = inv @ ki
    a_cl = np.block(
        [
            [plant.a + plant.b @ u_x, plant.b @ u_z],
            [sel @ (c + d @ u_x), sel @ d @ u_z],
        ]
    )
    ev = np.linalg.eigvals(a_cl)
    return bool(np.all(ev.real < 1e-6))


def loop_margins(
    plant: LinearPlant, gains: dict[str, float], omega_rad_s: F64 = OMEGA_RAD_S
) -> list[LoopMargin]:
    resp = loop_responses(plant, gains, omega_rad_s)
    return [margins_from_response(name, resp[name], omega_rad_s) for name in LOOPS]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("type", metavar="TYPE", help="aircraft type (aircraft_configs/TYPE.toml)")
    parser.add_argument(
        "--alt-ft", type=float, nargs="+", default=[26000.0, 34000.0], help="altitudes [ft]"
    )
    parser.add_argument("--mach", type=float, nargs="+", default=[0.72, 0.78], help="Mach numbers")


def run(args: argparse.Namespace) -> int:
    from acas_fdm.dynamics.jsbsim_model import autopilot_gains

    try:
        gains = autopilot_gains(args.type)
    except DynamicsError as exc:
        print(f"acas-fdm autopilot-margins: {exc}", file=sys.stderr)
        return 2
    print(f"autopilot loop margins, {args.type} (loop at a time, other loops closed;")
    print("gm_low_db: gain decrease to instability of a conditionally stable loop)")
    print(
        f"{'alt_ft':>8} {'mach':>5} {'loop':<15} {'gm_db':>7} {'gm_low_db':>9}"
        f" {'pm_deg':>7} {'wc_rad_s':>8}"
    )
    worst = math.inf
    for alt_ft in args.alt_ft:
        for mach in args.mach:
            try:
                plant = linearise(args.type, alt_ft, mach)
            except DynamicsError as exc:
                print(f"acas-fdm autopilot-margins: {exc}", file=sys.stderr)
                return 1
            stable = closed_loop_stable(plant, gains)
            for m in loop_margins(plant, gains):
                worst = min(worst, m.phase_margin_deg)
                print(
                    f"{alt_ft:8.0f} {mach:5.2f} {m.loop:<15} {m.gain_margin_db:7.1f}"
                    f" {m.gain_reduction_db:9.1f} {m.phase_margin_deg:7.1f}"
                    f" {m.crossover_rad_s:8.3f}" + ("" if stable else "  CLOSED LOOP UNSTABLE")
                )
            if not stable:
                worst = -math.inf
    print(f"worst phase margin {worst:.1f} deg")
    return 0 if worst >= 30.0 else 1
