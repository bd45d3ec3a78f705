"""The vertical band for crowds and around the plan (``[logic] vertical_band_crowd_ft``,
``vertical_band_on_plan``; off): an aircraft with more threats than
``vertical_band_max_threats`` gets the crowd band instead of none, and the band's edges can
follow the planned profile now instead of the altitudes the plan spans from the route's
start. Measured in docs/experiments.md, round 41."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from acas_fdm.logic.params import BandOnPlan, LogicParams
from acas_fdm.logic.resolve import Plan, Traffic, avoidance, desired_vertical_speed, vertical_band
from acas_fdm.units import FT, KT, NM

PARAMS = LogicParams()
Z0 = 30000.0 * FT
GAIN, T_VS = PARAMS.att_alt_gain_per_s, PARAMS.att_vs_time_constant_s


def _scene(
    threats: int, dz_ft: float, vz_mps: float, plan_above_ft: float = 0.0
) -> tuple[Traffic, Plan]:
    """Own aircraft ``dz_ft`` above its start altitude, climbing at ``vz_mps``; ``threats``
    cooperative aircraft head-on 12-20 NM ahead at its altitude; the plan (from the
    start altitude) at ``plan_above_ft`` above the start now, climbing to 4000 ft above."""
    v = 450.0 * KT
    own_z = Z0 + dz_ft * FT
    pos = [[0.0, 0.0, own_z]]
    vel = [[0.0, v, vz_mps]]
    for k in range(threats):
        pos.append([(k - 0.5 * (threats - 1)) * 0.5 * NM, (12.0 + 4.0 * k) * NM, own_z])
        vel.append([0.0, -v, 0.0])
    n = len(pos)
    traffic = Traffic(
        pos_m=np.array(pos),
        vel_mps=np.array(vel),
        acc_mps2=np.zeros((n, 3)),
        cooperative=np.ones(n, dtype=bool),
        address=np.arange(1, n + 1),
    )
    z_plan = Z0 + plan_above_ft * FT
    plan = Plan(
        target_m=np.array([[0.0, 200.0 * NM, Z0 + 4000.0 * FT]] * n),
        has_target=np.ones(n, dtype=bool),
        speed_mps=np.full(n, v),
        planned_vs_mps=np.full(n, 10.0),
        planned_alt_m=np.full(n, z_plan),
        start_alt_m=np.full(n, Z0),
    )
    return traffic, plan


def _vertical(params: LogicParams, traffic: Traffic, plan: Plan, demand_mps2: float) -> float:
    n = len(traffic.pos_m)
    avo = avoidance(traffic, params, np.full(n, 3.0))
    accel = np.zeros((n, 3))
    accel[:, 2] = demand_mps2
    return float(vertical_band(accel, traffic, plan, params, avo)[0, 2])


def test_off_by_default() -> None:
    assert PARAMS.vertical_band_crowd_m == 0.0 and PARAMS.vertical_band_on_plan is BandOnPlan.NONE


def test_a_crowd_gets_no_band_by_default_and_the_crowd_band_with_the_option() -> None:
    # Two threats (more than vertical_band_max_threats = 1), 1300 ft up, climbing 10 m/s.
    traffic, plan = _scene(2, 1300.0, 10.0)
    assert _vertical(PARAMS, traffic, plan, 5.0) == 5.0  # no band in a crowd
    crowd = replace(PARAMS, vertical_band_crowd_m=1400.0 * FT)
    # The 1400 ft edge 100 ft above: approached at the altitude gain.
    assert _vertical(crowd, traffic, plan, 5.0) == pytest.approx((GAIN * 100.0 * FT - 10.0) / T_VS)
    # One threat: the shipped 950 ft band, whatever the crowd band (1300 ft is beyond it:
    # the excursion only stops growing).
    one, plan1 = _scene(1, 1300.0, 10.0)
    assert _vertical(crowd, one, plan1, 5.0) == _vertical(PARAMS, one, plan1, 5.0)
    assert _vertical(PARAMS, one, plan1, 5.0) == pytest.approx(-10.0 / T_VS)


def test_the_band_on_the_plan_brings_a_held_aircraft_along() -> None:
    # Held level at its start altitude while its plan is 2000 ft above and climbing: the
    # plan's span (start to plan) holds it; the band on the plan, 1050 ft beyond its lower
    # edge, brings it along at the plan's own rate (beyond an edge the excursion stops
    # growing; the way back is the attraction's).
    traffic, plan = _scene(1, 0.0, 0.0, plan_above_ft=2000.0)
    span = _vertical(PARAMS, traffic, plan, 0.0)
    assert span == 0.0
    on = replace(PARAMS, vertical_band_on_plan=BandOnPlan.ALL)
    vz_plan = float(desired_vertical_speed(np.array(2000.0 * FT), 10.0, PARAMS))
    assert vz_plan == 10.0
    assert _vertical(on, traffic, plan, 0.0) == pytest.approx(vz_plan / T_VS)
    # A demand to climb faster passes; one to descend is lifted to the plan's rate.
    assert _vertical(on, traffic, plan, 2.0) == 2.0
    assert _vertical(on, traffic, plan, -2.0) == pytest.approx(vz_plan / T_VS)


@settings(max_examples=200, deadline=None)
@given(
    dz_ft=st.floats(-3000.0, 3000.0),
    vz=st.floats(-20.0, 20.0),
    plan_ft=st.floats(-3000.0, 3000.0),
    start_ft=st.floats(-5000.0, 5000.0),
    demand=st.floats(-5.0, 5.0),
    more=st.floats(0.0, 5.0),
)
def test_the_band_on_the_plan_knows_only_the_plan(
    dz_ft: float, vz: float, plan_ft: float, start_ft: float, demand: float, more: float
) -> None:
    # Around the plan, the route's start altitude plays no part; and the band only clips:
    # a larger demand never gives a smaller command, and inside the band (moving with it)
    # nothing is clipped.
    params = replace(
        PARAMS, vertical_band_on_plan=BandOnPlan.ALL, vertical_band_crowd_m=1400.0 * FT
    )
    traffic, plan = _scene(2, dz_ft, vz, plan_above_ft=plan_ft)
    moved = replace(plan, start_alt_m=np.full(len(traffic.pos_m), Z0 + start_ft * FT))
    out = _vertical(params, traffic, plan, demand)
    assert _vertical(params, traffic, moved, demand) == out
    assert _vertical(params, traffic, plan, demand + more) >= out
    band_m = 1400.0 * FT
    gap_m = (dz_ft - plan_ft) * FT
    if abs(gap_m) < band_m:
        vz_plan = float(desired_vertical_speed(np.array((4000.0 - plan_ft) * FT), 10.0, PARAMS))
        lo = (vz_plan + GAIN * min(-band_m - gap_m, 0.0) - vz) / T_VS
        hi = (vz_plan + GAIN * max(band_m - gap_m, 0.0) - vz) / T_VS
        if lo + 1e-9 <= demand <= hi - 1e-9:  # (clear of the edges' rounding)
            assert out == demand


@pytest.mark.parametrize("plan_ft, dz_ft, vz", [(2000.0, 0.0, 0.0), (2000.0, -800.0, -2.0)])
def test_unheld_is_the_plan_band_except_for_the_held(
    plan_ft: float, dz_ft: float, vz: float
) -> None:
    traffic, plan = _scene(1, dz_ft, vz, plan_above_ft=plan_ft)
    n = len(traffic.pos_m)
    avo = avoidance(traffic, PARAMS, np.full(n, 3.0))
    accel = np.zeros((n, 3))  # no vertical demand: what the band asks alone

    def band(mode: BandOnPlan, held: np.ndarray | None) -> float:
        params = replace(PARAMS, vertical_band_on_plan=mode)
        return float(vertical_band(accel, traffic, plan, params, avo, held)[0, 2])

    held = np.ones(n, dtype=bool)
    assert band(BandOnPlan.UNHELD, held) == band(BandOnPlan.NONE, None)
    assert band(BandOnPlan.UNHELD, ~held) == band(BandOnPlan.ALL, None)
    assert band(BandOnPlan.UNHELD, None) == band(BandOnPlan.ALL, None)  # no hold ran
    assert band(BandOnPlan.ALL, None) != band(BandOnPlan.NONE, None)  # the case tells
