"""Batched runs: a run flown inside a batch (one vectorised state for many runs) gives exactly
the result, reports and runs.csv row it gives alone; finished runs leave the batch."""

from __future__ import annotations

import csv
import tomllib
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from acas_fdm import sweep
from acas_fdm.dynamics.pointmass import PointMassDynamics
from acas_fdm.io import load_scenario
from acas_fdm.io.scenario_file import parse_scenario
from acas_fdm.io.sweep_file import RunTask, load_sweep
from acas_fdm.logic.params import (
    Attraction,
    BandOnPlan,
    LevelOff,
    LogicParams,
    Resolver,
    Saturation,
    SignBy,
    ThresholdRule,
    TieBreak,
)
from acas_fdm.logic.resolve import Plan, Traffic, commands
from acas_fdm.logic.sliding import MODE_NONE
from acas_fdm.scenario import Model, Scenario
from acas_fdm.simulation import RunResult, batch_key, run, run_batch
from acas_fdm.units import FT, KT, NM

ROOT = Path(__file__).resolve().parent.parent
FIGURE11 = ROOT / "scenarios" / "figure11.toml"


def _tasks(ns: set[int], ranges: set[int], seeds: set[int]) -> list[RunTask]:
    return [
        t
        for t in load_sweep(FIGURE11).tasks()
        if dict(t.params)["n"] in ns and dict(t.params)["range_nm"] in ranges and t.seed in seeds
    ]


def _scenario(task: RunTask) -> Scenario:
    return parse_scenario(task.document, Path(task.source), task.name)


def _comparable(result: RunResult) -> dict[str, Any]:
    d = asdict(result)
    d.pop("wall_s")
    return d


# Ranges: none (0), no reaction volume with the look-ahead rule (16), around the paper's 35
# NM and the top of the grid; durations cut so that runs of a batch end at different times.
SAMPLE = _tasks({2, 8, 16}, {0, 16, 36, 60}, {0, 3})
DURATIONS_S = (1800.0, 900.0, 1200.0, 610.0)


@pytest.mark.parametrize("n", [2, 8, 16])
def test_batched_runs_are_bit_identical_to_single_runs(n: int) -> None:
    scenarios = [
        replace(_scenario(t), duration_s=DURATIONS_S[k % len(DURATIONS_S)])
        for k, t in enumerate(t for t in SAMPLE if dict(t.params)["n"] == n)
    ]
    groups: dict[tuple[object, ...], list[Scenario]] = {}
    for sc in scenarios:
        groups.setdefault(batch_key(sc), []).append(sc)
    assert len(groups) == 2  # the two logic configurations
    for group in groups.values():
        assert len({sc.logic.range_m for sc in group}) == 4
        assert len({sc.duration_s for sc in group}) == 4
        batched = run_batch(group)
        for sc, res in zip(group, batched, strict=True):
            alone = run(sc)
            assert res.simulated_s == sc.duration_s
            assert _comparable(res) == _comparable(alone), (sc.name, sc.seed, sc.logic.range_m)
    # The sample is not trivial: some runs avoid, some lose separation or conflict.
    assert any(a.avoiding_s > 0 for r in batched for a in r.aircraft)


def test_batched_reports_are_byte_identical(tmp_path: Path) -> None:
    base = load_scenario(ROOT / "scenarios" / "convergence-8.toml")
    scenarios = [
        base,
        replace(base, seed=4, duration_s=900.0, logic=replace(base.logic, range_m=20 * 1852.0)),
    ]
    batched = [tmp_path / "batched" / str(k) for k in range(2)]
    run_batch(scenarios, out_dirs=batched)
    for k, sc in enumerate(scenarios):
        alone = tmp_path / "alone" / str(k)
        run(sc, out_dir=alone)
        names = sorted(p.name for p in alone.iterdir())
        assert names == sorted(p.name for p in batched[k].iterdir())
        for name in names:
            assert (alone / name).read_bytes() == (batched[k] / name).read_bytes(), name


def test_a_finished_run_leaves_the_batch(monkeypatch: pytest.MonkeyPatch) -> None:
    base = load_scenario(ROOT / "scenarios" / "convergence-8.toml")
    scenarios = [replace(base, duration_s=d) for d in (300.0, 100.0, 200.0)]
    sizes: list[int] = []
    real_step = PointMassDynamics.step

    def step(self: PointMassDynamics, *args: Any, **kwargs: Any) -> Any:
        sizes.append(len(self.pos))
        return real_step(self, *args, **kwargs)

    monkeypatch.setattr(PointMassDynamics, "step", step)
    results = run_batch(scenarios)
    assert [r.simulated_s for r in results] == [300.0, 100.0, 200.0]
    assert sizes == [24] * 10 + [16] * 10 + [8] * 10


def test_only_compatible_runs_fly_together() -> None:
    base = load_scenario(ROOT / "scenarios" / "convergence-8.toml")
    other = replace(base, logic=replace(base.logic, eta_d_mps2=2.0))
    assert batch_key(base) != batch_key(other)
    assert batch_key(base) == batch_key(
        replace(base, seed=3, duration_s=60.0, logic=replace(base.logic, range_m=1.0))
    )
    with pytest.raises(ValueError, match="cannot fly in a batch"):
        run_batch([base, other])
    with pytest.raises(ValueError, match="point-mass"):
        run_batch([base, base], model=Model.JSBSIM)


def test_sweep_batches_group_point_mass_runs_only() -> None:
    tasks = _tasks({2, 16}, set(range(0, 61, 2)), set(range(10)))
    work = sweep.batches(tasks, 32)
    assert sorted(t.key for b in work for t in b) == sorted(t.key for t in tasks)
    assert all(len(b) <= 32 for b in work)
    for b in work:
        assert len({(t.config, dict(t.params)["n"]) for t in b}) == 1
    assert dict(work[0][0].params)["n"] == 16  # the most costly first
    jsbsim = [replace(t, model="jsbsim") for t in tasks[:5]]
    assert sweep.batches(jsbsim, 32) == [[t] for t in jsbsim]
    assert sweep.batch_size(2480, 2) == 310
    assert sweep.batch_size(100_000, 2) == sweep.MAX_BATCH
    assert sweep.batch_size(16, 2) == 2
    # Automatic sizes also cap the aircraft per batch: 64 runs of 16 aircraft, 256 of 2.
    capped = sweep.batches(tasks, 512, 1024)
    for b in capped:
        n = dict(b[0].params)["n"]
        assert len(b) <= 1024 // n
    assert max(len(b) for b in capped) == 310  # n = 2: 31 ranges x 10 seeds, one batch


def test_sweep_rows_batched_and_alone_are_identical() -> None:
    tasks = _tasks({4}, {10, 40}, {0, 1, 2})

    def without_wall(rows: list[dict[str, str]]) -> list[dict[str, str]]:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]

    batched = without_wall(sweep.execute_batch(tasks))
    assert batched == without_wall([sweep.execute_task(t) for t in tasks])
    assert all(r["status"] == "ok" for r in batched)


def test_a_run_failing_at_parse_time_in_a_batch_is_recorded() -> None:
    tasks = _tasks({2}, {10}, {0, 1})
    broken = replace(tasks[1], document={**tasks[1].document, "cycle_s": -1.0})
    rows = sweep.execute_batch([tasks[0], broken])
    assert [r["status"] for r in rows] == ["ok", "failed"]
    assert "cycle_s" in rows[1]["reason"]
    assert rows[0] == {**sweep.execute_task(tasks[0]), "wall_s": rows[0]["wall_s"]}


def test_batched_sweep_csv_matches_unbatched(tmp_path: Path) -> None:
    text = f"""
[sweep]
name = "b"
base = "{(ROOT / "scenarios" / "convergence-8.toml").as_posix()}"
seeds = 3
models = "pointmass"
plot = false
[sweep.vary]
"generator.n" = [2, 8]
"logic.range_nm" = [12, 36]
"""
    path = tmp_path / "b.toml"
    path.write_text(text)
    out = {}
    for size in (1, 6):
        sweep.run_sweep(path, out_dir=tmp_path / str(size), workers=1, progress=False, batch=size)
        with (tmp_path / str(size) / "runs.csv").open(newline="") as f:
            out[size] = [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(f)]
    assert len(out[1]) == 12
    assert out[1] == out[6]
    assert np.all([r["status"] == "ok" for r in out[6]])


# --- the logic alone: a batch of different runs, every option --------------------------------

LOGIC_OPTIONS = [
    LogicParams(),
    LogicParams(vertical_split_rate_mps=0.0),
    LogicParams(
        threshold_rule=ThresholdRule.LOOKAHEAD,
        level_off=LevelOff.TANGENT,
        hold_level_when_threatened=False,
        sign_by=SignBy.VELOCITY,
        saturation=Saturation.PAIR,
        ignore_diverging=False,
        repulsive_blend_rad=0.0,
        attraction=Attraction.LEG,
        att_accel_avoiding_mps2=1.5,
    ),
    LogicParams(sign_by=SignBy.ACCELERATION, tie_break=TieBreak.ADDRESS, adaptive_blend_rad=0.2),
    LogicParams(saturation=Saturation.URGENCY, threshold_rule=ThresholdRule.EXPLICIT),
    LogicParams(resolver=Resolver.REPULSIVE),
    LogicParams(resolver=Resolver.NONE),
    # Issue 9's options: release, signing by the miss, the band, the passive split.
    LogicParams(
        release_miss_low=1.0,
        release_miss_high=1.5,
        release_isolated_only=True,
        passive_by_miss=True,
        normal_blend=0.05,
        vertical_split_passive=True,
        vertical_band_m=300.0,
        vertical_band_max_threats=1,
    ),
    LogicParams(sign_by=SignBy.MISS, release_miss_low=0.5, release_miss_high=2.0),
    # Round 41's: the crowd's larger repulsive share, its band around the plan, the hold
    # judged at the closest point of approach.
    LogicParams(
        crowd_blend_rad=0.3,
        crowd_blend_visible=2,
        vertical_band_crowd_m=400.0,
        vertical_band_on_plan=BandOnPlan.CROWD,
        vertical_band_max_visible=2,
        vertical_band_seen_m=500.0,
        hold_level_miss_h0=1.0,
        att_crowd_accel_max_mps2=2.0,
        att_crowd_accel_avoiding_mps2=1.0,
    ),
    LogicParams(crowd_blend_rad=0.5, adaptive_blend_rad=0.2, vertical_band_on_plan=BandOnPlan.HOLD),
    # Round 43's: pairs kept apart vertically released, their gaps held.
    LogicParams(release_vertical_gap=True),
    LogicParams(release_vertical_gap=True, vertical_band_max_threats=0, vertical_band_m=600.0),
    LogicParams(release_crowd_miss_low=2.0, release_crowd_miss_high=2.5, release_gap_level_mps=0.5),
    # Round 44's: the crowd judged on the broadcast plans (a wider release, so that this
    # sample's crowds keep some pairs avoiding).
    LogicParams(
        release_crowd_on_plan=True,
        release_plan_vertical=True,
        release_miss_low=2.5,
        release_miss_high=3.0,
    ),
    LogicParams(crowd_by_plan_miss=True, release_plan_vertical=True),
    LogicParams(release_vertical_gap=True, release_gap_on_plan=True),
]


def _intents(runs: int, n: int, alt_m: np.ndarray) -> np.ndarray:
    rng = np.random.default_rng(11)
    target = alt_m + rng.choice([0.0, 0.0, -2000.0 * FT, 1500.0 * FT], (runs, n))
    return np.where(rng.uniform(size=(runs, n)) < 0.85, target, np.nan)


def _random_runs(rng: np.random.Generator, runs: int, n: int) -> tuple[Traffic, Plan]:
    """``runs`` different traffic pictures of n aircraft (mixed equipage, addresses), close
    enough to interact, as (runs, n, ...) arrays."""
    pos = np.stack(
        [
            rng.uniform(-15 * NM, 15 * NM, (runs, n)),
            rng.uniform(-15 * NM, 15 * NM, (runs, n)),
            rng.choice([29000 * FT, 30000 * FT, 31000 * FT], (runs, n))
            + rng.uniform(-300 * FT, 300 * FT, (runs, n)),
        ],
        axis=-1,
    )
    hdg = rng.uniform(0, 2 * np.pi, (runs, n))
    spd = rng.uniform(380 * KT, 460 * KT, (runs, n))
    vz = rng.choice([0.0, 5.0, -8.0, 1.0], (runs, n))
    vel = np.stack([spd * np.sin(hdg), spd * np.cos(hdg), vz], axis=-1)
    traffic = Traffic(
        pos_m=pos,
        vel_mps=vel,
        acc_mps2=rng.uniform(-1.0, 1.0, (runs, n, 3)),
        cooperative=rng.uniform(size=(runs, n)) < 0.7,
        address=rng.permutation(runs * n).reshape(runs, n).astype(np.int64) + 0xA00000,
        # Broadcast target altitudes (``release_gap_on_plan``), some none (NaN), from a
        # generator of their own (the other draws stay as they were).
        intent_alt_m=_intents(runs, n, pos[..., 2]),
    )
    plan = Plan(
        target_m=np.concatenate([-pos[..., :2], np.full((runs, n, 1), 30000 * FT)], axis=-1),
        has_target=rng.uniform(size=(runs, n)) < 0.9,
        speed_mps=spd,
        planned_vs_mps=np.full((runs, n), 8.0),
        leg_start_m=pos[..., :2] * 1.1,
        planned_alt_m=pos[..., 2] + rng.uniform(-800.0, 800.0, (runs, n)),
        start_alt_m=pos[..., 2] + rng.uniform(-800.0, 800.0, (runs, n)),
    )
    return traffic, plan


def _run(traffic: Traffic, plan: Plan, b: int) -> tuple[Traffic, Plan]:
    """Run ``b`` of a batch, as (n, ...) arrays (the unbatched call)."""
    fields = {f: getattr(traffic, f) for f in Traffic.__dataclass_fields__}
    t = Traffic(**{f: None if v is None else v[b] for f, v in fields.items()})  # perceived None
    p = Plan(**{f: getattr(plan, f)[b] for f in Plan.__dataclass_fields__})
    return t, p


@pytest.mark.parametrize("params", LOGIC_OPTIONS, ids=range(len(LOGIC_OPTIONS)))
def test_logic_commands_of_a_batch_are_those_of_each_run(params: LogicParams) -> None:
    rng = np.random.default_rng(7)
    runs, n = 4, 6
    traffic, plan = _random_runs(rng, runs, n)
    u_max = rng.uniform(1.5, 3.0, (runs, n))
    ranges = np.array([0.0, 12 * NM, 30 * NM, 60 * NM])
    accel, avo = commands(traffic, plan, params, u_max, ranges)
    assert accel.shape == (runs, n, 3) and avo.pair_force.shape == (runs, n, n, 3)
    for b in range(runs):
        t, p = _run(traffic, plan, b)
        one = replace(params, range_m=float(ranges[b]))
        accel_1, avo_1 = commands(t, p, one, u_max[b])
        np.testing.assert_array_equal(accel[b], accel_1)
        np.testing.assert_array_equal(avo.force[b], avo_1.force)
        np.testing.assert_array_equal(avo.pair_force[b], avo_1.pair_force)
        np.testing.assert_array_equal(avo.mode[b], avo_1.mode)
        np.testing.assert_array_equal(avo.potential.u[b], avo_1.potential.u)
    if params.resolver is not Resolver.NONE:
        assert (avo.mode[1:] != MODE_NONE).any()  # the sample avoids


def test_runs_with_routes_of_different_lengths_fly_together(tmp_path: Path) -> None:
    """Lincoln encounters have routes of 2 to 7 waypoints: padded in a batch, each run's
    reports are byte-identical to the run flown alone."""
    doc = tomllib.loads((ROOT / "scenarios" / "lincoln.toml").read_text())
    scenarios = []
    for seed in range(6):
        doc["seed"] = seed
        scenarios.append(parse_scenario(doc, ROOT / "scenarios" / "lincoln.toml", "lincoln"))
    assert len({max(len(a.route) for a in s.aircraft) for s in scenarios}) > 1
    outs = [tmp_path / f"batched{k}" for k in range(len(scenarios))]
    run_batch(scenarios, out_dirs=outs)
    for k in (0, 5):
        alone = tmp_path / f"alone{k}"
        run(scenarios[k], out_dir=alone)
        for name in ("trajectory.csv", "events.csv", "pairs.csv", "summary.csv", "run.csv"):
            assert (alone / name).read_bytes() == (outs[k] / name).read_bytes(), (k, name)
