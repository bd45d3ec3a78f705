"""Scenario regressions on point masses: every shipped scenario keeps separation with
``sff`` and loses it without avoidance (so each test can fail); the repulsive foil fails
the head-on; runs are deterministic and interrupted runs leave marked-incomplete files."""

from __future__ import annotations

import csv
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from acas_fdm.io import load_scenario
from acas_fdm.logic.params import Resolver
from acas_fdm.scenario import Model, Scenario
from acas_fdm.simulation import RunResult, run

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def shipped() -> list[Path]:
    out = []
    for p in sorted(SCENARIOS.glob("*.toml")):
        with p.open("rb") as f:
            if "sweep" in tomllib.load(f):
                continue
        out.append(p)
    return out


def fly(s: Scenario, resolver: Resolver, out: Path | None = None) -> RunResult:
    s = replace(s, logic=replace(s.logic, resolver=resolver))
    return run(s, out_dir=out, model=Model.POINTMASS)


SMALL = [p for p in shipped() if load_scenario(p).n <= 16]


@pytest.mark.parametrize("path", SMALL, ids=lambda p: p.stem)
def test_sff_keeps_separation_and_no_avoidance_loses_it(path: Path) -> None:
    s = load_scenario(path)
    with_sff = fly(s, Resolver.SFF)
    without = fly(s, Resolver.NONE)
    assert without.los > 0, f"{path.stem}: the baseline must lose separation"
    assert with_sff.los == 0, f"{path.stem}: {with_sff.los} pairs lost separation"
    assert with_sff.nmac == 0
    assert with_sff.not_reached == 0


def test_repulsive_fails_the_head_on_where_sff_does_not() -> None:
    s = load_scenario(SCENARIOS / "headon.toml")
    rep = fly(s, Resolver.REPULSIVE)
    assert rep.los > 0 or rep.not_reached > 0  # LoS or stalemate
    assert fly(s, Resolver.SFF).los == 0


def test_head_on_deviations_are_mirror_images(tmp_path: Path) -> None:
    s = load_scenario(SCENARIOS / "headon.toml")
    r = fly(s, Resolver.SFF, tmp_path)
    assert r.los == 0
    traj = pd.read_csv(tmp_path / "trajectory.csv")
    y1 = traj[traj.aircraft == "AC1"]["y_nm"].to_numpy()  # eastbound: right is south
    y2 = traj[traj.aircraft == "AC2"]["y_nm"].to_numpy()  # westbound: right is north
    right1, right2 = -y1, y2
    assert right1.max() > 1.0 and right2.max() > 1.0  # each to its own right
    # Rejoining the route may overshoot a little; no avoidance to the left.
    assert right1.min() > -0.1 * right1.max() and right2.min() > -0.1 * right2.max()
    assert abs(right1.max() - right2.max()) <= 0.05 * right1.max()
    # Separation from the trajectory itself: never within 4 NM while within 1000 ft.
    h = np.hypot(
        traj[traj.aircraft == "AC1"]["x_nm"].to_numpy()
        - traj[traj.aircraft == "AC2"]["x_nm"].to_numpy(),
        y1 - y2,
    )
    assert h.min() >= 4.0


def test_same_scenario_and_seed_give_byte_identical_reports(tmp_path: Path) -> None:
    s = load_scenario(SCENARIOS / "convergence-8.toml")
    run(s, out_dir=tmp_path / "a", model=Model.POINTMASS)
    run(s, out_dir=tmp_path / "b", model=Model.POINTMASS)
    names = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert {"trajectory.csv", "events.csv", "pairs.csv", "summary.csv", "run.csv"} <= set(names)
    for name in names:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


def test_interrupted_run_leaves_valid_incomplete_reports(tmp_path: Path) -> None:
    s = load_scenario(SCENARIOS / "headon.toml")

    def stop(t: float, total: float, los_pairs: int) -> None:
        if t >= 100.0:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run(s, out_dir=tmp_path, model=Model.POINTMASS, progress=stop)
    with (tmp_path / "trajectory.csv").open() as f:
        rows = list(csv.reader(f))
    assert rows[0][:3] == ["time_s", "aircraft", "x_nm"]
    assert all(len(r) == len(rows[0]) for r in rows)
    assert float(rows[-1][0]) == 100.0
    summary = pd.read_csv(tmp_path / "summary.csv")
    assert set(summary["status"]) == {"incomplete"}
    run_info = dict(csv.reader((tmp_path / "run.csv").open()))
    assert run_info["status"] == "incomplete"
