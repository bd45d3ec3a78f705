"""The parametric encounter generator (``[generator] kind = "encounter"``): without
avoidance the drawn CPA is what the aircraft fly; every draw is inside its types' envelopes;
seeded; errors are one line; a drawn encounter written out with --dump flies the same."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from acas_fdm.aircraft import load_type
from acas_fdm.cli import main
from acas_fdm.encounters.cpa import cpa_of_tracks, trajectory_cpa
from acas_fdm.encounters.envelope import tas_range_mps
from acas_fdm.encounters.parametric import EncounterParams, encounter
from acas_fdm.errors import InputError
from acas_fdm.io import load_scenario, parse_scenario
from acas_fdm.io.scenario_file import encounter_params
from acas_fdm.logic.params import Resolver
from acas_fdm.scenario import Equipage, Model, Scenario
from acas_fdm.simulation import run, run_batch
from acas_fdm.tomlfile import read_toml
from acas_fdm.units import FT, NM

ROOT = Path(__file__).resolve().parent.parent
ENCOUNTER = ROOT / "scenarios" / "encounter.toml"
HMD_TOL_M = 0.1 * NM
VMD_TOL_M = 50.0 * FT


def _doc(**generator: Any) -> dict[str, Any]:
    doc = read_toml(ENCOUNTER)
    doc["generator"].update(generator)
    return doc


def _scenario(seed: int, **generator: Any) -> Scenario:
    doc = _doc(**generator)
    doc["seed"] = seed
    return parse_scenario(doc, ENCOUNTER, "encounter")


def _params(doc: dict[str, Any]) -> EncounterParams:
    return encounter_params(doc["generator"], ENCOUNTER)


@pytest.mark.parametrize("intruders", [1, 3])
def test_unequipped_runs_fly_the_drawn_cpa(tmp_path: Path, intruders: int) -> None:
    """Without avoidance, each own-intruder pair meets at the drawn time, HMD and VMD
    (recomputed from trajectory.csv) within 0.1 NM and 50 ft, on point masses."""
    seeds = range(24 if intruders == 1 else 8)
    scenarios = []
    for seed in seeds:
        s = _scenario(seed, intruders=intruders)
        scenarios.append(replace(s, logic=replace(s.logic, resolver=Resolver.NONE)))
    outs = [tmp_path / f"s{seed}" for seed in seeds]
    results = run_batch(scenarios, out_dirs=outs, model=Model.POINTMASS)
    doc = _doc(intruders=intruders)
    params = _params(doc)
    climbing = 0
    for seed, out, res in zip(seeds, outs, results, strict=True):
        assert res.status == "complete"
        enc = encounter(params, seed)
        assert enc.aircraft == scenarios[seed].aircraft
        climbing += sum(a.vs_mps != 0.0 for a in enc.aircraft)
        for c in enc.cpas:
            ids = ("AC1", enc.aircraft[c.intruder].aircraft_id)
            got = trajectory_cpa(out / "trajectory.csv", *ids)
            assert abs(got.hmd_m - c.hmd_m) < HMD_TOL_M, (seed, ids, got, c)
            assert abs(got.vmd_m - c.vmd_m) < VMD_TOL_M, (seed, ids, got, c)
            assert abs(got.time_s - c.time_s) < 2.0, (seed, ids, got, c)
    assert climbing > 0  # climbers and descenders are among the draws


def test_draws_are_inside_the_envelopes_and_seeded() -> None:
    doc = _doc()
    params = _params(doc)
    passive = 0
    kinds = set()
    for seed in range(200):
        enc = encounter(params, seed)
        assert enc == encounter(params, seed)
        kinds.add(enc.aircraft[1].type_name)
        passive += enc.aircraft[1].equipage is Equipage.PASSIVE
        assert enc.aircraft[0].equipage is Equipage.COOPERATIVE
        for a in enc.aircraft:
            env = load_type(a.type_name).envelope
            alts = [a.pos_m[2], a.route[-1].alt_m]
            lo, hi = tas_range_mps(env, alts)
            assert lo - 1e-9 <= a.speed_mps <= hi + 1e-9
            assert max(alts) <= env.ceiling_m
            assert min(alts) >= params.alt_min_m
            assert env.vs_min_mps <= a.vs_mps <= env.vs_max_mps
        for c in enc.cpas:
            assert params.hmd_m.lo <= c.hmd_m <= params.hmd_m.hi
            assert params.vmd_m.lo <= c.vmd_m <= params.vmd_m.hi
            assert params.tcpa_s.lo <= c.time_s <= params.tcpa_s.hi
    assert encounter(params, 1) != encounter(params, 2)
    assert 20 <= passive <= 60  # one intruder in five is passive
    assert len(kinds) == 5


def test_the_cpa_of_two_tracks() -> None:
    t = np.arange(0.0, 11.0)
    a = np.column_stack([t * 100.0, np.zeros_like(t), np.full_like(t, 9000.0)])
    b = np.column_stack([1000.0 - t * 100.0 + 0.5, np.full_like(t, 300.0), 9000.0 + 10.0 * t])
    c = cpa_of_tracks(t, a, b)
    assert c.time_s == pytest.approx(5.0025)
    assert c.hmd_m == pytest.approx(300.0)
    assert c.vmd_m == pytest.approx(50.025)


def test_dumped_encounter_flies_the_same(tmp_path: Path) -> None:
    dumped = tmp_path / "enc.toml"
    assert main(["validate", str(ENCOUNTER), "--dump", str(dumped)]) == 0
    again = load_scenario(dumped)
    s = load_scenario(ENCOUNTER)
    assert again.aircraft == s.aircraft or all(
        a.aircraft_id == b.aircraft_id and np.allclose(a.pos_m, b.pos_m, rtol=1e-12)
        for a, b in zip(again.aircraft, s.aircraft, strict=True)
    )
    assert again.notes == s.notes and "CPA at" in s.notes
    run(s, out_dir=tmp_path / "a", model=Model.POINTMASS)
    run(again, out_dir=tmp_path / "b", model=Model.POINTMASS)
    for name in ("trajectory.csv", "events.csv", "pairs.csv", "summary.csv"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


@pytest.mark.parametrize(
    ("change", "key", "words"),
    [
        ({"hmd_nm": {"min": 2.0, "max": 1.0}}, "generator.hmd_nm.max", "at least min"),
        ({"hmd_nm": {"lo": 2.0}}, "generator.hmd_nm.lo", "unknown key"),
        ({"crossing_deg": 200.0}, "generator.crossing_deg", "[0, 180]"),
        ({"types": ["A320", "Concorde"]}, "generator.types[1]", "unknown aircraft type"),
        ({"vs_fpm": []}, "generator.vs_fpm", "empty array"),
        ({"vmd_ft": [0.0, "x"]}, "generator.vmd_ft[1]", "expected"),
        ({"intruders": 0}, "generator.intruders", "integer in [1, 16]"),
        ({"passive_fraction": 1.5}, "generator.passive_fraction", "[0, 1]"),
        ({"wind_kt": 3.0}, "generator.wind_kt", "unknown key"),
        (
            {"alt_ft": 45000.0, "types": ["737"], "max_draws": 20},
            "generator",
            "no acceptable encounter in 20 draws",
        ),
    ],
)
def test_bad_generator_input_is_one_line(change: dict[str, Any], key: str, words: str) -> None:
    with pytest.raises(InputError) as err:
        _scenario(0, **change)
    assert err.value.key == key
    assert words in err.value.message


def test_bad_generator_input_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(ENCOUNTER.read_text().replace("hmd_nm = {", "hmd_nm = { x = 2,"))
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "generator.hmd_nm" in err and "Traceback" not in err


@pytest.mark.jsbsim
def test_unequipped_jsbsim_runs_fly_the_drawn_cpa(tmp_path: Path) -> None:
    """On JSBSim the drawn encounter trims and flies its CPA: HMD within 0.1 NM; VMD within
    50 ft for level pairs, within 200 ft when someone climbs or descends (the vertical-speed
    hold lags its plan: 145 ft measured at most over seeds 0-7)."""
    params = _params(_doc())
    for seed in range(4):
        s = _scenario(seed)
        s = replace(s, logic=replace(s.logic, resolver=Resolver.NONE))
        out = tmp_path / f"s{seed}"
        assert run(s, out_dir=out, model=Model.JSBSIM).status == "complete"
        enc = encounter(params, seed)
        (c,) = enc.cpas
        got = trajectory_cpa(out / "trajectory.csv", "AC1", "AC2")
        level = all(a.vs_mps == 0.0 for a in enc.aircraft)
        assert abs(got.hmd_m - c.hmd_m) < HMD_TOL_M, (seed, got, c)
        assert abs(got.vmd_m - c.vmd_m) < (VMD_TOL_M if level else 200.0 * FT), (seed, got, c)
        assert abs(got.time_s - c.time_s) < 2.0, (seed, got, c)
