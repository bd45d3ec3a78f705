"""Round 41's options (docs/experiments.md), off: the crowd's larger repulsive share
(``[logic] crowd_blend_rad``, ``crowd_blend_visible``) and the hold judged at the closest
point of approach (``hold_level_miss_h0``).

- A pair is a crowd's when either aircraft sees more than ``crowd_blend_visible`` aircraft
  within the detection range. Both aircraft judge it alike from one picture, so the forces
  of a cooperative pair stay exactly opposite even when only one of them sees the crowd.
  A two-aircraft encounter is never touched.
- The hold applies only if, climbing or descending as demanded, the predicted miss (the
  scaled distance at the closest point of approach of the straight lines) would be below
  ``hold_level_miss_h0`` h0, and holding level would leave a larger one.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from acas_fdm.logic.params import LogicParams
from acas_fdm.logic.resolve import Plan, Traffic, avoidance, commands
from acas_fdm.units import FT, KT, NM

PARAMS = LogicParams()
CROWD = replace(PARAMS, crowd_blend_rad=0.3)
V = 450.0 * KT
Z0 = 30000.0 * FT


def _traffic(pos: list[list[float]], vel: list[list[float]]) -> Traffic:
    n = len(pos)
    return Traffic(
        pos_m=np.array(pos),
        vel_mps=np.array(vel),
        acc_mps2=np.zeros((n, 3)),
        cooperative=np.ones(n, dtype=bool),
        address=np.arange(1, n + 1),
    )


def _crossing(third_nm: float | None) -> Traffic:
    """A and B crossing at 60 degrees, 12 NM from their crossing point; C, if given,
    ``third_nm`` west of A flying north (in A's sight, out of B's with a 40 NM range when
    far enough)."""
    pos = [[0.0, -12.0 * NM, Z0], [12.0 * NM * np.sin(np.pi / 3), -6.0 * NM, Z0]]
    vel = [[0.0, V, 0.0], [-V * np.sin(np.pi / 3), V * 0.5, 0.0]]
    if third_nm is not None:
        pos.append([-third_nm * NM, -12.0 * NM, Z0 + 3000.0 * FT])
        vel.append([0.0, V, 0.0])
    return _traffic(pos, vel)


def test_off_by_default() -> None:
    assert PARAMS.crowd_blend_rad == 0.0 and PARAMS.hold_level_miss_h0 == 0.0


def test_a_two_aircraft_encounter_is_never_touched() -> None:
    t = _crossing(None)
    base = avoidance(t, PARAMS, np.full(2, 3.0))
    on = avoidance(t, CROWD, np.full(2, 3.0))
    assert np.abs(base.force).max() > 0.1  # they do avoid
    np.testing.assert_array_equal(on.pair_force, base.pair_force)


def test_a_third_aircraft_in_sight_turns_the_pair_force_away() -> None:
    t = _crossing(30.0)  # C 30 NM west of A: A sees B and C; B (41 NM from C) sees A only
    assert np.hypot(*(t.pos_m[1, :2] - t.pos_m[2, :2])) > PARAMS.range_m
    base = avoidance(t, PARAMS, np.full(3, 3.0))
    on = avoidance(t, CROWD, np.full(3, 3.0))
    f0, f1 = base.pair_force[0, 1], on.pair_force[0, 1]
    assert np.linalg.norm(f0) > 0.1
    # The same magnitude, turned by 0.3 rad further from the sliding direction towards
    # fleeing (the vertical part of a horizontal-mode force is unchanged).
    assert np.linalg.norm(f1) == pytest.approx(np.linalg.norm(f0), rel=1e-9)
    cos = float(f0[:2] @ f1[:2]) / (np.linalg.norm(f0[:2]) * np.linalg.norm(f1[:2]))
    assert np.arccos(np.clip(cos, -1.0, 1.0)) == pytest.approx(0.3, abs=1e-6)
    # B sees no crowd itself, but the pair is a crowd's for both: exactly opposite forces.
    np.testing.assert_array_equal(on.pair_force[1, 0], -on.pair_force[0, 1])


@pytest.mark.parametrize("visible_limit, touched", [(1, True), (2, False)])
def test_the_crowd_is_counted_in_sight(visible_limit: int, touched: bool) -> None:
    t = _crossing(30.0)
    params = replace(CROWD, crowd_blend_visible=visible_limit)
    base = avoidance(t, PARAMS, np.full(3, 3.0))
    on = avoidance(t, params, np.full(3, 3.0))
    same = np.array_equal(on.pair_force[0, 1], base.pair_force[0, 1])
    assert same is not touched


# The hold judged at the closest point of approach.
VS = 1500.0 * FT / 60.0


def _hold(dz_ft: float, vz_other: float, miss_h0: float, dist_nm: float = 20.0) -> float:
    """The own aircraft's vertical command (it descends at 1500 ft/min to a waypoint
    10,000 ft lower), head-on with a cooperative aircraft ``dist_nm`` ahead and ``dz_ft``
    below it, flying at ``vz_other``."""
    pos = [[0.0, 0.0, Z0], [0.0, dist_nm * NM, Z0 - dz_ft * FT]]
    vel = [[0.0, V, -VS], [0.0, -V, vz_other]]
    t = _traffic(pos, vel)
    plan = Plan(
        target_m=np.array([[0.0, 200.0 * NM, Z0 - 10000.0 * FT], [0.0, -200.0 * NM, pos[1][2]]]),
        has_target=np.array([True, True]),
        speed_mps=np.array([V, V]),
        planned_vs_mps=np.array([VS, 1.0]),
    )
    params = replace(PARAMS, hold_level_miss_h0=miss_h0)
    cmd, avo = commands(t, plan, params, np.full(2, 3.0))
    assert avo.mode[0, 1] != 0
    return float(cmd[0, 2])


def test_a_descent_onto_a_level_threat_at_the_cpa_is_still_held() -> None:
    # 20 NM head-on at 900 kt, 1000 ft above a level threat, descending 1500 ft/min: the
    # descent crosses its level 40 s before the CPA and comes within about 0.7 h0 (scaled)
    # of it on the way; held level, the miss is 1000 ft = 1 h0: held.
    assert _hold(1000.0, 0.0, 1.0) == _hold(1000.0, 0.0, 0.0)
    assert _hold(1000.0, 0.0, 1.0) > 0.5 * VS / PARAMS.att_vs_time_constant_s


def test_two_aircraft_descending_alike_are_not_held() -> None:
    # The threat 1000 ft below descends as fast: descending, the miss is the 1000 ft gap
    # (1 h0 scaled), above a 0.9 h0 criterion: no hold (holding would open the gap, but
    # the descent does not need it).
    held = _hold(1000.0, -VS, 0.0)
    free = _hold(1000.0, -VS, 0.9)
    assert held > 0.5 * VS / PARAMS.att_vs_time_constant_s
    assert free < held - 0.5 * VS / PARAMS.att_vs_time_constant_s


def test_a_descent_that_reaches_the_level_long_after_the_cpa_is_not_held() -> None:
    # 1900 ft below, 12 NM ahead: at the CPA (48 s) the descent has 700 ft left (0.7 h0
    # scaled), the closest point a few seconds later 0.65 h0: held with a 1 h0
    # criterion, not with 0.5 h0.
    assert _hold(1900.0, 0.0, 1.0, 12.0) == _hold(1900.0, 0.0, 0.0, 12.0)
    assert _hold(1900.0, 0.0, 0.5, 12.0) < _hold(1900.0, 0.0, 1.0, 12.0)


# A crowd's attraction caps.
ATT = replace(PARAMS, att_crowd_accel_max_mps2=2.0, att_crowd_accel_avoiding_mps2=1.0)


def _turn_back(third: bool) -> tuple[np.ndarray, Traffic]:
    """An aircraft whose waypoint is 10 NM behind its right wing (the attraction turns it
    at its cap), with, if ``third``, two aircraft in sight 30 NM away, 20,000 ft above and
    below (no threats)."""
    pos = [[0.0, 0.0, Z0]]
    vel = [[0.0, V, 0.0]]
    if third:
        pos += [[-30.0 * NM, 0.0, Z0 + 20000.0 * FT], [30.0 * NM, 0.0, Z0 - 20000.0 * FT]]
        vel += [[0.0, V, 0.0], [0.0, V, 0.0]]
    t = _traffic(pos, vel)
    n = len(pos)
    plan = Plan(
        target_m=np.array([[10.0 * NM, -10.0 * NM, Z0]] * n),
        has_target=np.ones(n, dtype=bool),
        speed_mps=np.full(n, V),
        planned_vs_mps=np.full(n, 10.0),
    )
    cmd, _ = commands(t, plan, ATT, np.full(n, 3.0))
    base, _ = commands(t, plan, PARAMS, np.full(n, 3.0))
    return np.stack([base[0], cmd[0]]), t


def test_the_crowd_attraction_leaves_an_aircraft_alone_untouched() -> None:
    (base, cmd), _ = _turn_back(False)
    np.testing.assert_array_equal(cmd, base)
    assert np.linalg.norm(base) == pytest.approx(PARAMS.att_accel_max_mps2)


def test_an_aircraft_that_sees_a_crowd_turns_back_harder() -> None:
    (base, cmd), _ = _turn_back(True)
    assert np.linalg.norm(base) == pytest.approx(PARAMS.att_accel_max_mps2)
    assert np.linalg.norm(cmd) == pytest.approx(2.0)
    # The same direction, only a larger cap.
    np.testing.assert_allclose(cmd / np.linalg.norm(cmd), base / np.linalg.norm(base), atol=1e-12)
