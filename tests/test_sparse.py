"""The sparse pair layout (neighbour lists within range, logic/pairs.py, acas_fdm/neighbours.py)
gives the dense layout's commands: the same pair forces at the same pairs, the same sums,
batches included, for every logic option; any superset of the pairs within range does too."""

from __future__ import annotations

import csv
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from acas_fdm import simulation
from acas_fdm.io import load_scenario
from acas_fdm.logic.field import Perceived
from acas_fdm.logic.pairs import dense, from_pairs
from acas_fdm.logic.params import LogicParams, Resolver
from acas_fdm.logic.resolve import Avoidance, Plan, Traffic, commands
from acas_fdm.logic.sliding import MODE_NONE
from acas_fdm.neighbours import layout_within, pairs_within
from acas_fdm.scenario import Model
from acas_fdm.simulation import RunResult, run_batch
from acas_fdm.units import NM
from tests.test_batch import LOGIC_OPTIONS, _random_runs

ROOT = Path(__file__).resolve().parent.parent
SFF_OPTIONS = [p for p in LOGIC_OPTIONS if p.resolver not in (Resolver.MVP, Resolver.VO)]


def _traffic(rng: np.random.Generator, runs: int, n: int, side_m: float) -> tuple[Traffic, Plan]:
    """``runs`` pictures of n aircraft (the batch tests' draws) spread over a square of
    ``side_m``: most pairs beyond range, some close enough to interact; each flying to a
    waypoint 100 NM ahead."""
    traffic, plan = _random_runs(rng, runs, n)
    pos = traffic.pos_m.copy()
    pos[..., :2] = (pos[..., :2] + 15 * NM) * (side_m / (30 * NM))
    track = traffic.vel_mps[..., :2] / np.linalg.norm(traffic.vel_mps[..., :2], axis=-1)[..., None]
    target = plan.target_m.copy()
    target[..., :2] = pos[..., :2] + 100 * NM * track
    assert plan.leg_start_m is not None
    return replace(traffic, pos_m=pos), replace(
        plan, target_m=target, leg_start_m=pos[..., :2] - 10 * NM
    )


def _scatter(avo: Avoidance, field: np.ndarray, n: int) -> np.ndarray:
    """A sparse pair array (runs, N, K, ...) at its dense places (runs, N, N, ...), 0 elsewhere."""
    lay = avo.pairs.layout
    assert lay.index is not None and lay.valid is not None
    runs = field.shape[0]
    out = np.zeros((runs, n, n, *field.shape[3:]), dtype=field.dtype)
    b, i, k = np.nonzero(lay.valid)
    out[b, i, lay.index[b, i, k] - b * n] = field[b, i, k]
    return out


def _assert_same(avo_d: Avoidance, avo_s: Avoidance, n: int) -> None:
    np.testing.assert_allclose(avo_s.force, avo_d.force, rtol=0, atol=1e-12)
    np.testing.assert_allclose(_scatter(avo_s, avo_s.pair_force, n), avo_d.pair_force, atol=1e-12)
    np.testing.assert_array_equal(_scatter(avo_s, avo_s.mode, n), avo_d.mode)
    u_d = np.where(avo_d.visible, avo_d.potential.u, 0.0)
    np.testing.assert_allclose(_scatter(avo_s, avo_s.potential.u, n), u_d, atol=1e-12)


@pytest.mark.parametrize("params", SFF_OPTIONS, ids=range(len(SFF_OPTIONS)))
def test_sparse_commands_are_the_dense_ones(params: LogicParams) -> None:
    rng = np.random.default_rng(11)
    runs, n = 3, 48
    traffic, plan = _traffic(rng, runs, n, 90 * NM)
    u_max = rng.uniform(1.5, 3.0, (runs, n))
    ranges = np.array([12 * NM, 25 * NM, 40 * NM])
    accel_d, avo_d = commands(traffic, plan, params, u_max, ranges)
    layout = layout_within(traffic.pos_m, ranges)
    assert layout.k < n  # really sparse
    accel_s, avo_s = commands(traffic, plan, params, u_max, ranges, layout)
    np.testing.assert_allclose(accel_s, accel_d, rtol=0, atol=1e-12)
    _assert_same(avo_d, avo_s, n)
    if params.resolver is not Resolver.NONE:
        assert (avo_s.mode != MODE_NONE).sum() >= 4  # the sample avoids


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), extra=st.integers(0, 200))
def test_any_superset_of_the_pairs_in_range_gives_the_same_commands(seed: int, extra: int) -> None:
    rng = np.random.default_rng(seed)
    runs, n = 2, 20
    traffic, plan = _traffic(rng, runs, n, 70 * NM)
    u_max = np.full((runs, n), 2.5)
    params = LogicParams()
    accel_d, avo_d = commands(traffic, plan, params, u_max)
    first, second = pairs_within(traffic.pos_m, params.range_m)
    # Pairs beyond range added at random (within each run): they must change nothing.
    b = rng.integers(0, runs, extra)
    i, j = rng.integers(0, n, extra), rng.integers(0, n, extra)
    keep = i != j
    lo, hi = np.minimum(i, j)[keep] + b[keep] * n, np.maximum(i, j)[keep] + b[keep] * n
    codes = np.unique(np.concatenate([first * runs * n + second, lo * runs * n + hi]))
    layout = from_pairs(codes // (runs * n), codes % (runs * n), (runs,), n)
    accel_s, avo_s = commands(traffic, plan, params, u_max, None, layout)
    np.testing.assert_allclose(accel_s, accel_d, rtol=0, atol=1e-12)
    _assert_same(avo_d, avo_s, n)


def test_cooperative_pair_forces_stay_antisymmetric_in_the_sparse_layout() -> None:
    rng = np.random.default_rng(5)
    runs, n = 2, 60
    traffic, plan = _traffic(rng, runs, n, 80 * NM)
    traffic = Traffic(
        pos_m=traffic.pos_m,
        vel_mps=traffic.vel_mps,
        acc_mps2=traffic.acc_mps2,
        cooperative=np.ones((runs, n), dtype=bool),
        address=traffic.address,
    )
    params = LogicParams(vertical_band_m=0.0)
    _, avo = commands(
        traffic,
        plan,
        params,
        np.full((runs, n), 2.5),
        None,
        layout_within(traffic.pos_m, params.range_m),
    )
    lay = avo.pairs.layout
    assert lay.reverse is not None
    f = avo.pair_force.reshape(-1, 3)
    back = f[lay.reverse.reshape(-1)].reshape(avo.pair_force.shape)
    assert (avo.mode != MODE_NONE).any()
    np.testing.assert_array_equal(
        np.where(lay.offdiag[..., None], back, 0.0),
        np.where(lay.offdiag[..., None], -avo.pair_force, 0.0),
    )


def test_layout_slots_and_reverse() -> None:
    """Each slot's reverse is the slot of the same pair seen from the other side; padding
    points at the aircraft itself and is masked out."""
    first = np.array([0, 0, 1, 4, 5])
    second = np.array([1, 2, 3, 5, 7])  # run 0: aircraft 0-3, run 1: 4-7
    lay = from_pairs(first, second, (2,), 4)
    assert lay.index is not None and lay.valid is not None and lay.reverse is not None
    assert lay.k == 2
    idx, valid, rev = lay.index.reshape(-1, 2), lay.valid.reshape(-1), lay.reverse.reshape(-1)
    flat_idx = idx.reshape(-1)
    for s in np.flatnonzero(valid):
        i, j = s // 2, flat_idx[s]
        assert flat_idx[rev[s]] == i and rev[s] // 2 == j
    assert not valid[2 * 2 + 1]  # aircraft 2 has one neighbour: its second slot is padding
    assert flat_idx[2 * 2 + 1] == 2
    assert dense(4).k == 4 and dense(4).dense


def _fly(path: Path, out: Path, runs: int = 1) -> list[RunResult]:
    base = load_scenario(path)
    scenarios = [replace(base, seed=base.seed + r) for r in range(runs)]
    return run_batch(scenarios, out_dirs=[out / str(r) for r in range(runs)], model=Model.POINTMASS)


@pytest.mark.parametrize("runs", [1, 3])
def test_sparse_monitor_reports_what_the_dense_one_does(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, runs: int
) -> None:
    """On the polygon every pair meets within range: the sparse monitor (pairs added as they
    come within range, tracked while they are in it) writes the dense one's reports byte for
    byte, batches included, but for the minima a pair reaches beyond range only (the dense
    monitor follows every pair everywhere; pairs.csv: the sparse one then says inf); so does
    the sparse logic beside the dense one (convergence-32 flies sparse already)."""
    path = ROOT / "scenarios" / "convergence-32.toml"
    dense_out, sparse_out = tmp_path / "dense", tmp_path / "sparse"
    monkeypatch.setattr(simulation, "SPARSE_LOGIC_MIN_N", 10_000)
    dense_res = _fly(path, dense_out, runs)
    monkeypatch.setattr(simulation, "SPARSE_LOGIC_MIN_N", 2)
    monkeypatch.setattr(simulation, "SPARSE_MONITOR_MIN_N", 2)
    _fly(path, sparse_out, runs)
    assert any(r.conflicts > 0 for r in dense_res)  # the sample has events to compare
    sc = load_scenario(path)
    # Out of range at both cycle samples around it (the minimum between them interpolated).
    reach_nm = (sc.logic.range_m - 2 * simulation.MAX_GROUND_SPEED_MPS * sc.cycle_s) / NM
    beyond = 0
    for r in range(runs):
        for name in ("trajectory.csv", "events.csv", "summary.csv", "run.csv"):
            a = (dense_out / str(r) / name).read_text()
            b = (sparse_out / str(r) / name).read_text()
            if name == "run.csv":  # the wall time differs
                a, b = (
                    "\n".join(x for x in t.splitlines() if not x.startswith("wall")) for t in (a, b)
                )
            assert a == b, name
        with (dense_out / str(r) / "pairs.csv").open() as f:
            rows_d = list(csv.DictReader(f))
        with (sparse_out / str(r) / "pairs.csv").open() as f:
            rows_s = list(csv.DictReader(f))
        assert [x["pair"] for x in rows_d] == [x["pair"] for x in rows_s]
        for d, sp in zip(rows_d, rows_s, strict=True):
            for key, value in d.items():
                if sp[key] != value:
                    # Only a minimum reached out of range (and its time) may differ.
                    metric = {"min_h_time_s": "min_h_nm", "min_dist_time_s": "min_dist_nm"}.get(
                        key, key
                    )
                    assert metric in d and float(d[metric]) > reach_nm, (key, d, sp)
                    beyond += 1
    assert beyond > 0  # the case is in the sample


def test_sparse_monitor_tracks_only_pairs_that_came_within_range(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Two aircraft far apart and a close head-on pair: the sparse monitor lists the pair
    that met (its LoS without avoidance counted as the dense monitor does), not the others."""
    path = ROOT / "scenarios" / "headon.toml"
    base = replace(
        load_scenario(path), logic=replace(load_scenario(path).logic, resolver=Resolver.NONE)
    )
    far = [
        replace(
            s,
            aircraft_id=f"FAR{k}",
            address=0xB00000 + k,
            pos_m=(s.pos_m[0] + 400 * NM, s.pos_m[1], s.pos_m[2]),
            route=tuple(replace(w, east_m=w.east_m + 400 * NM) for w in s.route),
        )
        for k, s in enumerate(base.aircraft)
    ]
    sc = replace(base, aircraft=base.aircraft + tuple(far))
    monkeypatch.setattr(simulation, "SPARSE_LOGIC_MIN_N", 2)
    monkeypatch.setattr(simulation, "SPARSE_MONITOR_MIN_N", 2)
    sparse = run_batch([sc], out_dirs=[tmp_path / "s"], model=Model.POINTMASS)[0]
    monkeypatch.setattr(simulation, "SPARSE_LOGIC_MIN_N", 10_000)
    monkeypatch.setattr(simulation, "SPARSE_MONITOR_MIN_N", 10_000)
    dense = run_batch([sc], out_dirs=[tmp_path / "d"], model=Model.POINTMASS)[0]
    assert dense.los == sparse.los >= 2  # each pair (the far one too) loses separation
    pairs = (tmp_path / "s" / "pairs.csv").read_text().splitlines()
    assert len(pairs) == 1 + 2  # header, the two pairs that met
    assert len((tmp_path / "d" / "pairs.csv").read_text().splitlines()) == 1 + 6


@pytest.mark.parametrize("params", SFF_OPTIONS, ids=range(len(SFF_OPTIONS)))
def test_a_perfect_picture_gives_the_commands_of_the_truth(params: LogicParams) -> None:
    """Each receiver's own picture of its intruders (surveillance), equal to the truth, gives
    the truth's commands; a track lost (``valid`` False) is an intruder not seen."""
    rng = np.random.default_rng(3)
    runs, n = 2, 12
    traffic, plan = _traffic(rng, runs, n, 30 * NM)
    u_max = np.full((runs, n), 2.5)
    accel, avo = commands(traffic, plan, params, u_max)
    full = (runs, n, n, 3)
    picture = Perceived(
        pos_m=np.broadcast_to(traffic.pos_m[:, None], full).copy(),
        vel_mps=np.broadcast_to(traffic.vel_mps[:, None], full).copy(),
        acc_mps2=np.broadcast_to(traffic.acc_mps2[:, None], full).copy(),
        valid=np.ones((runs, n, n), dtype=bool),
    )
    accel_p, avo_p = commands(replace(traffic, perceived=picture), plan, params, u_max)
    np.testing.assert_allclose(accel_p, accel, rtol=0, atol=1e-12)
    np.testing.assert_allclose(avo_p.pair_force, avo.pair_force, rtol=0, atol=1e-12)
    # Receiver 0 of run 0 loses every track but one: it sees that one only.
    valid = picture.valid.copy()
    valid[0, 0, 2:] = False
    lost = replace(picture, pos_m=np.where(valid[..., None], picture.pos_m, np.nan), valid=valid)
    _, avo_l = commands(replace(traffic, perceived=lost), plan, params, u_max)
    assert np.isfinite(avo_l.force).all()
    assert not avo_l.visible[0, 0, 2:].any()
    np.testing.assert_array_equal(avo_l.visible[0, 0, :2], avo.visible[0, 0, :2])
