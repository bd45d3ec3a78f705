"""The options of issue 9's round 18 against passive intruders: the side by the own plan's
predicted miss (``passive_miss_by_plan``) and the vertical split's sense from where the
passive intruder will be (``split_passive_by_cpa``). Neither may touch a cooperative pair."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from acas_fdm.logic.params import LogicParams
from acas_fdm.logic.resolve import Plan, Traffic, avoidance, commands, vertical_split
from acas_fdm.logic.sliding import MODE_HORIZONTAL, STATIC_W2
from acas_fdm.units import FPM, FT, KT, NM

PARAMS = LogicParams()
PLAN_MISS = replace(PARAMS, passive_miss_by_plan=True)
SPLIT_CPA = replace(PARAMS, split_passive_by_cpa=True)


def _f(draw: st.DrawFn, lo: float, hi: float) -> float:
    return draw(st.floats(lo, hi, allow_nan=False))


def _vel(draw: st.DrawFn) -> list[float]:
    hdg, spd = _f(draw, 0.0, 2 * np.pi), _f(draw, 250.0, 500.0) * KT
    return [spd * np.sin(hdg), spd * np.cos(hdg), 0.0]


@st.composite
def three(draw: st.DrawFn) -> tuple[Traffic, np.ndarray]:
    """Own (cooperative), a cooperative and a passive intruder within 20 NM, and a plan
    velocity for each aircraft."""
    pos = [[0.0, 0.0, 10000.0]]
    for _ in range(2):
        e, n, up = _f(draw, -20, 20) * NM, _f(draw, -20, 20) * NM, _f(draw, -300, 300)
        assume(np.hypot(e, n) > 0.5 * NM)
        pos.append([e, n, 10000.0 + up])
    vel = np.array([_vel(draw) for _ in range(3)])
    plan = np.array([_vel(draw) for _ in range(3)])
    t = Traffic(
        pos_m=np.array(pos),
        vel_mps=vel,
        acc_mps2=np.zeros((3, 3)),
        cooperative=np.array([True, True, False]),
        address=np.array([1, 2, 3]),
    )
    return t, plan


# Found by the property below (a random seed): a passive intruder 2 NM away whose pair's
# flee share is kept off the predicted miss; with the plan's miss it must be kept off it too.
FLEE_KEPT_OFF_THE_MISS = (
    Traffic(
        pos_m=np.array([[0.0, 0.0, 10000.0], [0.0, 2025.625, 10000.0], [3704.0, 0.0, 10175.0]]),
        vel_mps=np.array(
            [
                [0.0, 128.61111111, 0.0],
                [162.35232013, -86.9524141, 0.0],
                [108.22251832, 69.48887989, 0.0],
            ]
        ),
        acc_mps2=np.zeros((3, 3)),
        cooperative=np.array([True, True, False]),
        address=np.array([1, 2, 3]),
    ),
    np.zeros((3, 3)),
)


@settings(max_examples=300, deadline=None)
@given(three())
@example(FLEE_KEPT_OFF_THE_MISS)
def test_plan_miss_is_the_present_one_when_flying_the_plan(
    case: tuple[Traffic, np.ndarray],
) -> None:
    t, _ = case
    on = avoidance(replace(t, plan_vel_mps=t.vel_mps), PLAN_MISS, np.full(3, 3.0))
    off = avoidance(t, PARAMS, np.full(3, 3.0))
    np.testing.assert_array_equal(on.pair_force, off.pair_force)


@settings(max_examples=300, deadline=None)
@given(three())
def test_plan_miss_leaves_cooperative_pairs_alone(case: tuple[Traffic, np.ndarray]) -> None:
    """Whatever the plans, the cooperative pair's forces are those without the option,
    hence still exact negations of each other."""
    t, plan = case
    on = avoidance(replace(t, plan_vel_mps=plan), PLAN_MISS, np.full(3, 3.0))
    off = avoidance(t, PARAMS, np.full(3, 3.0))
    np.testing.assert_array_equal(on.pair_force[:2, :2], off.pair_force[:2, :2])
    np.testing.assert_array_equal(on.pair_force[0, 1], -on.pair_force[1, 0])


@st.composite
def converging(draw: st.DrawFn) -> tuple[Traffic, np.ndarray]:
    """:func:`three` with the passive intruder drawn on a conflict with the own aircraft
    (closest approach within h0, 60-300 s ahead, on the present velocities), so that the
    own aircraft avoids it in most draws."""
    t, plan = draw(three())
    miss = np.array([_f(draw, -1.0, 1.0), _f(draw, -1.0, 1.0)]) * PARAMS.h0_m
    ahead_s = _f(draw, 60.0, 300.0)
    w = t.vel_mps[2, :2] - t.vel_mps[0, :2]
    assume(float(w @ w) > 25.0)
    pos = t.pos_m.copy()
    pos[2, :2] = miss - w * ahead_s
    return replace(t, pos_m=pos), plan


# Found by the property below (a random seed): the own plan's velocity and the intruder's
# differ by 1.5e-5 m/s; the closest approach of that "relative motion" was 8 years ahead.
STATIC_BY_PLAN = (
    Traffic(
        pos_m=np.array(
            [
                [0.0, 0.0, 10000.0],
                [0.0, 1852.0, 10000.0],
                [-3987.99350869, -12760.61660766, 10000.0],
            ]
        ),
        vel_mps=np.array(
            [
                [-97.3332098, -84.0658323, 0.0],
                [0.0, 128.611111, 0.0],
                [1.53316392e-05, 128.611111, 0.0],
            ]
        ),
        acc_mps2=np.zeros((3, 3)),
        cooperative=np.array([True, True, False]),
        address=np.array([1, 2, 3]),
    ),
    np.array([[0.0, 128.611111, 0.0]] * 3),
)


@settings(max_examples=300, deadline=None)
@given(converging())
@example(STATIC_BY_PLAN)
def test_plan_miss_never_moves_towards_the_plans_closest_approach(
    case: tuple[Traffic, np.ndarray],
) -> None:
    """Against the passive intruder the horizontal force has no component towards where
    the intruder will be, relative to the own aircraft flying its plan, at their closest
    approach: the side does not depend on the manoeuvre being flown."""
    t, plan = case
    params = replace(PLAN_MISS, repulsive_blend_rad=0.0)  # the sliding force alone
    avo = avoidance(replace(t, plan_vel_mps=plan), params, np.full(3, 3.0))
    f = avo.pair_force[0, 2]
    assume(avo.mode[0, 2] == MODE_HORIZONTAL and np.linalg.norm(f) > 0.0)
    r = t.pos_m[2, :2] - t.pos_m[0, :2]
    w = t.vel_mps[2, :2] - plan[0, :2]
    tc = max(-float(r @ w) / float(w @ w), 0.0) if float(w @ w) > STATIC_W2 else 0.0
    m = r + w * tc
    assert float(f[:2] @ -m) >= -1e-9 * np.linalg.norm(f) * np.linalg.norm(m)


def _climber(coop: bool, intent_alt_ft: float | None = None) -> tuple[Traffic, Plan]:
    """Own level at FL300 flying north; the intruder 2 NM east, 900 ft below, on a
    parallel track a little faster, climbing at 1500 ft/min (it will be 1200 ft above in
    under two minutes)."""
    v = 450.0 * KT
    z = 30000.0 * FT
    t = Traffic(
        pos_m=np.array([[0.0, 0.0, z], [2.0 * NM, -1.0 * NM, z - 900.0 * FT]]),
        vel_mps=np.array([[0.0, v, 0.0], [0.0, v + 20.0 * KT, 1500.0 * FPM]]),
        acc_mps2=np.zeros((2, 3)),
        cooperative=np.array([True, coop]),
        address=np.array([1, 2]),
        intent_alt_m=None if intent_alt_ft is None else np.array([np.nan, intent_alt_ft * FT]),
    )
    plan = Plan(
        target_m=np.array([[0.0, 200 * NM, z], [2.0 * NM, 200 * NM, z + 3000 * FT]]),
        has_target=np.array([True, True]),
        speed_mps=np.array([v, v + 20.0 * KT]),
        planned_vs_mps=np.array([10.0, 1500.0 * FPM]),
    )
    return t, plan


def test_split_passes_a_passive_climber_on_the_side_it_leaves() -> None:
    t, _ = _climber(coop=False)
    u = np.full(2, 3.0)
    now, _ = vertical_split(t, avoidance(t, PARAMS, u), PARAMS, u)
    ahead, splitting = vertical_split(t, avoidance(t, SPLIT_CPA, u), SPLIT_CPA, u)
    assert splitting[0]
    assert now[0] > 0.0  # above it now: up, into where it climbs
    assert ahead[0] < 0.0  # it will be above: down


def test_split_with_intent_keeps_above_a_climber_levelling_below() -> None:
    """The same climber broadcasting a target 500 ft below the own level: stay above."""
    params = replace(SPLIT_CPA, use_intent=True)
    t, _ = _climber(coop=False, intent_alt_ft=29500.0)
    u = np.full(2, 3.0)
    sense, splitting = vertical_split(t, avoidance(t, params, u), params, u)
    assert splitting[0] and sense[0] > 0.0


def test_split_by_cpa_leaves_cooperative_pairs_alone() -> None:
    t, plan = _climber(coop=True)
    u = np.full(2, 3.0)
    on, _ = commands(t, plan, SPLIT_CPA, u)
    off, _ = commands(t, plan, PARAMS, u)
    np.testing.assert_array_equal(on, off)


def test_split_room_bounds_the_climb_towards_a_neighbour_above() -> None:
    """A co-altitude head-on threat 100 ft below splits the own aircraft up; a neighbour
    1300 ft above, 7 NM abeam on a parallel track (too far to weigh in the split's sense), is
    within its reach. With a room
    of 1200 ft the climb demanded is at most the altitude gain times the 100 ft beyond the
    room; without it, faster."""
    v = 450.0 * KT
    z = 30000.0 * FT
    t = Traffic(
        pos_m=np.array(
            [[0.0, 0.0, z], [0.0, 6.0 * NM, z - 100.0 * FT], [7.0 * NM, 0.0, z + 1300.0 * FT]]
        ),
        vel_mps=np.array([[0.0, v, 0.0], [0.0, -v, 0.0], [0.0, v, 0.0]]),
        acc_mps2=np.zeros((3, 3)),
        cooperative=np.array([True, True, True]),
        address=np.array([1, 2, 3]),
    )
    plan = Plan(
        target_m=np.array([[0.0, 200 * NM, z], [0.0, -200 * NM, z], [7 * NM, 200 * NM, z]]),
        has_target=np.array([True, True, True]),
        speed_mps=np.full(3, v),
        planned_vs_mps=np.full(3, 10.0),
    )
    u = np.full(3, 3.0)
    base = replace(PARAMS, vertical_band_m=0.0)
    free, _ = commands(t, plan, base, u)
    room = replace(base, split_room_m=1200.0 * FT)
    held, _ = commands(t, plan, room, u)
    tv = base.att_vs_time_constant_s
    bound = base.att_alt_gain_per_s * 100.0 * FT / tv
    assert free[0, 2] > 3.0 * bound  # the split climbs
    assert 0.0 < held[0, 2] <= bound + 1e-12
    # The aircraft below it (AC2, splitting down from AC1) has nobody below: unbounded.
    assert held[1, 2] == pytest.approx(free[1, 2])


def _split_sandwich(dz_above_ft: float) -> Traffic:
    """AC1 level; a co-altitude head-on threat 300 ft below it (AC2, which splits it up)
    and a neighbour ``dz_above_ft`` above, head-on too, 5 NM ahead (AC3)."""
    v = 450.0 * KT
    z = 30000.0 * FT
    return Traffic(
        pos_m=np.array(
            [
                [0.0, 0.0, z],
                [0.0, 6.0 * NM, z - 300.0 * FT],
                [0.5 * NM, 5.0 * NM, z + dz_above_ft * FT],
            ]
        ),
        vel_mps=np.array([[0.0, v, 0.0], [0.0, -v, 0.0], [0.0, -v, 0.0]]),
        acc_mps2=np.zeros((3, 3)),
        cooperative=np.array([True, True, True]),
        address=np.array([1, 2, 3]),
    )


def test_split_toward_unfaded_holds_an_aircraft_under_a_neighbour_near_the_band_edge() -> None:
    """Pushed up by a threat 300 ft below, AC1 climbs towards AC3 1900 ft above: that pair,
    near the split band's edge (2000 ft), is faded to almost nothing (sense 0.375). Unfaded
    on the side the split moves towards, AC3 weighs its full sense and AC1 holds (0). AC2,
    below both, moves away from both: unchanged. With AC3 1000 ft above (inside the fade's
    start) the option changes nothing."""
    u = np.full(3, 3.0)
    on = replace(PARAMS, split_toward_unfaded=True)
    t = _split_sandwich(1900.0)
    sense_off, split_off = vertical_split(t, avoidance(t, PARAMS, u), PARAMS, u)
    sense_on, split_on = vertical_split(t, avoidance(t, on, u), on, u)
    assert split_off[0] and split_on[0]
    assert sense_off[0] > 0.3  # up, towards AC3
    assert abs(sense_on[0]) < 1e-12
    assert sense_on[1] == sense_off[1] == -1.0
    near = _split_sandwich(1000.0)
    a0 = vertical_split(near, avoidance(near, PARAMS, u), PARAMS, u)[0]
    a1 = vertical_split(near, avoidance(near, on, u), on, u)[0]
    np.testing.assert_array_equal(a0, a1)


@st.composite
def stack(draw: st.DrawFn) -> Traffic:
    """Two to five level aircraft within 8 NM horizontally and 2000 ft vertically (the
    split's band and its edge fade), cooperative or passive."""
    n = draw(st.integers(2, 5))
    pos = [[0.0, 0.0, 10000.0]]
    for _ in range(n - 1):
        e, nn = _f(draw, -7, 7) * NM, _f(draw, -7, 7) * NM
        assume(np.hypot(e, nn) > 0.5 * NM)
        pos.append([e, nn, 10000.0 + _f(draw, -2000, 2000) * FT])
    coop = [True] + [draw(st.booleans()) for _ in range(n - 1)]
    return Traffic(
        pos_m=np.array(pos),
        vel_mps=np.array([_vel(draw) for _ in range(n)]),
        acc_mps2=np.zeros((n, 3)),
        cooperative=np.array(coop),
        address=np.arange(1, n + 1),
    )


@settings(max_examples=300, deadline=None)
@given(stack())
def test_split_toward_unfaded_never_moves_further_towards_anyone(traffic: Traffic) -> None:
    """Unfading the pairs on the side the split moves towards can only slow that motion
    (or turn it): ``sign(s_off) * s_on <= |s_off|``; the pair forces are untouched (the
    exact antisymmetry of the cooperative ones with them), and two cooperative aircraft
    alone still split in mirror image."""
    n = len(traffic.pos_m)
    u = np.full(n, 3.0)
    on = replace(PARAMS, split_toward_unfaded=True)
    avo_off, avo_on = avoidance(traffic, PARAMS, u), avoidance(traffic, on, u)
    np.testing.assert_array_equal(avo_on.pair_force, avo_off.pair_force)
    s_off, split_off = vertical_split(traffic, avo_off, PARAMS, u)
    s_on, split_on = vertical_split(traffic, avo_on, on, u)
    np.testing.assert_array_equal(split_on, split_off)
    assert np.all(np.sign(s_off) * s_on <= np.abs(s_off) + 1e-12)
    if n == 2 and traffic.cooperative.all():
        assert s_on[0] == -s_on[1]
