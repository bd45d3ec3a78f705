"""Scenario regressions on JSBSim 6-DOF airliners: every shipped scenario keeps
separation with ``sff`` and loses it without avoidance; the head-on is flown with real
bank and within 300 ft of the level; point masses and JSBSim agree on who turns which way."""

from __future__ import annotations

from dataclasses import replace
from functools import cache
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from acas_fdm.io import load_scenario
from acas_fdm.logic.params import Resolver
from acas_fdm.scenario import Model
from acas_fdm.simulation import RunResult, run

pytestmark = pytest.mark.jsbsim

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"
NAMES = [
    "headon", "headon-offset", "crossing", "overtaking", "passive-intruder", "level-off",
    "fig10a", "fig10b", "fig10c", "fig10d",
]  # fmt: skip


@cache
def flown(name: str, resolver: str, model: str, out: str) -> RunResult:
    s = load_scenario(SCENARIOS / f"{name}.toml")
    s = replace(s, logic=replace(s.logic, resolver=Resolver(resolver)))
    return run(s, out_dir=Path(out), model=Model(model))


@pytest.fixture(scope="module")
def outdir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("jsbsim")


@pytest.mark.parametrize("name", NAMES)
def test_sff_keeps_separation_on_jsbsim_and_none_loses_it(name: str, outdir: Path) -> None:
    sff = flown(name, "sff", "jsbsim", str(outdir / f"{name}-sff"))
    none = flown(name, "none", "jsbsim", str(outdir / f"{name}-none"))
    assert none.los > 0, f"{name}: the baseline must lose separation"
    assert sff.los == 0 and sff.nmac == 0, f"{name}: {sff.los} pairs lost separation"
    assert sff.not_reached == 0


def test_head_on_banks_and_stays_within_its_vertical_band(outdir: Path) -> None:
    """The head-on pair turns (bank) and, since issue 9, also splits vertically once the
    release has stopped the horizontal resolution at 1.4-1.6 h0 (the pair is then within
    the split's 8 NM): about 470 ft each way on point masses, never beyond the 1000 ft
    band (a little overshoot allowed on the 6-DOF)."""
    r = flown("headon", "sff", "jsbsim", str(outdir / "headon-sff"))
    traj = pd.read_csv(outdir / "headon-sff" / "trajectory.csv")
    assert {"bank_deg", "load_factor", "pitch_deg", "cas_kt", "mach", "throttle"} <= set(traj)
    for aid, g in traj.groupby("aircraft"):
        assert g["bank_deg"].abs().max() > 5.0, aid
        assert (g["alt_ft"] - 33000.0).abs().max() < 1100.0, aid
    assert all(a.max_load_factor < 1.5 for a in r.aircraft)


def _lateral_side(traj: pd.DataFrame) -> dict[str, float]:
    """Per aircraft, the sign of its largest offset from the straight start-to-end line
    (> 0: to the right of its initial track); 0 for an aircraft that stays within
    0.5 NM of it (a passive intruder)."""
    out = {}
    for aid, g in traj.groupby("aircraft"):
        x, y = g["x_nm"].to_numpy(), g["y_nm"].to_numpy()
        hdg = np.deg2rad(g["heading_deg"].iloc[0])
        right = np.array([np.cos(hdg), -np.sin(hdg)])  # right of the initial track
        off = (x - x[0]) * right[0] + (y - y[0]) * right[1]
        big = off[np.argmax(np.abs(off))]
        out[str(aid)] = float(np.sign(big)) if abs(big) > 0.5 else 0.0
    return out


@pytest.mark.parametrize("name", ["headon", "crossing", "fig10c", "passive-intruder"])
def test_point_mass_and_jsbsim_agree_on_who_turns_which_way(name: str, outdir: Path) -> None:
    flown(name, "sff", "jsbsim", str(outdir / f"{name}-sff"))
    flown(name, "sff", "pointmass", str(outdir / f"{name}-sff-pm"))
    j = _lateral_side(pd.read_csv(outdir / f"{name}-sff" / "trajectory.csv"))
    p = _lateral_side(pd.read_csv(outdir / f"{name}-sff-pm" / "trajectory.csv"))
    assert j == p
    assert any(v != 0.0 for v in j.values())
