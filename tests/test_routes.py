"""Flight plans (acas_fdm.routes): waypoints sequenced when passed abeam, a direct-to leg to
a final waypoint passed abeam out of tolerance, the orbit guard that bounds it; and flown
on point masses, a displaced aircraft that turns back, whose deviation does not grow with
the run's length."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from acas_fdm.io import parse_scenario
from acas_fdm.logic.params import LogicParams
from acas_fdm.routes import Routes
from acas_fdm.scenario import AircraftSpec, Equipage, Model, Scenario, Waypoint
from acas_fdm.simulation import run
from acas_fdm.units import KT, NM

ALT_M = 10_000.0


def _spec(
    route_nm: list[tuple[float, float]], start_nm: tuple[float, float] = (0.0, 0.0)
) -> AircraftSpec:
    return AircraftSpec(
        aircraft_id="AC1",
        type_name="A320",
        equipage=Equipage.COOPERATIVE,
        address=1,
        pos_m=(start_nm[0] * NM, start_nm[1] * NM, ALT_M),
        heading_rad=np.pi / 2,
        speed_mps=450.0 * KT,
        vs_mps=0.0,
        planned_vs_mps=7.62,
        route=tuple(Waypoint(east_m=x * NM, north_m=y * NM, alt_m=ALT_M) for x, y in route_nm),
    )


def _at(*xy_nm: tuple[float, float]) -> np.ndarray:
    return np.array([[x * NM, y * NM, ALT_M] for x, y in xy_nm])


def test_an_intermediate_waypoint_passed_abeam_is_sequenced() -> None:
    r = Routes((_spec([(10.0, 0.0), (20.0, 0.0)]),), LogicParams())
    r.update(100.0, _at((10.1, 5.0)))  # 5 NM abeam of the first waypoint
    assert r.idx[0] == 1 and not r.done[0]
    assert r.leg_start[0] == pytest.approx([10.0 * NM, 0.0])
    assert r.direct_to[0] == 0


def test_a_final_waypoint_missed_abeam_gets_a_direct_to_leg_and_is_reached() -> None:
    r = Routes((_spec([(20.0, 0.0)]),), LogicParams())
    assert r.update(100.0, _at((19.0, 4.0)))[0] == 0.0  # still ahead
    rest = r.update(110.0, _at((20.1, 4.0)))  # passed 4 NM abeam: the old rule gave up here
    assert not r.done[0] and not r.reached[0] and rest[0] == 0.0
    assert r.direct_to[0] == 1
    assert r.leg_start[0] == pytest.approx([20.1 * NM, 4.0 * NM])  # direct to, from here
    assert r.plan().target_m[0, :2] == pytest.approx([20.0 * NM, 0.0])
    assert r.plan().has_target[0]
    r.update(200.0, _at((21.0, 3.0)))  # on the direct-to leg, not there yet
    assert not r.done[0]
    rest = r.update(300.0, _at((20.5, 1.5)))  # within capture (2 NM)
    assert r.done[0] and r.reached[0] and r.reached_time_s[0] == 300.0
    assert rest[0] == pytest.approx(np.hypot(0.5, 1.5) * NM)  # the rest of the flown path
    # Then it holds the planned final course (east), not the direct-to leg's (south).
    target = r.plan().target_m[0]
    assert target[0] > 1.0e5 and target[1] == pytest.approx(0.0)


def test_passing_abeam_on_a_direct_to_leg_within_its_tolerance_counts_as_reached() -> None:
    r = Routes((_spec([(20.0, 0.0)]),), LogicParams())
    r.update(100.0, _at((20.1, 4.0)))  # direct to, heading south
    assert r.direct_to[0] == 1
    r.update(200.0, _at((23.0, -0.1)))  # passed abeam 3 NM away: < 2 x capture
    assert r.done[0] and r.reached[0] and r.reached_time_s[0] == 200.0


def test_the_orbit_guard_terminates() -> None:
    """An aircraft circling its final waypoint 5 NM out (inside its turn radius, say)
    passes it abeam on every leg: after ``max_direct_to`` direct-to legs it has missed it,
    within one and a quarter turns."""
    r = Routes((_spec([(20.0, 0.0)]),), LogicParams())
    assert r.max_direct_to == 3 and r.direct_tol_m == pytest.approx(4.0 * NM)
    angles = np.deg2rad(np.arange(180.0, 180.0 - 3 * 360.0, -1.0))  # clockwise
    for k, a in enumerate(angles):
        r.update(float(k), _at((20.0 + 5.0 * np.cos(a), 5.0 * np.sin(a))))
        if r.done[0]:
            break
    assert r.done[0] and not r.reached[0] and np.isnan(r.reached_time_s[0])
    assert r.direct_to[0] == 3
    assert k <= 450  # 1.25 turns (degrees flown, one per update)
    r.update(float(k + 1), _at((20.0, 5.0)))  # done: no more legs
    assert r.direct_to[0] == 3
    target = r.plan().target_m[0]  # on along the planned final course
    assert target[0] > 1.0e5 and target[1] == pytest.approx(0.0)


def test_without_direct_to_a_miss_is_final() -> None:
    r = Routes((_spec([(20.0, 0.0)]),), LogicParams(), max_direct_to=0)
    r.update(110.0, _at((20.1, 4.0)))
    assert r.done[0] and not r.reached[0]


def test_keep_carries_the_direct_to_state() -> None:
    r = Routes((_spec([(20.0, 0.0)]), _spec([(30.0, 0.0)])), LogicParams())
    r.update(110.0, _at((19.0, 0.0), (30.1, 4.0)))  # AC 0 reached, AC 1 direct to
    r.keep(np.array([1]))
    assert r.direct_to.tolist() == [1] and not r.done[0]
    assert r.leg_start[0] == pytest.approx([30.1 * NM, 4.0 * NM])
    r.update(200.0, _at((30.5, 1.0)))
    assert r.reached.tolist() == [True]


# --- flown on point masses -----------------------------------------------------------


def _displaced(duration_s: float) -> Scenario:
    """An A320 heading east, 4 NM north of its destination and nearly abeam of it: its
    point attractor turns it too slowly, so it passes the waypoint abeam about 4 NM out."""
    doc = {
        "name": "displaced",
        "duration_s": duration_s,
        "model": "pointmass",
        "aircraft": [
            {
                "id": "AC1",
                "type": "A320",
                "x_nm": -4.0,
                "y_nm": 4.0,
                "alt_ft": 33000.0,
                "heading_deg": 90.0,
                "speed_kt": 450.0,
                "route": [{"x_nm": 0.0, "y_nm": 0.0}],
            }
        ],
    }
    return parse_scenario(doc, Path("displaced.toml"), "displaced")


def test_a_displaced_aircraft_turns_back_and_reaches_its_final_waypoint(tmp_path: Path) -> None:
    s = _displaced(1800.0)
    res = run(s, out_dir=tmp_path, model=Model.POINTMASS)
    traj = pd.read_csv(tmp_path / "trajectory.csv")
    # The planned leg runs south-east from (-4, 4) to (0, 0): the first sample past it is
    # abeam, about 4 NM out (the old rule counted the destination missed there).
    past = traj[traj.x_nm - traj.y_nm >= 0.0].iloc[0]
    abeam_nm = float(np.hypot(past.x_nm, past.y_nm))
    assert 3.5 < abeam_nm < 4.5
    a = res.aircraft[0]
    assert a.reached
    reached = traj[traj.waypoint == 1].iloc[0]
    assert float(np.hypot(reached.x_nm, reached.y_nm)) <= 2.0  # captured, after a loop
    assert reached.time_s > past.time_s + 600.0
    assert a.flown_nm > a.planned_nm + 20.0  # the turn back, measured to the waypoint
    # The same flight 15 minutes longer: the same path to the waypoint, the same deviation.
    longer = run(replace(s, duration_s=s.duration_s + 900.0), model=Model.POINTMASS)
    b = longer.aircraft[0]
    assert b.reached
    assert (b.flown_nm, b.deviation_pct) == (a.flown_nm, a.deviation_pct)
    # Past the waypoint it turns onto the planned final course and flies along it.
    assert a.max_xtrack_nm <= b.max_xtrack_nm < a.max_xtrack_nm + 2.0
