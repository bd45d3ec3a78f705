"""Properties of the logic options of issue 9: the release of pairs that will not conflict,
signing by the predicted miss, the vertical band around the plan, the passive split and
the blended normal near a crossing of two potentials."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

# The example the rotation property test found (tau and s of one pair equal: the
# dominating term, picked at a threshold, flipped under a rotation's rounding).
from test_logic_properties import TIED

from acas_fdm.logic.params import LogicParams, SignBy
from acas_fdm.logic.resolve import Plan, Traffic, avoidance, commands, release_fade, vertical_band
from acas_fdm.logic.sliding import MODE_HORIZONTAL, STATIC_W2
from acas_fdm.units import FT, KT, NM

# The options one at a time: the release, alone or not, over the logic without it.
PARAMS = replace(LogicParams(), release_miss_low=0.0, release_miss_high=0.0)
RELEASE = replace(PARAMS, release_miss_low=1.0, release_miss_high=1.5, release_isolated_only=False)


def pair(hmd_m: float, vmd_m: float = 0.0, coop: bool = True) -> Traffic:
    """Own aircraft at the origin flying north at 450 kt, an intruder 20 NM east flying
    west at 450 kt, offset north by ``hmd_m`` (the predicted miss) and up by ``vmd_m``."""
    v = 450.0 * KT
    return Traffic(
        pos_m=np.array([[0.0, 0.0, 10000.0], [20 * NM, 20 * NM + hmd_m, 10000.0 + vmd_m]]),
        vel_mps=np.array([[0.0, v, 0.0], [-v, 0.0, 0.0]]),
        acc_mps2=np.zeros((2, 3)),
        cooperative=np.array([True, coop]),
        address=np.array([1, 2]),
    )


def with_head_on_threat(t: Traffic) -> Traffic:
    """``t`` and a third cooperative aircraft head-on to the own one, 15 NM ahead."""
    v = 450.0 * KT
    return Traffic(
        pos_m=np.vstack([t.pos_m, [0.0, 15 * NM, 10000.0]]),
        vel_mps=np.vstack([t.vel_mps, [0.0, -v, 0.0]]),
        acc_mps2=np.zeros((3, 3)),
        cooperative=np.array([True, True, True]),
        address=np.array([1, 2, 3]),
    )


def test_release_fade_is_the_predicted_miss_in_h0() -> None:
    h0 = PARAMS.h0_m
    for miss_h0, expected in ((0.0, 1.0), (0.9, 1.0), (1.25, 0.5), (1.5, 0.0), (3.0, 0.0)):
        t = pair(miss_h0 * h0 * np.sqrt(2.0))  # the offset north is seen at 45 deg
        avo = avoidance(t, RELEASE, np.full(2, 3.0))
        fade = release_fade(avo.pairs, RELEASE)
        assert fade is not None
        np.testing.assert_allclose(fade[0, 1], expected, atol=1e-6)
        np.testing.assert_allclose(fade[1, 0], expected, atol=1e-6)


def test_released_pair_has_no_force_and_a_conflict_keeps_all_of_it() -> None:
    u = np.full(2, 3.0)
    far = pair(2.0 * PARAMS.h0_m * np.sqrt(2.0))
    assert avoidance(far, PARAMS, u).force.any()  # the paper's logic pushes it
    assert not avoidance(far, RELEASE, u).force.any()
    hit = pair(0.0)
    np.testing.assert_array_equal(avoidance(hit, RELEASE, u).force, avoidance(hit, PARAMS, u).force)


def test_vertical_miss_releases_too() -> None:
    """2000 ft apart level: the scaled miss is 8 NM = 2 h0, no force at all."""
    t = pair(0.0, vmd_m=2000 * FT)
    assert not avoidance(t, RELEASE, np.full(2, 3.0)).force.any()


def test_release_isolated_only_keeps_crowds() -> None:
    """A third aircraft threatening the own one: the released pair keeps its force."""
    params = replace(RELEASE, release_isolated_only=True)
    t = pair(2.0 * PARAMS.h0_m * np.sqrt(2.0))
    t3 = with_head_on_threat(t)
    u = np.full(3, 3.0)
    assert not avoidance(t, params, u[:2]).pair_force[0, 1].any()
    assert avoidance(t3, params, u).pair_force[0, 1].any()
    assert not avoidance(t3, RELEASE, u).pair_force[0, 1].any()


def test_a_crowd_releases_with_its_own_wider_margin() -> None:
    """``release_crowd_miss_low/high``: in the same crowd, the pair predicted to miss by
    2 h0 keeps its force with a crowd margin of 2.5-3 h0 and is released with 1.5-1.8."""
    params = replace(RELEASE, release_isolated_only=True)
    t = pair(2.0 * PARAMS.h0_m * np.sqrt(2.0))
    t3 = with_head_on_threat(t)
    u = np.full(3, 3.0)
    wide = replace(params, release_crowd_miss_low=2.5, release_crowd_miss_high=3.0)
    kept, whole = avoidance(t3, wide, u).pair_force, avoidance(t3, params, u).pair_force
    assert kept[0, 1].any()
    np.testing.assert_array_equal(kept[0, 1], whole[0, 1])
    np.testing.assert_array_equal(kept[1, 0], whole[1, 0])
    narrow = replace(params, release_crowd_miss_low=1.5, release_crowd_miss_high=1.8)
    got = avoidance(t3, narrow, u).pair_force
    assert not got[0, 1].any() and not got[1, 0].any()
    assert got[0, 2].any()  # the head-on threat of the crowd keeps its force


@st.composite
def passive_pairs(draw: st.DrawFn) -> Traffic:
    def f(lo: float, hi: float) -> float:
        return draw(st.floats(lo, hi, allow_nan=False))

    east, north, up = f(-20, 20) * NM, f(-20, 20) * NM, f(-300, 300)
    pos = np.array([[0.0, 0.0, 10000.0], [east, north, 10000.0 + up]])
    assume(np.hypot(pos[1, 0], pos[1, 1]) > 0.5 * NM)
    vel = []
    for _ in range(2):
        hdg, spd = f(0.0, 2 * np.pi), f(250.0, 500.0) * KT
        vel.append([spd * np.sin(hdg), spd * np.cos(hdg), 0.0])
    return Traffic(
        pos_m=pos,
        vel_mps=np.array(vel),
        acc_mps2=np.zeros((2, 3)),
        cooperative=np.array([True, False]),
        address=np.array([1, 2]),
    )


# Found by the property below (a random seed of the README's test command): a passive
# intruder 0.75 NM away, 7 s before the closest approach; the flee share, away from where
# the intruder is, pointed towards where it will be.
FLEE_TOWARDS_THE_MISS = Traffic(
    pos_m=np.array([[0.0, 0.0, 10000.0], [-1389.0, 0.0, 10057.0]]),
    vel_mps=np.array([[0.0, 128.61111111, 0.0], [183.34578772, 87.61746364, 0.0]]),
    acc_mps2=np.zeros((2, 3)),
    cooperative=np.array([True, False]),
    address=np.array([1, 2]),
)


@settings(max_examples=500, deadline=None)
@given(passive_pairs(), st.sampled_from([0.0, 0.3]))
@example(FLEE_TOWARDS_THE_MISS, 0.3)
def test_passive_by_miss_never_reduces_the_predicted_miss(t: Traffic, blend: float) -> None:
    """Against a passive intruder the horizontal force has no component towards where
    the intruder will be at the closest point of approach (full responsibility)."""
    params = replace(PARAMS, passive_by_miss=True, repulsive_blend_rad=blend)
    avo = avoidance(t, params, np.full(2, 3.0))
    f = avo.pair_force[0, 1]
    assume(avo.mode[0, 1] == MODE_HORIZONTAL and np.linalg.norm(f) > 0.0)
    r = t.pos_m[1, :2] - t.pos_m[0, :2]
    w = t.vel_mps[1, :2] - t.vel_mps[0, :2]
    tc = max(-float(r @ w) / float(w @ w), 0.0) if float(w @ w) > STATIC_W2 else 0.0
    m = r + w * tc
    assert float(f[:2] @ -m) >= -1e-9 * np.linalg.norm(f) * np.linalg.norm(m)


@settings(max_examples=300, deadline=None)
@given(
    st.floats(-3000.0, 3000.0),
    st.floats(-20.0, 20.0),
    st.floats(-3.0, 3.0),
    st.floats(-2000.0, 2000.0),
    st.floats(200.0, 3000.0),
)
def test_vertical_band_keeps_within_the_planned_altitudes(
    dz_ft: float, vz: float, az: float, climb_ft: float, band_ft: float
) -> None:
    """Whatever the avoidance asks, the vertical speed the command leads to (within the
    vertical time constant) is at most the edge's rate plus the gain times the room left."""
    params = replace(PARAMS, vertical_band_m=band_ft * FT)
    z0, z_plan = 10000.0, 10000.0 + climb_ft * FT
    t = Traffic(
        pos_m=np.array([[0.0, 0.0, z_plan + dz_ft * FT]]),
        vel_mps=np.array([[200.0, 0.0, vz]]),
        acc_mps2=np.zeros((1, 3)),
        cooperative=np.array([True]),
        address=np.array([1]),
    )
    plan = Plan(
        target_m=np.array([[1e6, 0.0, z_plan]]),
        has_target=np.array([True]),
        speed_mps=np.array([200.0]),
        planned_vs_mps=np.array([10.0]),
        planned_alt_m=np.array([z_plan]),
        start_alt_m=np.array([z0]),
    )
    avo = avoidance(t, params, np.full(1, 3.0))
    out = vertical_band(np.array([[0.0, 0.0, az]]), t, plan, params, avo)
    vz_next = vz + out[0, 2] * params.att_vs_time_constant_s
    z = z_plan + dz_ft * FT
    hi = max(z0, z_plan) + band_ft * FT
    lo = min(z0, z_plan) - band_ft * FT
    gain = params.att_alt_gain_per_s
    # The plan is at its target: it does not move, nor do the edges. Beyond an edge the
    # excursion stops growing (the way back is the attraction's).
    assert vz_next <= gain * max(hi - z, 0.0) + 1e-9
    assert vz_next >= gain * min(lo - z, 0.0) - 1e-9
    inside = lo <= z <= hi
    free = vz + az * params.att_vs_time_constant_s
    if inside and gain * (lo - z) <= free <= gain * (hi - z):
        assert out[0, 2] == az  # inside and not heading out too fast: untouched


def test_commands_hold_an_aircraft_at_the_band_edge() -> None:
    """A co-altitude head-on pair splitting: nobody is commanded beyond plan + band."""
    params = replace(PARAMS, vertical_band_m=500 * FT)
    v = 450.0 * KT
    t = Traffic(
        pos_m=np.array([[0.0, 0.0, 10000.0 + 500 * FT], [0.0, 6 * NM, 10000.0 - 500 * FT]]),
        vel_mps=np.array([[0.0, v, 0.0], [0.0, -v, 0.0]]),
        acc_mps2=np.zeros((2, 3)),
        cooperative=np.array([True, True]),
        address=np.array([1, 2]),
    )
    plan = Plan(
        target_m=np.array([[0.0, 100 * NM, 10000.0], [0.0, -100 * NM, 10000.0]]),
        has_target=np.array([True, True]),
        speed_mps=np.array([v, v]),
        planned_vs_mps=np.array([10.0, 10.0]),
        planned_alt_m=np.array([10000.0, 10000.0]),
        start_alt_m=np.array([10000.0, 10000.0]),
    )
    free, _ = commands(t, replace(plan, planned_alt_m=None), params, np.full(2, 3.0))
    held, _ = commands(t, plan, params, np.full(2, 3.0))
    assert free[0, 2] > 0.0 > free[1, 2]  # the split: the upper one climbs, the lower descends
    np.testing.assert_allclose(held[:, 2], 0.0, atol=1e-12)  # at the edge: held level


def _rotated(t: Traffic, angle: float) -> Traffic:
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return replace(t, pos_m=t.pos_m @ rot.T, vel_mps=t.vel_mps @ rot.T, acc_mps2=t.acc_mps2 @ rot.T)


def test_blended_normal_is_continuous_where_two_terms_cross() -> None:
    """Moving the second intruder of TIED across the crossing of its tau and s (60 m in
    10 cm steps): the dominating term's force jumps by more than 1 m/s^2 there, the
    blended one changes smoothly."""
    u = np.full(3, 3.0)

    def largest_step(blend: float) -> float:
        params = replace(PARAMS, normal_blend=blend)
        forces = []
        for dy in np.linspace(-30.0, 30.0, 601):
            t = replace(TIED, pos_m=TIED.pos_m + np.array([[0, 0, 0], [0, dy, 0], [0, 0, 0]]))
            forces.append(avoidance(t, params, u).force[2])
        return float(np.abs(np.diff(np.array(forces), axis=0)).max())

    assert largest_step(0.0) > 1.0  # the test can fail: the paper's normal jumps
    assert largest_step(0.05) < 0.01


def test_miss_signing_keeps_cooperative_pairs_symmetrical() -> None:
    params = replace(PARAMS, sign_by=SignBy.MISS, passive_by_miss=True)
    t = pair(1.0 * NM)
    avo = avoidance(t, params, np.full(2, 3.0))
    np.testing.assert_allclose(avo.pair_force[1, 0], -avo.pair_force[0, 1], atol=1e-12)
    assert avo.pair_force[0, 1].any()


@settings(max_examples=2000, deadline=None)
@given(st.floats(0.0, 2 * np.pi))
@example(1.0)
def test_tied_example_rotation_invariance(angle: float) -> None:
    params = replace(PARAMS, normal_blend=0.05)
    a = avoidance(TIED, params, np.full(3, 3.0))
    b = avoidance(_rotated(TIED, angle), params, np.full(3, 3.0))
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(b.force, a.force @ rot.T, atol=1e-6)
