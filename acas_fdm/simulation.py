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
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import FrameType

import numpy as np
from numpy.typing import NDArray

from acas_fdm.aircraft import load_type
from acas_fdm.dynamics.base import BatchDynamics, Dynamics, FleetState, InitialState, Setpoints
from acas_fdm.geo import LocalFrame
from acas_fdm.guidance import EnvelopeArrays, GuidanceParams, along_track_room, setpoints
from acas_fdm.io.reports import EVENT_COLUMNS, EXTRA_COLUMNS, ReportWriter, fmt, fmt_column
from acas_fdm.logic.attractive import attraction_direction
from acas_fdm.logic.field import PairParameters, Perceived, pair_parameters
from acas_fdm.logic.pairs import Layout
from acas_fdm.logic.params import AlongReaim, LogicParams, Resolver
from acas_fdm.logic.resolve import Plan, Traffic, commands
from acas_fdm.logic.sliding import MODE_NAMES
from acas_fdm.monitor import Event, ManoeuvreMonitor, SeparationMonitor
from acas_fdm.neighbours import layout_within
from acas_fdm.routes import Routes
from acas_fdm.scenario import Equipage, Model, Scenario
from acas_fdm.surveillance import (
    Surveillance,
    horizontal_sense,
    incompatible_senses,
    vertical_sense,
)
from acas_fdm.units import FPM, FT, KT, NM
from acas_fdm.wind import Wind, air_data_wind, air_velocity, ground_speed_for_airspeed

F64 = NDArray[np.float64]


class Interrupted(Exception):
    """The run was stopped by a signal (SIGTERM); reports are left marked incomplete.
    ``signum``: the signal (the command line exits with 128 + it, as a shell would)."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"signal {signum}")
        self.signum = signum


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
    # How much further from its starting altitude the aircraft went than its plan did
    # (max |z - z0| minus the plan's max |z_plan - z0|): the excursion avoidance added.
    max_alt_excess_ft: float
    max_xtrack_nm: float  # largest horizontal distance from the planned path
    avoiding_s: float
    bank_reversals: int  # turns reversed (beyond +5 deg of bank to beyond -5 deg, or back)
    vs_reversals: int  # vertical speed reversed (beyond +-500 ft/min, as the bank)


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
    # The same, counting only the pairs with at least one cooperative (equipped) aircraft:
    # a loss between two passive aircraft is the same with or without avoidance.
    los_equipped: int = 0
    nmac_equipped: int = 0
    conflicts: int  # protection-volume entries (the paper's "conflicts")
    conflict_pairs: int
    min_sep_nm: float  # min horizontal separation while vertically within v0
    min_h_2v0_nm: float = float("inf")  # min horizontal separation while within 2 v0
    # Symmetry under noise: cooperative pairs whose two aircraft chose incompatible
    # manoeuvres at some cycle (_Incompatibility: both turning the same way in the world,
    # towards where the other goes; or both climbing, both descending), in the horizontal
    # plane, the vertical, either; and the pair-cycles of either.
    incompatible_pairs: int = 0
    incompatible_h_pairs: int = 0
    incompatible_v_pairs: int = 0
    incompatible_cycles: int = 0
    weight: float = 1.0  # the scenario's (encounter sets)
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

    @property
    def max_alt_excess_ft(self) -> float:
        return max((a.max_alt_excess_ft for a in self.aircraft), default=0.0)

    @property
    def max_xtrack_nm(self) -> float:
        return max((a.max_xtrack_nm for a in self.aircraft), default=0.0)

    @property
    def max_bank_reversals(self) -> int:
        return max((a.bank_reversals for a in self.aircraft), default=0)

    @property
    def max_vs_reversals(self) -> int:
        return max((a.vs_reversals for a in self.aircraft), default=0)


def make_dynamics(model: Model, frame: LocalFrame, workers: int = 1) -> Dynamics:
    if model is Model.POINTMASS:
        from acas_fdm.dynamics.pointmass import PointMassDynamics

        return PointMassDynamics()
    from acas_fdm.dynamics.jsbsim_model import JSBSimDynamics

    return JSBSimDynamics(frame, workers=workers)


def set_wind(dyn: Dynamics, wind: Wind | None) -> None:
    """Fly the dynamics in ``wind`` (every model here has ``set_wind``; one without it can
    only fly in still air)."""
    setter = getattr(dyn, "set_wind", None)
    if setter is not None:
        setter(wind)
    elif wind is not None:
        raise ValueError(f"{type(dyn).__name__} cannot fly in wind (no set_wind)")


@contextmanager
def stop_on_signals() -> Iterator[None]:
    """Turn SIGTERM into an exception so the reports get finalised (SIGINT already is)."""

    def handler(signum: int, frame: FrameType | None) -> None:
        raise Interrupted(signum)

    try:
        old = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def batch_key(scenario: Scenario, model: Model | None = None) -> tuple[object, ...]:
    """Scenarios with the same key fly together in :func:`run_batch`: the same model,
    number of aircraft, cycle, wind and logic parameters but the detection range (routes of any
    length: shorter ones are padded, and padding changes no run's arithmetic).
    They may differ in the range, the duration, the aircraft (types, start states,
    routes, equipage, addresses), the seed, the reference point and the surveillance (a
    batch's :class:`~acas_fdm.surveillance.Surveillance` gives each run the numbers it gets
    alone, and a perfect picture in the logic gives the truth's commands bit for bit)."""
    return (
        (model or scenario.model).value,
        scenario.n,
        scenario.cycle_s,
        replace(scenario.logic, range_m=0.0),
        scenario.wind,
    )


def plan_over_ground(plan: Plan, state: FleetState, params: LogicParams) -> Plan:
    """The plan with its speeds turned into the ground speeds that fly the planned true
    airspeed along the attraction's course in the wind the aircraft measure (the route is
    flown over the ground, the logic works in the ground frame). No wind: ``plan``."""
    wind = air_data_wind(state)
    if wind is None:
        return plan
    direction = attraction_direction(
        state.pos_m,
        state.vel_mps,
        plan.target_m,
        plan.has_target,
        params,
        plan.leg_start_m,
    )
    gs = ground_speed_for_airspeed(direction, np.asarray(plan.speed_mps, dtype=float), wind)
    return replace(plan, speed_mps=gs)


# The pair layouts (logic/pairs.py): the logic's neighbour lists beat its all-pairs arrays
# from about 24 aircraft (benchmarks/bench_logic_scaling.py), with the same commands; the
# monitor's stay all pairs up to a few hundred aircraft, so that pairs.csv lists every pair.
SPARSE_LOGIC_MIN_N = 24
SPARSE_MONITOR_MIN_N = 400
# Ground speed no airliner exceeds (Mach 1 at sea level plus a jet stream): the bound on how
# far a pair closes in a cycle, for the sparse monitor's range check.
MAX_GROUND_SPEED_MPS = 420.0


def pair_layouts(
    n: int, params: LogicParams, range_m: F64, cycle_s: float, surveillance: bool = False
) -> tuple[bool, bool]:
    """Whether the logic and the separation monitor use sparse pair layouts: the logic from
    ``SPARSE_LOGIC_MIN_N`` aircraft (the force fields and ``none``; the baselines are dense
    only); the monitor from ``SPARSE_MONITOR_MIN_N``, and only if every run's range exceeds
    h0 by what a pair can close in a cycle, so that no loss of separation starts out of it.
    With ``surveillance`` on (an imperfect picture, acas_fdm/surveillance.py) both are dense
    at any n: the picture is (N, N) per run (surveillance is for N up to a few hundred)."""
    logic = (
        n >= SPARSE_LOGIC_MIN_N
        and params.resolver not in (Resolver.MVP, Resolver.VO)
        and not surveillance
    )
    reach = params.h0_m + 2.0 * MAX_GROUND_SPEED_MPS * cycle_s
    monitor = logic and n >= SPARSE_MONITOR_MIN_N and bool(np.all(range_m >= reach))
    return logic, monitor


def run(
    scenario: Scenario,
    *,
    out_dir: Path | None = None,
    model: Model | None = None,
    workers: int = 1,
    dynamics: Dynamics | None = None,
    progress: Callable[[float, float, int], None] | None = None,
) -> RunResult:
    """Fly a scenario; write reports to ``out_dir`` (none if None); return the result.
    A batch of one: :func:`run_batch`."""
    return run_batch(
        [scenario],
        out_dirs=[out_dir],
        model=model,
        workers=workers,
        dynamics=dynamics,
        progress=progress,
    )[0]


def run_batch(
    scenarios: Sequence[Scenario],
    *,
    out_dirs: Sequence[Path | None] | None = None,
    model: Model | None = None,
    workers: int = 1,
    dynamics: Dynamics | None = None,
    progress: Callable[[float, float, int], None] | None = None,
) -> list[RunResult]:
    """Fly scenarios of the same :func:`batch_key` together, as one state with a leading
    batch axis (B runs of n aircraft: per-aircraft arrays (B * n, ...) for the guidance
    and the dynamics, (B, n, ...) views for the logic and the monitor, pair arrays
    (B, n, n, ...)); return one result per scenario, in order. Each run's result (and
    reports, in its ``out_dirs`` entry) is the same as when flown alone: the runs share
    no arithmetic, and a run leaves the batch at its own end (its duration).
    ``progress(t_s, duration_s, los_pairs)`` is called every cycle: the time, the longest
    duration and the pairs of the runs still flying that lost separation so far."""
    t_wall = time.perf_counter()
    if not scenarios:
        return []
    n_runs = len(scenarios)
    outs = list(out_dirs) if out_dirs is not None else [None] * n_runs
    first = scenarios[0]
    model = model or first.model
    key = batch_key(first, model)
    for sc in scenarios[1:]:
        if batch_key(sc, model) != key:
            raise ValueError(f"{sc.name} cannot fly in a batch with {first.name}")
    if len(outs) != n_runs:
        raise ValueError("one out_dir per scenario")
    if n_runs > 1 and model is not Model.POINTMASS:
        raise ValueError("only point-mass runs fly in batches")
    params = first.logic
    n = first.n
    frames = [LocalFrame(sc.ref_lat_deg, sc.ref_lon_deg) for sc in scenarios]
    specs = tuple(s for sc in scenarios for s in sc.aircraft)  # B * n, run by run
    types = [load_type(s.type_name) for s in specs]
    envelopes = [t.envelope for t in types]
    # The residual-climb speed floor is the 6-DOF models' power curve (behind it a JSBSim
    # airliner near its ceiling cannot accelerate again); the point mass has none: it slows
    # and accelerates within its envelope at any altitude, so it flies without the floor
    # (measured with it: docs/experiments.md, round 28).
    env = EnvelopeArrays.of(
        envelopes, [t.performance for t in types] if model is Model.JSBSIM else None
    )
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
    routes = Routes(specs, params)
    range_m = np.array([sc.logic.range_m for sc in scenarios])
    # Each aircraft's own picture (acas_fdm/surveillance.py) when a scenario asks for one
    # and it is not the truth bit for bit (a perfect one flies as none: the same numbers).
    surv_configs = [sc.surveillance_configs() for sc in scenarios]
    picture: _Picture | None = None
    if any(c is not None for c in surv_configs):
        surv = Surveillance.batch(
            surv_configs, n, [sc.seed for sc in scenarios], cycle_s=first.cycle_s
        )
        picture = None if surv.perfect else _Picture(surv, first.cycle_s)
    sparse_logic, sparse_monitor = pair_layouts(
        n, params, range_m, first.cycle_s, surveillance=picture is not None
    )
    monitor = SeparationMonitor(params, n, n_runs, sparse=sparse_monitor)
    manoeuvres = ManoeuvreMonitor(n_runs * n)
    incompatible = _Incompatibility(n_runs)
    dt = first.cycle_s
    # The active runs (indices into ``scenarios``), their last cycle and range.
    active = np.arange(n_runs)
    last_cycle = np.array([round(sc.duration_s / dt) for sc in scenarios])
    duration_s = max(sc.duration_s for sc in scenarios)

    dyn = dynamics if dynamics is not None else make_dynamics(model, frames[0], workers)
    set_wind(dyn, first.wind)
    if n_runs > 1 and not isinstance(dyn, BatchDynamics):
        raise ValueError("batched runs need dynamics that can drop finished runs (keep)")
    writers: list[ReportWriter | None] = [None] * n_runs
    results: list[RunResult | None] = [None] * n_runs
    t = 0.0
    stats = _Stats(n_runs * n)
    extra_cols: list[str] = []

    def finish(which: NDArray[np.intp], status: str) -> None:
        """Results (and reports) of the active runs at positions ``which``."""
        for pos in which:
            b = int(active[pos])
            rows = slice(pos * n, (pos + 1) * n)
            try:
                results[b] = incompatible.record(
                    _result(
                        scenarios[b],
                        model,
                        status,
                        t,
                        t_wall,
                        monitor,
                        int(pos),
                        routes,
                        stats,
                        manoeuvres,
                        rows,
                        outs[b],
                    ),
                    b,
                )
                writer = writers[b]
                if writer is not None:
                    ids = [s.aircraft_id for s in scenarios[b].aircraft]
                    res = results[b]
                    assert res is not None
                    open_events = [e for e in res.events if not e.closed]
                    writer.event_rows([_event_row(e, ids) for e in open_events])
                    _write_tables(writer, res, monitor, int(pos), ids, scenarios[b])
            finally:
                w = writers[b]
                writers[b] = None
                if w is not None:
                    w.close()

    try:
        with stop_on_signals():
            state = dyn.reset(initial, envelopes)
            extra_cols = [c for c in EXTRA_COLUMNS if _extra_source(c) in state.extra]
            for b, out_dir in enumerate(outs):
                if out_dir is not None:
                    writers[b] = ReportWriter(
                        out_dir, extra_cols, scenarios[b].output, scenarios[b].cycle_s
                    )
            any_writer = any(w is not None for w in writers)
            prev_vel = state.vel_mps.copy()
            prev_pos = state.pos_m.copy()
            sp_prev: Setpoints | None = None
            guidance = GuidanceParams(
                vs_lead_s=params.att_vs_time_constant_s, speed_lead_s=params.att_time_constant_s
            )
            k = 0
            while True:
                t = k * dt
                n_act = len(active)
                shape = (n_act, n)
                acc = (state.vel_mps - prev_vel) / dt if k > 0 else np.zeros((n_act * n, 3))
                dx = state.pos_m[:, 0] - prev_pos[:, 0]
                dy = state.pos_m[:, 1] - prev_pos[:, 1]
                step_len = np.sqrt(dx * dx + dy * dy)
                stats.flown += np.where(
                    routes.done & ~np.isnan(routes.reached_time_s), 0.0, step_len
                )
                stats.flown += routes.update(t, state.pos_m)
                plan = plan_over_ground(routes.plan(), state, params)
                true_pos = state.pos_m.reshape(*shape, 3)
                true_vel = state.vel_mps.reshape(*shape, 3)
                if picture is None:  # every aircraft sees the truth
                    own_pos, own_vel, own_acc = true_pos, true_vel, acc.reshape(*shape, 3)
                    perceived = None
                else:
                    own_pos, own_vel, own_acc, perceived = picture.step(t, true_pos, true_vel)
                traffic = Traffic(
                    pos_m=own_pos,
                    vel_mps=own_vel,
                    acc_mps2=own_acc,
                    cooperative=cooperative.reshape(shape),
                    address=address.reshape(shape),
                    perceived=perceived,
                    intent_alt_m=(
                        routes.intent_altitude(state.pos_m).reshape(shape)
                        if params.use_intent or params.release_gap_on_plan
                        else None
                    ),
                    along_room_mps2=(
                        None
                        if params.reaim_along is AlongReaim.NONE
                        else along_track_room(
                            state, env, guidance, params.reaim_along is AlongReaim.AUTHORITY
                        ).reshape(*shape, 2)
                    ),
                )
                accel_b, avo = commands(
                    traffic,
                    _batch_plan(
                        replace(
                            plan, planned_alt_m=routes.alt_plan, start_alt_m=routes.start[:, 2]
                        ),
                        shape,
                    ),
                    params,
                    env.avoid_accel_max_mps2.reshape(shape),
                    range_m[active],
                    layout_within(traffic.pos_m, range_m[active]) if sparse_logic else None,
                )
                accel = accel_b.reshape(n_act * n, 3)
                sp = setpoints(accel, state, env, dt, previous=sp_prev, params=guidance)
                sp_prev = sp
                # The monitor and the symmetry count judge the true geometry.
                true_pairs = (
                    avo.pairs if perceived is None else pair_parameters(true_pos, true_vel, params)
                )
                closed = monitor.update(t, true_pos, true_pairs)
                incompatible.update(active, avo.pair_force, true_pairs, cooperative.reshape(shape))
                # Statistics.
                stats.max_bank = np.maximum(stats.max_bank, np.abs(state.bank_rad))
                lf = state.extra.get("load_factor")
                if lf is None:
                    lf = 1.0 / np.cos(state.bank_rad)
                stats.max_n = np.maximum(stats.max_n, lf)
                stats.max_dn = np.maximum(stats.max_dn, np.abs(lf - 1.0))
                stats.max_vs = np.maximum(stats.max_vs, np.abs(state.vel_mps[:, 2]))
                stats.max_alt_dev = np.maximum(
                    stats.max_alt_dev, np.abs(state.pos_m[:, 2] - routes.alt_plan)
                )
                z0 = routes.start[:, 2]
                stats.max_exc = np.maximum(stats.max_exc, np.abs(state.pos_m[:, 2] - z0))
                stats.max_plan_exc = np.maximum(stats.max_plan_exc, np.abs(routes.alt_plan - z0))
                stats.max_xtrack = np.maximum(stats.max_xtrack, routes.cross_track_m(state.pos_m))
                manoeuvres.update(state.bank_rad, state.vel_mps[:, 2])
                ending = last_cycle[active] == k
                f = avo.force.reshape(n_act * n, 3)
                avoiding = f[:, 0] * f[:, 0] + f[:, 1] * f[:, 1] + f[:, 2] * f[:, 2] > 0.0
                avoiding &= ~np.repeat(ending, n)  # not at a run's last sample
                stats.avoiding_s += np.where(avoiding, dt, 0.0)
                for pos in range(n_act if any_writer else 0):
                    b = int(active[pos])
                    writer = writers[b]
                    if writer is not None:
                        rows = slice(pos * n, (pos + 1) * n)
                        ids = [s.aircraft_id for s in scenarios[b].aircraft]
                        if writer.records(k):
                            writer.trajectory_rows(
                                _trajectory_rows(
                                    t,
                                    ids,
                                    _state_rows(state, rows),
                                    frames[b],
                                    accel[rows],
                                    avo.force[pos],
                                    avo.potential.u[pos],
                                    avo.mode[pos],
                                    _setpoint_rows(sp, rows),
                                    routes.idx[rows] + routes.done[rows],
                                    extra_cols,
                                )
                            )
                        writer.event_rows([_event_row(e, ids) for e in closed[pos]])
                if progress is not None:
                    los_pairs = sum(monitor.pairs_in_state("los", p) for p in range(n_act))
                    progress(t, duration_s, los_pairs)
                if ending.any():
                    finish(np.flatnonzero(ending), "complete")
                    keep = np.flatnonzero(~ending)
                    if len(keep) == 0:
                        break
                    active = active[keep]
                    rows_kept = (keep[:, None] * n + np.arange(n)).ravel()
                    assert isinstance(dyn, BatchDynamics)
                    state = dyn.keep(rows_kept)
                    sp_prev = _setpoint_rows(sp, rows_kept)
                    routes.keep(rows_kept)
                    monitor.select(keep)
                    stats.keep(rows_kept)
                    manoeuvres.keep(rows_kept)
                    if picture is not None:
                        picture.keep(keep)
                    env = env.rows(rows_kept)
                    cooperative = cooperative[rows_kept]
                    address = address[rows_kept]
                prev_vel = state.vel_mps.copy()
                prev_pos = state.pos_m.copy()
                routes.advance_plan_altitude(dt)
                state = dyn.step(sp_prev, dt)
                k += 1
    finally:
        try:
            if len(active) and any(results[b] is None for b in active):
                finish(np.flatnonzero([results[b] is None for b in active]), "incomplete")
        finally:
            for w in writers:
                if w is not None:
                    w.close()
            if dynamics is None:
                dyn.close()
    out: list[RunResult] = []
    for r in results:
        assert r is not None
        out.append(r)
    return out


@dataclass(slots=True)
class _Stats:
    """Per-aircraft statistics of a batch (B * n rows)."""

    flown: F64
    max_bank: F64
    max_n: F64
    max_dn: F64
    max_vs: F64
    max_alt_dev: F64
    max_exc: F64  # max |z - z0|
    max_plan_exc: F64  # max |z_plan - z0|
    max_xtrack: F64
    avoiding_s: F64

    def __init__(self, rows: int) -> None:
        self.flown = np.zeros(rows)
        self.max_bank = np.zeros(rows)
        self.max_n = np.ones(rows)
        self.max_dn = np.zeros(rows)
        self.max_vs = np.zeros(rows)
        self.max_alt_dev = np.zeros(rows)
        self.max_exc = np.zeros(rows)
        self.max_plan_exc = np.zeros(rows)
        self.max_xtrack = np.zeros(rows)
        self.avoiding_s = np.zeros(rows)

    def keep(self, rows: NDArray[np.intp]) -> None:
        for name in self.__slots__:
            setattr(self, name, getattr(self, name)[rows])


class _Picture:
    """The picture phase with surveillance on: each receiver's picture of a batch
    (:class:`Surveillance`) as the logic takes it. Accelerations are estimated as the
    truth's are (difference of velocities over the cycle), from what each aircraft has:
    its own navigation velocity for itself, each track's velocity for an intruder (0 at
    the first cycle and on a track new this cycle, i.e. none the cycle before)."""

    def __init__(self, surveillance: Surveillance, dt: float) -> None:
        self.surveillance = surveillance
        self.dt = dt
        self.own_vel: F64 | None = None  # (B, N, 3) of the last cycle
        self.vel: F64 | None = None  # (B, N, N, 3) of the last cycle, NaN where no track

    def step(self, t: float, pos_m: F64, vel_mps: F64) -> tuple[F64, F64, F64, Perceived]:
        """Own position, velocity, acceleration (B, N, 3) and the intruders' tracks, from
        the true state (B, N, 3)."""
        pic = self.surveillance.step(t, pos_m, vel_mps)
        if self.own_vel is None or self.vel is None:
            own_acc = np.zeros(pic.own_vel_mps.shape)
            acc = np.zeros(pic.vel_mps.shape)
        else:
            own_acc = (pic.own_vel_mps - self.own_vel) / self.dt
            with np.errstate(invalid="ignore"):
                acc = (pic.vel_mps - self.vel) / self.dt
            acc = np.where(np.isfinite(acc), acc, 0.0)  # no track now or the cycle before
        self.own_vel, self.vel = pic.own_vel_mps, pic.vel_mps
        perceived = Perceived(pos_m=pic.pos_m, vel_mps=pic.vel_mps, acc_mps2=acc, valid=pic.valid)
        return pic.own_pos_m, pic.own_vel_mps, own_acc, perceived

    def keep(self, runs: NDArray[np.intp]) -> None:
        """Keep the runs ``runs`` (positions in the current batch), in that order."""
        self.surveillance.keep(runs)
        if self.own_vel is not None and self.vel is not None:
            self.own_vel, self.vel = self.own_vel[runs], self.vel[runs]


class _Incompatibility:
    """Symmetry under noise, per run of a batch: the cooperative pairs whose two aircraft
    chose incompatible manoeuvres (:func:`acas_fdm.surveillance.incompatible_senses`) from
    each aircraft's pair forces, the lateral sense taken about the TRUE line of sight (the
    geometry they actually fly, not each one's noisy picture of it). Counted per run: the
    distinct pairs ever incompatible (horizontal, vertical, either) and the pair-cycles
    (either). Without surveillance the pictures are the truth and the symmetrical forces
    are opposite by construction: every count is 0 unless the logic breaks its symmetry."""

    def __init__(self, runs: int) -> None:
        self.h: list[set[tuple[int, int]]] = [set() for _ in range(runs)]
        self.v: list[set[tuple[int, int]]] = [set() for _ in range(runs)]
        self.cycles = np.zeros(runs, dtype=np.int64)

    def update(
        self,
        active: NDArray[np.intp],
        pair_force: F64,
        true_pairs: PairParameters,
        cooperative: NDArray[np.bool_],
    ) -> None:
        """One cycle: ``pair_force`` (B, N, K, 3) of the runs ``active``, in the slots of
        ``true_pairs.layout``; ``cooperative`` (B, N)."""
        if not pair_force.any():
            return
        lay = true_pairs.layout
        sh = horizontal_sense(pair_force, true_pairs.r)
        sv = vertical_sense(pair_force)
        if lay.dense:
            inc = incompatible_senses(sh, sv, cooperative)
            h, v = inc.horizontal, inc.vertical
            jj: NDArray[np.intp] = np.broadcast_to(np.arange(lay.n), h.shape)
        else:
            h, v, jj = _incompatible_sparse(sh, sv, cooperative, lay)
        upper = jj > np.arange(lay.n)[:, None]  # each pair once, i < j
        h, v = h & upper, v & upper
        self.cycles[active] += np.sum(h | v, axis=(-2, -1))
        for flags, store in ((h, self.h), (v, self.v)):
            for pos, i, k in zip(*np.nonzero(flags), strict=True):
                store[int(active[pos])].add((int(i), int(jj[pos, i, k])))

    def record(self, result: RunResult, run: int) -> RunResult:
        """``result`` (of the run ``run`` of the batch) with its counts."""
        result.incompatible_pairs = len(self.h[run] | self.v[run])
        result.incompatible_h_pairs = len(self.h[run])
        result.incompatible_v_pairs = len(self.v[run])
        result.incompatible_cycles = int(self.cycles[run])
        return result


def _incompatible_sparse(
    sh: F64, sv: F64, cooperative: NDArray[np.bool_], lay: Layout
) -> tuple[NDArray[np.bool_], NDArray[np.bool_], NDArray[np.intp]]:
    """:func:`incompatible_senses` in a sparse layout's slots (B, N, K): the flags and each
    slot's intruder (index within its run)."""
    both = cooperative[..., :, None] & lay.oth(cooperative) & lay.offdiag
    h = (sh * lay.transpose(sh) < 0.0) & both
    v = (sv * lay.transpose(sv) > 0.0) & both
    assert lay.index is not None
    return h, v, np.asarray(lay.index % lay.n, dtype=np.intp)


def _batch_plan(plan: Plan, shape: tuple[int, int]) -> Plan:
    """The (B * n, ...) plan as (B, n, ...) views."""
    return Plan(
        target_m=plan.target_m.reshape(*shape, 3),
        has_target=plan.has_target.reshape(shape),
        speed_mps=plan.speed_mps.reshape(shape),
        planned_vs_mps=plan.planned_vs_mps.reshape(shape),
        leg_start_m=None if plan.leg_start_m is None else plan.leg_start_m.reshape(*shape, 2),
        planned_alt_m=None if plan.planned_alt_m is None else plan.planned_alt_m.reshape(shape),
        start_alt_m=None if plan.start_alt_m is None else plan.start_alt_m.reshape(shape),
    )


def _state_rows(state: FleetState, rows: slice | NDArray[np.intp]) -> FleetState:
    return FleetState(
        pos_m=state.pos_m[rows],
        vel_mps=state.vel_mps[rows],
        bank_rad=state.bank_rad[rows],
        extra={k: v[rows] for k, v in state.extra.items()},
    )


def _setpoint_rows(sp: Setpoints, rows: slice | NDArray[np.intp]) -> Setpoints:
    return Setpoints(bank_rad=sp.bank_rad[rows], vs_mps=sp.vs_mps[rows], tas_mps=sp.tas_mps[rows])


def _result(
    scenario: Scenario,
    model: Model,
    status: str,
    t: float,
    t_wall: float,
    monitor: SeparationMonitor,
    pos: int,
    routes: Routes,
    stats: _Stats,
    manoeuvres: ManoeuvreMonitor,
    rows: slice,
    out_dir: Path | None,
) -> RunResult:
    """The result of the run in row ``pos`` of the monitor (aircraft ``rows``), at its end
    ``t``; its events still open are closed (``closed=False``)."""
    monitor.close_all(t, pos)
    counts = monitor.counts(pos)
    equipped = np.array([a.equipage is Equipage.COOPERATIVE for a in scenario.aircraft])
    result = RunResult(
        name=scenario.name,
        status=status,
        model=model.value,
        resolver=scenario.logic.resolver.value,
        seed=scenario.seed,
        simulated_s=t,
        wall_s=time.perf_counter() - t_wall,
        los=monitor.pairs_in_state("los", pos),
        los_events=counts["los"],
        nmac=monitor.pairs_in_state("nmac", pos),
        los_equipped=monitor.pairs_in_state("los", pos, equipped),
        nmac_equipped=monitor.pairs_in_state("nmac", pos, equipped),
        conflicts=counts["protection"],
        conflict_pairs=monitor.pairs_in_state("protection", pos),
        min_sep_nm=float(np.min(monitor.min_h_m[pos], initial=np.inf)) / NM,
        min_h_2v0_nm=float(np.min(monitor.min_h_2v0_m[pos], initial=np.inf)) / NM,
        weight=scenario.weight,
        events=list(monitor.events[pos]),
        out_dir=out_dir,
    )
    planned_m = routes.planned_length_m[rows]
    reached = routes.reached[rows]
    flown = stats.flown[rows]
    max_bank = stats.max_bank[rows]
    max_n = stats.max_n[rows]
    max_dn = stats.max_dn[rows]
    max_vs = stats.max_vs[rows]
    max_alt_dev = stats.max_alt_dev[rows]
    alt_excess = stats.max_exc[rows] - stats.max_plan_exc[rows]
    max_xtrack = stats.max_xtrack[rows]
    avoiding_s = stats.avoiding_s[rows]
    bank_reversals = manoeuvres.bank.count[rows]
    vs_reversals = manoeuvres.vs.count[rows]
    for i, s in enumerate(scenario.aircraft):
        planned = float(planned_m[i])
        result.aircraft.append(
            AircraftSummary(
                aircraft_id=s.aircraft_id,
                type_name=s.type_name,
                equipage=s.equipage.value,
                planned_nm=planned / NM,
                flown_nm=float(flown[i]) / NM,
                deviation_pct=100.0 * (flown[i] - planned) / planned if planned > 0 else 0.0,
                reached=bool(reached[i]),
                max_bank_deg=float(np.rad2deg(max_bank[i])),
                max_load_factor=float(max_n[i]),
                max_abs_n_minus_1=float(max_dn[i]),
                max_vs_fpm=float(max_vs[i] / FPM),
                max_alt_dev_ft=float(max_alt_dev[i] / FT),
                max_alt_excess_ft=float(alt_excess[i] / FT),
                max_xtrack_nm=float(max_xtrack[i] / NM),
                avoiding_s=float(avoiding_s[i]),
                bank_reversals=int(bank_reversals[i]),
                vs_reversals=int(vs_reversals[i]),
            )
        )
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
    force: F64,
    u: F64,
    pair_mode: NDArray[np.int64],
    sp: Setpoints,
    waypoint: NDArray[np.int64],
    extra_cols: list[str],
) -> list[list[str]]:
    """One run's rows: its state, commands (``accel``, the avoidance ``force`` (n, 3)),
    pair potentials ``u`` and modes (n, n), setpoints and waypoint numbers."""
    pos, vel = state.pos_m, state.vel_mps
    if "lat_rad" in state.extra and "lon_rad" in state.extra:
        lat, lon = state.extra["lat_rad"], state.extra["lon_rad"]
    else:
        lat, lon, _ = frame.to_geodetic(pos)
    air = air_velocity(state)  # heading: of the velocity relative to the air
    heading = np.rad2deg(np.mod(np.arctan2(air[:, 0], air[:, 1]), 2 * np.pi))
    gs = np.linalg.norm(vel[:, :2], axis=-1)
    threat = u.max(axis=1) if len(u) > 1 else np.zeros(len(ids))
    strongest = np.argmax(u, axis=1) if len(u) > 1 else np.zeros(len(ids), dtype=int)
    mode = pair_mode[np.arange(len(ids)), strongest]
    extras = {
        "pitch_deg": lambda: np.rad2deg(state.extra["pitch_rad"]),
        "load_factor": lambda: state.extra["load_factor"],
        "cas_kt": lambda: state.extra["cas_mps"] / KT,
        "mach": lambda: state.extra["mach"],
        "throttle": lambda: state.extra["throttle"],
        "sideslip_deg": lambda: np.rad2deg(state.extra["sideslip_rad"]),
    }
    extra_vals = {c: extras[c]() for c in extra_cols}
    n = len(ids)
    columns = [
        [fmt(t, 1)] * n,
        ids,
        fmt_column(pos[:, 0] / NM, 6),
        fmt_column(pos[:, 1] / NM, 6),
        fmt_column(pos[:, 2] / FT, 2),
        fmt_column(np.rad2deg(lat), 7),
        fmt_column(np.rad2deg(lon), 7),
        fmt_column(heading, 3),
        fmt_column(gs / KT, 3),
        fmt_column(vel[:, 2] / FPM, 1),
        fmt_column(np.rad2deg(state.bank_rad), 3),
        *(fmt_column(accel[:, c], 4) for c in range(3)),
        *(fmt_column(force[:, c], 4) for c in range(3)),
        fmt_column(np.rad2deg(sp.bank_rad), 3),
        fmt_column(sp.vs_mps / FPM, 1),
        fmt_column(sp.tas_mps / KT, 3),
        fmt_column(threat, 4),
        [MODE_NAMES[int(m)] if th > 0 else "none" for m, th in zip(mode, threat, strict=True)],
        [str(int(w)) for w in waypoint],
        *(fmt_column(extra_vals[c], 4) for c in extra_cols),
    ]
    return [list(row) for row in zip(*columns, strict=True)]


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
    "max_alt_excess_ft",
    "max_xtrack_nm",
    "avoiding_s",
    "bank_reversals",
    "vs_reversals",
    "status",
]


def _write_tables(
    writer: ReportWriter,
    result: RunResult,
    monitor: SeparationMonitor,
    run: int,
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
                fmt(monitor.min_h_m[run, k] / NM, 4),
                fmt(monitor.min_h_time_s[run, k], 1),
                fmt(monitor.min_v_m[run, k] / FT, 1),
                fmt(monitor.min_v_time_s[run, k], 1),
                fmt(monitor.min_dist_m[run, k] / NM, 4),
                fmt(monitor.min_dist_time_s[run, k], 1),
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
            fmt(a.max_alt_excess_ft, 1),
            fmt(a.max_xtrack_nm, 3),
            fmt(a.avoiding_s, 1),
            str(a.bank_reversals),
            str(a.vs_reversals),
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
        ["los_pairs_equipped", str(result.los_equipped)],
        ["nmac_pairs_equipped", str(result.nmac_equipped)],
        ["conflicts", str(result.conflicts)],
        ["conflict_pairs", str(result.conflict_pairs)],
        ["min_sep_nm", fmt(result.min_sep_nm, 4)],
        ["min_h_2v0_nm", fmt(result.min_h_2v0_nm, 4)],
        ["weight", repr(result.weight)],
        ["mean_deviation_pct", fmt(result.mean_deviation_pct, 3)],
        ["not_reached", str(result.not_reached)],
        ["incompatible_pairs", str(result.incompatible_pairs)],
        ["incompatible_h_pairs", str(result.incompatible_h_pairs)],
        ["incompatible_v_pairs", str(result.incompatible_v_pairs)],
        ["incompatible_cycles", str(result.incompatible_cycles)],
    ]
    writer.table("run.csv", ["key", "value"], run_rows)


__all__ = [
    "EVENT_COLUMNS",
    "Interrupted",
    "RunResult",
    "batch_key",
    "run",
    "run_batch",
    "stop_on_signals",
]
