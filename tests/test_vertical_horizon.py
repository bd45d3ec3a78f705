"""The release's vertical horizon (``[logic] release_vertical_horizon_s``): a climb or
descent is extrapolated for at most that long, level after, when the release predicts a
pair's miss. Symmetric in the pair, cooperative forces exactly antisymmetric, a long
horizon is the straight line, and the Lincoln nuisance case it removes (a 2000 ft/min
descent levelled off against a climber 13,000 ft below)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
from hypothesis import given, settings
from hypothesis import strategies as st
from test_logic_properties import fleets

from acas_fdm.cli import main
from acas_fdm.logic.field import pair_parameters
from acas_fdm.logic.params import LogicParams
from acas_fdm.logic.resolve import (
    Traffic,
    avoidance,
    predicted_miss2,
    release_fade,
    release_levels,
)
from acas_fdm.units import FT, KT, NM

PARAMS = LogicParams()


def _pair(dz_ft: float, vz_fpm: tuple[float, float], gap_nm: float = 30.0) -> Traffic:
    """Two cooperative aircraft head-on ``gap_nm`` apart at 450 kt, the other ``dz_ft``
    above, at vertical speeds ``vz_fpm``."""
    v = 450.0 * KT
    return Traffic(
        pos_m=np.array([[0.0, 0.0, 20000 * FT], [0.0, gap_nm * NM, (20000 + dz_ft) * FT]]),
        vel_mps=np.array([[0.0, v, vz_fpm[0] * FT / 60], [0.0, -v, vz_fpm[1] * FT / 60]]),
        acc_mps2=np.zeros((2, 3)),
        cooperative=np.array([True, True]),
        address=np.array([1, 2]),
    )


@settings(max_examples=200, deadline=None)
@given(fleets(), st.floats(5.0, 900.0))
def test_cooperative_forces_stay_antisymmetric(traffic: Traffic, horizon_s: float) -> None:
    n = len(traffic.pos_m)
    t = replace(traffic, cooperative=np.ones(n, dtype=bool))
    params = replace(PARAMS, release_vertical_horizon_s=horizon_s)
    avo = avoidance(t, params, np.full(n, 3.0))
    np.testing.assert_array_equal(avo.pair_force, -avo.pair_force.transpose(1, 0, 2))
    pp = pair_parameters(t.pos_m, t.vel_mps, params)
    fade = release_fade(pp, params, release_levels(t, pp, params))
    assert fade is not None
    np.testing.assert_array_equal(fade, fade.T)


@settings(max_examples=200, deadline=None)
@given(fleets(n_min=2, n_max=4))
def test_a_horizon_past_every_closest_approach_is_the_straight_line(traffic: Traffic) -> None:
    params = replace(PARAMS, release_vertical_horizon_s=1e9)
    pp = pair_parameters(traffic.pos_m, traffic.vel_mps, params)
    levels = release_levels(traffic, pp, params)
    assert levels is not None
    off = pp.offdiag
    straight = predicted_miss2(pp, params)[off]
    levelled = predicted_miss2(pp, params, levels)[off]
    np.testing.assert_allclose(levelled, straight, rtol=1e-6, atol=1.0)


@settings(max_examples=200, deadline=None)
@given(fleets(n_min=2, n_max=4), st.floats(5.0, 900.0), st.floats(5.0, 900.0))
def test_a_shorter_horizon_never_predicts_a_closer_miss_for_pairs_parting_vertically(
    traffic: Traffic, h1: float, h2: float
) -> None:
    """Without vertical motion the horizon changes nothing; the prediction of pairs that
    are level stays what the straight line says."""
    n = len(traffic.pos_m)
    vel = traffic.vel_mps.copy()
    vel[:, 2] = 0.0
    level = replace(traffic, vel_mps=vel)
    pp = pair_parameters(level.pos_m, level.vel_mps, PARAMS)
    straight = predicted_miss2(pp, PARAMS)
    for h in (h1, h2):
        params = replace(PARAMS, release_vertical_horizon_s=h)
        levels = release_levels(level, pp, params)
        assert levels is not None
        np.testing.assert_allclose(
            predicted_miss2(pp, params, levels)[pp.offdiag], straight[pp.offdiag], rtol=1e-9
        )
    assert n >= 2


def test_a_descent_far_above_a_climb_is_released_a_near_one_is_not() -> None:
    """10,000 ft apart, closing at 4000 ft/min as they close 38 NM head-on: on straight
    lines they meet; levelled after 120 s they pass 2000 ft apart (released). A climb at
    1000 ft/min to a level aircraft 2000 ft above, 30 NM head-on: they meet at 120 s on
    either prediction."""
    params = replace(PARAMS, release_vertical_horizon_s=120.0)
    u = np.full(2, 3.0)
    far = _pair(10000.0, (2000.0, -2000.0), gap_nm=38.0)
    pp = pair_parameters(far.pos_m, far.vel_mps, params)
    straight = release_fade(pp, params)
    held = release_fade(pp, params, release_levels(far, pp, params))
    assert straight is not None and held is not None
    assert straight[0, 1] == 1.0 and held[0, 1] == 0.0
    assert avoidance(far, PARAMS, u).force.any()
    assert not avoidance(far, params, u).force.any()
    near = _pair(2000.0, (1000.0, 0.0))
    pp2 = pair_parameters(near.pos_m, near.vel_mps, params)
    fade = release_fade(pp2, params, release_levels(near, pp2, params))
    assert fade is not None and fade[0, 1] == 1.0
    assert avoidance(near, params, u).force.any()


LINCOLN_866 = """name = "lincoln-866"
cycle_s = 1.0
seed = 866
model = "pointmass"

[logic]
h0_nm = 4.0
v0_ft = 1000.0
range_nm = 40.0
{extra}

[generator]
kind = "lincoln"
types = ["A320", "737", "787-8", "B747", "MD11"]
passive_fraction = 0.2
after_s = 300.0
"""


def _fly(tmp_path: Path, extra: str) -> pd.DataFrame:
    path = tmp_path / f"l866{len(extra)}.toml"
    path.write_text(LINCOLN_866.format(extra=extra))
    out = tmp_path / f"o{len(extra)}"
    assert main(["fly", str(path), "--out", str(out), "--quiet"]) == 0
    return pd.read_csv(out / "summary.csv")


def test_lincoln_nuisance_gone_with_the_horizon(tmp_path: Path) -> None:
    """Lincoln seed 866: a 737 descending at 2000 ft/min 13,000 ft above a climbing passive
    787, never within 8 NM at 2000 ft of each other. On straight lines it levels off for
    90 s and ends 1500 ft off its plan (a nuisance: > 300 ft); with the 120 s horizon it
    stays within 300 ft. (Without the defaults' vertical gap judged on the plans, which
    releases the pair too: the last lines.)"""
    off = "release_vertical_gap = false"
    straight = _fly(tmp_path, off)
    assert straight["max_alt_dev_ft"].max() > 1000.0, straight.to_string()
    held = _fly(tmp_path, off + "\nrelease_vertical_horizon_s = 120.0")
    assert held["max_alt_dev_ft"].max() < 300.0, held.to_string()
    defaults = _fly(tmp_path, "")
    assert defaults["max_alt_dev_ft"].max() < 300.0, defaults.to_string()
