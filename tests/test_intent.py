"""Intent (issue 10): broadcast target altitudes, the release's levelled-off prediction of
the miss (``[logic] use_intent``), the routes' target altitude, and the nuisance case
it removes (a descent that levels off 4000 ft above a climb that levels off below it)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st
from test_logic_properties import fleets

from acas_fdm.io import load_scenario
from acas_fdm.logic.field import pair_parameters
from acas_fdm.logic.params import LogicParams
from acas_fdm.logic.resolve import (
    Levels,
    Traffic,
    avoidance,
    commands,
    intent_levels,
    level_times,
    predicted_miss2,
    release_fade,
)
from acas_fdm.neighbours import layout_within
from acas_fdm.routes import Routes
from acas_fdm.simulation import run
from acas_fdm.units import FT, KT, NM
from tests.test_batch import _run
from tests.test_sparse import _traffic

# The logic that reads no broadcast target at all (the defaults' vertical gap judged on
# the plans reads them too: tests/test_vertical_gap.py), and the intent's release alone.
PARAMS = LogicParams(release_vertical_gap=False)
INTENT = replace(PARAMS, use_intent=True)
ROOT = Path(__file__).resolve().parents[1]


GRID_POINTS = 400_000


def brute_horizon_s(pp_r: np.ndarray, pp_w: np.ndarray, lv: Levels) -> float:
    """How far ahead the brute force looks: past twice the horizontal closest approach
    and twice each level-off (a slow in-trail pair closes in over thousands of seconds),
    at least 4000 s."""
    ww = float(pp_w[0] ** 2 + pp_w[1] ** 2)
    t_cpa = max(-float(pp_r[0] * pp_w[0] + pp_r[1] * pp_w[1]) / ww, 0.0) if ww > 0.0 else 0.0
    levels = [float(x) for x in (lv.t_own_s[0, 0], lv.t_oth_s[0, 1]) if np.isfinite(x)]
    return float(min(max(4000.0, 2.0 * t_cpa, *[2.0 * x for x in levels]), 1e6))


def brute_miss2(pp_r: np.ndarray, pp_w: np.ndarray, lv: Levels, rho: float) -> float:
    """min over a fine time grid (:data:`GRID_POINTS` steps to :func:`brute_horizon_s`) of
    the scaled distance of the piecewise prediction of one pair (slot [0, 1]), straight
    lines until each levels off."""
    horizon = brute_horizon_s(pp_r, pp_w, lv)
    t = np.concatenate([np.linspace(0.0, horizon, GRID_POINTS + 1), [1e5, 1e6]])
    t_own, t_oth = float(lv.t_own_s[0, 0]), float(lv.t_oth_s[0, 1])
    vz_own, vz_oth = float(lv.vz_own_mps[0, 0]), float(lv.vz_oth_mps[0, 1])
    z_own = vz_own * np.minimum(t, t_own)
    z_oth = vz_oth * np.minimum(t, t_oth)
    # The relative vertical position: the straight-line one, less the vertical motion
    # each aircraft no longer makes once level.
    dz = pp_r[2] + (z_oth - vz_oth * t) - (z_own - vz_own * t) + pp_w[2] * t
    dx, dy = pp_r[0] + pp_w[0] * t, pp_r[1] + pp_w[1] * t
    return float(np.min(dx * dx + dy * dy + rho * rho * dz * dz))


def climbing_pair(intent_ft: tuple[float, float], vz_fpm: tuple[float, float]) -> Traffic:
    """Two aircraft converging head-on 30 NM apart at 450 kt, 6000 ft apart vertically
    (own below), climbing / descending at ``vz_fpm`` towards the broadcast ``intent_ft``."""
    v = 450.0 * KT
    return Traffic(
        pos_m=np.array([[0.0, 0.0, 20000 * FT], [0.0, 30 * NM, 26000 * FT]]),
        vel_mps=np.array([[0.0, v, vz_fpm[0] * FT / 60], [0.0, -v, vz_fpm[1] * FT / 60]]),
        acc_mps2=np.zeros((2, 3)),
        cooperative=np.array([True, True]),
        address=np.array([1, 2]),
        intent_alt_m=np.array(intent_ft) * FT,
    )


def test_level_times() -> None:
    z = np.array([0.0, 0.0, 0.0, 0.0, 0.0])
    vz = np.array([10.0, -10.0, 10.0, 0.0, 10.0])
    intent = np.array([1000.0, 1000.0, -500.0, 1000.0, np.nan])
    expected = [100.0, np.inf, np.inf, np.inf, np.inf]
    np.testing.assert_array_equal(level_times(z, vz, intent), expected)


def test_without_intent_the_prediction_is_the_straight_lines() -> None:
    """Levels that never come (inf) give the straight-line miss of the release."""
    t = climbing_pair((np.nan, np.nan), (3000.0, -3000.0))
    pp = pair_parameters(t.pos_m, t.vel_mps, INTENT)
    lv = intent_levels(t, pp)
    assert lv is not None and not np.isfinite(lv.t_own_s).any()
    np.testing.assert_allclose(predicted_miss2(pp, INTENT, lv), predicted_miss2(pp, INTENT))


# Found by the property test below (random seed): two level aircraft in trail, 4 km apart,
# closing at 1 m/s, collide after 4021 s, beyond the brute force's old 4000 s grid.
SLOW_IN_TRAIL = Traffic(
    pos_m=np.array([[0.0, 0.0, 7620.0], [0.0, 4021.0, 7620.0]]),
    vel_mps=np.array([[0.0, 222.0, 0.0], [0.0, 221.0, 0.0]]),
    acc_mps2=np.zeros((2, 3)),
    cooperative=np.array([False, False]),
    address=np.array([0, 1]),
)


@settings(max_examples=200, deadline=None)
@given(
    fleets(n_min=2, n_max=2),
    st.floats(-6000.0, 6000.0),
    st.floats(-6000.0, 6000.0),
)
@example(SLOW_IN_TRAIL, 0.0, 0.0)
def test_levelled_miss_is_the_minimum_of_the_piecewise_prediction(
    traffic: Traffic, d_own_ft: float, d_oth_ft: float
) -> None:
    """The closed form against a brute-force minimum over a fine time grid; symmetric in
    the pair bit for bit."""
    intent = traffic.pos_m[:, 2] + np.array([d_own_ft, d_oth_ft]) * FT
    t = replace(traffic, intent_alt_m=intent)
    pp = pair_parameters(t.pos_m, t.vel_mps, INTENT)
    lv = intent_levels(t, pp)
    assert lv is not None
    m2 = predicted_miss2(pp, INTENT, lv)
    assert m2[0, 1] == m2[1, 0]
    brute = brute_miss2(pp.r[0, 1], pp.w[0, 1], lv, INTENT.rho)
    step_s = brute_horizon_s(pp.r[0, 1], pp.w[0, 1], lv) / GRID_POINTS
    # The grid's step bounds the error of the brute force from above (a scaled speed of at
    # most 1000 m/s).
    assert m2[0, 1] <= brute * (1 + 1e-9) + 1e-6
    assert m2[0, 1] >= brute - 2.0 * np.sqrt(brute) * step_s * 1000.0 - 1.0


@settings(max_examples=200, deadline=None)
@given(fleets(), st.lists(st.floats(-8000.0, 8000.0), min_size=5, max_size=5))
def test_cooperative_forces_stay_antisymmetric_with_intent(
    traffic: Traffic, d_ft: list[float]
) -> None:
    n = len(traffic.pos_m)
    t = replace(
        traffic,
        cooperative=np.ones(n, dtype=bool),
        intent_alt_m=traffic.pos_m[:, 2] + np.array(d_ft[:n]) * FT,
    )
    avo = avoidance(t, INTENT, np.full(n, 3.0))
    np.testing.assert_array_equal(avo.pair_force, -avo.pair_force.transpose(1, 0, 2))


def test_a_climb_that_levels_off_short_of_the_other_is_released() -> None:
    """Own climbs to 22000 ft, the other descends to 24000 ft: on straight lines they
    meet (closing 6000 ft in 2 min, as they close 30 NM); with the intent they pass
    2000 ft apart."""
    t = climbing_pair((22000.0, 24000.0), (1500.0, -1500.0))
    u = np.full(2, 3.0)
    pp = pair_parameters(t.pos_m, t.vel_mps, INTENT)
    straight = release_fade(pp, INTENT)
    levelled = release_fade(pp, INTENT, intent_levels(t, pp))
    assert straight is not None and levelled is not None
    assert straight[0, 1] == 1.0 and levelled[0, 1] == 0.0
    assert avoidance(t, PARAMS, u).force.any()
    assert not avoidance(t, INTENT, u).force.any()
    # A climb through the other's level: the intent changes nothing.
    through = climbing_pair((30000.0, 18000.0), (1500.0, -1500.0))
    np.testing.assert_array_equal(
        avoidance(through, INTENT, u).force, avoidance(through, PARAMS, u).force
    )
    # Levelling off at the other's level is a conflict however far the straight lines miss.
    # Own climbs at 6000 ft/min: on a straight line 6000 ft above the other at the closest
    # point, levelled at its level with the intent.
    level_at = climbing_pair((26000.0, np.nan), (6000.0, 0.0))
    pp2 = pair_parameters(level_at.pos_m, level_at.vel_mps, INTENT)
    fade_straight = release_fade(pp2, INTENT)
    fade = release_fade(pp2, INTENT, intent_levels(level_at, pp2))
    assert fade_straight is not None and fade_straight[0, 1] == 0.0
    assert fade is not None and fade[0, 1] == 1.0 and fade[1, 0] == 1.0


def test_routes_target_altitude_is_where_the_climb_or_descent_ends(tmp_path: Path) -> None:
    """A stepped descent (the Lincoln routes' legs) broadcasts its last step, a climb its
    top, a level aircraft its level."""

    def aircraft(ident: str, x_nm: float, alt_ft: float, route: list[tuple[float, float]]) -> str:
        legs = ", ".join(f"{{ x_nm = {x_nm}, y_nm = {y}, alt_ft = {a} }}" for y, a in route)
        return (
            f'[[aircraft]]\nid = "{ident}"\ntype = "A320"\nx_nm = {x_nm}\ny_nm = 0.0\n'
            f"alt_ft = {alt_ft}\nheading_deg = 0.0\nspeed_kt = 400.0\nroute = [{legs}]\n"
        )

    text = "\n".join(
        [
            'name = "intent-routes"\nduration_s = 60.0\ncycle_s = 1.0\nmodel = "pointmass"\n',
            aircraft(
                "D",
                0.0,
                27000.0,
                [
                    (10.0, 23000.0),
                    (20.0, 22000.0),
                    (30.0, 21000.0),
                    (40.0, 21000.0),
                    (50.0, 25000.0),
                ],
            ),
            aircraft("C", 20.0, 20000.0, [(10.0, 24000.0), (20.0, 22000.0)]),
            aircraft("L", 40.0, 30000.0, [(50.0, 30000.0)]),
        ]
    )
    path = tmp_path / "routes.toml"
    path.write_text(text)
    sc = load_scenario(path)
    routes = Routes(sc.aircraft, PARAMS)
    pos = np.array([a.pos_m for a in sc.aircraft])
    np.testing.assert_allclose(routes.intent_altitude(pos), np.array([21000, 24000, 30000]) * FT)


def test_lincoln_nuisance_gone_with_intent(tmp_path: Path) -> None:
    """Lincoln encounter 866 (a cooperative 737 descending to FL211 over a passive 787
    climbing to 16500 ft, 3700 ft apart at the closest point): never a conflict, yet on
    straight lines the 737 levels off for 85 s and ends 1500 ft off its profile; with the
    intent it flies its plan, and so it does with the defaults (the vertical gap judged on
    the plans: the bands of the two plans 3700 ft apart). No loss of separation."""
    text = (ROOT / "scenarios" / "lincoln.toml").read_text().replace("seed = 3", "seed = 866")
    path = tmp_path / "l866.toml"
    path.write_text(text)
    sc = load_scenario(path)
    logic = replace(sc.logic, release_vertical_gap=False)
    plain = run(replace(sc, logic=logic), out_dir=tmp_path / "plain")
    intent = run(replace(sc, logic=replace(logic, use_intent=True)), out_dir=tmp_path / "int")
    defaults = run(sc, out_dir=tmp_path / "defaults")
    assert plain.los == 0 and intent.los == 0 and defaults.los == 0
    dev = {}
    for name in ("plain", "int", "defaults"):
        rows = (tmp_path / name / "summary.csv").read_text().splitlines()
        header = rows[0].split(",")
        ac1 = dict(zip(header, rows[1].split(","), strict=True))
        dev[name] = float(ac1["max_alt_dev_ft"])
    assert dev["plain"] > 1000.0
    assert dev["int"] < 100.0 and dev["defaults"] < 100.0


def test_intent_is_batch_and_layout_invariant() -> None:
    """With the intent on, the sparse layout and a batch of 3 runs give the commands of
    the dense layout and of each run alone; and the intent changes some commands (the
    release for every pair, so that the crowds of the sample are released too)."""
    params = replace(INTENT, release_isolated_only=False)
    rng = np.random.default_rng(5)
    runs, n = 3, 48
    traffic, plan = _traffic(rng, runs, n, 60 * NM)
    steps = rng.choice([-4000.0, -1500.0, 0.0, 1500.0, 4000.0, np.nan], (runs, n))
    traffic = replace(traffic, intent_alt_m=traffic.pos_m[..., 2] + steps * FT)
    u_max = rng.uniform(1.5, 3.0, (runs, n))
    ranges = np.array([12 * NM, 25 * NM, 40 * NM])
    accel_d, _ = commands(traffic, plan, params, u_max, ranges)
    layout = layout_within(traffic.pos_m, ranges)
    accel_s, _ = commands(traffic, plan, params, u_max, ranges, layout)
    np.testing.assert_allclose(accel_s, accel_d, rtol=0, atol=1e-12)
    for b in range(runs):
        t_b, p_b = _run(traffic, plan, b)
        accel_b, _ = commands(t_b, p_b, params, u_max[b], ranges[b])
        np.testing.assert_allclose(accel_b, accel_d[b], rtol=0, atol=1e-12)
    plain, _ = commands(traffic, plan, replace(params, use_intent=False), u_max, ranges)
    assert not np.array_equal(plain, accel_d)
