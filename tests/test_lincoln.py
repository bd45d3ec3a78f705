"""The MIT Lincoln Laboratory correlated encounter model generator (acas_fdm.encounters.lincoln)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import chisquare

from acas_fdm import simulation
from acas_fdm.aircraft import load_type
from acas_fdm.encounters import lincoln
from acas_fdm.encounters.cpa import trajectory_cpa
from acas_fdm.encounters.envelope import tas_range_mps
from acas_fdm.logic.params import LogicParams, Resolver
from acas_fdm.scenario import Equipage, Model, Scenario

TYPES = ["A320", "737", "787-8", "B747", "MD11"]


@pytest.fixture(scope="module")
def model() -> lincoln.LincolnModel:
    return lincoln.load_model()


def test_model_shapes(model: lincoln.LincolnModel) -> None:
    assert model.n_init == 16
    assert model.labels_initial[1] == "L"
    for v in range(model.n_init):
        q = int(np.prod([model.r_initial[p] for p in model.parents_initial[v]]))
        assert model.n_initial[v].shape == (model.r_initial[v], q)
    # transition counts are 49 transitions per initial observation (50 s windows)
    for a, b in model.temporal_map:
        ratio = model.n_transition[b - model.n_init].sum() / model.n_initial[a].sum()
        assert ratio == pytest.approx(49.0)
    assert lincoln.load_model() is model


def test_initial_marginals_match_counts(model: lincoln.LincolnModel) -> None:
    rng = np.random.default_rng(12345)
    n = 20_000
    draws = np.array([lincoln.sample_initial(model, rng) for _ in range(n)])
    expected = lincoln.initial_marginals(model)
    for v, p in enumerate(expected):
        obs = np.bincount(draws[:, v], minlength=len(p)).astype(float)
        exp = p * n
        # merge bins with expected count < 5 into one
        small = exp < 5.0
        o = np.append(obs[~small], obs[small].sum()) if small.any() else obs
        e = np.append(exp[~small], exp[small].sum()) if small.any() else exp
        if small.any() and e[-1] == 0.0:
            assert o[-1] == 0.0
            o, e = o[:-1], e[:-1]
        if len(e) < 2:
            continue
        pval = chisquare(o, e * o.sum() / e.sum()).pvalue
        assert pval > 0.001, (model.labels_initial[v], obs, exp)


def test_marginals_of_roots_are_counts(model: lincoln.LincolnModel) -> None:
    i_l = model.index("L")
    m = lincoln.initial_marginals(model)[i_l]
    np.testing.assert_allclose(m, model.n_initial[i_l][:, 0] / model.n_initial[i_l].sum())


def test_conditioning_on_layer(model: lincoln.LincolnModel) -> None:
    rng = np.random.default_rng(7)
    i_l = model.index("L")
    for layer in (3, 4):
        bins = [lincoln.sample_initial(model, rng, {i_l: layer})[i_l] for _ in range(200)]
        assert set(bins) == {layer}
    with pytest.raises(ValueError, match="parents"):
        lincoln.sample_initial(model, rng, {model.index("v_1"): 2})


def test_determinism() -> None:
    a = lincoln.lincoln_encounter(seed=3, types=TYPES, passive_fraction=0.5)
    b = lincoln.lincoln_encounter(seed=3, types=TYPES, passive_fraction=0.5)
    c = lincoln.lincoln_encounter(seed=4, types=TYPES, passive_fraction=0.5)
    assert a.aircraft == b.aircraft and a == b
    assert a.aircraft != c.aircraft


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="types"):
        lincoln.lincoln_encounter(seed=0, types=[])
    with pytest.raises(ValueError, match="types"):
        lincoln.lincoln_encounter(seed=0, types=["NOPE"])
    with pytest.raises(ValueError, match="passive_fraction"):
        lincoln.lincoln_encounter(seed=0, types=TYPES, passive_fraction=1.5)
    with pytest.raises(ValueError, match="layers"):
        lincoln.lincoln_encounter(seed=0, types=TYPES, layers=[6])
    with pytest.raises(ValueError, match="lead_s"):
        lincoln.lincoln_encounter(seed=0, types=TYPES, lead_s=-1.0)
    with pytest.raises(ValueError, match="max_draws"):
        lincoln.lincoln_encounter(seed=0, types=TYPES, max_draws=0)
    with pytest.raises(ValueError, match="max_draws"):
        lincoln.lincoln_encounter(seed=0, types=TYPES, max_draws=1, layers=[1])


def test_encounters_within_envelopes() -> None:
    passive = 0
    for seed in range(50):
        enc = lincoln.lincoln_encounter(seed=seed, types=TYPES, passive_fraction=0.5)
        assert enc.tca_s == pytest.approx(lincoln.DEFAULT_LEAD_S + 40.0)
        assert enc.layer in (4, 5) and enc.draws >= 1
        ids = [a.aircraft_id for a in enc.aircraft]
        assert ids == ["AC1", "AC2"]
        assert enc.aircraft[0].equipage is Equipage.COOPERATIVE
        passive += enc.aircraft[1].equipage is Equipage.PASSIVE
        for a in enc.aircraft:
            env = load_type(a.type_name).envelope
            alts = [a.pos_m[2]] + [w.alt_m for w in a.route]
            assert max(alts) <= env.ceiling_m and min(alts) > 18000.0 * 0.3048 - 3000.0
            lo, hi = tas_range_mps(env, [min(alts), max(alts)])
            assert lo <= a.speed_mps <= hi
            assert env.vs_min_mps <= a.vs_mps <= env.vs_max_mps
            assert a.planned_vs_mps >= 2.54
    assert 5 < passive < 45


def _fly(enc: lincoln.LincolnEncounter, seed: int, out: Path) -> tuple[float, float, float]:
    sc = Scenario(
        name="l",
        duration_s=enc.tca_s + 120,
        cycle_s=1.0,
        seed=seed,
        model=Model.POINTMASS,
        logic=replace(LogicParams(), resolver=Resolver.NONE),
        aircraft=enc.aircraft,
    )
    simulation.run(sc, out_dir=out)
    cpa = trajectory_cpa(out / "trajectory.csv", "AC1", "AC2")
    return cpa.hmd_m - enc.hmd_m, cpa.vmd_m - enc.vmd_m, cpa.time_s - enc.tca_s


# Tolerances. Only windows without turns and without speed changes are drawn (our
# flight-plan law cannot follow the model's 0.25-3 deg/s turns: lincoln.TURN_ACCEL_MPS2), so
# the horizontal geometry is flown exactly (measured over seeds 0-39: HMD and CPA time
# errors below 0.01 m and 0.01 s). A window whose vertical rate changes is flown at one
# planned rate towards each waypoint's altitude: VMD errors up to 85 m (median 9 m) over
# the 24 such windows of seeds 0-39, none for the 16 level or constant-rate ones.
STRAIGHT_TOL = (0.1 * 1852.0, 50.0 * 0.3048, 1.0)
MANOEUVRE_TOL = (0.1 * 1852.0, 120.0, 1.0)


def test_cpa_reproduced_without_avoidance(tmp_path: Path) -> None:
    straight = 0
    for seed in range(20):
        enc = lincoln.lincoln_encounter(seed=seed, types=TYPES)
        dh, dv, dt = _fly(enc, seed, tmp_path / str(seed))
        tol = MANOEUVRE_TOL if enc.manoeuvring else STRAIGHT_TOL
        straight += not enc.manoeuvring
        assert abs(dh) <= tol[0] and abs(dv) <= tol[1] and abs(dt) <= tol[2], (seed, dh, dv, dt)
    assert straight >= 1  # seeds 0-19 have straight windows with constant vertical rates
