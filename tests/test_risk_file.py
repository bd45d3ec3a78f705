"""risk.csv of an encounter sweep: its columns, its counts recounted from runs.csv, its
ratios and nuisance share computed independently, failed runs left out."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest

from acas_fdm.io.risk_file import RISK_COLUMNS, risk_table
from acas_fdm.io.scenario_file import parse_scenario
from acas_fdm.io.sweep_file import parse_sweep
from acas_fdm.logic.params import Resolver
from acas_fdm.scenario import Model
from acas_fdm.simulation import run
from acas_fdm.sweep import is_encounter_sweep, run_sweep

ROOT = Path(__file__).resolve().parent.parent
ISSUE_COLUMNS = (
    "encounters, los_none, los, los_risk_ratio, los_risk_ratio_ci95_low, "
    "los_risk_ratio_ci95_high, nmac_none, nmac, nmac_risk_ratio, induced_los, induced_nmac, "
    "nuisance_pct, max_deviation_pct_max, max_alt_dev_ft_max"
).split(", ")


def _sweep_doc(out: Path, seeds: int) -> dict[str, object]:
    return {
        "sweep": {
            "name": "risk-test",
            "base": str(ROOT / "scenarios" / "encounter.toml"),
            "out": str(out),
            "seeds": seeds,
            "models": ["pointmass"],
            "resolvers": ["sff", "repulsive", "none"],
            "plot": True,
            "vary": {
                "generator": {"hmd_nm": [{"min": 0.0, "max": 3.0}, {"min": 6.0, "max": 12.0}]}
            },
        }
    }


def test_risk_csv_agrees_with_a_recount_of_runs_csv(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    run_sweep(_sweep_doc(out, 12), workers=2, progress=False)
    runs = pd.read_csv(out / "runs.csv")
    risk = pd.read_csv(out / "risk.csv")
    assert (out / "risk.png").stat().st_size > 0
    assert set(ISSUE_COLUMNS) <= set(risk.columns)
    assert len(risk) == 4  # 2 cells x (sff, repulsive)
    assert set(risk["hmd_nm"]) == {"0.0..3.0", "6.0..12.0"}
    for row in risk.itertuples():
        cell = runs[runs["hmd_nm"] == row.hmd_nm]
        none = cell[cell["resolver"] == "none"].set_index("seed")
        eq = cell[cell["resolver"] == row.resolver].set_index("seed")
        assert row.encounters == 12 == len(none) == len(eq)
        assert row.los_none == int((none["los"] > 0).sum())
        assert row.los == int((eq["los"] > 0).sum())
        assert row.nmac_none == int((none["nmac"] > 0).sum())
        assert row.nmac == int((eq["nmac"] > 0).sum())
        induced = int(((eq["los"] > 0) & ~(none["los"] > 0)).sum())
        assert row.induced_los == induced
        if row.los_none:
            assert row.los_risk_ratio == pytest.approx(row.los / row.los_none, abs=1e-6)
            assert row.los_risk_ratio_ci95_low <= row.los_risk_ratio + 1e-9
            assert row.los_risk_ratio <= row.los_risk_ratio_ci95_high + 1e-9
        far = none["min_h_2v0_nm"] >= 8.0
        moved = (eq["max_xtrack_nm"] > 1.0) | (eq["max_alt_dev_ft"] > 300.0)
        assert row.non_conflicts == int(far.sum())
        if far.any():
            assert row.nuisance_pct == pytest.approx(100.0 * (far & moved).sum() / far.sum())
        else:
            assert math.isnan(row.nuisance_pct)
        # risk.csv keeps 6 significant digits.
        assert row.max_alt_dev_ft_max == pytest.approx(eq["max_alt_dev_ft"].max(), rel=1e-5)
        assert row.not_reached == int((eq["not_reached"] > 0).sum())
    conflicts = risk[risk["hmd_nm"] == "0.0..3.0"]
    assert (conflicts["los_none"] == 12).all()  # HMD < 4 NM, VMD < 900 ft: all conflicts
    wide = risk[risk["hmd_nm"] == "6.0..12.0"]
    assert (wide["non_conflicts"] > 0).all()


def _runs(rows: list[tuple[str, int, int, int, float, float, float, str]]) -> pd.DataFrame:
    cols = ["resolver", "seed", "los", "nmac", "min_h_2v0_nm", "max_xtrack_nm", "max_alt_dev_ft"]
    df = pd.DataFrame([r[:7] for r in rows], columns=cols)
    df["status"] = [r[7] for r in rows]
    df["config"] = "base"
    df["model"] = "pointmass"
    df["weight"] = 1.0
    df["mean_deviation_pct"] = 1.0
    df["max_deviation_pct"] = 2.0
    df["not_reached"] = [1 if r[0] == "sff" and r[1] == 1 else 0 for r in rows]
    return df


def test_risk_table_on_known_runs() -> None:
    rows = [
        # resolver, seed, los, nmac, min_h_2v0_nm, max_xtrack_nm, max_alt_dev_ft, status
        ("none", 0, 1, 1, 0.1, 0.0, 0.0, "ok"),
        ("none", 1, 1, 0, 2.0, 0.0, 0.0, "ok"),
        ("none", 2, 0, 0, 9.0, 0.0, 0.0, "ok"),  # never a conflict
        ("none", 3, 0, 0, 10.0, 0.0, 0.0, "ok"),  # never a conflict
        ("none", 4, 1, 0, 1.0, 0.0, 0.0, "failed"),
        ("sff", 0, 0, 0, 5.0, 3.0, 0.0, "ok"),
        ("sff", 1, 1, 0, 3.0, 2.0, 100.0, "ok"),
        ("sff", 2, 1, 0, 3.0, 0.5, 500.0, "ok"),  # induced LoS, moved vertically
        ("sff", 3, 0, 0, 10.0, 0.2, 100.0, "ok"),  # not moved
        ("sff", 4, 0, 0, 9.0, 0.0, 0.0, "ok"),
    ]
    t = risk_table(_runs(rows), [], {"base": 4.0}, n_boot=200)
    assert list(t.columns) == ["config", "model", "resolver", *RISK_COLUMNS]
    r = t.iloc[0]
    assert (r.encounters, r.failed) == (4, 1)
    assert (r.los_none, r.los, r.induced_los) == (2, 2, 1)
    assert r.los_risk_ratio == pytest.approx(1.0)
    assert r.induced_los_risk == pytest.approx(0.5)
    assert (r.nmac_none, r.nmac) == (1, 0)
    assert r.nmac_risk_ratio == 0.0
    assert r.non_conflicts == 2
    assert r.nuisance_pct == pytest.approx(50.0)
    assert r.max_alt_dev_ft_max == 500.0
    assert r.max_xtrack_nm_max == 3.0
    assert r.not_reached == 1
    assert r.los_risk_ratio_ci95_low <= 1.0 <= r.los_risk_ratio_ci95_high


def test_only_encounter_sweeps_with_none_get_a_risk_table(tmp_path: Path) -> None:
    doc = _sweep_doc(tmp_path, 2)
    assert is_encounter_sweep(parse_sweep(doc, tmp_path / "s.toml", Path.cwd()))
    doc["sweep"]["resolvers"] = ["sff"]  # type: ignore[index]
    assert not is_encounter_sweep(parse_sweep(doc, tmp_path / "s.toml", Path.cwd()))
    fig11 = parse_sweep(
        {
            "sweep": {
                "base": str(ROOT / "scenarios" / "convergence-8.toml"),
                "resolvers": ["sff", "none"],
            }
        },
        tmp_path / "f.toml",
        Path.cwd(),
    )
    assert not is_encounter_sweep(fig11)


def _three(equipage: tuple[str, str, str]) -> dict[str, object]:
    """AC2 and AC3 meet head-on at FL330; AC1 flies 60 NM north of them, parallel."""
    ac = [
        ("AC1", equipage[0], -30.0, 60.0, 40.0),
        ("AC2", equipage[1], -30.0, 0.0, 40.0),
        ("AC3", equipage[2], 30.0, 0.0, -40.0),
    ]
    return {
        "name": "two-passive",
        "duration_s": 500.0,
        "aircraft": [
            {
                "id": i,
                "type": "A320",
                "equipage": e,
                "x_nm": x,
                "y_nm": y,
                "alt_ft": 33000.0,
                "speed_kt": 450.0,
                "route": [{"x_nm": to, "y_nm": y}],
            }
            for i, e, x, y, to in ac
        ],
    }


def test_a_loss_between_two_passive_aircraft_is_not_the_logics() -> None:
    # Two passive aircraft lose separation with each other whatever the cooperative one does:
    # counted in every pair's count, not in the pairs with an equipped aircraft.
    s = parse_scenario(_three(("cooperative", "passive", "passive")), Path("t.toml"), "t")
    res = run(s, model=Model.POINTMASS)
    assert (res.los, res.los_equipped, res.nmac_equipped) == (1, 0, 0)
    assert res.nmac == 1
    # The same geometry with AC2 cooperative: now the pair is the logic's, and it avoids.
    s = parse_scenario(_three(("cooperative", "cooperative", "passive")), Path("t.toml"), "t")
    res = run(s, model=Model.POINTMASS)
    assert (res.los, res.los_equipped) == (0, 0)
    none = run(replace(s, logic=replace(s.logic, resolver=Resolver.NONE)), model=Model.POINTMASS)
    assert (none.los, none.los_equipped) == (1, 1)


def test_risk_table_counts_only_pairs_with_an_equipped_aircraft() -> None:
    rows = [
        ("none", 0, 1, 0, 0.1, 0.0, 0.0, "ok"),
        ("none", 1, 1, 1, 0.1, 0.0, 0.0, "ok"),
        ("none", 2, 2, 0, 0.1, 0.0, 0.0, "ok"),
        ("sff", 0, 1, 0, 0.1, 0.0, 0.0, "ok"),  # the passive pair's loss remains
        ("sff", 1, 1, 1, 0.1, 0.0, 0.0, "ok"),  # the same
        ("sff", 2, 0, 0, 5.0, 0.0, 0.0, "ok"),  # resolved
    ]
    runs = _runs(rows)
    # Seeds 0 and 1: the loss (and NMAC) is between two passive aircraft; seed 2: the own
    # aircraft's two losses, both resolved.
    runs["los_equipped"] = [0, 0, 2, 0, 0, 0]
    runs["nmac_equipped"] = 0
    r = risk_table(runs, [], {"base": 4.0}, n_boot=200).iloc[0]
    assert (r.los_none, r.los, r.los_risk_ratio) == (1, 0, 0.0)
    assert math.isnan(r.nmac_risk_ratio)  # no equipped NMAC unequipped: undefined
    assert (r.los_all_none, r.los_all) == (3, 2)
    assert r.los_all_risk_ratio == pytest.approx(2.0 / 3.0)
    assert (r.nmac_all_none, r.nmac_all, r.nmac_all_risk_ratio) == (1, 1, 1.0)
    # Without the columns (an older runs.csv) every pair counts, as before.
    old = risk_table(_runs(rows), [], {"base": 4.0}, n_boot=200).iloc[0]
    assert (old.los_none, old.los, old.los_risk_ratio) == (3, 2, pytest.approx(2.0 / 3.0))
