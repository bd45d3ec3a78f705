"""The along-track force an airliner cannot fly, turned across its track (issue 9, round
45): ``reaim_along``, ``reaim_share``, ``reaim_passive_only``, ``reaim_tie_h0`` and the
guidance's ``along_track_room``."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from acas_fdm.aircraft import load_type
from acas_fdm.dynamics.base import FleetState
from acas_fdm.guidance import EnvelopeArrays, GuidanceParams, along_track_room
from acas_fdm.io import load_scenario
from acas_fdm.logic.params import AlongReaim, LogicParams, Resolver
from acas_fdm.logic.resolve import Traffic, avoidance, reaim_along
from acas_fdm.scenario import Model
from acas_fdm.simulation import run
from acas_fdm.units import FT, KT, NM

V = 450.0 * KT
Z0 = 33000.0 * FT
OFF = LogicParams(reaim_along=AlongReaim.NONE)
ENV = LogicParams(
    reaim_along=AlongReaim.ENVELOPE, reaim_share=1.0, reaim_passive_only=False, reaim_miss_h0=0.0
)
ENV_P = replace(ENV, reaim_passive_only=True)
VEL_J = [V * np.sqrt(0.5), V * np.sqrt(0.5), 0.0]


def _crossing(coop: bool, room: tuple[float, float] | None) -> Traffic:
    """Own aircraft flying north at V; the intruder 7 NM west and 7 NM north, flying
    north-east at V, 300 ft above: it crosses ahead from the left (the straight lines miss
    by 3.80 NM, 0.95 h0), and the sliding force asks own aircraft for a speed change (along
    its track: braking)."""
    pos = np.array([[0.0, 0.0, Z0], [-7.0 * NM, 7.0 * NM, Z0 + 300.0 * FT]])
    vel = np.array([[0.0, V, 0.0], VEL_J])
    return Traffic(
        pos_m=pos,
        vel_mps=vel,
        acc_mps2=np.zeros((2, 3)),
        cooperative=np.array([True, coop]),
        address=np.array([1, 2]),
        along_room_mps2=None if room is None else np.array([room, room], dtype=float),
    )


def _force(coop: bool, room: tuple[float, float] | None, params: LogicParams) -> np.ndarray:
    return avoidance(_crossing(coop, room), params, np.full(2, 3.0)).force


NO_ROOM = (0.0, 0.0)


def test_off_or_without_a_room_the_forces_are_the_defaults_bit_for_bit() -> None:
    best = _force(False, NO_ROOM, OFF)
    # reaim_along on, but no room given (the simulation gives none when it is off).
    np.testing.assert_array_equal(_force(False, None, ENV), best)
    # Room enough for every along-track part: nothing to turn.
    np.testing.assert_array_equal(_force(False, (10.0, 10.0), ENV), best)


def test_a_force_along_the_track_with_no_room_turns_across_it_away_from_the_miss() -> None:
    u = np.full(2, 3.0)
    best = avoidance(_crossing(False, None), OFF, u)
    f = best.force[0]
    assert abs(f[1]) > 2.0 * abs(f[0])  # mostly along the own track (north)
    got = avoidance(_crossing(False, (0.0, 0.0)), ENV, u)
    g = got.force[0]
    assert g[1] == 0.0  # no along-track part left: the aircraft can fly none
    # Where the intruder will be at the closest point of approach: the own aircraft turns
    # away from it.
    r = np.array([-7.0 * NM, 7.0 * NM])
    w = np.array(VEL_J[:2]) - np.array([0.0, V])
    t = -(r @ w) / (w @ w)
    m = r + w * t
    assert np.sign(g[0]) == -np.sign(m[0])
    assert abs(g[0]) > 0.0
    assert np.hypot(*g[:2]) <= np.hypot(*f[:2]) * (1.0 + 1e-12)  # the norm never grows
    np.testing.assert_array_equal(got.pair_force, best.pair_force)  # pairs untouched
    assert g[2] == f[2]


def test_a_share_turns_part_of_the_excess_and_keeps_the_rest_along_the_track() -> None:
    f = _force(False, None, OFF)[0]
    half = _force(False, NO_ROOM, replace(ENV, reaim_share=0.5))[0]
    full = _force(False, NO_ROOM, ENV)[0]
    np.testing.assert_allclose(half[1], 0.5 * f[1], rtol=1e-12)
    assert 0.0 < abs(half[0]) < abs(full[0])


def test_a_miss_limit_turns_only_the_pairs_predicted_to_miss_by_less() -> None:
    """The crossing's straight lines miss by 0.95 h0: no turn under a 0.9 h0 limit, all of
    it under 1 h0."""
    np.testing.assert_array_equal(
        _force(False, NO_ROOM, replace(ENV, reaim_miss_h0=0.9)), _force(False, NO_ROOM, OFF)
    )
    np.testing.assert_array_equal(
        _force(False, NO_ROOM, replace(ENV, reaim_miss_h0=1.0)), _force(False, NO_ROOM, ENV)
    )


def test_the_defaults_turn_half_the_excess_against_passive_conflicts_only() -> None:
    d = LogicParams()
    assert d.reaim_along is AlongReaim.ENVELOPE and d.reaim_passive_only and d.reaim_share == 0.5
    assert d.reaim_miss_h0 == 1.0
    half = replace(ENV, reaim_share=0.5, reaim_passive_only=True, reaim_miss_h0=1.0)
    assert not np.array_equal(_force(False, NO_ROOM, d), _force(False, NO_ROOM, OFF))
    np.testing.assert_array_equal(_force(False, NO_ROOM, d), _force(False, NO_ROOM, half))


def test_passive_only_leaves_a_cooperative_pair_alone_and_turns_a_passive_one() -> None:
    np.testing.assert_array_equal(_force(True, NO_ROOM, ENV_P), _force(True, None, OFF))
    # Its only pair is passive: all of it turned.
    np.testing.assert_array_equal(_force(False, NO_ROOM, ENV_P), _force(False, NO_ROOM, ENV))


def _rot(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@settings(max_examples=200, deadline=None)
@given(
    x=st.floats(-30.0, 30.0),
    y=st.floats(-30.0, 30.0),
    dz=st.floats(-900.0, 900.0),
    hdg=st.floats(0.0, 2.0 * np.pi),
    hdg2=st.floats(0.0, 2.0 * np.pi),
    fwd=st.floats(0.0, 3.0),
    bwd=st.floats(0.0, 3.0),
    theta=st.floats(0.0, 2.0 * np.pi),
    share=st.floats(0.1, 1.0),
)
def test_the_turned_force_turns_with_the_picture_and_never_grows(
    x: float,
    y: float,
    dz: float,
    hdg: float,
    hdg2: float,
    fwd: float,
    bwd: float,
    theta: float,
    share: float,
) -> None:
    """Rotating the whole picture about the vertical rotates each aircraft's force (the
    room is along each own track, rotating with it), and the horizontal norm is never above
    the unturned force's."""
    pos = np.array([[0.0, 0.0, Z0], [x * NM, y * NM, Z0 + dz * FT]])
    vel = np.array(
        [[V * np.sin(hdg), V * np.cos(hdg), 0.0], [V * np.sin(hdg2), V * np.cos(hdg2), 0.0]]
    )
    # An exactly static pair (the same velocity to the last bit) is a case of its own: its
    # closing rate is 0 and a rotation's rounding makes it closing or parting (the logic's
    # ``ignore_diverging``, with or without the re-aim).
    assume(float(np.hypot(*(vel[1, :2] - vel[0, :2]))) > 1.0)
    params = replace(ENV, reaim_share=share)
    room = np.array([[fwd, bwd], [fwd, bwd]])
    u = np.full(2, 3.0)

    def picture(rot: np.ndarray) -> Traffic:
        return Traffic(
            pos_m=pos @ rot.T,
            vel_mps=vel @ rot.T,
            acc_mps2=np.zeros((2, 3)),
            cooperative=np.array([True, False]),
            address=np.array([1, 2]),
            along_room_mps2=room,
        )

    base = avoidance(picture(np.eye(3)), params, u)
    rot = _rot(theta)
    turned = avoidance(picture(rot), params, u)
    scale = max(1.0, float(np.abs(base.force).max()))
    np.testing.assert_allclose(turned.force, base.force @ rot.T, atol=1e-9 * scale)
    plain = avoidance(picture(np.eye(3)), OFF, u)
    assert np.all(
        np.hypot(base.force[:, 0], base.force[:, 1])
        <= np.hypot(plain.force[:, 0], plain.force[:, 1]) * (1.0 + 1e-12) + 1e-15
    )


def test_reaim_along_kept_where_nothing_is_in_excess() -> None:
    """The function alone: a force within the room is returned bit for bit."""
    t = _crossing(False, (5.0, 5.0))
    avo = avoidance(t, OFF, np.full(2, 3.0))
    assert t.along_room_mps2 is not None
    got = reaim_along(
        avo.force,
        avo.pair_force,
        avo.pairs,
        t.vel_mps,
        t.along_room_mps2,
        ENV,
        t.cooperative,
        avo.pairs.layout,
    )
    np.testing.assert_array_equal(got, avo.force)


def test_the_room_falls_to_zero_at_the_speed_range_s_edges() -> None:
    env = EnvelopeArrays.of([load_type("A320").envelope] * 3)
    alt = np.full(3, Z0)
    tas_min, tas_max = env.tas_limits(alt)
    speeds = np.array([tas_min[0], 0.5 * (tas_min[0] + tas_max[0]), tas_max[0]])
    state = FleetState(
        pos_m=np.stack([np.zeros(3), np.zeros(3), alt], axis=-1),
        vel_mps=np.stack([np.zeros(3), speeds, np.zeros(3)], axis=-1),
        bank_rad=np.zeros(3),
    )
    gp = GuidanceParams()
    room = along_track_room(state, env, gp, authority=False)
    top = env.avoid_accel_max_mps2[0]
    np.testing.assert_allclose(room[0], [top, 0.0])  # slowest: can only speed up
    np.testing.assert_allclose(room[1], [top, top])
    np.testing.assert_allclose(room[2], [0.0, top])  # fastest: can only brake
    auth = along_track_room(state, env, gp, authority=True)
    np.testing.assert_allclose(auth[1], [env.long_accel_max_mps2[0]] * 2)
    assert np.all(room >= 0.0)


REGRESSIONS = sorted((Path(__file__).resolve().parent / "data" / "reaim").glob("*.toml"))


@pytest.mark.parametrize("path", REGRESSIONS, ids=lambda p: p.stem)
def test_the_encounters_the_re_aim_keeps_and_round_44_lost(path: Path) -> None:
    """Mixdev's two-intruder encounters lost with round 44's defaults: kept with the
    shipped ones, lost with the re-aim off and without avoidance (so the test can fail)."""
    s = load_scenario(path)

    def flown(logic: LogicParams) -> tuple[int, int]:
        r = run(replace(s, logic=logic), model=Model.POINTMASS)
        return r.los, r.nmac

    assert flown(replace(s.logic, resolver=Resolver.SFF)) == (0, 0)
    assert flown(replace(s.logic, resolver=Resolver.SFF, reaim_along=AlongReaim.NONE))[0] > 0
    assert flown(replace(s.logic, resolver=Resolver.NONE))[0] > 0


def test_on_jsbsim_the_re_aim_keeps_mixdev_20708() -> None:
    """The same on JSBSim's models, where it holds (mixdev 20931 still loses there: 3.67 NM
    with the re-aim, 3.19 NM without)."""
    s = load_scenario(Path(__file__).resolve().parent / "data" / "reaim" / "mixdev-20708.toml")
    shipped = run(replace(s, logic=replace(s.logic, resolver=Resolver.SFF)), model=Model.JSBSIM)
    assert (shipped.los, shipped.nmac) == (0, 0)
    off = replace(s.logic, resolver=Resolver.SFF, reaim_along=AlongReaim.NONE)
    assert run(replace(s, logic=off), model=Model.JSBSIM).los > 0
