"""Properties of the SFF logic: symmetry of cooperative forces, orthogonality to the
gradient, invariances, potential shape and the analytic gradient."""

from __future__ import annotations

import os
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from acas_fdm.logic.field import PairParameters, pair_parameters, potential, potential_terms
from acas_fdm.logic.params import LevelOff, LogicParams, Resolver, SignBy, ThresholdRule, TieBreak
from acas_fdm.logic.resolve import Traffic, avoidance, vertical_split
from acas_fdm.logic.sliding import split_senses
from acas_fdm.units import FT, KT, NM

PARAMS = LogicParams()
U_MAX = 3.0


def coords(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


@st.composite
def fleets(draw: st.DrawFn, n_min: int = 2, n_max: int = 5) -> Traffic:
    n = draw(st.integers(n_min, n_max))
    pos = np.array(
        [
            [draw(coords(-30 * NM, 30 * NM)), draw(coords(-30 * NM, 30 * NM)),
             draw(coords(25000 * FT, 35000 * FT))]
            for _ in range(n)
        ]
    )  # fmt: skip
    vel = []
    for _ in range(n):
        hdg = draw(coords(0.0, 2 * np.pi))
        spd = draw(coords(250 * KT, 500 * KT))
        vz = draw(st.sampled_from([0.0, draw(coords(-20.0, 20.0))]))
        vel.append([spd * np.sin(hdg), spd * np.cos(hdg), vz])
    acc = np.array(
        [[draw(coords(-2, 2)), draw(coords(-2, 2)), draw(coords(-1, 1))] for _ in range(n)]
    )
    addr = np.array(draw(st.lists(st.integers(0, 0xFFFFFF), min_size=n, max_size=n, unique=True)))
    coop = np.array([draw(st.booleans()) for _ in range(n)])
    # Keep aircraft apart: the logic is not asked about coincident points.
    d = np.linalg.norm(pos[:, None, :2] - pos[None, :, :2], axis=-1) + np.eye(n) * 1e9
    assume(d.min() > 0.5 * NM)
    return Traffic(pos_m=pos, vel_mps=np.array(vel), acc_mps2=acc, cooperative=coop, address=addr)


def option_params() -> st.SearchStrategy[LogicParams]:
    return st.builds(
        lambda sign, tie, lvl, rule, rng, rel, blend, by_miss, gap: replace(
            PARAMS, sign_by=sign, tie_break=tie, level_off=lvl, threshold_rule=rule,
            range_m=rng * NM, release_miss_low=rel[0], release_miss_high=rel[1],
            release_isolated_only=rel[2], normal_blend=blend, passive_by_miss=by_miss,
            release_vertical_gap=gap,
        ),
        st.sampled_from(list(SignBy)),
        st.sampled_from(list(TieBreak)),
        st.sampled_from(list(LevelOff)),
        st.sampled_from(list(ThresholdRule)),
        st.floats(20.0, 60.0),
        st.sampled_from([(0.0, 0.0, False), (1.0, 1.5, True), (1.0, 1.5, False), (0.5, 2.5, True)]),
        st.sampled_from([0.0, 0.05, 0.2]),
        st.booleans(),
        st.booleans(),
    )  # fmt: skip


def umax(n: int) -> np.ndarray:
    return np.full(n, U_MAX)


@settings(max_examples=300, deadline=None)
@given(fleets(), option_params())
def test_cooperative_pair_forces_are_symmetrical(traffic: Traffic, params: LogicParams) -> None:
    """For every cooperative pair F_ji = -F_ij, each computed from its own view only."""
    coop = np.ones(len(traffic.pos_m), dtype=bool)
    t = replace(traffic, cooperative=coop)
    avo = avoidance(t, params, umax(len(coop)))
    np.testing.assert_allclose(avo.pair_force, -avo.pair_force.transpose(1, 0, 2), atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(fleets(n_min=2, n_max=2), option_params())
def test_pair_force_from_own_view_only(traffic: Traffic, params: LogicParams) -> None:
    """Each aircraft of a pair, computing alone from the picture (its own row first),
    gets the opposite of what the other computes: no shared intermediate state."""
    t = replace(traffic, cooperative=np.array([True, True]))
    f_01 = avoidance(t, params, umax(2)).pair_force[0, 1]
    swapped = Traffic(
        pos_m=t.pos_m[::-1].copy(),
        vel_mps=t.vel_mps[::-1].copy(),
        acc_mps2=t.acc_mps2[::-1].copy(),
        cooperative=t.cooperative[::-1].copy(),
        address=t.address[::-1].copy(),
    )
    f_10 = avoidance(swapped, params, umax(2)).pair_force[0, 1]
    np.testing.assert_allclose(f_10, -f_01, atol=1e-9)


@settings(max_examples=300, deadline=None)
@given(fleets())
def test_sliding_force_is_tangent_with_norm_u(traffic: Traffic) -> None:
    """Sliding forces (the paper's level-off as a tangent projection, and every
    horizontal force) lie in the tangent plane and have the norm of U."""
    # Without the release (its fade scales the norm; tested in test_logic_options.py).
    params = replace(
        PARAMS, level_off=LevelOff.TANGENT, repulsive_blend_rad=0.0, release_miss_high=0.0
    )
    avo = avoidance(traffic, params, np.full(len(traffic.pos_m), 1e6))
    f = avo.pair_force
    n = avo.potential.normal
    active = avo.potential.active & traffic.cooperative[:, None] & avo.pair_force.any(axis=-1)
    # The only threatened pairs without a force are the diverging ones.
    silent = avo.potential.active & traffic.cooperative[:, None] & ~avo.pair_force.any(axis=-1)
    assert np.all(avo.pairs.q[silent] > 0.0)
    dots = np.einsum("ijk,ijk->ij", f, n)
    assert np.all(np.abs(dots[active]) <= 1e-9 * (1 + avo.potential.u[active]))
    norms = np.linalg.norm(f, axis=-1)
    np.testing.assert_allclose(norms[active], avo.potential.u[active], rtol=1e-9)


@settings(max_examples=200, deadline=None)
@given(fleets(), st.floats(0.0, 1.2))
def test_repulsive_blend_tilts_away_from_the_intruder(traffic: Traffic, blend: float) -> None:
    """With a blend angle b the horizontal force keeps norm U, makes angle b with the
    tangent plane and points away from the intruder (F . grad U <= 0)."""
    params = replace(
        PARAMS, repulsive_blend_rad=blend, adaptive_blend_rad=0.0, release_miss_high=0.0
    )
    avo = avoidance(traffic, params, np.full(len(traffic.pos_m), 1e6))
    active = avo.potential.active & traffic.cooperative[:, None] & (avo.mode != 3)
    active &= avo.pair_force.any(axis=-1)  # diverging pairs exert none (ignore_diverging)
    f = avo.pair_force
    n = avo.potential.normal.copy()
    n[..., 2] = 0.0  # the blend flees horizontally
    nn = np.linalg.norm(n, axis=-1)
    ok = active & (nn > 1e-6)
    u = avo.potential.u[ok]
    np.testing.assert_allclose(np.linalg.norm(f, axis=-1)[ok], u, rtol=1e-9)
    along = np.einsum("ijk,ijk->ij", f, n)[ok] / nn[ok]
    assert np.all(along <= 1e-9 * (1 + u))


@settings(max_examples=100, deadline=None)
@given(fleets(n_min=3, n_max=5), st.randoms(use_true_random=False))
def test_permutation_invariance(traffic: Traffic, rnd: object) -> None:
    n = len(traffic.pos_m)
    perm = np.random.default_rng(n).permutation(n)
    a = avoidance(traffic, PARAMS, umax(n)).force
    t2 = Traffic(
        pos_m=traffic.pos_m[perm], vel_mps=traffic.vel_mps[perm], acc_mps2=traffic.acc_mps2[perm],
        cooperative=traffic.cooperative[perm], address=traffic.address[perm],
    )  # fmt: skip
    b = avoidance(t2, PARAMS, umax(n)).force
    np.testing.assert_allclose(b, a[perm], atol=1e-9)


# The example that failed (hypothesis 6.177, CI): a passive aircraft flying exactly as the
# cooperative one (w ~ 1e-43) decided by the sign of q's rounding whether the cooperative one
# had "another threat", which switched its release of a third pair on and off under a 3 m
# translation. The crowd's test now judges diverging as the avoidance does (q beyond the
# guard), whatever the rounding.
FORMATION = Traffic(
    pos_m=np.array(
        [[-7458.0, -4460.0, 7620.0], [-13357.0, -92.0, 7620.0],
         [-1.77204633e-16, 2670.0, 7902.0], [0.0, 1552.0, 10668.0]]
    ),
    vel_mps=np.array(
        [[-194.498241, -167.986411, 20.0], [0.0, 129.0, 0.0], [0.0, 129.0, 0.0],
         [1.80767502e-43, 129.0, 0.0]]
    ),
    acc_mps2=np.zeros((4, 3)),
    cooperative=np.array([False, False, False, True]),
    address=np.array([0, 1, 2, 3]),
)  # fmt: skip


@settings(max_examples=100, deadline=None)
@given(fleets(), coords(-50 * NM, 50 * NM), coords(-50 * NM, 50 * NM), coords(-3000.0, 3000.0))
@example(FORMATION, 3.0, 0.0, 0.0)
def test_translation_invariance(traffic: Traffic, dx: float, dy: float, dz: float) -> None:
    n = len(traffic.pos_m)
    a = avoidance(traffic, PARAMS, umax(n)).force
    t2 = replace(traffic, pos_m=traffic.pos_m + np.array([dx, dy, dz]))
    b = avoidance(t2, PARAMS, umax(n)).force
    np.testing.assert_allclose(b, a, atol=1e-6)


# Issue 9: the rotation invariance is to hold on 20,000 examples; the suite runs 1000, and
# ROTATION_EXAMPLES=20000 python3 -m pytest tests/test_logic_properties.py -k rotation runs
# the 20,000.
ROTATION_EXAMPLES = int(os.environ.get("ROTATION_EXAMPLES", "1000"))
# The example that failed with the dominating term's normal alone (tau and s of the pair
# (2, 1) equal: which one dominates flipped under the rotation's rounding).
TIED = Traffic(
    pos_m=np.array([[0.0, 927.0, 7620.0], [965.0, 0.0, 7620.0], [0.0, 0.0, 7620.0]]),
    vel_mps=np.array([[0.0, 129.0, 0.0], [-147.6743383, 43.68397656, 0.0], [0.0, 129.0, 0.0]]),
    acc_mps2=np.zeros((3, 3)),
    cooperative=np.array([False, False, True]),
    address=np.array([0, 1, 2]),
)


# The second one: formation flight (every velocity equal), a passive intruder exactly abeam of
# the cooperative aircraft; the rules-of-the-air tie-break had no component along l there and
# its sign was rounding's (now decided a little ahead: sliding.TIE_AHEAD).
ABEAM = Traffic(
    pos_m=np.array(
        [[0.0, 0.0, 7620.0], [0.0, 1760.0, 7620.0], [1537.0, 1760.0, 7620.0],
         [1760.0, 405.0, 7620.0], [927.0, 0.0, 7620.0]]
    ),
    vel_mps=np.tile([0.0, 129.0, 0.0], (5, 1)),
    acc_mps2=np.zeros((5, 3)),
    cooperative=np.array([False, False, True, False, False]),
    address=np.array([0, 1, 4, 3, 2]),
)  # fmt: skip


@settings(max_examples=ROTATION_EXAMPLES, deadline=None)
@given(fleets(), coords(0.0, 2 * np.pi))
@example(TIED, 1.0)
@example(ABEAM, 3.0)
def test_rotation_about_vertical_invariance(traffic: Traffic, angle: float) -> None:
    n = len(traffic.pos_m)
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    a = avoidance(traffic, PARAMS, umax(n))
    t2 = replace(
        traffic,
        pos_m=traffic.pos_m @ rot.T,
        vel_mps=traffic.vel_mps @ rot.T,
        acc_mps2=traffic.acc_mps2 @ rot.T,
    )
    b = avoidance(t2, PARAMS, umax(n))
    # Ties decide by a threshold: compare only where both sides agree they are no tie.
    same_mode = (a.mode == b.mode).all()
    assume(same_mode)
    np.testing.assert_allclose(b.force, a.force @ rot.T, atol=1e-6)


def _pp_for(p_values: dict[str, float]) -> PairParameters:
    """A 2-aircraft head-on fixture and its parameters."""
    pos = np.array([[0.0, 0.0, 10000.0], [p_values["d"], 0.0, 10000.0]])
    vel = np.array([[200.0, 0.0, 0.0], [-200.0, 0.0, 0.0]])
    return pair_parameters(pos, vel, PARAMS)


@given(st.floats(1.01, 30.0), st.floats(1.5, 12.0))
def test_potential_zero_beyond_threshold_and_increasing_inwards(x: float, k: float) -> None:
    params = replace(PARAMS, threshold_rule=ThresholdRule.EXPLICIT, ratio_k=k)

    # A pair that is only distance-threatened: tangent geometry, no closing, no s.
    def u_at(dist_m: float) -> float:
        pos = np.array([[0.0, 0.0, 0.0], [dist_m, 0.0, 0.0]])
        vel = np.array([[0.0, 200.0, 0.0], [0.0, 200.0, 0.0]])
        pp = pair_parameters(pos, vel, params)
        return float(potential_terms(pp, params, np.ones((2, 2)))[0, 1].max())

    h0 = params.h0_m
    if x > k:
        assert u_at(x * h0) == 0.0
    else:
        assert u_at(x * h0) >= 0.0
        assert u_at(0.99 * x * h0 + 0.01 * h0) > u_at(x * h0) or u_at(x * h0) == 0.0
    assert u_at(0.9 * h0) == np.inf  # protection volume


@settings(max_examples=300, deadline=None)
@given(fleets(n_min=2, n_max=2))
def test_analytic_gradient_matches_finite_differences(traffic: Traffic) -> None:
    """grad U (dominating term, wrt own position) against central differences."""
    vis = np.ones((2, 2), dtype=bool) & ~np.eye(2, dtype=bool)
    scale = np.ones((2, 2))
    pp = pair_parameters(traffic.pos_m, traffic.vel_mps, PARAMS)
    pot = potential(pp, PARAMS, traffic.vel_mps, scale, np.full(2, np.inf), vis)
    u0 = pot.u_raw[0, 1]
    assume(0.0 < u0 < np.inf)
    dom = pot.dominant[0, 1]
    fd = np.zeros(3)
    for k in range(3):
        h = 0.05 if k < 2 else 0.05 / PARAMS.rho  # metres: the vertical axis is scaled
        vals = []
        for sgn in (1.0, -1.0):
            pos = traffic.pos_m.copy()
            pos[0, k] += sgn * h
            pp2 = pair_parameters(pos, traffic.vel_mps, PARAMS)
            terms = potential_terms(pp2, PARAMS, scale)[0, 1]
            vals.append(terms[dom])
        assume(all(np.isfinite(vals)) and all(v > 0 for v in vals))
        fd[k] = (vals[0] - vals[1]) / (2 * h)
    g = pot.grad[0, 1]
    np.testing.assert_allclose(g, fd, rtol=1e-4, atol=1e-9 * max(1.0, np.abs(fd).max()))


def test_tau_of_a_head_on_at_10_nm_450_kt_each_is_40_s() -> None:
    pos = np.array([[-5 * NM, 0.0, 10000.0], [5 * NM, 0.0, 10000.0]])
    vel = np.array([[450 * KT, 0.0, 0.0], [-450 * KT, 0.0, 0.0]])
    pp = pair_parameters(pos, vel, PARAMS)
    assert pp.tau[0, 1] == pytest.approx(40.0)
    assert pp.tau[1, 0] == pytest.approx(40.0)
    # Time spacing: each reaches the other's position in 80 s.
    assert pp.s[0, 1] == pytest.approx(80.0)
    assert pp.d[0, 1] == pytest.approx(10 * NM)


def test_time_spacing_small_in_overtaking_large_in_head_on() -> None:
    pos = np.array([[0.0, 0.0, 10000.0], [8 * NM, 0.0, 10000.0]])
    over = pair_parameters(pos, np.array([[480 * KT, 0, 0], [380 * KT, 0, 0.0]]), PARAMS)
    head = pair_parameters(pos, np.array([[480 * KT, 0, 0], [-380 * KT, 0, 0.0]]), PARAMS)
    assert over.s[0, 1] < over.tau[0, 1]  # overtaking: s is the significant parameter
    assert head.tau[0, 1] < head.s[0, 1]  # head-on: tau is


def test_head_on_tie_both_turn_right_mirror_images() -> None:
    pos = np.array([[-15 * NM, 0.0, 10000.0], [15 * NM, 0.0, 10000.0]])
    vel = np.array([[450 * KT, 0.0, 0.0], [-450 * KT, 0.0, 0.0]])
    t = Traffic(pos_m=pos, vel_mps=vel, acc_mps2=np.zeros((2, 3)),
                cooperative=np.array([True, True]), address=np.array([1, 2]))  # fmt: skip
    f = avoidance(t, PARAMS, umax(2)).force
    assert f[0, 1] < 0.0 < f[1, 1]  # eastbound pushed south (its right), westbound north
    np.testing.assert_allclose(f[0], -f[1])


def test_in_trail_tie_separates_laterally_with_either_tie_break() -> None:
    pos = np.array([[0.0, 0.0, 10000.0], [6 * NM, 0.0, 10000.0]])
    vel = np.array([[480 * KT, 0.0, 0.0], [380 * KT, 0.0, 0.0]])
    for tie in TieBreak:
        t = Traffic(pos_m=pos, vel_mps=vel, acc_mps2=np.zeros((2, 3)),
                    cooperative=np.array([True, True]), address=np.array([5, 9]))  # fmt: skip
        f = avoidance(t, replace(PARAMS, tie_break=tie), umax(2)).force
        assert abs(f[0, 1]) > 0.1 and np.sign(f[0, 1]) == -np.sign(f[1, 1])


def test_passive_intruder_only_own_avoids_with_double_eta() -> None:
    pos = np.array([[-15 * NM, 0.0, 10000.0], [15 * NM, 0.0, 10000.0]])
    vel = np.array([[450 * KT, 0.0, 0.0], [-450 * KT, 0.0, 0.0]])
    coop = Traffic(pos_m=pos, vel_mps=vel, acc_mps2=np.zeros((2, 3)),
                   cooperative=np.array([True, True]), address=np.array([1, 2]))  # fmt: skip
    mixed = replace(coop, cooperative=np.array([True, False]))
    big = np.full(2, 1e6)
    u_coop = avoidance(coop, PARAMS, big).potential.u[0, 1]
    avo = avoidance(mixed, PARAMS, big)
    assert avo.potential.u[0, 1] == pytest.approx(2.0 * u_coop)
    assert np.all(avo.force[1] == 0.0)  # the passive aircraft does not avoid
    assert avo.force[0, 1] < 0.0  # rules of the air: turn right


@pytest.mark.parametrize(
    ("params", "vz_mps"),
    [
        # The paper's rule: climbing = faster than vs_threshold_mps (500 ft/min).
        (replace(PARAMS, vertical_split_rate_mps=0.0), 10.0),
        # With the vertical split on, a cooperative climber levels off above the split's
        # threshold (2100 ft/min); slower vertical conflicts are the split's.
        (PARAMS, 15.0),
    ],
    ids=["paper", "split-on"],
)
def test_climber_levels_off_and_other_gets_opposite_force(
    params: LogicParams, vz_mps: float
) -> None:
    pos = np.array([[0.0, 0.0, 30000 * FT], [10 * NM, 0.0, 32000 * FT]])
    vel = np.array([[230.0, 0.0, vz_mps], [-230.0, 0.0, 0.0]])
    t = Traffic(pos_m=pos, vel_mps=vel, acc_mps2=np.zeros((2, 3)),
                cooperative=np.array([True, True]), address=np.array([1, 2]))  # fmt: skip
    avo = avoidance(t, params, umax(2))
    assert avo.pair_force[0, 1, 2] < 0.0 < avo.pair_force[1, 0, 2]


def test_no_avoidance_beyond_range_and_with_resolver_none() -> None:
    pos = np.array([[-15 * NM, 0.0, 10000.0], [15 * NM, 0.0, 10000.0]])
    vel = np.array([[450 * KT, 0.0, 0.0], [-450 * KT, 0.0, 0.0]])
    t = Traffic(pos_m=pos, vel_mps=vel, acc_mps2=np.zeros((2, 3)),
                cooperative=np.array([True, True]), address=np.array([1, 2]))  # fmt: skip
    assert np.all(avoidance(t, replace(PARAMS, range_m=20 * NM), umax(2)).force == 0.0)
    assert np.all(avoidance(t, replace(PARAMS, resolver=Resolver.NONE), umax(2)).force == 0.0)
    rep = avoidance(t, replace(PARAMS, resolver=Resolver.REPULSIVE), umax(2)).force
    assert rep[0, 0] < 0.0 and abs(rep[0, 1]) < 1e-9  # flee: straight back, no turn


# Vertical split (LogicParams.vertical_split_rate_mps): odd senses, a pair alone splits in
# mirror image, the decision does not depend on vertical speeds (no chatter), invariances.


def _all_cooperative(traffic: Traffic) -> Traffic:
    return replace(traffic, cooperative=np.ones(len(traffic.pos_m), dtype=bool))


@settings(max_examples=200, deadline=None)
@given(fleets(n_min=2, n_max=6))
def test_split_senses_are_odd(traffic: Traffic) -> None:
    r = traffic.pos_m[None, :, :] - traffic.pos_m[:, None, :]
    sen = split_senses(r, traffic.address)
    off = ~np.eye(len(r), dtype=bool)
    np.testing.assert_array_equal(sen[off], -sen.T[off])
    assert set(np.unique(sen[off])) <= {-1.0, 1.0}


@st.composite
def close_pairs(draw: st.DrawFn) -> Traffic:
    """Two cooperative aircraft 3-12 NM apart horizontally, within 600 m vertically,
    any headings and vertical speeds below the split's climbing threshold."""
    dist = draw(coords(3 * NM, 12 * NM))
    brg = draw(coords(0.0, 2 * np.pi))
    dz = draw(st.sampled_from([0.0, draw(coords(-600.0, 600.0))]))
    pos = np.array([[0.0, 0.0, 9000.0], [dist * np.sin(brg), dist * np.cos(brg), 9000.0 + dz]])
    vel = []
    for _ in range(2):
        hdg = draw(coords(0.0, 2 * np.pi))
        spd = draw(coords(250 * KT, 500 * KT))
        vel.append([spd * np.sin(hdg), spd * np.cos(hdg), draw(coords(-10.0, 10.0))])
    addr = np.array(draw(st.lists(st.integers(0, 0xFFFFFF), min_size=2, max_size=2, unique=True)))
    return Traffic(
        pos_m=pos, vel_mps=np.array(vel), acc_mps2=np.zeros((2, 3)),
        cooperative=np.array([True, True]), address=addr,
    )  # fmt: skip


def _swapped(t: Traffic) -> Traffic:
    return Traffic(
        pos_m=t.pos_m[::-1].copy(), vel_mps=t.vel_mps[::-1].copy(),
        acc_mps2=t.acc_mps2[::-1].copy(), cooperative=t.cooperative[::-1].copy(),
        address=t.address[::-1].copy(),
    )  # fmt: skip


@settings(max_examples=300, deadline=None)
@given(close_pairs())
def test_pair_alone_splits_in_mirror_image(t: Traffic) -> None:
    """Two cooperative aircraft: both split or neither, with opposite senses, the upper
    one up; each computing from its own view (own row first) gets the same."""
    sense, splitting = vertical_split(t, avoidance(t, PARAMS, umax(2)), PARAMS, umax(2))
    assert splitting[0] == splitting[1]
    assume(splitting[0])
    assert sense[0] == -sense[1]
    dz = t.pos_m[1, 2] - t.pos_m[0, 2]
    fade = (PARAMS.vertical_split_band_m - abs(dz)) / (
        PARAMS.vertical_split_band_m - PARAMS.vertical_split_fade_m
    )
    assert abs(sense[0]) == pytest.approx(min(fade, 1.0), rel=1e-12)
    if abs(dz) > 1.0:
        assert np.sign(sense[1]) == np.sign(dz)
    else:  # an exact tie: the lower address goes down
        assert sense[int(np.argmin(t.address))] < 0.0
    sw = _swapped(t)
    s2, _ = vertical_split(sw, avoidance(sw, PARAMS, umax(2)), PARAMS, umax(2))
    assert s2[0] == sense[1] and s2[1] == sense[0]


@settings(max_examples=150, deadline=None)
@given(
    fleets(n_min=2, n_max=6),
    st.lists(coords(-10.0, 10.0), min_size=6, max_size=6),
    st.lists(coords(-10.0, 10.0), min_size=6, max_size=6),
)
def test_split_does_not_depend_on_vertical_speeds(
    traffic: Traffic, vz1: list[float], vz2: list[float]
) -> None:
    """The threats and weights are judged in level flight: changing the vertical speeds
    (below the split's climbing threshold, so no pair turns into a level-off) changes
    neither who splits nor the sense."""
    t = _all_cooperative(traffic)
    n = len(t.pos_m)
    vel = t.vel_mps.copy()
    vel[:, 2] = vz1[:n]
    t = replace(t, vel_mps=vel)
    a = vertical_split(t, avoidance(t, PARAMS, umax(n)), PARAMS, umax(n))
    vel = t.vel_mps.copy()
    vel[:, 2] = vz2[:n]
    t2 = replace(t, vel_mps=vel)
    b = vertical_split(t2, avoidance(t2, PARAMS, umax(n)), PARAMS, umax(n))
    np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_allclose(a[0], b[0], atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(fleets(n_min=3, n_max=6), coords(-50 * NM, 50 * NM), coords(-3000.0, 3000.0))
def test_split_permutation_and_translation_invariance(
    traffic: Traffic, dx: float, dz: float
) -> None:
    n = len(traffic.pos_m)
    sense, splitting = vertical_split(traffic, avoidance(traffic, PARAMS, umax(n)), PARAMS, umax(n))
    perm = np.random.default_rng(n).permutation(n)
    t2 = Traffic(
        pos_m=traffic.pos_m[perm] + np.array([dx, 0.0, dz]), vel_mps=traffic.vel_mps[perm],
        acc_mps2=traffic.acc_mps2[perm], cooperative=traffic.cooperative[perm],
        address=traffic.address[perm],
    )  # fmt: skip
    s2, sp2 = vertical_split(t2, avoidance(t2, PARAMS, umax(n)), PARAMS, umax(n))
    # Exact altitude ties (address tie-break) survive a translation; thresholds may
    # flip by rounding: compare where both agree on who splits.
    assume((sp2 == splitting[perm]).all())
    np.testing.assert_allclose(s2, sense[perm], atol=1e-9)
