"""Surveillance in the cycle loop (issue 10): each receiver's own picture feeds the logic, the
separation monitor judges the truth; a perfect picture changes no byte of the reports;
symmetry under noise (incompatible manoeuvres of cooperative pairs) is counted per run."""

from __future__ import annotations

import tomllib
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from acas_fdm.io.scenario_file import parse_scenario
from acas_fdm.io.sweep_file import load_sweep
from acas_fdm.logic.field import pair_parameters
from acas_fdm.logic.pairs import from_pairs
from acas_fdm.logic.params import LogicParams, Resolver
from acas_fdm.scenario import Scenario
from acas_fdm.simulation import (
    RunResult,
    _Incompatibility,
    _incompatible_sparse,
    batch_key,
    pair_layouts,
    run,
    run_batch,
)
from acas_fdm.surveillance import (
    SurveillanceConfig,
    horizontal_sense,
    incompatible_senses,
    vertical_sense,
)

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"
# Ordinary ADS-B: issue 10's cell (NACp 8 / NACv 2, 1 s latency, 10 % drops).
ADSB = {"nacp": 8, "nacv": 2, "latency_s": 1.0, "drop_probability": 0.1}
# Every key that can say "no error" spelled out.
PERFECT = {
    "position_sigma_m": 0.0,
    "velocity_sigma_mps": 0.0,
    "altitude_sigma_m": 0.0,
    "vertical_rate_sigma_mps": 0.0,
    "update_s": 1.0,
    "latency_s": 0.0,
    "drop_probability": 0.0,
    "own_position_sigma_m": 0.0,
}


def _doc(name: str) -> dict[str, Any]:
    with (SCENARIOS / f"{name}.toml").open("rb") as f:
        doc = tomllib.load(f)
    doc["model"] = "pointmass"
    return doc


def _scenario(doc: dict[str, Any], name: str = "s") -> Scenario:
    return parse_scenario(doc, SCENARIOS / f"{name}.toml", name)


def _files(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


def _comparable(result: RunResult) -> dict[str, Any]:
    d = asdict(result)
    d.pop("wall_s")
    d.pop("out_dir")
    return d


@pytest.mark.parametrize("name", ["headon", "convergence-16"])
def test_a_perfect_picture_changes_no_byte(name: str, tmp_path: Path) -> None:
    """No [surveillance], an empty one, one spelling every error out as 0 (and an aircraft's
    own perfect table): every report byte for byte the same."""
    plain = _doc(name)
    if name == "headon":
        plain["duration_s"] = 400.0  # past the closest approach (about 240 s)
    empty = {**plain, "surveillance": {}}
    explicit = {**plain, "surveillance": dict(PERFECT)}
    if "aircraft" in plain:
        aircraft = [dict(a) for a in plain["aircraft"]]
        aircraft[0]["surveillance"] = {"position_sigma_m": 0.0, "latency_s": 0.0}
        explicit["aircraft"] = aircraft
    outs = {}
    for label, doc in (("plain", plain), ("empty", empty), ("explicit", explicit)):
        sc = _scenario(doc, name)
        assert (sc.surveillance_configs() is None) == (label == "plain")
        run(sc, out_dir=tmp_path / label)
        outs[label] = _files(tmp_path / label)
    assert "run.csv" in outs["plain"] and "pairs.csv" in outs["plain"]
    assert outs["empty"] == outs["plain"]
    assert outs["explicit"] == outs["plain"]


def test_a_perfect_run_in_a_noisy_batch_is_the_run_alone() -> None:
    """Runs with different surveillance share a batch (batch_key ignores it): the perfect
    one, then flown through the picture path, gets the truth's numbers bit for bit."""
    doc = _doc("convergence-8")
    doc["duration_s"] = 900.0
    sc = _scenario(doc)
    noisy = replace(sc, surveillance=SurveillanceConfig(**ADSB))  # type: ignore[arg-type]
    perfect = replace(sc, surveillance=SurveillanceConfig())
    assert batch_key(noisy) == batch_key(sc) == batch_key(perfect)
    alone = run_batch([sc])[0]
    mixed = run_batch([noisy, perfect])
    assert _comparable(mixed[1]) == _comparable(alone)
    assert _comparable(mixed[0]) != _comparable(alone)


def test_noisy_runs_are_deterministic_and_the_same_in_a_batch(tmp_path: Path) -> None:
    doc = {**_doc("fig10c"), "surveillance": dict(ADSB), "duration_s": 360.0}
    sc = _scenario(doc, "fig10c")
    run(sc, out_dir=tmp_path / "a")
    run(sc, out_dir=tmp_path / "b")
    assert _files(tmp_path / "a") == _files(tmp_path / "b")
    # the seed draws the errors and drops
    other = replace(sc, seed=sc.seed + 1)
    run(other, out_dir=tmp_path / "c")
    assert _files(tmp_path / "c")["trajectory.csv"] != _files(tmp_path / "a")["trajectory.csv"]
    # in a batch, with runs leaving it at different times: each run as alone
    short = replace(sc, seed=sc.seed + 2, duration_s=200.0)
    batch = run_batch([short, sc, other], out_dirs=[None, tmp_path / "d", None])
    assert _files(tmp_path / "d") == _files(tmp_path / "a")
    assert _comparable(batch[0]) == _comparable(run(short))
    assert _comparable(batch[2]) == _comparable(run(other))


def test_the_monitor_judges_the_truth() -> None:
    """Without avoidance (``none``) and with an exact own navigation, a noisy picture cannot
    change the flight: the separation monitor (which judges the true states) finds the same
    losses, minima and protection-volume entries as with the perfect picture."""
    doc = {**_doc("fig10c"), "resolver": "none", "duration_s": 360.0}
    truth = run(_scenario(doc, "fig10c"))
    noisy_doc = {**doc, "surveillance": {**ADSB, "nacp": 5, "latency_s": 3.0}}
    noisy = run(_scenario(noisy_doc, "fig10c"))
    assert truth.los > 0 and truth.conflicts > 0
    assert _comparable(noisy) == _comparable(truth)


def test_surveillance_takes_the_dense_pair_layout() -> None:
    params = LogicParams()
    far = np.full(3, 1e9)
    assert pair_layouts(100, params, far, 10.0) == (True, False)
    assert pair_layouts(500, params, far, 10.0) == (True, True)
    assert pair_layouts(100, params, far, 10.0, surveillance=True) == (False, False)
    assert pair_layouts(500, params, far, 10.0, surveillance=True) == (False, False)


def test_a_noisy_run_with_many_aircraft_flies_dense() -> None:
    """From 24 aircraft the logic is sparse without surveillance, dense with it."""
    doc = _doc("convergence-32")
    doc["duration_s"] = 60.0
    doc["surveillance"] = dict(ADSB)
    result = run(_scenario(doc, "convergence-32"))
    assert result.status == "complete"


def _random_forces(rng: np.random.Generator, runs: int, n: int) -> tuple[Any, ...]:
    pos = rng.normal(0.0, 20_000.0, (runs, n, 3))
    vel = rng.normal(0.0, 200.0, (runs, n, 3))
    pf = rng.normal(0.0, 1.0, (runs, n, n, 3))
    pf[rng.random((runs, n, n)) < 0.3] = 0.0
    pf[..., np.arange(n), np.arange(n), :] = 0.0
    coop = rng.random((runs, n)) < 0.8
    return pos, vel, pf, coop


def test_incompatibility_in_sparse_slots_is_the_dense_one() -> None:
    rng = np.random.default_rng(5)
    runs, n = 3, 7
    pos, vel, pf, coop = _random_forces(rng, runs, n)
    params = LogicParams()
    dense_pp = pair_parameters(pos, vel, params)
    inc = incompatible_senses(horizontal_sense(pf, dense_pp.r), vertical_sense(pf), coop)
    assert inc.horizontal.any() and inc.vertical.any()
    # every pair but a few, as slots
    iu, ju = np.triu_indices(n, 1)
    keep = rng.random(len(iu)) < 0.8
    first = np.concatenate([b * n + iu[keep] for b in range(runs)])
    second = np.concatenate([b * n + ju[keep] for b in range(runs)])
    lay = from_pairs(first, second, (runs,), n)
    assert lay.index is not None
    jj = lay.index % n
    pf_s = np.take_along_axis(pf, jj[..., None], axis=2)
    pp = pair_parameters(pos, vel, params, lay)
    h, v, j_s = _incompatible_sparse(horizontal_sense(pf_s, pp.r), vertical_sense(pf_s), coop, lay)
    kept = np.zeros((runs, n, n), dtype=bool)
    kept[:, iu[keep], ju[keep]] = kept[:, ju[keep], iu[keep]] = True
    for dense_flags, sparse_flags in ((inc.horizontal, h), (inc.vertical, v)):
        got = {(b, i, int(j_s[b, i, k])) for b, i, k in zip(*np.nonzero(sparse_flags), strict=True)}
        want = {(b, i, j) for b, i, j in zip(*np.nonzero(dense_flags & kept), strict=True)}
        assert got == want


def test_incompatibility_counts_pairs_and_pair_cycles() -> None:
    rng = np.random.default_rng(2)
    runs, n = 2, 5
    pos, vel, _, _ = _random_forces(rng, runs, n)
    coop = np.ones((runs, n), dtype=bool)
    pp = pair_parameters(pos, vel, LogicParams())
    lateral = np.stack([pp.r[..., 1], -pp.r[..., 0], np.zeros((runs, n, n))], axis=-1)
    # symmetrical forces (F_ji = -F_ij), right of each line of sight: never incompatible
    pf = lateral / np.maximum(np.linalg.norm(lateral, axis=-1, keepdims=True), 1e-9)
    counter = _Incompatibility(4)
    active = np.array([1, 3])
    counter.update(active, pf, pp, coop)
    assert counter.cycles.tolist() == [0, 0, 0, 0]
    # run 0 of the batch (scenario 1): pair (1, 3) both right of the same world direction
    bad = pf.copy()
    bad[0, 3, 1] = -bad[0, 3, 1]  # j moves left of its line of sight: same way as i
    bad[0, 3, 1, 2] = bad[0, 1, 3, 2] = 0.5  # and both climb
    for _ in range(3):
        counter.update(active, bad, pp, coop)
    res = counter.record(RunResult(**_result_fields()), 1)
    assert (res.incompatible_pairs, res.incompatible_h_pairs, res.incompatible_v_pairs) == (1, 1, 1)
    assert res.incompatible_cycles == 3
    assert counter.record(RunResult(**_result_fields()), 3).incompatible_pairs == 0
    # a passive aircraft's pairs are never counted
    counter = _Incompatibility(2)
    coop[0, 3] = False
    counter.update(np.array([0, 1]), bad, pp, coop)
    assert counter.cycles.tolist() == [0, 0]


def _result_fields() -> dict[str, Any]:
    return dict(
        name="x",
        status="complete",
        model="pointmass",
        resolver="sff",
        seed=0,
        simulated_s=0.0,
        wall_s=0.0,
        los=0,
        los_events=0,
        nmac=0,
        conflicts=0,
        conflict_pairs=0,
        min_sep_nm=0.0,
    )


def _noisy_seeds(name: str, seeds: int) -> list[RunResult]:
    doc = {**_doc(name), "surveillance": dict(ADSB)}
    sc = _scenario(doc, name)
    return run_batch([replace(sc, seed=s) for s in range(seeds)])


# The exact head-on and the symmetric stars (Figure 10c, 10d: four aircraft at one level)
# with ordinary ADS-B: no pair ever turns towards the other. Issue 10 asks for 50 seeds: the
# head-on here, the stars on fewer (50 each measured in docs/surveillance.md: 0 everywhere).
@pytest.mark.parametrize(("name", "seeds"), [("headon", 50), ("fig10c", 20), ("fig10d", 10)])
def test_no_pair_turns_towards_the_other_under_noise(name: str, seeds: int) -> None:
    results = _noisy_seeds(name, seeds)
    assert [r.incompatible_h_pairs for r in results] == [0] * seeds
    assert [r.incompatible_v_pairs for r in results] == [0] * seeds
    assert [r.los for r in results] == [0] * seeds
    assert len({r.min_sep_nm for r in results}) > 1  # the noise did change the flights


@pytest.mark.xfail(
    strict=True,
    reason="known (docs/surveillance.md): in the 3-D polygon the horizontal signing of pairs "
    "2000+ ft apart follows the noisy picture (rho^2-scaled vertical rates), and the two "
    "aircraft of a pair pick opposite sides with the shipped defaults; the remedy "
    "(sign_by los_side + flee_by los, tests/test_symmetry_remedy.py) is off by default",
)
def test_no_pair_turns_towards_the_other_in_the_3d_polygon_under_noise() -> None:
    results = _noisy_seeds("convergence-8", 4)
    assert [r.incompatible_h_pairs for r in results] == [0] * 4


def test_without_noise_no_pair_is_incompatible() -> None:
    """The truth's forces are symmetrical by construction: the count is 0 (polygon, 3-D)."""
    result = run(_scenario(_doc("convergence-8"), "convergence-8"))
    assert result.incompatible_pairs == result.incompatible_cycles == 0


def test_a_sweep_over_surveillance_quality() -> None:
    """Whole [surveillance] tables as one axis (accuracy classes in pairs, and no errors),
    keys within them as others; each run gets its own copy of its table."""
    spec = load_sweep(SCENARIOS / "surveillance-encounters.toml")
    assert spec.columns == ["surveillance", "latency_s", "drop_probability", "hmd_nm", "vmd_ft"]
    assert [len(p.values) for p in spec.params] == [5, 3, 3, 3, 2]
    # the surveillance axes only, one seed, one resolver: the 45 cells
    small = replace(spec, params=spec.params[:3], seeds=(0,), resolvers=("sff",))
    tasks = small.tasks()
    assert len(tasks) == 45
    configs = set()
    for t in tasks:
        sc = parse_scenario(t.document, Path(t.source), t.name)
        cfgs = sc.surveillance_configs()
        assert cfgs is not None
        c = cfgs[0]
        params = dict(t.params)
        assert c.latency_s == params["latency_s"]
        assert c.drop_probability == params["drop_probability"]
        assert t.document["surveillance"] is not params["surveillance"]
        configs.add((c.nacp, c.nacv, c.latency_s, c.drop_probability))
    assert len(configs) == 45
    assert (None, None, 0.0, 0.0) in configs and (8, 2, 1.0, 0.1) in configs
    assert all(not v for v in small.params[0].values[0:1])  # {}: the perfect picture
    sizes = {
        "surveillance-polygon": [5, 3, 3, 3],
        "surveillance-encounters-adsb": [2, 3, 2],
        "surveillance-polygon-adsb": [2, 3],
    }
    for name, size in sizes.items():
        assert [len(p.values) for p in load_sweep(SCENARIOS / f"{name}.toml").params] == size


def test_the_baselines_see_the_picture_too() -> None:
    """mvp and vo take the dense picture as well: a noisy run completes and differs."""
    doc = {**_doc("headon"), "resolver": "mvp", "duration_s": 300.0}
    truth = run(_scenario(doc, "headon"))
    noisy = run(_scenario({**doc, "surveillance": dict(ADSB)}, "headon"))
    assert noisy.status == "complete"
    assert _comparable(noisy) != _comparable(truth)
    assert Resolver.MVP.value == noisy.resolver
