"""The hold's closing-rate test (``[logic] hold_level_closure_fpm``, off): an aircraft is held
level near a threat only when its climb or descent closes the vertical gap to it faster than
the given rate. Two aircraft descending alike do not hold each other; a descent onto a level
threat is held as before. Measured on every set and not a default (docs/experiments.md,
round 37): it is kept so that the round can be replayed."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from acas_fdm.logic.params import LogicParams
from acas_fdm.logic.resolve import Plan, Traffic, commands
from acas_fdm.units import FT, KT, NM

PARAMS = LogicParams()
VS = 1500.0 * FT / 60.0
T_Z = PARAMS.att_vs_time_constant_s


def _vertical_commands(vz_other_mps: float, params: LogicParams) -> np.ndarray:
    """Two cooperative aircraft head-on 20 NM apart at 450 kt; the first 300 ft above the
    other, descending at 1500 ft/min to a waypoint 10,000 ft lower; the other at
    ``vz_other_mps`` towards a waypoint of its own altitude trend."""
    v = 450.0 * KT
    z0 = 30000.0 * FT
    pos = np.array([[0.0, 0.0, z0], [0.0, 20.0 * NM, z0 - 300.0 * FT]])
    vel = np.array([[0.0, v, -VS], [0.0, -v, vz_other_mps]])
    traffic = Traffic(
        pos_m=pos,
        vel_mps=vel,
        acc_mps2=np.zeros((2, 3)),
        cooperative=np.array([True, True]),
        address=np.array([1, 2]),
    )
    other_target_z = pos[1, 2] + np.sign(vz_other_mps) * 10000.0 * FT
    plan = Plan(
        target_m=np.array(
            [[0.0, 200.0 * NM, z0 - 10000.0 * FT], [0.0, -200.0 * NM, other_target_z]]
        ),
        has_target=np.array([True, True]),
        speed_mps=np.array([v, v]),
        planned_vs_mps=np.array([VS, max(abs(vz_other_mps), 1.0)]),
    )
    cmd, avo = commands(traffic, plan, params, np.full(2, 3.0))
    assert avo.mode[0, 1] != 0 and avo.mode[1, 0] != 0  # a threat each: the hold applies
    return cmd[:, 2]


def test_off_by_default() -> None:
    assert PARAMS.hold_level_closure_mps == 0.0


def test_two_aircraft_descending_alike_do_not_hold_each_other() -> None:
    old = _vertical_commands(-VS, PARAMS)
    new = _vertical_commands(-VS, replace(PARAMS, hold_level_closure_mps=100.0 * FT / 60.0))
    # Without the closing-rate test the upper aircraft, descending towards the lower one,
    # is held level: its vertical demand is the level-off one, -vz / T (upwards).
    assert old[0] > 0.5 * VS / T_Z
    # With it, nothing closes the gap: no hold, the descent goes on (no upward demand).
    assert new[0] == pytest.approx(old[0] - VS / T_Z, abs=0.2)
    assert new[0] < 0.2 * VS / T_Z


def test_a_descent_onto_a_level_threat_is_still_held() -> None:
    old = _vertical_commands(0.0, PARAMS)
    new = _vertical_commands(0.0, replace(PARAMS, hold_level_closure_mps=100.0 * FT / 60.0))
    np.testing.assert_array_equal(new, old)
    assert new[0] > 0.5 * VS / T_Z
