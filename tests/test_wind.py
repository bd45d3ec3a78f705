"""Wind ([wind]): the conventions, the scenario table, the point mass's air-mass motion,
JSBSim's atmosphere wind, and the shipped encounters flown in 60 kt of wind."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from acas_fdm.cli import main
from acas_fdm.dynamics.base import InitialState
from acas_fdm.dynamics.pointmass import PointMassDynamics
from acas_fdm.errors import InputError
from acas_fdm.io import load_scenario
from acas_fdm.io.scenario_file import parse_scenario, scenario_to_dict
from acas_fdm.logic.params import Resolver
from acas_fdm.scenario import Model, Scenario
from acas_fdm.simulation import RunResult, run
from acas_fdm.tomlfile import read_toml
from acas_fdm.units import DEG, FT, KT, NM
from acas_fdm.wind import Wind, WindLayer, ground_speed_for_airspeed

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
HEADON = (SCENARIOS / "headon.toml").read_text()

ONE = """
name = "wind-one"
duration_s = 600.0
resolver = "none"

[[aircraft]]
id = "AC1"
type = "A320"
x_nm = -40.0
y_nm = 0.0
alt_ft = 33000.0
speed_kt = 450.0
route = [{ x_nm = 60.0, y_nm = 0.0 }]
"""


def _with_wind(text: str, table: str) -> str:
    return text + "\n[wind]\n" + table + "\n"


def _load(tmp_path: Path, text: str, name: str = "s.toml") -> Scenario:
    path = tmp_path / name
    path.write_text(text)
    return load_scenario(path)


# --- Conventions -------------------------------------------------------------------


def test_wind_from_west_moves_the_air_east() -> None:
    w = Wind.constant(270.0 * DEG, 10.0).velocity_mps(np.array([0.0, 5000.0]))
    np.testing.assert_allclose(w, [[10.0, 0.0], [10.0, 0.0]], atol=1e-12)
    w = Wind.constant(0.0, 10.0).velocity_mps(np.array([0.0]))  # from north: air moves south
    np.testing.assert_allclose(w, [[0.0, -10.0]], atol=1e-12)


def test_calm_wind_is_positive_zero() -> None:
    w = Wind.constant(0.0, 0.0).velocity_mps(np.array([1.0, 2.0]))
    assert not np.signbit(w).any() and not w.any()


def test_layers_interpolate_the_vector_and_hold_beyond_the_ends() -> None:
    wind = Wind(
        layers=(
            WindLayer(alt_m=1000.0, from_rad=0.0, speed_mps=20.0),  # air moves south
            WindLayer(alt_m=3000.0, from_rad=math.pi, speed_mps=20.0),  # air moves north
        ),
        uniform=False,
    )
    w = wind.velocity_mps(np.array([0.0, 1000.0, 2000.0, 2500.0, 3000.0, 9000.0]))
    # The components, not speed and direction: calm half way between opposite layers.
    np.testing.assert_allclose(w[:, 1], [-20.0, -20.0, 0.0, 10.0, 20.0, 20.0], atol=1e-12)
    np.testing.assert_allclose(w[:, 0], 0.0, atol=1e-12)


def test_wind_triangle() -> None:
    rng = np.random.default_rng(1)
    d = rng.normal(size=(50, 2))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    w = rng.uniform(-40.0, 40.0, size=(50, 2))
    v = rng.uniform(100.0, 250.0, size=50)
    gs = ground_speed_for_airspeed(d, v, w)
    np.testing.assert_allclose(np.linalg.norm(gs[:, None] * d - w, axis=1), v, rtol=1e-12)
    calm = ground_speed_for_airspeed(d, v, np.zeros((50, 2)))
    assert (calm == v).all()


# --- The [wind] table ----------------------------------------------------------------


def test_uniform_and_layers_parse_and_dump_round_trip(tmp_path: Path) -> None:
    s = _load(tmp_path, _with_wind(HEADON, "from_deg = 225.0\nspeed_kt = 60.0"))
    assert s.wind == Wind.constant(225.0 * DEG, 60.0 * KT)
    layered = _with_wind(
        HEADON,
        "layers = [{ alt_ft = 10000.0, from_deg = 270.0, speed_kt = 30.0 },"
        " { alt_ft = 35000.0, from_deg = 250.0, speed_kt = 90.0 }]",
    )
    s2 = _load(tmp_path, layered, "l.toml")
    assert s2.wind is not None and not s2.wind.uniform
    assert [x.alt_m for x in s2.wind.layers] == [10000.0 * FT, 35000.0 * FT]
    for sc in (s, s2):
        back = parse_scenario(scenario_to_dict(sc), tmp_path / "d.toml", "d")
        assert back.wind is not None and sc.wind is not None
        for a, b in zip(back.wind.layers, sc.wind.layers, strict=True):
            assert a.alt_m == pytest.approx(b.alt_m)
            assert a.from_rad == pytest.approx(b.from_rad)
            assert a.speed_mps == pytest.approx(b.speed_mps)
        assert back.wind.uniform == sc.wind.uniform
    assert _load(tmp_path, HEADON, "none.toml").wind is None


def test_dump_writes_the_wind(tmp_path: Path) -> None:
    src = tmp_path / "w.toml"
    src.write_text(_with_wind(HEADON, "from_deg = 90.0\nspeed_kt = 60.0"))
    out = tmp_path / "dumped.toml"
    assert main(["validate", str(src), "--dump", str(out)]) == 0
    assert read_toml(out)["wind"] == {"from_deg": 90.0, "speed_kt": 60.0}
    assert load_scenario(out).wind == load_scenario(src).wind


@pytest.mark.parametrize(
    ("table", "needles"),
    [
        ("speed_kt = -5.0\nfrom_deg = 0.0", ["wind.speed_kt", "[0, 300]"]),
        ("speed_kt = 60.0\nfrom_deg = 400.0", ["wind.from_deg", "[0, 360]"]),
        ("speed_kt = 60.0", ["wind.from_deg", "missing"]),
        ("from_deg = 10.0", ["wind.speed_kt", "missing"]),
        ("speed_kt = 60.0\nfrom_deg = 0.0\ngust_kt = 3.0", ["wind.gust_kt", "unknown key"]),
        ('speed_kt = "fast"\nfrom_deg = 0.0', ["wind.speed_kt", "'fast'"]),
        ("layers = []", ["wind.layers", "empty"]),
        ("layers = 3", ["wind.layers", "array"]),
        ("layers = [{ alt_ft = 1000.0, from_deg = 0.0 }]", ["wind.layers[0].speed_kt"]),
        (
            "layers = [{ alt_ft = 9000.0, from_deg = 0.0, speed_kt = 10.0 },"
            " { alt_ft = 9000.0, from_deg = 0.0, speed_kt = 20.0 }]",
            ["wind.layers[1].alt_ft", "above"],
        ),
        (
            "speed_kt = 10.0\nlayers = [{ alt_ft = 9000.0, from_deg = 0.0, speed_kt = 10.0 }]",
            ["wind.speed_kt", "not both"],
        ),
        ("layers = [{ alt_ft = 9000.0, from_deg = 0.0, speed_kt = 10.0, dir = 1 }]", ["dir"]),
    ],
)
def test_bad_wind_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], table: str, needles: list[str]
) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(_with_wind(HEADON, table))
    with pytest.raises(InputError):
        load_scenario(bad)
    assert main(["fly", str(bad), "--model", "pointmass", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    for n in [str(bad), *needles]:
        assert n in err, err


def test_wind_not_a_table_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(HEADON.replace('name = "headon"', 'name = "headon"\nwind = 3'))
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "wind" in err and "table" in err


# --- Zero wind changes nothing ---------------------------------------------------------


def test_zero_wind_reports_are_byte_identical(tmp_path: Path) -> None:
    """An explicit calm ``[wind]`` goes through every wind code path (point mass drift,
    air-relative guidance, the plan's ground speeds, the trajectory's heading) and must
    change no byte of the reports."""
    short = HEADON.replace("duration_s = 720.0", "duration_s = 400.0")
    outs = []
    for name, text in (("still", short), ("calm", _with_wind(short, "speed_kt = 0.0"))):
        s = _load(tmp_path, text, f"{name}.toml")
        out = tmp_path / name
        run(s, out_dir=out, model=Model.POINTMASS)
        outs.append(out)
    files = sorted(p.name for p in outs[0].iterdir())
    assert "trajectory.csv" in files and files == sorted(p.name for p in outs[1].iterdir())
    for f in files:
        assert (outs[0] / f).read_bytes() == (outs[1] / f).read_bytes(), f


# --- The point mass in wind ----------------------------------------------------------


def test_point_mass_moves_with_the_air() -> None:
    """Wings level, no commands: the ground velocity is the air velocity plus the wind,
    the position drifts with it; layered winds at the aircraft's altitude."""
    from acas_fdm.aircraft import load_type
    from acas_fdm.dynamics.base import Setpoints

    env = load_type("A320").envelope
    for wind, expect in (
        (Wind.constant(270.0 * DEG, 30.0), (30.0, 0.0)),
        (
            Wind(
                layers=(
                    WindLayer(alt_m=9000.0, from_rad=180.0 * DEG, speed_mps=10.0),
                    WindLayer(alt_m=11000.0, from_rad=180.0 * DEG, speed_mps=30.0),
                ),
                uniform=False,
            ),
            (0.0, 20.0),  # at 10 km: half way, air moving north at 20 m/s
        ),
    ):
        dyn = PointMassDynamics()
        dyn.set_wind(wind)
        init = InitialState(
            aircraft_id="A", type_name="A320", pos_m=(0.0, 0.0, 10000.0), heading_rad=0.0,
            tas_mps=200.0,
        )  # fmt: skip
        st = dyn.reset([init], [env])
        np.testing.assert_allclose(st.vel_mps[0, :2], [expect[0], 200.0 + expect[1]], atol=1e-9)
        sp = Setpoints(bank_rad=np.zeros(1), vs_mps=np.zeros(1), tas_mps=np.array([200.0]))
        for _ in range(100):
            st = dyn.step(sp, 1.0)
        np.testing.assert_allclose(
            st.pos_m[0, :2], [100.0 * expect[0], 100.0 * (200.0 + expect[1])], atol=1e-6
        )
        np.testing.assert_allclose(st.extra["wind_east_mps"], [expect[0]], atol=1e-12)
        np.testing.assert_allclose(st.extra["wind_north_mps"], [expect[1]], atol=1e-12)


def test_point_mass_keeps_its_ground_velocity_through_a_shear() -> None:
    """Climbing into a layer where the air moves north 20 m/s faster: the ground velocity
    stays (inertia), the air velocity takes the change (a headwind component here)."""
    from acas_fdm.aircraft import load_type
    from acas_fdm.dynamics.base import Setpoints

    wind = Wind(
        layers=(
            WindLayer(alt_m=9000.0, from_rad=180.0 * DEG, speed_mps=0.0),
            WindLayer(alt_m=9100.0, from_rad=180.0 * DEG, speed_mps=20.0),
        ),
        uniform=False,
    )
    dyn = PointMassDynamics()
    dyn.set_wind(wind)
    init = InitialState(
        aircraft_id="A", type_name="A320", pos_m=(0.0, 0.0, 9000.0), heading_rad=0.0,
        tas_mps=200.0, vs_mps=10.0,
    )  # fmt: skip
    st = dyn.reset([init], [load_type("A320").envelope])
    sp = Setpoints(bank_rad=np.zeros(1), vs_mps=np.array([10.0]), tas_mps=np.array([200.0]))
    v0 = st.vel_mps[0].copy()
    st = dyn.step(sp, 1.0)  # through 9000-9010 m: 2 m/s more wind
    np.testing.assert_allclose(st.vel_mps[0], v0, atol=1e-9)
    assert dyn.speed[0] == pytest.approx(198.0)  # relative to the air


def _track(out: Path, aircraft: str = "AC1") -> dict[float, tuple[float, ...]]:
    import csv

    rows: dict[float, tuple[float, ...]] = {}
    with (out / "trajectory.csv").open() as f:
        for r in csv.DictReader(f):
            if r["aircraft"] == aircraft:
                rows[float(r["time_s"])] = (
                    float(r["x_nm"]),
                    float(r["y_nm"]),
                    float(r["heading_deg"]),
                    float(r["ground_speed_kt"]),
                    float(r["speed_cmd_kt"]),
                )
    return rows


def test_point_mass_crabs_along_its_route(tmp_path: Path) -> None:
    """60 kt from the north on an eastbound route: heading into the wind by asin(60/450),
    ground speed sqrt(450^2 - 60^2), true airspeed 450, on the route over the ground."""
    s = _load(tmp_path, _with_wind(ONE, "from_deg = 0.0\nspeed_kt = 60.0"))
    out = tmp_path / "o"
    run(s, out_dir=out, model=Model.POINTMASS)
    x, y, hdg, gs, tas_cmd = _track(out)[600.0]
    # (0.3 deg: still closing the last 0.1 NM of the start's drift, at an intercept angle)
    assert hdg == pytest.approx(90.0 - math.degrees(math.asin(60.0 / 450.0)), abs=0.3)
    assert gs == pytest.approx(math.sqrt(450.0**2 - 60.0**2), abs=0.3)
    assert tas_cmd == pytest.approx(450.0, abs=0.01)
    assert abs(y) < 0.15  # back on the route after the start's drift (0.3 NM at most)
    assert x == pytest.approx(-40.0 + 600.0 / 3600.0 * 445.98, abs=0.3)


# --- The shipped encounters in wind ------------------------------------------------------


def _fly(s: Scenario, resolver: Resolver, model: Model = Model.POINTMASS) -> RunResult:
    return run(replace(s, logic=replace(s.logic, resolver=resolver)), model=model)


@pytest.mark.parametrize("name", ["headon", "crossing"])
@pytest.mark.parametrize("from_deg", [0.0, 90.0, 225.0])
def test_shipped_encounters_in_60_kt(name: str, from_deg: float) -> None:
    s = replace(
        load_scenario(SCENARIOS / f"{name}.toml"), wind=Wind.constant(from_deg * DEG, 60.0 * KT)
    )
    assert _fly(s, Resolver.NONE).los >= 1
    kept = _fly(s, Resolver.SFF)
    assert kept.los == 0 and kept.min_sep_nm > s.logic.h0_m / NM


@pytest.mark.jsbsim
def test_jsbsim_headon_in_60_kt_from_225() -> None:
    """The head-on on the 6-DOF in a quartering wind: lost without avoidance, kept with."""
    s = replace(
        load_scenario(SCENARIOS / "headon.toml"), wind=Wind.constant(225.0 * DEG, 60.0 * KT)
    )
    assert _fly(s, Resolver.NONE, Model.JSBSIM).los >= 1
    kept = _fly(s, Resolver.SFF, Model.JSBSIM)
    assert kept.los == 0 and kept.min_sep_nm > s.logic.h0_m / NM


# --- JSBSim --------------------------------------------------------------------------


@pytest.mark.jsbsim
def test_jsbsim_trims_in_the_wind_and_its_sign() -> None:
    """A 6-DOF start trimmed in 60 kt from the north flying east: true airspeed 450 kt, the
    ground velocity the air velocity plus the wind (north component -60 kt: JSBSim's
    ``atmosphere/wind-north-fps`` is the air's velocity towards north), no sideslip."""
    from acas_fdm.aircraft import load_type
    from acas_fdm.dynamics.jsbsim_model import JSBSimDynamics
    from acas_fdm.geo import LocalFrame

    with JSBSimDynamics(LocalFrame(45.0, 2.0)) as dyn:
        dyn.set_wind(Wind.constant(0.0, 60.0 * KT))
        init = InitialState(
            aircraft_id="A", type_name="A320", pos_m=(0.0, 0.0, 33000.0 * FT),
            heading_rad=math.pi / 2, tas_mps=450.0 * KT,
        )  # fmt: skip
        st = dyn.reset([init], [load_type("A320").envelope])
        assert st.extra["tas_mps"][0] / KT == pytest.approx(450.0, abs=0.1)
        assert st.vel_mps[0, 0] / KT == pytest.approx(450.0, abs=0.5)
        assert st.vel_mps[0, 1] / KT == pytest.approx(-60.0, abs=0.1)
        assert abs(st.extra["sideslip_rad"][0]) < 1e-3
        fdm = dyn._local.aircraft[0].fdm  # type: ignore[union-attr]
        assert fdm["atmosphere/wind-north-fps"] * FT / KT == pytest.approx(-60.0, abs=1e-6)


@pytest.mark.jsbsim
def test_jsbsim_and_point_mass_agree_on_the_ground_track(tmp_path: Path) -> None:
    """One aircraft, 60 kt crosswind, no avoidance, 10 minutes: within 0.5 NM."""
    s = _load(tmp_path, _with_wind(ONE, "from_deg = 0.0\nspeed_kt = 60.0"))
    tracks = {}
    for model in (Model.POINTMASS, Model.JSBSIM):
        out = tmp_path / model.value
        run(s, out_dir=out, model=model)
        tracks[model] = _track(out)
    for t in (60.0, 300.0, 600.0):
        (xp, yp, hp, *_), (xj, yj, hj, *_) = tracks[Model.POINTMASS][t], tracks[Model.JSBSIM][t]
        assert math.hypot(xp - xj, yp - yj) < 0.5, t
        assert abs(hp - hj) < 0.5, t  # both crabbed (82.3 deg)
    assert tracks[Model.JSBSIM][600.0][2] == pytest.approx(82.34, abs=0.3)
    assert math.hypot(*np.subtract(tracks[Model.JSBSIM][600.0][:2], (-40.0, 0.0))) > 70.0


@pytest.mark.jsbsim
def test_jsbsim_zero_wind_reports_are_byte_identical(tmp_path: Path) -> None:
    short = HEADON.replace("duration_s = 720.0", "duration_s = 60.0")
    outs = []
    for name, text in (("still", short), ("calm", _with_wind(short, "speed_kt = 0.0"))):
        out = tmp_path / name
        run(_load(tmp_path, text, f"{name}.toml"), out_dir=out, model=Model.JSBSIM)
        outs.append(out)
    for f in sorted(p.name for p in outs[0].iterdir()):
        assert (outs[0] / f).read_bytes() == (outs[1] / f).read_bytes(), f


CLIMB = """
name = "wind-climb"
duration_s = 600.0
resolver = "none"

[wind]
layers = [{ alt_ft = 25000.0, from_deg = 270.0, speed_kt = 30.0 },
          { alt_ft = 35000.0, from_deg = 0.0, speed_kt = 90.0 }]

[[aircraft]]
id = "AC1"
type = "A320"
x_nm = -40.0
y_nm = 0.0
alt_ft = 25000.0
speed_kt = 430.0
planned_vs_fpm = 1500.0
route = [{ x_nm = 60.0, y_nm = 0.0, alt_ft = 35000.0 }]
"""


@pytest.mark.jsbsim
def test_jsbsim_and_point_mass_agree_climbing_through_layers(tmp_path: Path) -> None:
    """A climb through a veering, strengthening wind (30 kt from 270 to 90 kt from 360):
    both stay on the route (the point mass keeps its ground velocity through the shear as
    the 6-DOF does) and agree within 0.5 NM."""
    s = _load(tmp_path, CLIMB)
    tracks = {}
    for model in (Model.POINTMASS, Model.JSBSIM):
        out = tmp_path / model.value
        run(s, out_dir=out, model=model)
        tracks[model] = _track(out)
    for t in (120.0, 300.0, 480.0, 600.0):
        (xp, yp, *_), (xj, yj, *_) = tracks[Model.POINTMASS][t], tracks[Model.JSBSIM][t]
        assert math.hypot(xp - xj, yp - yj) < 0.5, t
        assert abs(yp) < 0.1 and abs(yj) < 0.1, t


def test_wind_direction_sweep_loads_and_needs_a_base_wind(tmp_path: Path) -> None:
    from acas_fdm.io.sweep_file import load_sweep

    spec = load_sweep(SCENARIOS / "wind-directions.toml")
    (param,) = spec.params
    assert param.path == "wind.from_deg" and len(param.values) == 8
    (tmp_path / "headon.toml").write_text(HEADON)
    bad = tmp_path / "sweep.toml"
    bad.write_text(
        '[sweep]\nname = "w"\nbase = "headon.toml"\n[sweep.vary]\n"wind.from_deg" = [0.0, 90.0]\n'
    )
    with pytest.raises(InputError, match="unknown key path"):
        load_sweep(bad)


def test_shipped_headon_in_wind_flies_in_wind() -> None:
    s = load_scenario(SCENARIOS / "headon-wind.toml")
    assert s.wind == Wind.constant(225.0 * DEG, 60.0 * KT)
