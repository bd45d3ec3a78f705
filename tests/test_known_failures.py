"""Encounters the safety instrument found that the logic lost before issue 9 (docs/safety.md),
kept as plain scenario files in tests/data/encounters/ (written by the sweeps' failures/):
every one is a passive intruder. Each test flies the sff logic as shipped and asserts no
LoS and no NMAC; the same files with the issue 9 options switched off still lose
separation (asserted too, so the regression can fail). The unequipped baselines are
asserted as they are: the conflicts lose separation without avoidance, the induced ones
do not."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from acas_fdm.io import load_scenario
from acas_fdm.logic.params import AlongReaim, Resolver
from acas_fdm.scenario import Equipage, Model
from acas_fdm.simulation import run

DATA = Path(__file__).resolve().parent / "data" / "encounters"
CASES = sorted(DATA.glob("*.toml"))


def _fly(path: Path, resolver: Resolver) -> tuple[int, int]:
    s = load_scenario(path)
    r = run(replace(s, logic=replace(s.logic, resolver=resolver)), model=Model.POINTMASS)
    return r.los, r.nmac


@pytest.mark.parametrize("path", CASES, ids=lambda p: p.stem)
def test_baseline_is_what_the_set_says(path: Path) -> None:
    s = load_scenario(path)
    assert s.aircraft[1].equipage is Equipage.PASSIVE
    los_none, _ = _fly(path, Resolver.NONE)
    if "induced" in path.stem:
        assert los_none == 0  # never a conflict: the logic made it
    else:
        assert los_none > 0


@pytest.mark.parametrize("path", CASES, ids=lambda p: p.stem)
def test_sff_keeps_separation(path: Path) -> None:
    assert _fly(path, Resolver.SFF) == (0, 0)


# The options of issue 9 that these encounters need, switched off: the logic as it was.
BEFORE_ISSUE_9 = {
    "release_miss_high": 0.0,
    "passive_by_miss": False,
    "vertical_split_passive": False,
    "normal_blend": 0.0,
    "vertical_band_m": 0.0,
    "reaim_along": AlongReaim.NONE,  # (round 45's re-aim alone saves lincoln-passive-crossing)
}


@pytest.mark.parametrize("path", CASES, ids=lambda p: p.stem)
def test_before_issue_9_the_logic_lost_them(path: Path) -> None:
    s = load_scenario(path)
    before = replace(s, logic=replace(s.logic, resolver=Resolver.SFF, **BEFORE_ISSUE_9))
    assert run(before, model=Model.POINTMASS).los > 0
