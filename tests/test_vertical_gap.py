"""``release_vertical_gap``: pairs kept apart vertically on the straight-line prediction
(aircraft level at adjacent flight levels, 1000 ft apart) exert no force and are nobody's
threat, and nobody closes the vertical gap to traffic at least v0 away that will pass
within the release's horizontal window.

Properties: the two masks are symmetric in (i, j) bit for bit; a pair closing vertically
is never released; the hold never asks for a vertical speed towards held traffic beyond
its room. Examples: the adjacent-level crossing (no force, both hold their levels; off,
the paper's forces push them apart), and the same crossing flown (no manoeuvre, no loss
with the option; a manoeuvre without it).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from hypothesis import given, settings
from hypothesis import strategies as st

from acas_fdm.io import parse_scenario
from acas_fdm.logic.field import pair_parameters
from acas_fdm.logic.pairs import dense
from acas_fdm.logic.params import LogicParams, Resolver
from acas_fdm.logic.resolve import Plan, Traffic, commands, vertical_gap_kept
from acas_fdm.simulation import run
from acas_fdm.units import FT, KT, NM

# The straight-line form (round 43's; the defaults judge the gap on the plans since 44).
GAP = LogicParams(release_vertical_gap=True, release_gap_on_plan=False)
Z0 = 35000.0 * FT


def _traffic(pos: list[list[float]], vel: list[list[float]]) -> tuple[Traffic, Plan]:
    n = len(pos)
    p, v = np.array(pos), np.array(vel)
    traffic = Traffic(
        pos_m=p,
        vel_mps=v,
        acc_mps2=np.zeros((n, 3)),
        cooperative=np.ones(n, dtype=bool),
        address=np.arange(1, n + 1),
    )
    ahead = p[:, :2] + 200.0 * NM * v[:, :2] / np.linalg.norm(v[:, :2], axis=-1)[:, None]
    plan = Plan(
        target_m=np.concatenate([ahead, p[:, 2:]], axis=-1),
        has_target=np.ones(n, dtype=bool),
        speed_mps=np.linalg.norm(v[:, :2], axis=-1),
        planned_vs_mps=np.full(n, 8.0),
        planned_alt_m=p[:, 2].copy(),
        start_alt_m=p[:, 2].copy(),
    )
    return traffic, plan


def _crossing(dz_ft: float, vz_mps: float = 0.0, offset_nm: float = 0.0) -> tuple[Traffic, Plan]:
    """Head-on, 20 NM apart, the intruder ``dz_ft`` above (climbing at ``vz_mps``)."""
    v = 450.0 * KT
    return _traffic(
        [[0.0, 0.0, Z0], [offset_nm * NM, 20.0 * NM, Z0 + dz_ft * FT]],
        [[0.0, v, 0.0], [0.0, -v, vz_mps]],
    )


def test_adjacent_levels_are_released_and_held() -> None:
    for dz_ft in (1000.0, -1000.0, 2000.0):
        traffic, plan = _crossing(dz_ft)
        u_max = np.full(2, 2.5)
        _, avo_off = commands(traffic, plan, LogicParams(release_vertical_gap=False), u_max)
        if abs(dz_ft) == 1000.0:
            # the defaults push them apart (2000 ft apart, the miss release frees them)
            assert np.abs(avo_off.pair_force).max() > 0.1
        accel, avo = commands(traffic, plan, GAP, u_max)
        assert avo.separated is not None and avo.separated[0, 1] and avo.separated[1, 0]
        assert np.all(avo.pair_force == 0.0)
        # nobody leaves its level
        assert np.all(accel[:, 2] == 0.0)


def test_a_gap_that_closes_is_not_released() -> None:
    # 999 ft: within the minimum now
    traffic, plan = _crossing(999.0)
    _, avo = commands(traffic, plan, GAP, np.full(2, 2.5))
    assert avo.separated is not None and not avo.separated.any()
    assert np.abs(avo.pair_force).max() > 0.1
    # 1500 ft above, descending 1000 ft/min: through the minimum before they pass
    traffic, plan = _crossing(1500.0, vz_mps=-1000.0 * FT / 60.0)
    _, avo = commands(traffic, plan, GAP, np.full(2, 2.5))
    assert avo.separated is not None and not avo.separated.any()
    # 1500 ft above and climbing away: released
    traffic, plan = _crossing(1500.0, vz_mps=1000.0 * FT / 60.0)
    _, avo = commands(traffic, plan, GAP, np.full(2, 2.5))
    assert avo.separated is not None and avo.separated[0, 1]


def test_the_hold_stops_a_climb_into_the_level_above() -> None:
    """The own aircraft asked to climb (its plan 3000 ft above) under traffic at the level
    above that will pass within the window: no vertical speed up beyond the room (none
    at exactly 1000 ft); with traffic that passes 10 NM abeam, the climb goes on."""
    traffic, plan = _crossing(1000.0)
    plan = replace(plan, target_m=plan.target_m + np.array([0.0, 0.0, 3000.0 * FT]))
    accel, _ = commands(traffic, plan, GAP, np.full(2, 2.5))
    assert accel[0, 2] <= 0.0
    traffic, plan = _crossing(1000.0, offset_nm=10.0)
    plan = replace(plan, target_m=plan.target_m + np.array([0.0, 0.0, 3000.0 * FT]))
    accel, _ = commands(traffic, plan, GAP, np.full(2, 2.5))
    assert accel[0, 2] > 0.1


coord = st.floats(-30.0, 30.0)
levels = st.sampled_from([-2000.0, -1000.0, -999.0, 0.0, 500.0, 1000.0, 1001.0, 3000.0])
speeds = st.floats(380.0, 480.0)
vzs = st.sampled_from([0.0, 0.0, 1.0, -2.5, 5.0])


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.tuples(coord, coord, levels, st.floats(0.0, 2 * np.pi), speeds, vzs),
        min_size=2,
        max_size=6,
    )
)
def test_the_masks_are_symmetric_bit_for_bit(aircraft: list[Any]) -> None:
    pos = np.array([[x * NM, y * NM, Z0 + z * FT] for x, y, z, *_ in aircraft])
    vel = np.array([[s * KT * np.sin(h), s * KT * np.cos(h), vz] for *_, h, s, vz in aircraft])
    pp = pair_parameters(pos, vel, GAP, dense(len(pos)))
    separated, held = vertical_gap_kept(pp, GAP, vel)
    level = replace(GAP, release_gap_level_mps=0.5)
    separated_level, held_level = vertical_gap_kept(pp, level, vel)
    assert np.array_equal(separated_level, separated_level.T)
    assert not (separated_level & ~separated).any()  # fewer pairs, the level ones only
    assert not (held_level & ~held).any()
    assert np.array_equal(separated, separated.T)
    assert np.array_equal(held, held.T)
    assert not separated.diagonal().any() and not held.diagonal().any()
    assert not (separated & ~held).any()
    # Sampled: a released pair is at least v0 apart vertically whenever it is within the
    # window horizontally, on the straight lines.
    window = max(GAP.release_miss_high, 1.0) * GAP.h0_m
    t = np.arange(0.0, 7200.0, 0.5)
    for i, j in zip(*np.nonzero(separated), strict=True):
        r, w = pp.r[i, j], pp.w[i, j]
        h = np.hypot(r[0] + w[0] * t, r[1] + w[1] * t)
        gap = np.abs(r[2] + w[2] * t)
        inside = h < window  # (empty for a window that opens beyond two hours)
        assert gap[inside].min(initial=np.inf) >= GAP.v0_m - 2e-6


@settings(max_examples=100, deadline=None)
@given(coord, coord, levels, st.floats(0.0, 2 * np.pi), vzs, vzs)
def test_no_vertical_speed_towards_held_traffic_beyond_its_room(
    x: float, y: float, dz: float, hdg: float, vz_own: float, vz_oth: float
) -> None:
    v = 450.0 * KT
    traffic, plan = _traffic(
        [[0.0, 0.0, Z0], [x * NM, y * NM, Z0 + dz * FT]],
        [[0.0, v, vz_own], [v * np.sin(hdg), v * np.cos(hdg), vz_oth]],
    )
    # both asked to go far up and down: the attraction pulls through the other's level
    plan = replace(plan, target_m=plan.target_m + np.array([[0, 0, 5000 * FT], [0, 0, -5000 * FT]]))
    accel, avo = commands(traffic, plan, GAP, np.full(2, 2.5))
    assert avo.gap_held is not None
    t = GAP.att_vs_time_constant_s
    for i, j in ((0, 1), (1, 0)):
        if avo.gap_held[i, j] and avo.visible[i, j]:
            rz = avo.pairs.r[i, j, 2]
            room = 0.5 * GAP.att_alt_gain_per_s * max(abs(rz) - GAP.v0_m, 0.0)
            vz_next = traffic.vel_mps[i, 2] + accel[i, 2] * t  # the vertical speed asked for
            assert np.sign(rz) * vz_next <= room + 1e-9 or np.sign(rz) * accel[i, 2] <= 1e-12


def _flown(gap: bool, dz_ft: float, tmp_path: Path, on_plan: bool = False) -> pd.DataFrame:
    def ac(name: str, y_nm: float, alt_ft: float, to_nm: float) -> dict[str, Any]:
        return {
            "id": name,
            "type": "A320",
            "x_nm": 0.0,
            "y_nm": y_nm,
            "alt_ft": alt_ft,
            "speed_kt": 450.0,
            "route": [{"x_nm": 0.0, "y_nm": to_nm}],
        }

    doc = {
        "name": "levels",
        "duration_s": 500.0,
        "cycle_s": 1.0,
        "model": "pointmass",
        "logic": {"release_vertical_gap": gap, "release_gap_on_plan": on_plan},
        "aircraft": [ac("AC1", -25.0, 35000.0, 50.0), ac("AC2", 25.0, 35000.0 + dz_ft, -50.0)],
    }
    out = tmp_path / f"{gap}-{dz_ft}-{on_plan}"
    r = run(parse_scenario(doc, Path("levels.toml"), "levels"), out_dir=out)
    assert r.los == 0
    return pd.read_csv(out / "summary.csv")


def test_an_adjacent_level_crossing_flown(tmp_path: Path) -> None:
    """Head-on at adjacent levels, exactly overhead: with the option nobody manoeuvres
    (the paper's forces turn and push both); 600 ft apart (a conflict) both avoid."""
    on = _flown(True, 1000.0, tmp_path)
    assert on["max_xtrack_nm"].max() < 0.01 and on["max_alt_dev_ft"].max() < 1.0
    off = _flown(False, 1000.0, tmp_path)
    assert off["max_xtrack_nm"].max() > 0.5 or off["max_alt_dev_ft"].max() > 100.0
    conflict = _flown(True, 600.0, tmp_path)
    assert conflict["max_xtrack_nm"].max() > 0.5 or conflict["max_alt_dev_ft"].max() > 100.0
    # The same on the plans' altitude bands (each level at its planned level).
    on = _flown(True, 1000.0, tmp_path, on_plan=True)
    assert on["max_xtrack_nm"].max() < 0.01 and on["max_alt_dev_ft"].max() < 1.0
    conflict = _flown(True, 600.0, tmp_path, on_plan=True)
    assert conflict["max_xtrack_nm"].max() > 0.5 or conflict["max_alt_dev_ft"].max() > 100.0


def test_unequipped_flights_are_untouched() -> None:
    """Without avoidance (the unequipped reference of every encounter set) the option
    changes nothing: no hold on the attraction's climb into the level above."""
    traffic, plan = _crossing(1000.0)
    plan = replace(plan, target_m=plan.target_m + np.array([0.0, 0.0, 3000.0 * FT]))
    none = replace(LogicParams(), resolver=Resolver.NONE, release_vertical_gap=False)
    accel_off, _ = commands(traffic, plan, none, np.full(2, 2.5))
    assert accel_off[0, 2] > 0.1  # it does climb
    # Both forms (the plan form with the targets broadcast: each at its level).
    targets = replace(traffic, intent_alt_m=traffic.pos_m[:, 2].copy())
    for form in (GAP, replace(LogicParams(), release_gap_hold_s=0.0)):
        on = replace(form, resolver=Resolver.NONE)
        for t in (traffic, targets):
            accel_on, _ = commands(t, plan, on, np.full(2, 2.5))
            np.testing.assert_array_equal(accel_on, accel_off)
    # (with avoidance, the plan form holds that climb: the test is not empty)
    held, _ = commands(
        targets, plan, replace(LogicParams(), release_gap_hold_s=0.0), np.full(2, 2.5)
    )
    assert held[0, 2] <= 0.0


# ``release_gap_on_plan``: the plans' altitude bands instead of the straight lines.
# The plan form, held whenever (the defaults: within 60 s).
GAP_PLAN = LogicParams(release_vertical_gap=True, release_gap_on_plan=True, release_gap_hold_s=0.0)


def _with_targets(traffic: Traffic, targets_ft: list[float]) -> Traffic:
    return replace(traffic, intent_alt_m=Z0 + np.array(targets_ft) * FT)


def test_plan_bands_release_level_traffic_and_keep_a_convergence() -> None:
    u_max = np.full(2, 2.5)
    traffic, plan = _crossing(1000.0)
    # Both level at their planned levels: released, no force, nobody leaves its level.
    accel, avo = commands(_with_targets(traffic, [0.0, 1000.0]), plan, GAP_PLAN, u_max)
    assert avo.separated is not None and avo.separated[0, 1] and avo.separated[1, 0]
    assert np.all(avo.pair_force == 0.0) and np.all(accel[:, 2] == 0.0)
    # The intruder bound for the own level (a descent to come): not released.
    _, avo = commands(_with_targets(traffic, [0.0, 0.0]), plan, GAP_PLAN, u_max)
    assert avo.separated is not None and not avo.separated.any()
    assert np.abs(avo.pair_force).max() > 0.1
    # No target broadcast at all (no intent): not released.
    _, avo = commands(traffic, plan, GAP_PLAN, u_max)
    assert avo.separated is not None and not avo.separated.any()
    # 1500 ft above and climbing away, its target 3000 ft above: released; climbing
    # away from its target (out of its band): not.
    traffic, plan = _crossing(1500.0, vz_mps=1000.0 * FT / 60.0)
    _, avo = commands(_with_targets(traffic, [0.0, 3000.0]), plan, GAP_PLAN, u_max)
    assert avo.separated is not None and avo.separated[0, 1]
    _, avo = commands(_with_targets(traffic, [0.0, 1500.0]), plan, GAP_PLAN, u_max)
    assert avo.separated is not None and not avo.separated.any()
    # Two aircraft 2000 ft apart bound for one altitude (a convergence): not released,
    # although the straight-line form (level now) releases them.
    traffic, plan = _crossing(2000.0)
    _, avo = commands(_with_targets(traffic, [1000.0, 1000.0]), plan, GAP_PLAN, u_max)
    assert avo.separated is not None and not avo.separated.any()
    _, avo = commands(_with_targets(traffic, [1000.0, 1000.0]), plan, GAP, u_max)
    assert avo.separated is not None and avo.separated[0, 1]


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.tuples(coord, coord, levels, st.floats(0.0, 2 * np.pi), speeds, vzs, levels),
        min_size=2,
        max_size=6,
    )
)
def test_plan_band_masks_are_symmetric_and_bands_apart(aircraft: list[Any]) -> None:
    """Bit for bit symmetric; every released pair's bands (present altitude to target)
    are at least v0 apart, and each of the two is level or moving towards its target."""
    pos = np.array([[x * NM, y * NM, Z0 + z * FT] for x, y, z, *_ in aircraft])
    vel = np.array(
        [[s * KT * np.sin(h), s * KT * np.cos(h), vz] for _, _, _, h, s, vz, _ in aircraft]
    )
    target = Z0 + np.array([t for *_, t in aircraft]) * FT
    traffic = Traffic(
        pos_m=pos,
        vel_mps=vel,
        acc_mps2=np.zeros_like(pos),
        cooperative=np.ones(len(pos), dtype=bool),
        address=np.arange(1, len(pos) + 1),
        intent_alt_m=target,
    )
    pp = pair_parameters(pos, vel, GAP_PLAN, dense(len(pos)))
    separated, held = vertical_gap_kept(pp, GAP_PLAN, vel, traffic)
    assert np.array_equal(separated, separated.T) and np.array_equal(held, held.T)
    assert not separated.diagonal().any() and not held.diagonal().any()
    # Held: the released pairs within the window, and pairs v0 apart bound v0 apart.
    rz = pos[None, :, 2] - pos[:, None, 2]
    bound = (target[None, :] - target[:, None]) * np.sign(rz)
    assert np.all(
        held
        <= (separated | ((np.abs(rz) >= GAP_PLAN.v0_m - 2e-6) & (bound >= GAP_PLAN.v0_m - 2e-6)))
    )
    assert not separated.diagonal().any()
    lo, hi = np.minimum(pos[:, 2], target), np.maximum(pos[:, 2], target)
    for i, j in zip(*np.nonzero(separated), strict=True):
        assert max(lo[j] - hi[i], lo[i] - hi[j]) >= GAP_PLAN.v0_m - 2e-6
        for k in (i, j):
            assert vel[k, 2] == 0.0 or vel[k, 2] * (target[k] - pos[k, 2]) > 0.0


def test_the_plan_hold_stops_a_climb_off_the_level_into_the_one_above() -> None:
    """An aircraft 500 ft above its level, climbing at 5 m/s (out of its band: nobody's
    released pair), towards traffic 1500 ft above bound for a level 2000 ft above its
    own, 39 NM ahead and 6 NM abeam (it will come within the window): the climb is slowed
    to the room the gap leaves; without the hold, or with no target broadcast, it is
    not (that far out the avoidance does not turn it)."""
    v = 450.0 * KT
    traffic, plan = _traffic(
        [[0.0, 0.0, Z0 + 500.0 * FT], [6.0 * NM, 39.0 * NM, Z0 + 2000.0 * FT]],
        [[0.0, v, 5.0], [0.0, -v, 0.0]],
    )
    plan = replace(plan, target_m=plan.target_m + np.array([0.0, 0.0, 3000.0 * FT]))
    u_max = np.full(2, 2.5)
    bound = _with_targets(traffic, [0.0, 2000.0])
    accel, avo = commands(bound, plan, GAP_PLAN, u_max)
    assert avo.separated is not None and not avo.separated.any()
    room = 0.5 * GAP_PLAN.att_alt_gain_per_s * (1500.0 - 1000.0) * FT
    t = GAP_PLAN.att_vs_time_constant_s
    np.testing.assert_allclose(5.0 + accel[0, 2] * t, room, rtol=1e-9)
    # Held within 200 s (it comes within the window in about 140 s), and not within 60 s.
    soon, _ = commands(bound, plan, replace(GAP_PLAN, release_gap_hold_s=200.0), u_max)
    np.testing.assert_array_equal(soon, accel)
    for free in (
        commands(bound, plan, replace(GAP_PLAN, release_gap_hold=False), u_max)[0],
        commands(traffic, plan, GAP_PLAN, u_max)[0],
        commands(bound, plan, replace(GAP_PLAN, release_gap_hold_s=60.0), u_max)[0],
    ):
        assert 5.0 + free[0, 2] * t > room + 1.0
