"""The residual-climb speed floor: a type's ``[performance] residual_climb_cas_min_kt``
(the lowest CAS still holding a 300 ft/min climb, measured by tools/trim_envelope.py) is
read and validated, the guidance slows no aircraft below it unless it is already slower,
changes nothing bit for bit where the floor is the envelope's own, and on JSBSim it keeps an
A320 near its ceiling from being slowed behind the power curve (Lincoln seed 130: without
the floor it sinks 2100 ft while the logic asks for level flight). The point mass, which has
no power curve, flies without it."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from acas_fdm.aircraft import available_types, config_dir, load_type, parse_type_file
from acas_fdm.atmosphere import cas_to_tas
from acas_fdm.dynamics.base import FleetState, Setpoints
from acas_fdm.errors import InputError
from acas_fdm.guidance import EnvelopeArrays, setpoints
from acas_fdm.units import FT, KT

ROOT = Path(__file__).resolve().parent.parent
ROW = "residual_climb_cas_min_kt = ["
KEY = "performance.residual_climb_cas_min_kt"


def test_the_a320_table_is_read() -> None:
    perf = load_type("A320").performance
    assert perf is not None and perf.residual_climb_cas_min_mps is not None
    floor = dict(zip(perf.alt_m, perf.residual_climb_cas_min_mps, strict=True))
    env = load_type("A320").envelope
    assert floor[36000.0 * FT] == env.cas_min_mps  # the envelope's own floor, bit for bit
    assert floor[39800.0 * FT] == pytest.approx(239.0 * KT)
    for name in available_types():
        if name != "A320":
            p = load_type(name).performance
            assert p is not None and p.residual_climb_cas_min_mps is None


def _a320_row(tmp_path: Path, new: str) -> Path:
    text = (config_dir() / "A320.toml").read_text()
    start = text.index(ROW)
    end = text.index("\n", start)
    path = tmp_path / "A320.toml"
    path.write_text(text[:start] + new + text[end:])
    return path


@pytest.mark.parametrize(
    ("new", "needles"),
    [
        ("residual_climb_cas_min_kt = [210.0]", [KEY, "12 values"]),
        ("residual_climb_cas_min_kt = 210.0", [KEY, "array"]),
        (
            "residual_climb_cas_min_kt = [" + ", ".join(["-1.0"] * 12) + "]",
            [KEY, "speeds > 0"],
        ),
        ("residual_climb_tas_min_kt = [1.0]", ["performance.residual_climb_tas_min_kt", "unknown"]),
    ],
)
def test_a_bad_floor_row_is_a_one_line_error(tmp_path: Path, new: str, needles: list[str]) -> None:
    path = _a320_row(tmp_path, new)
    with pytest.raises(InputError) as info:
        parse_type_file(path)
    line = str(info.value)
    assert "\n" not in line and line.startswith(f"{path}: ")
    for needle in needles:
        assert needle in line, f"{needle!r} not in {line!r}"


def test_without_the_row_there_is_no_floor(tmp_path: Path) -> None:
    text = (config_dir() / "A320.toml").read_text()
    start = text.index(ROW)
    path = tmp_path / "A320.toml"
    path.write_text(text[:start] + text[text.index("\n", start) + 1 :])
    perf = parse_type_file(path).performance
    assert perf is not None and perf.residual_climb_cas_min_mps is None


TYPES = available_types()


def _state(alt_m: np.ndarray, speed_mps: np.ndarray) -> FleetState:
    n = len(alt_m)
    pos = np.zeros((n, 3))
    pos[:, 2] = alt_m
    vel = np.zeros((n, 3))
    vel[:, 1] = speed_mps
    return FleetState(pos_m=pos, vel_mps=vel, bank_rad=np.zeros(n))


fleet = st.lists(
    st.tuples(
        st.sampled_from(TYPES),
        st.floats(15000.0, 41000.0),  # altitude, ft
        st.floats(0.0, 1.0),  # speed within the envelope at that altitude (fraction)
        st.floats(-3.0, 3.0),  # longitudinal demand, m/s^2
        st.one_of(st.none(), st.floats(-30.0, 30.0)),  # previous target - speed, kt
    ),
    min_size=1,
    max_size=6,
)


@settings(max_examples=300, deadline=None)
@given(fleet=fleet)
def test_the_guidance_slows_no_aircraft_below_its_floor(
    fleet: list[tuple[str, float, float, float, float | None]],
) -> None:
    """Whatever the demand and the previous target: the speed target is at least the
    floor, or the present speed where that is lower, and at most the envelope's top; and
    it is the floorless guidance's target, bit for bit, wherever the floor is not above
    the envelope's CAS floor."""
    types = [load_type(t) for t, *_ in fleet]
    envs = [t.envelope for t in types]
    with_floor = EnvelopeArrays.of(envs, [t.performance for t in types])
    without = EnvelopeArrays.of(envs)
    alt = np.array([min(a * FT, e.ceiling_m) for (_, a, *_), e in zip(fleet, envs, strict=True)])
    lo, hi = without.tas_limits(alt)
    speed = lo + np.array([f for _, _, f, _, _ in fleet]) * (hi - lo)
    state = _state(alt, speed)
    accel = np.zeros((len(fleet), 3))
    accel[:, 1] = [d for *_, d, _ in fleet]
    prev = None
    if any(p is not None for *_, p in fleet):
        prev = Setpoints(
            bank_rad=np.zeros(len(fleet)),
            vs_mps=np.zeros(len(fleet)),
            tas_mps=speed + np.array([(p or 0.0) * KT for *_, p in fleet]),
        )
    sp = setpoints(accel, state, with_floor, 1.0, previous=prev)
    ref = setpoints(accel, state, without, 1.0, previous=prev)
    floor_cas = with_floor.cas_floor(alt)
    if floor_cas is None:  # no A320: no table, the floorless guidance itself
        assert "A320" not in [t for t, *_ in fleet]
        floor_cas = np.zeros(len(fleet))
    floor_tas = cas_to_tas(floor_cas, alt)
    assert np.all(sp.tas_mps >= np.minimum(floor_tas, speed) - 1e-9)
    assert np.all(sp.tas_mps <= hi)
    same = floor_cas <= with_floor.cas_min_mps
    assert np.array_equal(sp.tas_mps[same], ref.tas_mps[same])
    assert np.array_equal(sp.vs_mps, ref.vs_mps) and np.array_equal(sp.bank_rad, ref.bank_rad)


def test_near_the_ceiling_a_braking_demand_stops_at_the_floor() -> None:
    """An A320 at FL395 at 447 kt asked to brake hard: its target stops at the floor
    (about 440 kt TAS, CAS 236 kt), not at the envelope's 210 kt CAS (about 400 kt)."""
    t = load_type("A320")
    env = EnvelopeArrays.of([t.envelope], [t.performance])
    alt = np.array([39500.0 * FT])
    speed = np.array([447.0 * KT])
    state = _state(alt, speed)
    sp = None
    for _ in range(300):
        sp = setpoints(np.array([[0.0, -3.0, 0.0]]), state, env, 1.0, previous=sp)
    assert sp is not None
    floor = cas_to_tas(env.cas_floor(alt), alt)  # type: ignore[arg-type]
    tas_min, _ = env.tas_limits(alt)
    assert float(sp.tas_mps[0]) == pytest.approx(float(floor[0]))
    assert float(floor[0]) > float(tas_min[0]) + 30.0 * KT


SEED130 = """name = "lincoln-130"
cycle_s = 1.0
seed = 130
model = "jsbsim"

[logic]
h0_nm = 4.0
v0_ft = 1000.0
range_nm = 40.0

[generator]
kind = "lincoln"
types = ["A320", "737", "787-8", "B747", "MD11"]
passive_fraction = 0.2
after_s = 300.0
"""


def _fly_seed130(tmp_path: Path, configs: Path | None, model: str = "jsbsim") -> pd.DataFrame:
    scenario = tmp_path / "s130.toml"
    scenario.write_text(SEED130)
    out = tmp_path / (("floor" if configs is None else "nofloor") + model)
    env = dict(os.environ)
    if configs is not None:
        env["ACAS_FDM_AIRCRAFT_DIR"] = str(configs)
    cmd = [sys.executable, "-m", "acas_fdm.cli", "fly", str(scenario), "--out", str(out), "--quiet",
           "--model", model]  # fmt: skip
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr[-600:]
    return pd.read_csv(out / "summary.csv")


def test_jsbsim_a320_near_its_ceiling_keeps_its_level(tmp_path: Path) -> None:
    """Lincoln seed 130 on JSBSim: two A320s at FL386 / FL395. With the floor neither moves
    more than 1000 ft from its start; with the row removed, the one at FL395 is braked to
    210 kt CAS and sinks beyond 1000 ft (the baseline that shows this test can fail)."""
    with_floor = _fly_seed130(tmp_path, None)
    assert with_floor["max_alt_dev_ft"].max() < 1000.0, with_floor.to_string()
    configs = tmp_path / "configs"
    shutil.copytree(config_dir(), configs)
    a320 = configs / "A320.toml"
    text = a320.read_text()
    start = text.index(ROW)
    a320.write_text(text[:start] + text[text.index("\n", start) + 1 :])
    without = _fly_seed130(tmp_path, configs)
    assert without["max_alt_dev_ft"].max() > 1000.0, without.to_string()
    # The point mass flies without the floor: the same reports with the row or without.
    pm, pm_without = (
        _fly_seed130(tmp_path, None, "pointmass"),
        _fly_seed130(tmp_path, configs, "pointmass"),
    )
    pd.testing.assert_frame_equal(pm, pm_without)
    for name in ("trajectory.csv", "pairs.csv", "events.csv"):
        a = (tmp_path / "floorpointmass" / name).read_bytes()
        assert a == (tmp_path / "nofloorpointmass" / name).read_bytes(), name
