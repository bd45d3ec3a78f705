"""risk.csv: the safety metrics of an encounter sweep, a row per (configuration, model,
varied parameters, resolver other than ``none``).

Every seed of an encounter sweep is one encounter; its ``none`` run (nobody avoids) is the
unequipped reference of every other resolver's run of the same encounter. Only encounters
whose two runs are both ``ok`` count (``failed`` says how many were left out). Columns:

- ``encounters``: encounters counted; ``los_none``, ``los``, ``nmac_none``, ``nmac``:
  encounters with at least one LoS / NMAC, unequipped and equipped (unweighted counts), of
  a pair with at least one cooperative aircraft (runs.csv's ``los_equipped``,
  ``nmac_equipped``): a loss between two passive aircraft is the same whatever the others
  do, so no avoidance logic can be credited or blamed for it (an encounter with two passive
  intruders that meet each other). ``los_all_none``, ``los_all``, ``nmac_all_none``,
  ``nmac_all`` and ``los_all_risk_ratio``, ``nmac_all_risk_ratio``: the same over every pair
  (equal to the above when no two aircraft are passive). A runs.csv written before those
  columns existed counts every pair in both;
- ``los_risk_ratio``, ``nmac_risk_ratio``: P(event | equipped) / P(event | unequipped),
  weighted by the encounters' weights (:func:`acas_fdm.risk.risk_ratio`), each with a 95 %
  percentile-bootstrap interval over encounters (``*_ci95_low``, ``*_ci95_high``);
- ``induced_los``, ``induced_nmac``: encounters with the event equipped but not unequipped
  (the logic made it); ``induced_los_risk``, ``induced_nmac_risk``: their weight over the
  unequipped events' weight (:func:`acas_fdm.risk.induced_risk`, the DEGAS definition);
- ``non_conflicts``: encounters whose unequipped run kept 2 h0 horizontally or 2 v0
  vertically at all times; ``nuisance_pct``: the weighted share of those in which an
  aircraft was moved more than 1 NM laterally (``max_xtrack_nm``) or 300 ft vertically
  (``max_alt_dev_ft``) from its plan;
- ``not_reached``: encounters in which an aircraft did not reach its destination by the
  end of the run (one pushed more than 2 NM abeam of its last waypoint flies a direct-to
  leg back to it, :mod:`acas_fdm.routes`, and misses it for good only after three);
- ``max_deviation_pct_max``, ``max_alt_dev_ft_max``, ``max_xtrack_nm_max``: the worst over
  the encounters; ``mean_deviation_pct``: the mean over encounters of the run's mean (over
  the aircraft that reached their destination).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from acas_fdm import risk

NONE = "none"
NUISANCE_LATERAL_NM = 1.0
NUISANCE_VERTICAL_FT = 300.0
BOOTSTRAP_SAMPLES = 2000
BOOTSTRAP_SEED = 0
RISK_FILE = "risk.csv"

RISK_COLUMNS = (
    "encounters",
    "failed",
    "los_none",
    "los",
    "los_risk_ratio",
    "los_risk_ratio_ci95_low",
    "los_risk_ratio_ci95_high",
    "nmac_none",
    "nmac",
    "nmac_risk_ratio",
    "nmac_risk_ratio_ci95_low",
    "nmac_risk_ratio_ci95_high",
    "induced_los",
    "induced_nmac",
    "induced_los_risk",
    "induced_nmac_risk",
    "non_conflicts",
    "nuisance_pct",
    "not_reached",
    "mean_deviation_pct",
    "max_deviation_pct_max",
    "max_alt_dev_ft_max",
    "max_xtrack_nm_max",
    "los_all_none",
    "los_all",
    "los_all_risk_ratio",
    "nmac_all_none",
    "nmac_all",
    "nmac_all_risk_ratio",
)


def _num(df: pd.DataFrame, col: str) -> np.ndarray:
    return np.asarray(pd.to_numeric(df[col], errors="coerce"), dtype=float)


def _max(v: np.ndarray) -> float:
    v = v[np.isfinite(v)]
    return float(v.max()) if len(v) else math.nan


def risk_table(
    runs: pd.DataFrame,
    columns: Sequence[str],
    h0_nm: Mapping[str, float],
    *,
    n_boot: int = BOOTSTRAP_SAMPLES,
    seed: int = BOOTSTRAP_SEED,
) -> pd.DataFrame:
    """The risk table of a sweep's runs (runs.csv as a DataFrame). ``columns``: the varied
    parameters; ``h0_nm``: the horizontal minimum of each configuration (the nuisance
    criterion's 2 h0)."""
    keys = ["config", "model", *columns]
    out: list[dict[str, Any]] = []
    for cell, group in runs.groupby(keys, sort=False):
        cell = cell if isinstance(cell, tuple) else (cell,)
        rec_keys = dict(zip(keys, cell, strict=True))
        base = group[group["resolver"] == NONE]
        if base.empty:
            continue
        for resolver, eq in group[group["resolver"] != NONE].groupby("resolver", sort=False):
            both = base.merge(eq, on="seed", suffixes=("_none", ""))
            ok = (both["status_none"] == "ok") & (both["status"] == "ok")
            failed = int((~ok).sum()) + abs(len(base) - len(eq))
            both = both[ok]
            rec: dict[str, Any] = {**rec_keys, "resolver": resolver}
            rec.update(_metrics(both, h0_nm[str(rec_keys["config"])], n_boot, seed))
            rec["failed"] = failed
            out.append(rec)
    cols = [*keys, "resolver", *RISK_COLUMNS]
    return pd.DataFrame(out, columns=cols)


def _metrics(both: pd.DataFrame, h0_nm: float, n_boot: int, seed: int) -> dict[str, Any]:
    w = _num(both, "weight") if "weight" in both else np.ones(len(both))
    w = np.where(np.isfinite(w), w, 1.0)
    rec: dict[str, Any] = {"encounters": len(both)}
    for kind in ("los", "nmac"):
        un_all = _num(both, f"{kind}_none") > 0
        eq_all = _num(both, kind) > 0
        rec[f"{kind}_all_none"] = int(un_all.sum())
        rec[f"{kind}_all"] = int(eq_all.sum())
        all_rr = risk.risk_ratio(eq_all, un_all, w) if len(both) else math.nan
        rec[f"{kind}_all_risk_ratio"] = all_rr
        col = f"{kind}_equipped"
        un, eq = (
            (_num(both, f"{col}_none") > 0, _num(both, col) > 0)
            if col in both and f"{col}_none" in both
            else (un_all, eq_all)
        )
        rec[f"{kind}_none"] = int(un.sum())
        rec[kind] = int(eq.sum())
        rec[f"{kind}_risk_ratio"] = risk.risk_ratio(eq, un, w) if len(both) else math.nan
        lo, hi = (
            risk.bootstrap_ci(risk.risk_ratio, [eq, un], w, n_boot=n_boot, seed=seed)
            if len(both)
            else (math.nan, math.nan)
        )
        rec[f"{kind}_risk_ratio_ci95_low"] = lo
        rec[f"{kind}_risk_ratio_ci95_high"] = hi
        rec[f"induced_{kind}"] = int((eq & ~un).sum())
        rec[f"induced_{kind}_risk"] = risk.induced_risk(eq, un, w) if len(both) else math.nan
    far = _num(both, "min_h_2v0_nm_none") >= 2.0 * h0_nm
    moved = (_num(both, "max_xtrack_nm") > NUISANCE_LATERAL_NM) | (
        _num(both, "max_alt_dev_ft") > NUISANCE_VERTICAL_FT
    )
    rec["non_conflicts"] = int(far.sum())
    wf = float(w[far].sum())
    rec["nuisance_pct"] = 100.0 * float(w[far & moved].sum()) / wf if wf > 0 else math.nan
    rec["not_reached"] = int((_num(both, "not_reached") > 0).sum()) if "not_reached" in both else 0
    dev = _num(both, "mean_deviation_pct")
    rec["mean_deviation_pct"] = float(np.nanmean(dev)) if np.isfinite(dev).any() else math.nan
    rec["max_deviation_pct_max"] = _max(_num(both, "max_deviation_pct"))
    rec["max_alt_dev_ft_max"] = _max(_num(both, "max_alt_dev_ft"))
    rec["max_xtrack_nm_max"] = _max(_num(both, "max_xtrack_nm"))
    return rec


FAILURES_FILE = "failures.csv"
FAILURES_DIR = "failures"
SHALLOW_RAD = math.radians(45.0)
HEAD_ON_RAD = math.radians(135.0)


def geometry_kind(scenario: Any) -> dict[str, Any]:
    """What an encounter is (own aircraft 0 against intruder 1), for sorting failures:
    the intruder's equipage, who climbs or descends, the crossing angle and its class
    (``shallow`` below 45 deg, ``head-on`` above 135 deg, ``crossing`` between)."""
    own, intr = scenario.aircraft[0], scenario.aircraft[1]
    crossing = abs((intr.heading_rad - own.heading_rad + math.pi) % (2.0 * math.pi) - math.pi)
    vertical = [a.aircraft_id for a in scenario.aircraft if a.vs_mps != 0.0]
    geometry = (
        "shallow" if crossing < SHALLOW_RAD else "head-on" if crossing > HEAD_ON_RAD else "crossing"
    )
    return {
        "passive": intr.equipage.value == "passive",
        "vertical": "+".join(vertical) if vertical else "level",
        "crossing_deg": round(math.degrees(crossing), 1),
        "geometry": geometry,
        "types": "/".join(a.type_name for a in scenario.aircraft),
    }


def failure_table(
    runs: pd.DataFrame, tasks: Sequence[Any], out_dir: Any, columns: Sequence[str]
) -> pd.DataFrame:
    """The equipped runs that lost separation (or had an NMAC) in a pair with a cooperative
    aircraft (``los``, ``nmac``: such pairs; losses between two passive aircraft alone are
    left out, as in :func:`risk_table`): a row each with what the
    encounter is (:func:`geometry_kind`), whether the unequipped run kept separation
    (``induced``), and the plain scenario file written to ``<out_dir>/failures/`` to replay
    it (``acas-fdm fly FILE``) or keep it as a regression test."""
    from dataclasses import replace
    from pathlib import Path

    from acas_fdm.io.scenario_file import dump_scenario, parse_scenario
    from acas_fdm.io.sweep_file import format_value
    from acas_fdm.logic.params import Resolver

    by_key = {t.key: t for t in tasks}
    ok = runs[runs["status"] == "ok"]
    none = ok[ok["resolver"] == NONE]
    keys = ["config", "model", *columns, "seed"]
    los_col, nmac_col = (
        ("los_equipped", "nmac_equipped") if "los_equipped" in runs else ("los", "nmac")
    )
    none_los = {tuple(r[k] for k in keys): r[los_col] for _, r in none.iterrows()}
    bad = ok[(ok["resolver"] != NONE) & ((ok[los_col] > 0) | (ok[nmac_col] > 0))]
    rows = []
    for _, r in bad.iterrows():
        task = by_key.get(r["run_key"])
        if task is None:
            continue
        sc = parse_scenario(task.document, Path(task.source), task.name)
        sc = replace(sc, logic=replace(sc.logic, resolver=Resolver(task.resolver)))
        name = f"{task.resolver}-{task.config}-{task.model}-" + "-".join(
            [f"{c}={format_value(v)}" for c, v in task.params] + [f"seed={task.seed}"]
        )
        path = dump_scenario(sc, Path(out_dir) / FAILURES_DIR / f"{name}.toml")
        los_none = none_los.get(tuple(r[k] for k in keys))
        rows.append(
            {
                "run_key": r["run_key"],
                **{k: r[k] for k in ["config", "model", "resolver", *columns, "seed"]},
                "los": int(r[los_col]),
                "nmac": int(r[nmac_col]),
                "induced": bool(los_none == 0),
                "min_sep_nm": r["min_sep_nm"],
                **geometry_kind(sc),
                "drawn": sc.notes,
                "replay": f"acas-fdm fly {path} --model {task.model}",
            }
        )
    return pd.DataFrame(rows)
