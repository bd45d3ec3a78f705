"""The cycle loop: traffic picture -> SFF logic -> guidance -> dynamics, with the
recorder and the separation monitor.

Every cycle (``scenario.cycle_s``): each aircraft receives the traffic picture
(position, velocity, equipage, 24-bit address of all aircraft, as ADS-B gives it; the
accelerations are estimated from the velocity history), the logic computes all
acceleration commands at once, the guidance turns them into bank / vertical-speed /
airspeed setpoints within each type's envelope, and the dynamics fly one cycle.
"""

from __future__ import annotations

import signal
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType

import numpy as np
from numpy.typing import NDArray

from acas_fdm.aircraft import load_type
from acas_fdm.dynamics.base import Dynamics, FleetState, InitialState, Setpoints
from acas_fdm.geo import LocalFrame
from acas_fdm.guidance import EnvelopeArrays, GuidanceParams, setpoints
from acas_fdm.io.reports import EVENT_COLUMNS, EXTRA_COLUMNS, ReportWriter, fmt
from acas_fdm.logic.resolve import Traffic, commands
from acas_fdm.logic.sliding import MODE_NAMES
from acas_fdm.monitor import Event, SeparationMonitor
from acas_fdm.routes import Routes
from acas_fdm.scenario import Equipage, Model, Scenario
from acas_fdm.units import FPM, FT, KT, NM

F64 = NDArray[np.float64]


class Interrupted(Exception):
    """The run was stopped (SIGINT / SIGTERM); reports are left marked incomplete."""


@dataclass(slots=True, kw_only=True)
class AircraftSummary:
    aircraft_id: str
    type_name: str
    equipage: str
    planned_nm: float
    flown_nm: float
    deviation_pct: float
    reached: bool
    max_bank_deg: float
    max_load_factor: float
    max_abs_n_minus_1: float
    max_vs_fpm: float
    max_alt_dev_ft: float
    avoiding_s: float


@dataclass(slots=True, kw_only=True)
class RunResult:
    name: str
    status: str  # "complete" | "incomplete"
    model: str
    resolver: str
    seed: int
    simulated_s: float
    wall_s: float
    los: int  # pairs that lost separation
    los_events: int
    nmac: int  # pairs with an NMAC
    conflicts: int  # protection-volume entries (the paper's "conflicts")
    conflict_pairs: int
    min_sep_nm: float  # min horizontal separation while vertically within v0
    aircraft: list[AircraftSummary] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    out_dir: Path | None = None

    @property
    def mean_deviation_pct(self) -> float:
        vals = [a.deviation_pct for a in self.aircraft if a.reached]
        return float(np.mean(vals)) if vals else float("nan")

    @property
    def max_deviation_pct(self) -> float:
        vals = [a.deviation_pct for a in self.aircraft if a.reached]
        return float(np.max(vals)) if vals else float("nan")

    @property
    def not_reached(self) -> int:
        return sum(not a.reached for a in self.aircraft)

    @property
    def max_alt_dev_ft(self) -> float:
        return max((a.max_alt_dev_ft for a in self.aircraft), default=0.0)


def make_dynamics(model: Model, frame: LocalFrame, workers: int = 1) -> Dynamics:
    if model is Model.POINTMASS:
        from acas_fdm.dynamics.pointmass import PointMassDynamics

        return PointMassDynamics()
    from acas_fdm.dynamics.jsbsim_model import JSBSimDynamics

    return JSBSimDynamics(frame, workers=workers)


@contextmanager
def _stop_on_signals() -> Iterator[None]:
    """Turn SIGTERM into an exception so the reports get finalised (SIGINT already is)."""

    def handler(signum: int, frame: FrameType | None) -> None:
        raise Interrupted(f"signal {signum}")

    try:
        old = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def run(
    scenario: Scenario,
    *,
    out_dir: Path | None = None,
    model: Model | None = None,
    workers: int = 1,
    dynamics: Dynamics | None = None,
    progress: Callable[[float, float], None] | None = None,
) -> RunResult:
    """Fly a scenario; write reports to ``out_dir`` (none if None); return the result."""
    t_wall = time.perf_counter()
    specs = scenario.aircraft
    params = scenario.logic
    model = model or scenario.model
    n = len(specs)
    frame = LocalFrame(scenario.ref_lat_deg, scenario.ref_lon_deg)
    types = [load_type(s.type_name) for s in specs]
    envelopes = [t.envelope for t in types]
    env = EnvelopeArrays.of(envelopes)
    initial = [
        InitialState(
            aircraft_id=s.aircraft_id,
            type_name=s.type_name,
            pos_m=s.pos_m,
            heading_rad=s.heading_rad,
            tas_mps=s.speed_mps,
            vs_mps=s.vs_mps,
        )
        for s in specs
    ]
    cooperative = np.array([s.equipage is Equipage.COOPERATIVE for s in specs])
    address = np.array([s.address for s in specs], dtype=np.int64)
    ids = [s.aircraft_id for s in specs]
    routes = Routes(specs, params)
    monitor = SeparationMonitor(params, n)
    dt = scenario.cycle_s
    n_cycles = round(scenario.duration_s / dt)

    dyn = dynamics if dynamics is not None else make_dynamics(model, frame, workers)
    writer: ReportWriter | None = None
    status = "incomplete"
    t = 0.0
    flown = np.zeros(n)
    max_bank = np.zeros(n)
    max_n = np.ones(n)
    max_dn = np.zeros(n)
    max_vs = np.zeros(n)
    max_alt_dev = np.zeros(n)
    avoiding_s = np.zeros(n)
    try:
        with _stop_on_signals():
            state = dyn.reset(initial, envelopes)
            extra_cols = [c for c in EXTRA_COLUMNS if _extra_source(c) in state.extra]
            if out_dir is not None:
                writer = ReportWriter(out_dir, extra_cols)
            prev_vel = state.vel_mps.copy()
            prev_pos = state.pos_m.copy()
            sp_prev: Setpoints | None = None
            guidance = GuidanceParams(
                vs_lead_s=params.att_vs_time_constant_s, speed_lead_s=params.att_time_constant_s
            )
            for k in range(n_cycles + 1):
                t = k * dt
                acc = (state.vel_mps - prev_vel) / dt if k > 0 else np.zeros((n, 3))
                dx = state.pos_m[:, 0] - prev_pos[:, 0]
                dy = state.pos_m[:, 1] - prev_pos[:, 1]
                step_len = np.sqrt(dx * dx + dy * dy)
                flown += np.where(routes.done & ~np.isnan(routes.reached_time_s), 0.0, step_len)
                flown += routes.update(t, state.pos_m)
                plan = routes.plan()
                traffic = Traffic(
                    pos_m=state.pos_m,
                    vel_mps=state.vel_mps,
                    acc_mps2=acc,
                    cooperative=cooperative,
                    address=address,
                )
                accel, avo = commands(traffic, plan, params, env.avoid_accel_max_mps2)
                sp = setpoints(accel, state, env, dt, previous=sp_prev, params=guidance)
                sp_prev = sp
                closed = monitor.update(t, state.pos_m, avo.pairs)
                # Statistics.
                max_bank = np.maximum(max_bank, np.abs(state.bank_rad))
                lf = state.extra.get("load_factor")
                if lf is None:
                    lf = 1.0 / np.cos(state.bank_rad)
                max_n = np.maximum(max_n, lf)
                max_dn = np.maximum(max_dn, np.abs(lf - 1.0))
                max_vs = np.maximum(max_vs, np.abs(state.vel_mps[:, 2]))
                max_alt_dev = np.maximum(max_alt_dev, np.abs(state.pos_m[:, 2] - routes.alt_plan))
                if k < n_cycles:
                    f = avo.force
                    avoiding = f[:, 0] * f[:, 0] + f[:, 1] * f[:, 1] + f[:, 2] * f[:, 2] > 0.0
                    avoiding_s += np.where(avoiding, dt, 0.0)
                if writer is not None:
                    writer.trajectory_rows(
                        _trajectory_rows(t, ids, state, frame, accel, avo, sp, routes, extra_cols)
                    )
                    writer.event_rows([_event_row(e, ids) for e in closed])
                if progress is not None:
                    progress(t, scenario.duration_s)
                if k == n_cycles:
                    break
                prev_vel = state.vel_mps.copy()
                prev_pos = state.pos_m.copy()
                routes.advance_plan_altitude(dt)
                state = dyn.step(sp, dt)
            status = "complete"
    finally:
        try:
            open_events = monitor.close_all(t)
            result = RunResult(
                name=scenario.name,
                status=status,
                model=model.value,
                resolver=params.resolver.value,
                seed=scenario.seed,
                simulated_s=t,
                wall_s=time.perf_counter() - t_wall,
                los=monitor.pairs_in_state("los"),
                los_events=monitor.counts["los"],
                nmac=monitor.pairs_in_state("nmac"),
                conflicts=monitor.counts["protection"],
                conflict_pairs=monitor.pairs_in_state("protection"),
                min_sep_nm=float(np.min(monitor.min_h_m, initial=np.inf)) / NM,
                events=list(monitor.events),
                out_dir=out_dir,
            )
            for i, s in enumerate(specs):
                planned = float(routes.planned_length_m[i])
                result.aircraft.append(
                    AircraftSummary(
                        aircraft_id=s.aircraft_id,
                        type_name=s.type_name,
                        equipage=s.equipage.value,
                        planned_nm=planned / NM,
                        flown_nm=float(flown[i]) / NM,
                        deviation_pct=100.0 * (flown[i] - planned) / planned
                        if planned > 0
                        else 0.0,
                        reached=bool(routes.reached[i]),
                        max_bank_deg=float(np.rad2deg(max_bank[i])),
                        max_load_factor=float(max_n[i]),
                        max_abs_n_minus_1=float(max_dn[i]),
                        max_vs_fpm=float(max_vs[i] / FPM),
                        max_alt_dev_ft=float(max_alt_dev[i] / FT),
                        avoiding_s=float(avoiding_s[i]),
                    )
                )
            if writer is not None:
                writer.event_rows([_event_row(e, ids) for e in open_events])
                _write_tables(writer, result, monitor, ids, scenario)
        finally:
            if writer is not None:
                writer.close()
            if dynamics is None:
                dyn.close()
    return result


def _extra_source(column: str) -> str:
    return {
        "pitch_deg": "pitch_rad",
        "load_factor": "load_factor",
        "cas_kt": "cas_mps",
        "mach": "mach",
        "throttle": "throttle",
        "sideslip_deg": "sideslip_rad",
    }[column]


def _trajectory_rows(
    t: float,
    ids: list[str],
    state: FleetState,
    frame: LocalFrame,
    accel: F64,
    avo: object,
    sp: object,
    routes: Routes,
    extra_cols: list[str],
) -> list[list[str]]:
    from acas_fdm.dynamics.base import Setpoints
    from acas_fdm.logic.resolve import Avoidance

    assert isinstance(avo, Avoidance) and isinstance(sp, Setpoints)
    pos, vel = state.pos_m, state.vel_mps
    if "lat_rad" in state.extra and "lon_rad" in state.extra:
        lat, lon = state.extra["lat_rad"], state.extra["lon_rad"]
    else:
        lat, lon, _ = frame.to_geodetic(pos)
    heading = np.rad2deg(np.mod(np.arctan2(vel[:, 0], vel[:, 1]), 2 * np.pi))
    gs = np.linalg.norm(vel[:, :2], axis=-1)
    u = avo.potential.u
    threat = u.max(axis=1) if len(u) > 1 else np.zeros(len(ids))
    strongest = np.argmax(u, axis=1) if len(u) > 1 else np.zeros(len(ids), dtype=int)
    mode = avo.mode[np.arange(len(ids)), strongest]
    extras = {
        "pitch_deg": lambda: np.rad2deg(state.extra["pitch_rad"]),
        "load_factor": lambda: state.extra["load_factor"],
        "cas_kt": lambda: state.extra["cas_mps"] / KT,
        "mach": lambda: state.extra["mach"],
        "throttle": lambda: state.extra["throttle"],
        "sideslip_deg": lambda: np.rad2deg(state.extra["sideslip_rad"]),
    }
    extra_vals = {c: extras[c]() for c in extra_cols}
    rows = []
    for i, aid in enumerate(ids):
        row = [
            fmt(t, 1),
            aid,
            fmt(pos[i, 0] / NM, 6),
            fmt(pos[i, 1] / NM, 6),
            fmt(pos[i, 2] / FT, 2),
            fmt(np.rad2deg(lat[i]), 7),
            fmt(np.rad2deg(lon[i]), 7),
            fmt(heading[i], 3),
            fmt(gs[i] / KT, 3),
            fmt(vel[i, 2] / FPM, 1),
            fmt(np.rad2deg(state.bank_rad[i]), 3),
            fmt(accel[i, 0], 4),
            fmt(accel[i, 1], 4),
            fmt(accel[i, 2], 4),
            fmt(avo.force[i, 0], 4),
            fmt(avo.force[i, 1], 4),
            fmt(avo.force[i, 2], 4),
            fmt(np.rad2deg(sp.bank_rad[i]), 3),
            fmt(sp.vs_mps[i] / FPM, 1),
            fmt(sp.tas_mps[i] / KT, 3),
            fmt(threat[i], 4),
            MODE_NAMES[int(mode[i])] if threat[i] > 0 else "none",
            str(int(routes.idx[i]) + (1 if routes.done[i] else 0)),
        ]
        row += [fmt(extra_vals[c][i], 4) for c in extra_cols]
        rows.append(row)
    return rows


def _event_row(e: Event, ids: list[str]) -> list[str]:
    return [
        fmt(e.start_s, 1),
        fmt(e.end_s, 1),
        f"{ids[e.i]}-{ids[e.j]}",
        ids[e.i],
        ids[e.j],
        e.kind,
        fmt(e.min_h_m / NM, 4),
        fmt(e.min_v_m / FT, 1),
        fmt(e.closed),
    ]


PAIR_COLUMNS = [
    "pair",
    "aircraft_1",
    "aircraft_2",
    "min_h_nm",
    "min_h_time_s",
    "min_v_ft",
    "min_v_time_s",
    "min_dist_nm",
    "min_dist_time_s",
    "los",
    "protection",
    "nmac",
]
SUMMARY_COLUMNS = [
    "aircraft",
    "type",
    "equipage",
    "planned_nm",
    "flown_nm",
    "deviation_pct",
    "reached",
    "max_bank_deg",
    "max_load_factor",
    "max_abs_n_minus_1",
    "max_vs_fpm",
    "max_alt_dev_ft",
    "avoiding_s",
    "status",
]


def _write_tables(
    writer: ReportWriter,
    result: RunResult,
    monitor: SeparationMonitor,
    ids: list[str],
    scenario: Scenario,
) -> None:
    counts: dict[tuple[str, int, int], int] = {}
    for e in result.events:
        counts[(e.kind, e.i, e.j)] = counts.get((e.kind, e.i, e.j), 0) + 1
    rows = []
    for k in range(len(monitor.iu)):
        i, j = int(monitor.iu[k]), int(monitor.ju[k])
        rows.append(
            [
                f"{ids[i]}-{ids[j]}",
                ids[i],
                ids[j],
                fmt(monitor.min_h_m[k] / NM, 4),
                fmt(monitor.min_h_time_s[k], 1),
                fmt(monitor.min_v_m[k] / FT, 1),
                fmt(monitor.min_v_time_s[k], 1),
                fmt(monitor.min_dist_m[k] / NM, 4),
                fmt(monitor.min_dist_time_s[k], 1),
                str(counts.get(("los", i, j), 0)),
                str(counts.get(("protection", i, j), 0)),
                str(counts.get(("nmac", i, j), 0)),
            ]
        )
    writer.table("pairs.csv", PAIR_COLUMNS, rows)
    srows = [
        [
            a.aircraft_id,
            a.type_name,
            a.equipage,
            fmt(a.planned_nm, 3),
            fmt(a.flown_nm, 3),
            fmt(a.deviation_pct, 3),
            fmt(a.reached),
            fmt(a.max_bank_deg, 2),
            fmt(a.max_load_factor, 4),
            fmt(a.max_abs_n_minus_1, 4),
            fmt(a.max_vs_fpm, 1),
            fmt(a.max_alt_dev_ft, 1),
            fmt(a.avoiding_s, 1),
            result.status,
        ]
        for a in result.aircraft
    ]
    writer.table("summary.csv", SUMMARY_COLUMNS, srows)
    run_rows = [
        ["scenario", result.name],
        ["status", result.status],
        ["model", result.model],
        ["resolver", result.resolver],
        ["seed", str(result.seed)],
        ["cycle_s", fmt(scenario.cycle_s, 3)],
        ["simulated_s", fmt(result.simulated_s, 1)],
        ["aircraft", str(len(ids))],
        ["los_pairs", str(result.los)],
        ["los_events", str(result.los_events)],
        ["nmac_pairs", str(result.nmac)],
        ["conflicts", str(result.conflicts)],
        ["conflict_pairs", str(result.conflict_pairs)],
        ["min_sep_nm", fmt(result.min_sep_nm, 4)],
        ["mean_deviation_pct", fmt(result.mean_deviation_pct, 3)],
        ["not_reached", str(result.not_reached)],
    ]
    writer.table("run.csv", ["key", "value"], run_rows)


__all__ = ["EVENT_COLUMNS", "Interrupted", "RunResult", "run"]
