"""JSBSim 6-DOF dynamics: trim, level flight, step responses, margins, sockets, workers."""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pytest

jsbsim = pytest.importorskip("jsbsim")

from acas_fdm.aircraft import available_types, load_type  # noqa: E402
from acas_fdm.dynamics import jsbsim_model as jm  # noqa: E402
from acas_fdm.dynamics.base import DynamicsError, FleetState, InitialState, Setpoints  # noqa: E402
from acas_fdm.geo import LocalFrame  # noqa: E402
from acas_fdm.units import DEG, FPM, FT, G0, KT, NM  # noqa: E402

pytestmark = pytest.mark.jsbsim

FRAME = LocalFrame(45.0, 5.0)
TYPES = available_types()
STEP_POINTS = ((26000.0, 0.72), (34000.0, 0.78))


def start(
    i: int, type_name: str, alt_ft: float, mach: float, heading_deg: float = 30.0
) -> InitialState:
    return InitialState(
        aircraft_id=f"{type_name}-{i}",
        type_name=type_name,
        pos_m=(20.0 * NM * i, -5.0 * NM * i, alt_ft * FT),
        heading_rad=heading_deg * DEG,
        tas_mps=jm.tas_for_mach(mach, alt_ft * FT),
    )


def fly(
    dyn: jm.JSBSimDynamics,
    initial: list[InitialState],
    bank_deg: list[float],
    vs_fpm: list[float],
    seconds: float,
    cycle_s: float,
) -> tuple[FleetState, list[FleetState]]:
    envs = [load_type(s.type_name).envelope for s in initial]
    first = dyn.reset(initial, envs)
    sp = Setpoints(
        bank_rad=np.array(bank_deg) * DEG,
        vs_mps=np.array(vs_fpm) * FPM,
        tas_mps=np.array([s.tas_mps for s in initial]),
    )
    states = [dyn.step(sp, cycle_s) for _ in range(round(seconds / cycle_s))]
    return first, states


def test_every_shipped_type_is_tested() -> None:
    assert set(TYPES) >= {"737", "A320", "787-8", "B747"}


def test_trim_matches_the_start_state() -> None:
    initial = [start(i, t, 30000.0, 0.76) for i, t in enumerate(TYPES)]
    with jm.JSBSimDynamics(FRAME) as dyn:
        st = dyn.reset(initial, [load_type(t).envelope for t in TYPES])
    for i, s in enumerate(initial):
        np.testing.assert_allclose(st.pos_m[i], s.pos_m, atol=0.05, err_msg=s.type_name)
        speed = np.hypot(st.vel_mps[i, 0], st.vel_mps[i, 1])
        assert abs(st.extra["tas_mps"][i] - s.tas_mps) < 0.5 * KT, s.type_name
        assert abs(speed - s.tas_mps) < 1.0, s.type_name  # no wind: ground speed = TAS
        heading = np.arctan2(st.vel_mps[i, 0], st.vel_mps[i, 1])
        assert abs(heading - s.heading_rad) < 0.5 * DEG, s.type_name
        assert abs(st.extra["mach"][i] - 0.76) < 0.005, s.type_name
        assert 0.05 < st.extra["throttle"][i] < 0.99, s.type_name
        assert abs(st.vel_mps[i, 2]) < 0.1 and abs(st.bank_rad[i]) < 0.5 * DEG, s.type_name
        for key in ("lat_rad", "lon_rad", "pitch_rad", "load_factor", "cas_mps", "mach"):
            assert np.isfinite(st.extra[key][i])
        for key in ("throttle", "sideslip_rad"):
            assert np.isfinite(st.extra[key][i])


def test_level_flight_ten_minutes() -> None:
    """Every shipped type, FL300 M0.76, holds altitude within 100 ft and speed within 5 kt."""
    initial = [start(i, t, 30000.0, 0.76) for i, t in enumerate(TYPES)]
    with jm.JSBSimDynamics(FRAME) as dyn:
        _, states = fly(dyn, initial, [0.0] * len(TYPES), [0.0] * len(TYPES), 600.0, 10.0)
    alt_ft = np.array([s.pos_m[:, 2] for s in states]) / FT
    tas_kt = np.array([s.extra["tas_mps"] for s in states]) / KT
    for i, s in enumerate(initial):
        dalt = np.abs(alt_ft[:, i] - 30000.0).max()
        dtas = np.abs(tas_kt[:, i] - s.tas_mps / KT).max()
        assert dalt < 100.0, f"{s.type_name}: altitude off by {dalt:.0f} ft"
        assert dtas < 5.0, f"{s.type_name}: airspeed off by {dtas:.1f} kt"


@pytest.fixture(scope="module")
def step_flights() -> dict[tuple[str, float, float, str], list[FleetState]]:
    """For every type and point: a 25 deg bank step and a 1500 ft/min climb step, 20 s."""
    keys: list[tuple[str, float, float, str]] = []
    initial: list[InitialState] = []
    bank: list[float] = []
    vs: list[float] = []
    for t in TYPES:
        for alt_ft, mach in STEP_POINTS:
            for kind in ("bank", "climb"):
                keys.append((t, alt_ft, mach, kind))
                initial.append(start(len(initial), t, alt_ft, mach))
                bank.append(25.0 if kind == "bank" else 0.0)
                vs.append(1500.0 if kind == "climb" else 0.0)
    with jm.JSBSimDynamics(FRAME) as dyn:
        first, states = fly(dyn, initial, bank, vs, 20.0, 0.25)
    seq = [first, *states]
    return {
        k: [
            FleetState(
                pos_m=s.pos_m[i : i + 1],
                vel_mps=s.vel_mps[i : i + 1],
                bank_rad=s.bank_rad[i : i + 1],
                extra={n: v[i : i + 1] for n, v in s.extra.items()},
            )
            for s in seq
        ]
        for i, k in enumerate(keys)
    }


def _series(states: list[FleetState]) -> dict[str, np.ndarray]:
    return {
        "t_s": np.arange(len(states)) * 0.25,
        "bank_deg": np.array([s.bank_rad[0] for s in states]) / DEG,
        "vs_fpm": np.array([s.vel_mps[0, 2] for s in states]) / FPM,
        "n": np.array([s.extra["load_factor"][0] for s in states]),
        "cas_mps": np.array([s.extra["cas_mps"][0] for s in states]),
        "mach": np.array([s.extra["mach"][0] for s in states]),
    }


def _inside_envelope(type_name: str, x: dict[str, np.ndarray]) -> None:
    env = load_type(type_name).envelope
    assert np.abs(x["bank_deg"]).max() <= env.bank_limit_rad / DEG + 0.5, type_name
    assert x["n"].max() <= env.max_load_factor and x["n"].min() >= 2.0 - env.max_load_factor
    assert x["vs_fpm"].max() <= env.vs_max_mps / FPM and x["vs_fpm"].min() >= env.vs_min_mps / FPM
    assert env.cas_min_mps <= x["cas_mps"].min() and x["cas_mps"].max() <= env.cas_max_mps
    assert x["mach"].max() <= env.mach_max
    # Vertical acceleration over 1 s windows: the reference ramps at 0.8 of the limit; the
    # loop's overshoot may add up to a quarter of the limit on top.
    acc = np.abs(np.diff(x["vs_fpm"][::4])) * FPM / 1.0
    assert acc.max() <= 1.25 * env.vert_accel_max_mps2, (type_name, acc.max() / G0)


@pytest.mark.parametrize("type_name", TYPES)
@pytest.mark.parametrize(("alt_ft", "mach"), STEP_POINTS)
def test_bank_step_reaches_25_deg_within_10_s(
    step_flights: dict[tuple[str, float, float, str], list[FleetState]],
    type_name: str,
    alt_ft: float,
    mach: float,
) -> None:
    x = _series(step_flights[(type_name, alt_ft, mach, "bank")])
    reached = x["t_s"][x["bank_deg"] >= 24.5]
    assert reached.size and reached[0] <= 10.0, f"{type_name}: 25 deg bank not reached in 10 s"
    assert abs(x["bank_deg"][-1] - 25.0) < 0.5
    _inside_envelope(type_name, x)


@pytest.mark.parametrize("type_name", TYPES)
@pytest.mark.parametrize(("alt_ft", "mach"), STEP_POINTS)
def test_climb_step_reaches_1500_fpm_within_10_s(
    step_flights: dict[tuple[str, float, float, str], list[FleetState]],
    type_name: str,
    alt_ft: float,
    mach: float,
) -> None:
    x = _series(step_flights[(type_name, alt_ft, mach, "climb")])
    reached = x["t_s"][x["vs_fpm"] >= 1470.0]
    assert reached.size and reached[0] <= 10.0, f"{type_name}: 1500 ft/min not reached in 10 s"
    _inside_envelope(type_name, x)


@pytest.mark.parametrize("type_name", TYPES)
@pytest.mark.parametrize(("alt_ft", "mach"), STEP_POINTS)
def test_phase_margin_at_least_30_deg(type_name: str, alt_ft: float, mach: float) -> None:
    from acas_fdm.margins import closed_loop_stable, linearise, loop_margins

    plant = linearise(type_name, alt_ft, mach)
    # The plant is the bare aircraft: the controls act (no autopilot inside overwriting them).
    ix = {n: i for i, n in enumerate(plant.x_names)}
    assert plant.b[ix["Q"], plant.u_names.index("DeCmd")] < -0.05
    assert plant.b[ix["P"], plant.u_names.index("DaCmd")] > 0.05
    assert plant.b[ix["Vt"], plant.u_names.index("ThtlCmd")] > 1.0
    gains = jm.autopilot_gains(type_name)
    assert closed_loop_stable(plant, gains), type_name
    omega = np.logspace(-3.0, 2.5, 1500)
    for m in loop_margins(plant, gains, omega):
        assert m.phase_margin_deg >= 30.0, f"{type_name} {m.loop}: PM {m.phase_margin_deg:.1f}"
        assert m.gain_margin_db >= 6.0, f"{type_name} {m.loop}: GM {m.gain_margin_db:.1f} dB"


def _socket_inodes(pid: str = "self") -> set[str]:
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        m = re.fullmatch(r"socket:\[(\d+)\]", target)
        if m:
            inodes.add(m.group(1))
    return inodes


def _listening(inodes: set[str]) -> list[str]:
    """Lines of /proc/net/{tcp,tcp6,udp,udp6} for our sockets that listen or are bound."""
    found = []
    for name in ("tcp", "tcp6", "udp", "udp6"):
        path = Path("/proc/net") / name
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            f = line.split()
            if f[9] in inodes and (name.startswith("udp") or f[3] == "0A"):
                found.append(f"{name}: {line.strip()}")
    return found


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs /proc/net")
def test_no_listening_socket() -> None:
    """Two stock 737s (whose XML asks for a telnet server on 5137 and UDP 5139)."""
    initial = [start(0, "737", 30000.0, 0.76), start(1, "737", 31000.0, 0.76)]
    with jm.JSBSimDynamics(FRAME) as dyn:
        fly(dyn, initial, [10.0, 0.0], [0.0, 500.0], 5.0, 1.0)
        assert _listening(_socket_inodes()) == []


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs /proc/net")
def test_no_listening_socket_in_workers() -> None:
    initial = [start(i, "737", 30000.0 + 1000.0 * i, 0.76) for i in range(4)]
    with jm.JSBSimDynamics(FRAME, workers=2) as dyn:
        fly(dyn, initial, [10.0, 0.0, -5.0, 0.0], [0.0, 500.0, 0.0, -500.0], 5.0, 1.0)
        pids = [str(pid) for pid in dyn.worker_pids]
        assert len(pids) == 2
        inodes = _socket_inodes().union(*(_socket_inodes(pid) for pid in pids))
        assert _listening(inodes) == []


def test_workers_give_identical_states() -> None:
    types = [TYPES[i % len(TYPES)] for i in range(5)]
    initial = [start(i, t, 28000.0 + 1000.0 * i, 0.74) for i, t in enumerate(types)]
    envs = [load_type(t).envelope for t in types]
    runs = []
    for workers in (1, 2):
        with jm.JSBSimDynamics(FRAME, workers=workers) as dyn:
            seq = [dyn.reset(initial, envs)]
            for k in range(4):
                sp = Setpoints(
                    bank_rad=np.array([(-1) ** (i + k) * 15.0 * DEG for i in range(5)]),
                    vs_mps=np.array([(k - 1.5) * 600.0 * FPM] * 5),
                    tas_mps=np.array([s.tas_mps + 5.0 * k for s in initial]),
                )
                seq.append(dyn.step(sp, 5.0))
        runs.append(seq)
    for a, b in zip(runs[0], runs[1], strict=True):
        _assert_same(a, b)


def test_start_in_a_climb_and_straight_track() -> None:
    """A start with a vertical speed is trimmed on that flight path and keeps it; with wings
    level the track in the simulation frame keeps the start heading."""
    s = InitialState(
        aircraft_id="climber",
        type_name="A320",
        pos_m=(-60.0 * NM, 40.0 * NM, 28000.0 * FT),
        heading_rad=120.0 * DEG,
        tas_mps=jm.tas_for_mach(0.74, 28000.0 * FT),
        vs_mps=1200.0 * FPM,
    )
    with jm.JSBSimDynamics(FRAME) as dyn:
        first, states = fly(dyn, [s], [0.0], [1200.0], 60.0, 10.0)
    for st in (first, *states):
        assert abs(st.vel_mps[0, 2] / FPM - 1200.0) < 60.0
        track = np.arctan2(st.vel_mps[0, 0], st.vel_mps[0, 1])
        assert abs(track - s.heading_rad) < 0.3 * DEG


def test_untrimmable_condition_is_a_clear_error() -> None:
    initial = [start(0, "A320", 41000.0, 0.60)]
    with (
        jm.JSBSimDynamics(FRAME) as dyn,
        pytest.raises(DynamicsError, match=r"^A320 cannot trim at FL410 M0\.60"),
    ):
        dyn.reset(initial, [load_type("A320").envelope])


def test_untrimmable_condition_is_a_clear_error_in_a_worker() -> None:
    initial = [start(0, "737", 30000.0, 0.76), start(1, "A320", 41000.0, 0.60)]
    envs = [load_type(s.type_name).envelope for s in initial]
    with (
        jm.JSBSimDynamics(FRAME, workers=2) as dyn,
        pytest.raises(DynamicsError, match=r"^A320 cannot trim at FL410 M0\.60"),
    ):
        dyn.reset(initial, envs)


def test_a_missing_property_fails_loudly(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(jm, "WRITTEN", (*jm.WRITTEN, "acas/no-such-setpoint"))
    with (
        jm.JSBSimDynamics(FRAME) as dyn,
        pytest.raises(DynamicsError, match="acas/no-such-setpoint"),
    ):
        dyn.reset([start(0, "737", 30000.0, 0.76)], [load_type("737").envelope])


def test_nothing_printed_and_folder_removed(capfd: pytest.CaptureFixture[str]) -> None:
    dyn = jm.JSBSimDynamics(FRAME)
    fly(dyn, [start(0, "B747", 30000.0, 0.76)], [5.0], [0.0], 2.0, 1.0)
    assert dyn._local is not None
    folder = dyn._local.folder.root
    assert folder.is_dir() and not str(folder).startswith(str(jm.jsbsim_root()))
    dyn.close()
    assert not folder.exists()
    out, _ = capfd.readouterr()
    assert out == ""


def test_cycle_must_be_whole_model_steps() -> None:
    with jm.JSBSimDynamics(FRAME) as dyn:
        fly(dyn, [start(0, "737", 30000.0, 0.76)], [0.0], [0.0], 1.0, 1.0)
        sp = Setpoints(bank_rad=np.zeros(1), vs_mps=np.zeros(1), tas_mps=np.full(1, 230.0))
        with pytest.raises(DynamicsError, match="whole number"):
            dyn.step(sp, 1.0 / 7.0)


@pytest.mark.parametrize("workers", [1, 2])
def test_empty_fleet_and_step_before_reset(workers: int) -> None:
    with jm.JSBSimDynamics(FRAME, workers=workers) as dyn:
        sp = Setpoints(bank_rad=np.zeros(0), vs_mps=np.zeros(0), tas_mps=np.zeros(0))
        with pytest.raises(DynamicsError, match="before"):
            dyn.step(sp, 1.0)
        assert dyn.reset([], []).n == 0
        assert dyn.step(sp, 1.0).pos_m.shape == (0, 3)


def _weave(initial: list[InitialState], workers: int) -> list[FleetState]:
    envs = [load_type(s.type_name).envelope for s in initial]
    n = len(initial)
    with jm.JSBSimDynamics(FRAME, workers=workers) as dyn:
        seq = [dyn.reset(initial, envs)]
        for k in range(3):
            sp = Setpoints(
                bank_rad=np.array([(-1) ** (i + k) * 15.0 * DEG for i in range(n)]),
                vs_mps=np.array([(k - 1.0) * 600.0 * FPM] * n),
                tas_mps=np.array([s.tas_mps + 5.0 * k for s in initial]),
            )
            seq.append(dyn.step(sp, 5.0))
    return seq


def _assert_same(a: FleetState, b: FleetState) -> None:
    assert np.array_equal(a.pos_m, b.pos_m)
    assert np.array_equal(a.vel_mps, b.vel_mps)
    assert np.array_equal(a.bank_rad, b.bank_rad)
    assert a.extra.keys() == b.extra.keys()
    for key in a.extra:
        assert np.array_equal(a.extra[key], b.extra[key]), key


def test_assign_covers_the_fleet_balanced_by_cost() -> None:
    from acas_fdm.dynamics.jsbsim_workers import assign, step_cost

    types = [TYPES[i % len(TYPES)] for i in range(16)] + ["no-such-type"]
    for parts in (1, 2, 3, 20):
        shares = assign(types, parts)
        assert len(shares) == parts
        flat = np.sort(np.concatenate([s.index for s in shares]))
        assert np.array_equal(flat, np.arange(len(types)))
        for s in shares:
            assert np.all(np.diff(s.index) > 0)
            assert s.cost == pytest.approx(sum(step_cost(types[i]) for i in s.index))
        costs = [s.cost for s in shares if s.index.size]
        assert max(costs) - min(costs) <= max(step_cost(t) for t in types) + 1e-12
    first, again = assign(types, 2), assign(types, 2)
    assert all(np.array_equal(a.index, b.index) for a, b in zip(first, again, strict=True))


def test_more_workers_and_empty_shares_give_identical_states() -> None:
    """Three processes on five aircraft of mixed types; four on two (two shares empty)."""
    types = [TYPES[i % len(TYPES)] for i in range(5)]
    initial = [start(i, t, 28000.0 + 1000.0 * i, 0.74) for i, t in enumerate(types)]
    for subset, workers in ((initial, 3), (initial[:2], 4)):
        ref = _weave(subset, 1)
        for a, b in zip(ref, _weave(subset, workers), strict=True):
            _assert_same(a, b)


def test_workers_count_the_main_process() -> None:
    with jm.JSBSimDynamics(FRAME, workers=3) as dyn:
        assert dyn.worker_pids[0] == os.getpid()
        assert dyn.worker_pids[1:] == dyn.spawned_pids
        assert len(dyn.spawned_pids) == 2


@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_forked_and_spawned_workers_give_identical_states(
    method: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    from acas_fdm.dynamics import jsbsim_workers as jw

    types = [TYPES[i % len(TYPES)] for i in range(4)]
    initial = [start(i, t, 29000.0 + 1000.0 * i, 0.75) for i, t in enumerate(types)]
    ref = _weave(initial, 1)
    monkeypatch.setattr(jw, "START_METHOD", method)
    for a, b in zip(ref, _weave(initial, 2), strict=True):
        _assert_same(a, b)


def test_start_method_is_spawn_beside_other_threads() -> None:
    import threading

    from acas_fdm.dynamics import jsbsim_workers as jw

    stop = threading.Event()
    thread = threading.Thread(target=stop.wait)
    thread.start()
    try:
        assert jw.start_method() == "spawn"
    finally:
        stop.set()
        thread.join()


def test_untrimmable_condition_in_the_worker_share() -> None:
    from acas_fdm.dynamics.jsbsim_workers import assign

    initial = [start(0, "A320", 30000.0, 0.76), start(1, "A320", 41000.0, 0.60)]
    assert [s.index.tolist() for s in assign([s.type_name for s in initial], 2)] == [[0], [1]]
    envs = [load_type(s.type_name).envelope for s in initial]
    with jm.JSBSimDynamics(FRAME, workers=2) as dyn:
        with pytest.raises(DynamicsError, match=r"^A320 cannot trim at FL410 M0\.60"):
            dyn.reset(initial, envs)
        # The pool is still in step: a good fleet resets and flies.
        state = dyn.reset(initial[:1] * 2, envs[:1] * 2)
        assert state.n == 2


def test_runnable_tasks_reads_the_machine() -> None:
    from acas_fdm.dynamics import jsbsim_workers as jw

    n = jw.runnable_tasks()
    if Path("/proc/loadavg").is_file():
        assert n is not None and n >= 1  # this process, at least
    assert jw.cores() >= 1


@pytest.mark.parametrize("crowded", [False, True])
def test_barrier_wait_spins_only_on_a_spare_cpu(
    crowded: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    import multiprocessing as mp
    import threading

    from acas_fdm.dynamics import jsbsim_workers as jw

    reads: list[int] = []

    def runnable() -> int:
        reads.append(1)
        return 99 if crowded else 1

    monkeypatch.setattr(jw, "runnable_tasks", runnable)
    ours, theirs = mp.Pipe()
    sender = threading.Timer(0.03, theirs.send, args=("state",))
    sender.start()
    try:
        jw._await(ours, 1.0, 2)
        assert ours.recv() == "state"
    finally:
        sender.join()
        ours.close()
        theirs.close()
    # Crowded: one look, then a blocking wait; else a spin that looks again every 2 ms.
    assert len(reads) == 1 if crowded else len(reads) >= 2


def test_workers_on_a_crowded_machine_give_identical_states(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from acas_fdm.dynamics import jsbsim_workers as jw

    types = [TYPES[i % len(TYPES)] for i in range(3)]
    initial = [start(i, t, 29000.0 + 1000.0 * i, 0.75) for i, t in enumerate(types)]
    ref = _weave(initial, 1)
    monkeypatch.setattr(jw, "runnable_tasks", lambda: 99)  # every wait blocks (forked too)
    for a, b in zip(ref, _weave(initial, 2), strict=True):
        _assert_same(a, b)
