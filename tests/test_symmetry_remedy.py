"""The symmetry remedy under noise (issue 10): the horizontal sense (``sign_by =
"los_side"``) and the repulsive share (``flee_by = "los"``) both taken about the line of
sight, which two noisy pictures see alike. With the truth, cooperative pair forces stay
exact negations; with ordinary ADS-B, the 3-D polygon's incompatible choices almost vanish."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from hypothesis import given, settings
from test_logic_properties import fleets
from test_surveillance_loop import ADSB, _doc, _scenario

from acas_fdm.logic.params import FleeBy, LogicParams, SignBy
from acas_fdm.logic.resolve import Traffic, avoidance
from acas_fdm.logic.sliding import MODE_HORIZONTAL, MODE_TIE
from acas_fdm.simulation import RunResult, run_batch

REMEDY = replace(LogicParams(), sign_by=SignBy.LOS_SIDE, flee_by=FleeBy.LOS)


@settings(max_examples=300, deadline=None)
@given(fleets())
def test_remedy_keeps_cooperative_forces_exact_negations(traffic: Traffic) -> None:
    n = len(traffic.pos_m)
    t = replace(traffic, cooperative=np.ones(n, dtype=bool))
    avo = avoidance(t, REMEDY, np.full(n, 3.0))
    np.testing.assert_array_equal(avo.pair_force, -avo.pair_force.transpose(1, 0, 2))


@settings(max_examples=300, deadline=None)
@given(fleets(n_min=2, n_max=2))
def test_the_repulsive_share_points_away_along_the_line_of_sight(traffic: Traffic) -> None:
    """With the whole force repulsive (a blend of 90 deg), a horizontal pair force is
    along -r, horizontally: away from the intruder, whatever the gradient."""
    params = replace(REMEDY, repulsive_blend_rad=np.pi / 2, release_miss_high=0.0)
    avo = avoidance(traffic, params, np.full(2, 3.0))
    for i, j in ((0, 1), (1, 0)):
        f = avo.pair_force[i, j]
        if avo.mode[i, j] not in (MODE_HORIZONTAL, MODE_TIE) or not f.any():
            continue
        r = traffic.pos_m[j] - traffic.pos_m[i]
        away = -r[:2] / np.linalg.norm(r[:2])
        assert abs(f[2]) < 1e-12
        np.testing.assert_allclose(f[:2] / np.linalg.norm(f[:2]), away, atol=1e-9)


def _polygon(params: LogicParams | None, seeds: int) -> list[RunResult]:
    sc = _scenario({**_doc("convergence-8"), "surveillance": dict(ADSB)}, "convergence-8")
    if params is not None:
        sc = replace(sc, logic=replace(sc.logic, sign_by=params.sign_by, flee_by=params.flee_by))
    return run_batch([replace(sc, seed=s) for s in range(seeds)])


def test_remedy_under_noise_in_the_3d_polygon() -> None:
    """convergence-8 with ordinary ADS-B, seeds 0-9: the shipped signing has incompatible
    horizontal pairs in every run (docs/surveillance.md: 396 pairs on 50 seeds); the remedy
    at most one pair in a run, and a tenth of the shipped count in all, with no loss."""
    shipped = _polygon(None, 10)
    remedy = _polygon(REMEDY, 10)
    before = sum(r.incompatible_h_pairs for r in shipped)
    after = [r.incompatible_h_pairs for r in remedy]
    assert all(r.incompatible_h_pairs > 0 for r in shipped)
    assert max(after) <= 1
    assert sum(after) * 10 <= before
    assert all(r.los == 0 for r in remedy)
