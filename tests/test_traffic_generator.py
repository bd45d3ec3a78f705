"""The traffic generator (``[generator] kind = "traffic"``): count, density, the semicircular
rule, types, speeds, equipage, determinism, start separation, and one-line errors."""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from acas_fdm.aircraft import load_type
from acas_fdm.cli import main
from acas_fdm.encounters.envelope import tas_range_mps
from acas_fdm.generators import flight_levels_m, is_eastbound
from acas_fdm.io import load_scenario, parse_scenario
from acas_fdm.scenario import Equipage, Scenario
from acas_fdm.units import FT, NM

ROOT = Path(__file__).resolve().parent.parent
SOURCE = Path("traffic.toml")


def traffic_doc(**generator: Any) -> dict[str, Any]:
    """A scenario document with a traffic generator (``generator`` overrides its keys)."""
    gen: dict[str, Any] = {"kind": "traffic", "n": 400, "passive_fraction": 0.2}
    gen.update(generator)
    return {
        "duration_s": 600.0,
        "cycle_s": 1.0,
        "seed": 7,
        "model": "pointmass",
        "logic": {"range_nm": 40.0},
        "generator": {k: v for k, v in gen.items() if v is not None},
    }


def generate(seed: int = 7, duration_s: float = 600.0, **generator: Any) -> Scenario:
    doc = traffic_doc(**generator)
    doc["seed"] = seed
    doc["duration_s"] = duration_s
    return parse_scenario(doc, SOURCE, "traffic")


def _arrays(s: Scenario) -> dict[str, np.ndarray]:
    a = s.aircraft
    return {
        "start": np.array([x.pos_m[:2] for x in a]),
        "alt": np.array([x.pos_m[2] for x in a]),
        "heading": np.array([x.heading_rad for x in a]),
        "speed": np.array([x.speed_mps for x in a]),
        "end": np.array([(x.route[0].east_m, x.route[0].north_m) for x in a]),
    }


def test_count_ids_addresses_and_level_flight() -> None:
    s = generate(n=400)
    assert s.n == 400
    assert len({a.aircraft_id for a in s.aircraft}) == 400
    assert len({a.address for a in s.aircraft}) == 400
    assert s.aircraft[0].aircraft_id == "AC001"
    for a in s.aircraft:
        assert a.vs_mps == 0.0
        assert len(a.route) == 1 and a.route[0].alt_m == a.pos_m[2]
    assert "400 aircraft over a 500 NM square" in s.notes


@pytest.mark.parametrize("area_nm2", [625.0, 2500.0])
def test_density_mid_run_points_fill_the_square(area_nm2: float) -> None:
    n, duration_s = 2000, 3600.0
    s = generate(n=n, area_per_aircraft_nm2=area_nm2, duration_s=duration_s)
    side_m = math.sqrt(n * area_nm2) * NM
    v = _arrays(s)
    direction = np.stack([np.sin(v["heading"]), np.cos(v["heading"])], axis=1)
    mid = v["start"] + (0.5 * duration_s * v["speed"])[:, None] * direction
    assert np.abs(mid).max() <= 0.5 * side_m * (1 + 1e-12)
    # Uniform over the square: each quarter holds a quarter (binomial, 5 sigma).
    q = Counter(zip(mid[:, 0] > 0, mid[:, 1] > 0, strict=True))
    sigma = math.sqrt(n * 0.25 * 0.75)
    assert all(abs(c - n / 4) < 5 * sigma for c in q.values())
    # The region's density is the one asked for: n aircraft on side^2.
    assert n / (side_m / NM) ** 2 == pytest.approx(1.0 / area_nm2)


def test_routes_have_the_given_length_along_the_course() -> None:
    s = generate(route_nm=321.0)
    v = _arrays(s)
    d = v["end"] - v["start"]
    assert np.allclose(np.hypot(d[:, 0], d[:, 1]), 321.0 * NM)
    course = np.mod(np.arctan2(d[:, 0], d[:, 1]), 2 * np.pi)
    diff = np.angle(np.exp(1j * (course - v["heading"])))
    assert np.abs(diff).max() < 1e-9
    # Courses in every direction.
    assert np.histogram(v["heading"], bins=8, range=(0, 2 * np.pi))[0].min() > 0


def test_semicircular_rule_holds_per_heading() -> None:
    s = generate(n=1000, levels="semicircular", fl_min=250, fl_max=410, types=["A320", "737"])
    v = _arrays(s)
    thousands = np.round(v["alt"] / FT / 1000.0).astype(int)
    assert np.allclose(thousands * 1000.0 * FT, v["alt"])
    east = is_eastbound(v["heading"])
    assert (thousands[east] % 2 == 1).all()  # eastbound: odd levels (FL250, FL270, ...)
    assert (thousands[~east] % 2 == 0).all()  # westbound: even levels
    assert ((thousands >= 25) & (thousands <= 41)).all()
    for a in s.aircraft:  # each type at most at its ceiling (737: 37000 ft)
        assert a.pos_m[2] <= load_type(a.type_name).envelope.ceiling_m
    levels = set(thousands.tolist())
    assert levels == set(range(25, 40))  # FL400, FL410: above both ceilings (A320: 39800 ft)
    assert {38, 39} & {
        round(a.pos_m[2] / FT / 1000) for a in s.aircraft if a.type_name == "737"
    } == set()


def test_random_levels_ignore_the_heading() -> None:
    s = generate(n=1000, levels="random", fl_min=300, fl_max=340)
    v = _arrays(s)
    thousands = np.round(v["alt"] / FT / 1000.0).astype(int)
    east = is_eastbound(v["heading"])
    assert set(thousands[east].tolist()) == {30, 31, 32, 33, 34}
    assert set(thousands[~east].tolist()) == {30, 31, 32, 33, 34}


def test_flight_levels_helper() -> None:
    assert [round(x / FT) for x in flight_levels_m(29_000 * FT, 33_000 * FT)] == [
        29000,
        30000,
        31000,
        32000,
        33000,
    ]
    assert [round(x / FT) for x in flight_levels_m(29_000 * FT, 33_000 * FT, eastbound=True)] == [
        29000,
        31000,
        33000,
    ]
    assert [round(x / FT) for x in flight_levels_m(29_500 * FT, 33_000 * FT, eastbound=False)] == [
        30000,
        32000,
    ]
    assert bool(is_eastbound(0.0)) and not bool(is_eastbound(math.pi))


@pytest.mark.parametrize("fraction", [0.0, 0.2, 0.55, 1.0])
def test_passive_share_is_exact(fraction: float) -> None:
    s = generate(n=400, passive_fraction=fraction)
    passive = sum(a.equipage is Equipage.PASSIVE for a in s.aircraft)
    assert passive == round(400 * fraction)


def test_types_mixed_by_weight() -> None:
    s = generate(n=4000, types=["A320", "737", "B747"], type_weights=[3.0, 1.0, 0.0])
    c = Counter(a.type_name for a in s.aircraft)
    assert c["B747"] == 0
    assert abs(c["A320"] / 4000 - 0.75) < 0.03
    assert abs(c["737"] / 4000 - 0.25) < 0.03
    equal = Counter(a.type_name for a in generate(n=4000, types=["A320", "737"]).aircraft)
    assert abs(equal["A320"] / 4000 - 0.5) < 0.03


def test_speeds_from_the_type_or_a_range() -> None:
    s = generate(n=600, types=["A320", "737"])
    speeds = set()
    for a in s.aircraft:
        lo, hi = tas_range_mps(load_type(a.type_name).envelope, [a.pos_m[2]])
        assert lo - 1e-9 <= a.speed_mps <= hi + 1e-9
        speeds.add(round(a.speed_mps, 3))
    assert len(speeds) > 500  # drawn, not one speed
    kt = 1852.0 / 3600.0
    r = generate(n=600, speed_kt={"min": 430.0, "max": 450.0})
    for a in r.aircraft:
        lo, hi = tas_range_mps(load_type(a.type_name).envelope, [a.pos_m[2]])
        assert max(430.0 * kt, lo) - 1e-9 <= a.speed_mps <= min(450.0 * kt, hi) + 1e-9
    fixed = generate(n=50, speed_kt=440.0, fl_min=330, fl_max=350)
    assert {round(a.speed_mps / kt, 9) for a in fixed.aircraft} == {440.0}


def test_no_two_aircraft_start_too_close_at_the_same_level() -> None:
    s = generate(n=2000, area_per_aircraft_nm2=100.0, fl_min=300, fl_max=310, levels="random")
    v = _arrays(s)
    from scipy.spatial import cKDTree

    pairs = cKDTree(v["start"]).query_pairs(5.0 * NM, output_type="ndarray")
    same = pairs[v["alt"][pairs[:, 0]] == v["alt"][pairs[:, 1]]]
    assert len(same) == 0
    assert len(pairs) > 0  # the rule is about the same level only


def test_deterministic_from_the_seed() -> None:
    a = generate(seed=3, n=300)
    b = generate(seed=3, n=300)
    c = generate(seed=4, n=300)
    assert a.aircraft == b.aircraft
    assert a.aircraft != c.aircraft
    assert _arrays(a)["start"].tolist() != _arrays(c)["start"].tolist()


def test_validate_and_dump_round_trip(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "t.toml"
    src.write_text(
        'duration_s = 300.0\nseed = 2\nmodel = "pointmass"\n\n[generator]\nkind = "traffic"\n'
        'n = 60\ntypes = ["A320", "737"]\npassive_fraction = 0.25\n'
    )
    out = tmp_path / "dumped.toml"
    assert main(["validate", str(src), "--dump", str(out)]) == 0
    text = capsys.readouterr().out
    assert "60 aircraft" in text and "15 passive" in text
    a, b = load_scenario(src), load_scenario(out)
    assert b.n == 60 and b.notes == a.notes
    for x, y in zip(a.aircraft, b.aircraft, strict=True):
        assert (x.aircraft_id, x.type_name, x.equipage, x.address) == (
            y.aircraft_id,
            y.type_name,
            y.equipage,
            y.address,
        )
        assert np.allclose(x.pos_m, y.pos_m, rtol=1e-12, atol=1e-6)
        assert math.isclose(x.heading_rad, y.heading_rad, abs_tol=1e-12)
        assert math.isclose(x.speed_mps, y.speed_mps, rel_tol=1e-12)


@pytest.mark.parametrize("n", [1000, 10000])
def test_shipped_traffic_scenarios(n: int) -> None:
    s = load_scenario(ROOT / "scenarios" / f"traffic-{n}.toml")
    assert s.n == n
    assert s.duration_s == 3600.0 and s.cycle_s == 1.0 and s.model.value == "pointmass"
    assert s.logic.range_m == pytest.approx(40.0 * NM)
    assert sum(a.equipage is Equipage.PASSIVE for a in s.aircraft) == n // 5
    assert "one per 625 NM^2" in s.notes and "semicircular" in s.notes
    assert s.output.trajectory_every_s == 10.0


def _validate_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], generator: str, *needles: str
) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(f'duration_s = 120.0\nmodel = "pointmass"\n\n[generator]\n{generator}\n')
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    for needle in (str(bad), *needles):
        assert needle in err, err


@pytest.mark.parametrize(
    ("generator", "needles"),
    [
        ('kind = "traffic"', ["generator.n", "missing"]),
        ('kind = "traffic"\nn = 0', ["generator.n", "[1, 100000]"]),
        ('kind = "traffic"\nn = 10\nbogus = 1', ["generator.bogus", "unknown key"]),
        ('kind = "traffic"\nn = 10\nlevels = "odd"', ["generator.levels", "semicircular"]),
        ('kind = "traffic"\nn = 10\narea_per_aircraft_nm2 = -1.0', ["area_per_aircraft_nm2"]),
        ('kind = "traffic"\nn = 10\nroute_nm = 0.0', ["generator.route_nm"]),
        ('kind = "traffic"\nn = 10\nfl_min = 350\nfl_max = 300', ["generator.fl_max", "350"]),
        ('kind = "traffic"\nn = 10\nfl_min = 29.5', ["generator.fl_min", "integer"]),
        ('kind = "traffic"\nn = 10\nfl_min = 310\nfl_max = 310', ["generator.fl_max", "westbound"]),
        ('kind = "traffic"\nn = 10\ntypes = ["737"]\nfl_min = 380', ["fl_max", "737", "ceiling"]),
        ('kind = "traffic"\nn = 10\ntypes = ["A999"]', ["generator.types[0]", "A999"]),
        (
            'kind = "traffic"\nn = 10\ntypes = ["A320", "737"]\ntype_weights = [1.0]',
            ["generator.type_weights", "2 weights"],
        ),
        ('kind = "traffic"\nn = 10\ntype_weights = [-1.0]', ["generator.type_weights[0]"]),
        ('kind = "traffic"\nn = 10\ntype_weights = [0.0]', ["generator.type_weights", "positive"]),
        ('kind = "traffic"\nn = 10\nspeed_kt = [400.0, 450.0]', ["generator.speed_kt", "array"]),
        ('kind = "traffic"\nn = 10\nspeed_kt = 900.0', ["generator.speed_kt", "700"]),
        ('kind = "traffic"\nn = 10\npassive_fraction = 1.5', ["generator.passive_fraction"]),
        (
            'kind = "traffic"\nn = 10\nmin_start_separation_nm = -1.0',
            ["generator.min_start_separation_nm"],
        ),
        ('kind = "traffic"\nn = 100000', ["generator", "2000 NM", "from the reference"]),
        (
            'kind = "traffic"\nn = 10000\nroute_nm = 2000.0',
            ["generator", "traffic reaches", "2000 NM"],
        ),
        (
            'kind = "traffic"\nn = 20\narea_per_aircraft_nm2 = 1.0\nlevels = "random"\n'
            "fl_min = 300\nfl_max = 300\nmin_start_separation_nm = 50.0",
            ["generator", "redraws"],
        ),
    ],
)
def test_bad_traffic_keys_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], generator: str, needles: list[str]
) -> None:
    _validate_error(tmp_path, capsys, generator, *needles)
