"""The crowd judged on the broadcast plans (issue 9, round 44): ``release_crowd_on_plan``
(a crowd's pair released only if it misses both as it flies and on the two plans),
``release_plan_vertical`` (the plans' vertical speed the planned profile's) and
``crowd_by_plan_miss`` (the forces' crowd only of the threats in conflict now or on the
plans)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from acas_fdm.logic.params import LogicParams
from acas_fdm.logic.resolve import Plan, Traffic, avoidance, commands
from acas_fdm.units import FT, KT, NM

V = 450.0 * KT
Z0 = 33000.0 * FT
ON_PLAN = LogicParams(release_crowd_on_plan=True)
BY_PLAN_MISS = LogicParams(crowd_by_plan_miss=True)


def _scene(
    pos: list[list[float]],
    vel: list[list[float]],
    plan_vel: list[list[float]],
    coop: list[bool] | None = None,
) -> tuple[Traffic, Plan]:
    """Aircraft at ``pos`` (NM, NM, ft) flying ``vel`` (m/s) whose plans ask for
    ``plan_vel`` (m/s, horizontal; level): each one's next waypoint 150 NM along it."""
    p = np.array([[x * NM, y * NM, z * FT] for x, y, z in pos])
    v, pv = np.array(vel, dtype=float), np.array(plan_vel, dtype=float)
    n = len(p)
    traffic = Traffic(
        pos_m=p,
        vel_mps=v,
        acc_mps2=np.zeros((n, 3)),
        cooperative=np.ones(n, dtype=bool) if coop is None else np.array(coop),
        address=np.arange(1, n + 1),
    )
    speed = np.linalg.norm(pv[:, :2], axis=-1)
    ahead = p[:, :2] + 150.0 * NM * pv[:, :2] / speed[:, None]
    plan = Plan(
        target_m=np.concatenate([ahead, p[:, 2:]], axis=-1),
        has_target=np.ones(n, dtype=bool),
        speed_mps=speed,
        planned_vs_mps=np.full(n, 8.0),
    )
    return traffic, plan


def _with_intent(traffic: Traffic, plan: Plan, params: LogicParams) -> Traffic:
    """``traffic`` with the plans' velocities ``commands`` broadcasts (level plans)."""
    to_wp = plan.target_m[:, :2] - traffic.pos_m[:, :2]
    course = to_wp / np.linalg.norm(to_wp, axis=-1)[:, None]
    vz = np.zeros(len(course)) if params.release_plan_vertical else traffic.vel_mps[:, 2]
    planned = np.concatenate([course * plan.speed_mps[:, None], vz[:, None]], axis=-1)
    return replace(traffic, intent_vel_mps=planned)


# A pair that misses by 2 h0 (8 NM) as it flies, aircraft 2 offset east and flying west;
# on its plan aircraft 1 flies north-east, straight at aircraft 2's path: a conflict.
# Aircraft 3 is head-on to aircraft 1, 15 NM ahead: the crowd.
OFFSET = 2.0 * LogicParams().h0_m * np.sqrt(2.0) / NM
ABEAM = [[0.0, 0.0, 33000.0], [20.0, 20.0 + OFFSET, 33000.0], [0.0, 15.0, 33000.0]]
VEL = [[0.0, V, 0.0], [-V, 0.0, 0.0], [0.0, -V, 0.0]]


def test_a_crowd_pair_missing_on_both_is_released_and_one_conflicting_on_plan_is_not() -> None:
    u = np.full(3, 3.0)
    # The plans are the present velocities: the pair misses on both, released.
    traffic, plan = _scene(ABEAM, VEL, VEL)
    best = avoidance(_with_intent(traffic, plan, ON_PLAN), LogicParams(), u).pair_force
    assert best[0, 1].any() and best[1, 0].any()  # the shipped crowd keeps every force
    got = avoidance(_with_intent(traffic, plan, ON_PLAN), ON_PLAN, u).pair_force
    assert not got[0, 1].any() and not got[1, 0].any()
    np.testing.assert_array_equal(got[0, 2], best[0, 2])  # the head-on threat unchanged
    # Aircraft 2's plan asks for a course to where aircraft 1 will be (both at V: the
    # point (0, y) as far from each): the pair conflicts on its plans and keeps its
    # whole force.
    a = 20.0 + OFFSET
    y = (400.0 + a * a) / (2.0 * a)
    to_meet = np.array([-20.0, y - a])
    meet = [*(to_meet / np.linalg.norm(to_meet) * V), 0.0]
    traffic, plan = _scene(ABEAM, VEL, [VEL[0], meet, VEL[2]])
    t = _with_intent(traffic, plan, ON_PLAN)
    kept = avoidance(t, ON_PLAN, u).pair_force
    np.testing.assert_array_equal(kept[0, 1], avoidance(t, LogicParams(), u).pair_force[0, 1])
    assert kept[0, 1].any()


def test_without_broadcast_plans_the_plans_are_the_present_velocities() -> None:
    traffic, plan = _scene(ABEAM, VEL, VEL)
    u = np.full(3, 3.0)
    a = avoidance(traffic, ON_PLAN, u).pair_force
    b = avoidance(_with_intent(traffic, plan, ON_PLAN), ON_PLAN, u).pair_force
    np.testing.assert_array_equal(a, b)


def test_a_threat_conflicting_on_plan_only_makes_a_crowd() -> None:
    """``crowd_by_plan_miss``: aircraft 3 flies parallel to aircraft 1, 12 NM abeam (no
    conflict: ``crowd_by_miss`` sees no crowd and releases the 1-2 pair), but its plan
    turns it into aircraft 1: a crowd, and the pair keeps its force."""
    u = np.full(3, 3.0)
    pos = [ABEAM[0], ABEAM[1], [-12.0, 12.0, 33000.0]]
    vel = [VEL[0], VEL[1], [0.0, V, 0.0]]
    east = [V, 0.0, 0.0]
    traffic, plan = _scene(pos, vel, [VEL[0], VEL[1], east])
    t = _with_intent(traffic, plan, BY_PLAN_MISS)
    by_miss = replace(BY_PLAN_MISS, crowd_by_plan_miss=False, crowd_by_miss=True)
    released = avoidance(t, by_miss, u).pair_force
    assert not released[0, 1].any()
    kept = avoidance(t, BY_PLAN_MISS, u).pair_force
    assert kept[0, 1].any()
    np.testing.assert_array_equal(kept[0, 1], avoidance(t, LogicParams(), u).pair_force[0, 1])


coord = st.floats(-25.0, 25.0, allow_nan=False)
heading = st.floats(0.0, 2 * np.pi, allow_nan=False)
OPTIONS = [
    ON_PLAN,
    replace(ON_PLAN, release_plan_vertical=True),
    BY_PLAN_MISS,
    replace(BY_PLAN_MISS, release_crowd_on_plan=True, release_plan_vertical=True),
]


@settings(max_examples=150, deadline=None)
@given(
    st.lists(
        st.tuples(
            coord, coord, st.sampled_from([-1000.0, 0.0, 600.0]), heading, heading, st.booleans()
        ),
        min_size=2,
        max_size=6,
    ),
    st.sampled_from(range(len(OPTIONS))),
)
def test_cooperative_pair_forces_stay_exact_negations(aircraft: list[tuple], k: int) -> None:
    """Any traffic, any plans: F_ji = -F_ij bit for bit for every cooperative pair, and
    two aircraft alone fly exactly as without the options (no crowd)."""
    params = OPTIONS[k]
    pos = [[x, y, 33000.0 + dz] for x, y, dz, *_ in aircraft]
    vel = [[V * np.sin(h), V * np.cos(h), dz / 60.0 * FT] for _, _, dz, h, *_ in aircraft]
    plan_vel = [[V * np.sin(p), V * np.cos(p), 0.0] for *_, p, _ in aircraft]
    d = np.hypot(*(np.array(pos)[:, None, :2] - np.array(pos)[None, :, :2]).transpose(2, 0, 1))
    if (d + np.eye(len(pos)) * 1e9).min() < 0.5:
        return
    coop = [c for *_, c in aircraft]
    traffic, plan = _scene(pos, vel, plan_vel, coop)
    u = np.full(len(pos), 3.0)
    accel, avo = commands(traffic, plan, params, u)
    f = avo.pair_force
    both = np.outer(coop, coop)
    assert np.array_equal(f[both], -f.transpose(1, 0, 2)[both])
    if len(pos) == 2:
        accel_off, _ = commands(traffic, plan, LogicParams(), u)
        np.testing.assert_array_equal(accel, accel_off)
