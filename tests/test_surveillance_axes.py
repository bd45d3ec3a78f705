"""tools/surveillance_axes.py: each run's picture read from runs.csv, the strata pooled
into one risk ratio per picture, the axes taken around ordinary ADS-B."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location(
    "surveillance_axes", ROOT / "tools" / "surveillance_axes.py"
)
assert spec is not None and spec.loader is not None
axes = importlib.util.module_from_spec(spec)
sys.modules["surveillance_axes"] = axes
spec.loader.exec_module(axes)

ADSB = "{'nacp': 8, 'nacv': 2, 'latency_s': 1.0, 'drop_probability': 0.1}"
LATE = "{'nacp': 8, 'nacv': 2, 'latency_s': 2.0, 'drop_probability': 0.1}"


def _runs() -> pd.DataFrame:
    """Two strata x 10 seeds x {perfect, ADS-B, ADS-B 2 s late} x {sff, none}: the
    unequipped runs lose separation in stratum "a" only; sff loses once in "a" with the
    late picture, and once in "b" (induced) with ADS-B."""
    rows = []
    for surv in ("{}", ADSB, LATE):
        for stratum in ("a", "b"):
            for seed in range(10):
                for resolver in ("sff", "none"):
                    los = 0
                    if resolver == "none":
                        los = int(stratum == "a")
                    elif surv == LATE and stratum == "a" and seed == 0:
                        los = 1
                    elif surv == ADSB and stratum == "b" and seed == 3:
                        los = 1
                    rows.append({"run_key": f"{surv}/{stratum}/{seed}/{resolver}", "config": "base",
                                 "model": "pointmass", "resolver": resolver, "surveillance": surv,
                                 "hmd_nm": stratum, "seed": seed, "status": "ok", "los": los,
                                 "nmac": 0, "min_sep_nm": 3.0 if los else 5.0,
                                 "incompatible_pairs": 1 if surv != "{}" else 0,
                                 "min_h_2v0_nm": 9.0, "max_xtrack_nm": 0.0, "max_alt_dev_ft": 0.0,
                                 "not_reached": 0, "mean_deviation_pct": 0.0,
                                 "max_deviation_pct": 0.0, "weight": 1.0})  # fmt: skip
    return pd.DataFrame(rows)


def test_pictures_are_read_from_the_table_and_the_varied_keys() -> None:
    row = pd.Series({"surveillance": "{'nacp': 8, 'nacv': 2}", "surveillance.latency_s": 2.0})
    assert axes.picture(row) == ("NACp 8 / NACv 2", 2.0, 0.0)
    assert axes.picture(pd.Series({"surveillance": "{}"})) == (axes.PERFECT, 0.0, 0.0)
    # runs.csv names a key varied over the tables by the key alone
    late = pd.Series({"surveillance": "{}", "latency_s": 1.0, "drop_probability": 0.3})
    assert axes.picture(late) == ("no errors", 1.0, 0.3)
    zero = "{'position_sigma_m': 0.0, 'velocity_sigma_mps': 0.0, 'latency_s': 1.0}"
    assert axes.picture(pd.Series({"surveillance": zero})) == ("no errors", 1.0, 0.0)


def test_strata_pooled_into_one_risk_ratio_per_picture() -> None:
    table = axes.summarise(_runs()).set_index(["accuracy", "latency_s"])
    assert table.loc[(axes.PERFECT, 0.0), "los_risk_ratio"] == 0.0
    assert table.loc[("NACp 8 / NACv 2", 1.0), "los"] == 1
    assert table.loc[("NACp 8 / NACv 2", 1.0), "induced_los"] == 1
    assert table.loc[("NACp 8 / NACv 2", 2.0), "los_risk_ratio"] == pytest.approx(0.1)
    assert table.loc[("NACp 8 / NACv 2", 1.0), "encounters"] == 20  # both strata
    assert table.loc[(axes.PERFECT, 0.0), "incompatible_pairs_per_run"] == 0.0


def test_axis_rows_hold_the_other_axes_at_ordinary_adsb(tmp_path: Path) -> None:
    table = axes.summarise(_runs())
    lat = axes.axis_rows(table, "latency_s")
    assert list(lat["latency_s"]) == [1.0, 2.0]
    assert list(axes.axis_rows(table, "accuracy")["accuracy"]) == ["NACp 8 / NACv 2"]
    _runs().to_csv(tmp_path / "runs.csv", index=False)
    assert axes.main([str(tmp_path)]) == 0
    assert (tmp_path / "surveillance_axes.png").stat().st_size > 0
    assert axes.main([str(tmp_path / "missing")]) == 2
