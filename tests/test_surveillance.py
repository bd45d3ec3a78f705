"""Surveillance: perfect mode is the truth bit for bit, the tracker against constant-velocity
truths (noise, drops, latency, range), determinism, the accuracy classes, the scenario table
and the incompatible-sense metric."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from acas_fdm.cli import main
from acas_fdm.io import load_scenario, parse_scenario, scenario_to_dict
from acas_fdm.io.toml_write import dumps
from acas_fdm.surveillance import (
    NACP_EPU_M,
    NACV_HORIZONTAL_MPS,
    QUANTISATION_SIGMA_M,
    R95_PER_SIGMA_2D,
    OwnSource,
    Picture,
    Surveillance,
    SurveillanceConfig,
    horizontal_sense,
    incompatible_senses,
    nacp_sigma_m,
    nacv_sigma_mps,
    nacv_vertical_sigma_mps,
    normals6,
    vertical_sense,
)
from acas_fdm.units import FT, NM

ROOT = Path(__file__).resolve().parent.parent
OFF = ~np.eye(2, dtype=bool)


def _ring(n: int, radius_m: float = 40_000.0, speed_mps: float = 230.0) -> tuple:
    """n aircraft on a circle flying at constant velocity through its centre (offset by
    index so that nobody collides), at slightly different altitudes and climb rates."""
    ang = 2.0 * np.pi * np.arange(n) / n
    pos = np.stack([radius_m * np.sin(ang), radius_m * np.cos(ang), 9000.0 + 100.0 * np.arange(n)])
    vel = np.stack([-speed_mps * np.sin(ang), -speed_mps * np.cos(ang), np.linspace(-5, 5, n)])
    return pos.T.copy(), vel.T.copy()


def _fly(
    surv: Surveillance, pos0: np.ndarray, vel: np.ndarray, times: np.ndarray
) -> list[tuple[Picture, np.ndarray]]:
    out = []
    for t in times:
        truth = pos0 + vel * t
        out.append((surv.step(float(t), truth, vel), truth))
    return out


def _errors_m(flown: list[tuple[Picture, np.ndarray]]) -> np.ndarray:
    """(steps, N, N) horizontal error of every track (NaN where invalid), diagonal NaN."""
    out = []
    for pic, truth in flown:
        e = np.linalg.norm(pic.pos_m[..., :2] - truth[None, :, :2], axis=-1)
        n = truth.shape[0]
        e[np.arange(n), np.arange(n)] = np.nan
        out.append(e)
    return np.array(out)


# ---------------------------------------------------------------------------------------
# Perfect mode


finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False, allow_subnormal=True)


@settings(max_examples=50, deadline=None)
@given(
    n=st.integers(1, 6),
    data=st.data(),
    cycle_s=st.sampled_from([0.5, 1.0, 10.0]),
)
def test_perfect_mode_is_the_truth_bit_for_bit(n: int, data: st.DataObject, cycle_s: float) -> None:
    config = SurveillanceConfig(update_s=min(cycle_s, 1.0))
    surv = Surveillance(config, n, seed=data.draw(st.integers(0, 2**32)), cycle_s=cycle_s)
    assert surv.perfect
    for k in range(3):
        pos = data.draw(arrays(np.float64, (n, 3), elements=finite))
        vel = data.draw(arrays(np.float64, (n, 3), elements=finite))
        pic = surv.step(k * cycle_s, pos, vel)
        for i in range(n):
            assert pic.pos_m[i].tobytes() == pos.tobytes()
            assert pic.vel_mps[i].tobytes() == vel.tobytes()
        assert pic.own_pos_m.tobytes() == pos.tobytes()
        assert pic.own_vel_mps.tobytes() == vel.tobytes()
        assert pic.valid.all()
        assert not pic.age_s.any()


def test_what_is_perfect() -> None:
    assert SurveillanceConfig().is_perfect(1.0)
    assert SurveillanceConfig(update_s=0.5).is_perfect(1.0)
    assert not SurveillanceConfig(update_s=2.0).is_perfect(1.0)  # slower than the cycle
    assert not SurveillanceConfig(latency_s=0.5).is_perfect(1.0)
    assert not SurveillanceConfig(drop_probability=0.01).is_perfect(1.0)
    assert not SurveillanceConfig(range_m=100 * NM).is_perfect(1.0)
    assert not SurveillanceConfig(nacp=11).is_perfect(1.0)
    assert not SurveillanceConfig(own_velocity_sigma_mps=0.1).is_perfect(1.0)
    assert SurveillanceConfig(own_source=OwnSource.BROADCAST).is_perfect(1.0)
    assert not SurveillanceConfig(own_source=OwnSource.BROADCAST, nacv=4).is_perfect(1.0)


def test_exact_pairs_stay_exact_beside_noisy_ones() -> None:
    """Aircraft 2 broadcasts noise and receives late: the pairs between 0 and 1 (exact
    transmitters, exact receivers) are still the truth bit for bit."""
    exact = SurveillanceConfig()
    noisy = SurveillanceConfig(nacp=7, nacv=1, latency_s=1.5, drop_probability=0.2)
    surv = Surveillance([exact, exact, noisy], 3, seed=4, cycle_s=1.0)
    assert not surv.perfect
    pos0, vel = _ring(3)
    for pic, truth in _fly(surv, pos0, vel, np.arange(0.0, 30.0)):
        for i in (0, 1):
            assert pic.pos_m[i, :2].tobytes() == truth[:2].tobytes()
            assert pic.own_pos_m[i].tobytes() == truth[i].tobytes()
        assert not np.array_equal(pic.pos_m[0, 2], truth[2])  # noisy transmitter
        assert pic.own_pos_m[2].tobytes() == truth[2].tobytes()  # its own nav is exact


# ---------------------------------------------------------------------------------------
# The tracker against a constant-velocity truth


NOISY = SurveillanceConfig(nacp=8, nacv=2, warmup_s=0.0)  # white errors


def test_track_error_shrinks_with_updates() -> None:
    n = 8
    surv = Surveillance(NOISY, n, seed=1, cycle_s=1.0)
    pos0, vel = _ring(n)
    err = _errors_m(_fly(surv, pos0, vel, np.arange(0.0, 121.0)))
    sigma = nacp_sigma_m(8)
    single = sigma * math.sqrt(math.pi / 2.0)  # mean radial error of one message
    first = np.nanmean(err[0])
    late = np.nanmean(err[60:])
    assert first == pytest.approx(single, rel=0.35)  # one message: its own error
    assert late < 0.4 * single, (first, late, single)


def test_tracks_survive_30_percent_drops() -> None:
    n = 8
    config = dataclasses.replace(NOISY, drop_probability=0.3, warmup_s=30.0)
    surv = Surveillance(config, n, seed=2, cycle_s=1.0)
    pos0, vel = _ring(n)
    flown = _fly(surv, pos0, vel, np.arange(0.0, 300.0))
    assert all(pic.valid.all() for pic, _ in flown)
    err = _errors_m(flown)
    single = nacp_sigma_m(8) * math.sqrt(math.pi / 2.0)
    assert np.nanmean(err) < 0.6 * single
    assert np.nanmax(err) < 6.0 * nacp_sigma_m(8)


def test_all_dropped_tracks_never_exist() -> None:
    config = dataclasses.replace(NOISY, drop_probability=1.0, coast_s=5.0)
    surv = Surveillance(config, 3, seed=2, cycle_s=1.0)
    pos0, vel = _ring(3)
    for pic, _ in _fly(surv, pos0, vel, np.arange(0.0, 20.0)):
        assert (pic.valid == np.eye(3, dtype=bool)).all()
        assert np.isnan(pic.pos_m[~np.eye(3, dtype=bool)]).all()


@pytest.mark.parametrize("cycle_s", [1.0, 0.5, 10.0])
@pytest.mark.parametrize("update_s", [1.0, 0.5, 3.0])
def test_latency_is_compensated_by_extrapolation(cycle_s: float, update_s: float) -> None:
    config = SurveillanceConfig(latency_s=2.0, update_s=update_s)
    surv = Surveillance(config, 5, seed=3, cycle_s=cycle_s)
    assert not surv.perfect
    pos0, vel = _ring(5)
    for pic, truth in _fly(surv, pos0, vel, np.arange(0.0, 120.0, cycle_s)):
        assert pic.valid.all()
        scale = np.maximum(1.0, np.abs(truth))[None]
        assert np.all(np.abs(pic.pos_m - truth[None]) <= 1e-9 * scale)
        assert np.all(np.abs(pic.vel_mps - vel[None]) <= 1e-9)
        off = ~np.eye(5, dtype=bool)
        assert np.all(pic.age_s[off] >= 2.0 - 1e-9)  # the message is at least 2 s old


def test_reception_range() -> None:
    """Two aircraft flying apart at 460 kt relative; reception range 10 NM, coast 10 s: a
    track lives while in range and coast_s after; the third, 50 NM away, is never seen."""
    range_m, coast_s = 10 * NM, 10.0
    config = SurveillanceConfig(range_m=range_m, coast_s=coast_s)
    surv = Surveillance(config, 3, seed=0, cycle_s=1.0)
    pos0 = np.array([[0.0, 0.0, 9000.0], [2000.0, 0.0, 9000.0], [50 * NM, 0.0, 9000.0]])
    vel = np.array([[-118.0, 0.0, 0.0], [118.0, 0.0, 0.0], [0.0, 100.0, 0.0]])
    t_out = (range_m - 2000.0) / 236.0  # when 0 and 1 are range_m apart
    for pic, truth in _fly(surv, pos0, vel, np.arange(0.0, 150.0)):
        t = pic.time_s
        assert not pic.valid[0, 2] and not pic.valid[2, 0] and not pic.valid[1, 2]
        if t <= t_out:
            assert pic.valid[0, 1] and pic.valid[1, 0]
            assert np.allclose(pic.pos_m[0, 1], truth[1], atol=1e-6)
        elif t > t_out + coast_s + 1.0:
            assert not pic.valid[0, 1] and not pic.valid[1, 0]
    # coasting: just after leaving the range the track is still there, extrapolated
    surv = Surveillance(config, 3, seed=0, cycle_s=1.0)
    flown = _fly(surv, pos0, vel, np.arange(0.0, math.floor(t_out) + 6.0))
    pic, truth = flown[-1]
    assert pic.valid[0, 1] and np.allclose(pic.pos_m[0, 1], truth[1], atol=1e-6)


# ---------------------------------------------------------------------------------------
# Errors: Gauss-Markov, own navigation, determinism


def test_own_navigation_error_is_gauss_markov() -> None:
    n, sigma, tau = 200, 20.0, 15.0
    config = SurveillanceConfig(own_position_sigma_m=sigma, correlation_s=tau)
    surv = Surveillance(config, n, seed=5, cycle_s=1.0)
    pos0, vel = _ring(n)
    errs = np.array(
        [pic.own_pos_m[:, 0] - tr[:, 0] for pic, tr in _fly(surv, pos0, vel, np.arange(300.0))]
    )
    assert errs.std() == pytest.approx(sigma, rel=0.1)
    lag = int(tau)
    rho = np.mean(errs[:-lag] * errs[lag:]) / errs.var()
    assert rho == pytest.approx(math.exp(-1.0), abs=0.08)
    # altitude and velocity untouched
    pic, truth = _fly(Surveillance(config, n, seed=5, cycle_s=1.0), pos0, vel, np.arange(1.0))[0]
    assert np.array_equal(pic.own_vel_mps, vel)
    assert np.array_equal(pic.own_pos_m[:, 2], truth[:, 2])


def test_own_source_broadcast_shares_the_transmitters_error() -> None:
    """One navigation source: what j believes of itself and what i tracks of j carry the
    same slowly drifting error, so their difference is far below the error itself (with a
    tracker that follows its measurements closely); with independent own errors it is not."""
    n = 6
    pos0, vel = _ring(n)

    def mean_diff_and_error(own: OwnSource, own_sigma_m: float) -> tuple[float, float]:
        config = SurveillanceConfig(
            nacp=7,
            nacv=3,
            correlation_s=600.0,
            own_source=own,
            own_position_sigma_m=own_sigma_m,
            track_accel_psd_m2ps3=1e4,
        )
        surv = Surveillance(config, n, seed=6, cycle_s=1.0)
        diffs, errs = [], []
        for pic, truth in _fly(surv, pos0, vel, np.arange(0.0, 100.0)):
            own_err = pic.own_pos_m - truth
            track_err = pic.pos_m - truth[None]
            diffs.append(np.abs(track_err - own_err[None])[~np.eye(n, dtype=bool)][:, :2])
            errs.append(np.abs(own_err[:, :2]))
        return float(np.mean(diffs)), float(np.mean(errs))

    diff, err = mean_diff_and_error(OwnSource.BROADCAST, 0.0)
    assert err > 0.3 * nacp_sigma_m(7)
    assert diff < 0.15 * err
    diff, err = mean_diff_and_error(OwnSource.INDEPENDENT, nacp_sigma_m(7))
    assert diff > 0.8 * err


def _pictures(n: int, seed: int, steps: int = 40) -> list[Picture]:
    config = SurveillanceConfig(
        nacp=8, nacv=2, correlation_s=30.0, latency_s=1.0, drop_probability=0.2,
        own_position_sigma_m=5.0, own_velocity_sigma_mps=0.2, warmup_s=10.0,
    )  # fmt: skip
    pos0, vel = _ring(8)
    surv = Surveillance(config, n, seed=seed, cycle_s=1.0)
    return [p for p, _ in _fly(surv, pos0[:n], vel[:n], np.arange(float(steps)))]


def test_deterministic_per_seed() -> None:
    a, b, c = _pictures(5, 7), _pictures(5, 7), _pictures(5, 8)
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x.pos_m, y.pos_m, equal_nan=True)
        assert np.array_equal(x.vel_mps, y.vel_mps, equal_nan=True)
        assert np.array_equal(x.valid, y.valid)
    assert not np.array_equal(a[-1].pos_m, c[-1].pos_m, equal_nan=True)


def test_adding_an_aircraft_reshuffles_nobody_else() -> None:
    for x, y in zip(_pictures(5, 9), _pictures(6, 9), strict=True):
        assert np.array_equal(x.pos_m, y.pos_m[:5, :5], equal_nan=True)
        assert np.array_equal(x.valid, y.valid[:5, :5])


def test_times_must_increase() -> None:
    surv = Surveillance(SurveillanceConfig(nacp=9), 2, seed=0, cycle_s=1.0)
    pos, vel = _ring(2)
    surv.step(1.0, pos, vel)
    with pytest.raises(ValueError, match="increase"):
        surv.step(1.0, pos, vel)


# ---------------------------------------------------------------------------------------
# Accuracy classes


def test_nac_tables() -> None:
    assert NACP_EPU_M[11] == 3.0 and NACP_EPU_M[10] == 10.0 and NACP_EPU_M[9] == 30.0
    assert NACP_EPU_M[8] == pytest.approx(92.6) and NACP_EPU_M[7] == pytest.approx(185.2)
    assert NACP_EPU_M[6] == pytest.approx(555.6)
    assert NACV_HORIZONTAL_MPS == {4: 0.3, 3: 1.0, 2: 3.0, 1: 10.0}
    assert R95_PER_SIGMA_2D == pytest.approx(2.448, abs=1e-3)
    assert nacp_sigma_m(9) == pytest.approx(30.0 / 2.448, rel=1e-3)
    assert nacv_sigma_mps(3) == pytest.approx(1.0 / 2.448, rel=1e-3)
    assert nacv_vertical_sigma_mps(3) == pytest.approx(5.0 * FT / 1.96, rel=1e-3)
    # 95 % of the horizontal errors fall within the bound
    w = normals6(11, 2, np.arange(200_000))
    radial = nacp_sigma_m(8) * np.hypot(w[:, 0], w[:, 1])
    assert np.mean(radial < NACP_EPU_M[8]) == pytest.approx(0.95, abs=0.005)
    vradial = nacv_sigma_mps(2) * np.hypot(w[:, 3], w[:, 4])
    assert np.mean(vradial < 3.0) == pytest.approx(0.95, abs=0.005)


def test_config_sigmas() -> None:
    c = SurveillanceConfig(nacp=8, nacv=2)
    assert c.broadcast_sigmas == pytest.approx(
        (
            nacp_sigma_m(8),
            nacp_sigma_m(8),
            QUANTISATION_SIGMA_M,
            nacv_sigma_mps(2),
            nacv_sigma_mps(2),
            nacv_vertical_sigma_mps(2),
        )
    )
    assert QUANTISATION_SIGMA_M == pytest.approx(25.0 * FT / math.sqrt(12.0))
    explicit = SurveillanceConfig(position_sigma_m=4.0, velocity_sigma_mps=0.5)
    assert explicit.broadcast_sigmas == (4.0, 4.0, 0.0, 0.5, 0.5, 0.0)
    assert SurveillanceConfig(nacp=8, altitude_sigma_m=0.0).vertical_sigma_m == 0.0
    assert SurveillanceConfig().broadcast_sigmas == (0.0,) * 6
    for bad in (
        {"nacp": 8, "position_sigma_m": 1.0},
        {"nacv": 2, "velocity_sigma_mps": 1.0},
        {"nacp": 0},
        {"nacv": 5},
        {"update_s": 0.0},
        {"latency_s": -1.0},
        {"drop_probability": 1.5},
        {"range_m": 0.0},
        {"own_source": OwnSource.BROADCAST, "own_position_sigma_m": 1.0},
    ):
        with pytest.raises(ValueError):
            SurveillanceConfig(**bad)


# ---------------------------------------------------------------------------------------
# The scenario table


BASE = """
name = "surv"
model = "pointmass"
{top}
[[aircraft]]
id = "A"
type = "A320"
x_nm = -30.0
y_nm = 0.0
alt_ft = 33000.0
speed_kt = 450.0
route = [ {{ x_nm = 40.0, y_nm = 0.0 }} ]
{own}
[[aircraft]]
id = "B"
type = "A320"
x_nm = 30.0
y_nm = 0.0
alt_ft = 33000.0
speed_kt = 450.0
route = [ {{ x_nm = -40.0, y_nm = 0.0 }} ]
"""

TOP = """
[surveillance]
nacp = 8
nacv = 2
correlation_s = 60.0
latency_s = 1.0
drop_probability = 0.1
range_nm = 60.0
own_position_sigma_m = 3.0
"""


def _write(tmp_path: Path, top: str = TOP, own: str = "") -> Path:
    p = tmp_path / "surv.toml"
    p.write_text(BASE.format(top=top, own=own), encoding="utf-8")
    return p


def test_table_is_parsed_and_overridden(tmp_path: Path) -> None:
    own = "[aircraft.surveillance]\nposition_sigma_m = 5.0\nlatency_s = 0.0\n"
    s = load_scenario(_write(tmp_path, own=own))
    assert s.surveillance == SurveillanceConfig(
        nacp=8,
        nacv=2,
        correlation_s=60.0,
        latency_s=1.0,
        drop_probability=0.1,
        range_m=60 * NM,
        own_position_sigma_m=3.0,
    )
    a, b = s.surveillance_configs() or ()
    assert b == s.surveillance
    # the override replaces nacp by an explicit sigma, keeps the rest
    assert a == dataclasses.replace(s.surveillance, nacp=None, position_sigma_m=5.0, latency_s=0.0)


def test_no_table_is_perfect_surveillance(tmp_path: Path) -> None:
    s = load_scenario(_write(tmp_path, top=""))
    assert s.surveillance is None and s.surveillance_configs() is None
    shipped = load_scenario(ROOT / "scenarios" / "headon.toml")
    assert shipped.surveillance_configs() is None
    only_own = load_scenario(_write(tmp_path, top="", own="[aircraft.surveillance]\nnacp = 9\n"))
    configs = only_own.surveillance_configs()
    assert configs == (SurveillanceConfig(nacp=9), SurveillanceConfig())


@pytest.mark.parametrize(
    "own", ["", '[aircraft.surveillance]\nnacp = 10\nown_source = "broadcast"\n'
            'own_position_sigma_m = 0.0\n', "[aircraft.surveillance]\n"]
)  # fmt: skip
def test_dump_round_trips(tmp_path: Path, own: str) -> None:
    s = load_scenario(_write(tmp_path, own=own))
    back = parse_scenario(
        __import__("tomllib").loads(dumps(scenario_to_dict(s))), tmp_path / "d.toml", "d"
    )
    assert back.surveillance == s.surveillance
    assert back.surveillance_configs() == s.surveillance_configs()
    assert [a.surveillance for a in back.aircraft] == [a.surveillance for a in s.aircraft]


@pytest.mark.parametrize(
    ("top", "own", "where"),
    [
        ("[surveillance]\nlatency = 1.0\n", "", "surveillance.latency: unknown key"),
        ("[surveillance]\nnacp = 0\n", "", "surveillance.nacp: expected an integer in [1, 11]"),
        ("[surveillance]\nnacp = 8.0\n", "", "surveillance.nacp: expected an integer"),
        ("[surveillance]\nnacv = 5\n", "", "surveillance.nacv"),
        ("[surveillance]\nnacp = 8\nposition_sigma_m = 3.0\n", "", "not both"),
        ("[surveillance]\nlatency_s = -1.0\n", "", "surveillance.latency_s: expected"),
        ("[surveillance]\ndrop_probability = 1.5\n", "", "surveillance.drop_probability"),
        ("[surveillance]\nupdate_s = 0\n", "", "surveillance.update_s"),
        ("[surveillance]\nrange_nm = 0\n", "", "surveillance.range_nm"),
        ('[surveillance]\nown_source = "gps"\n', "", "surveillance.own_source: unknown value"),
        ("surveillance = 3\n", "", "surveillance: expected a table"),
        (
            '[surveillance]\nown_source = "broadcast"\nown_position_sigma_m = 2.0\n',
            "",
            "surveillance: expected a consistent surveillance table",
        ),
        ("", "[aircraft.surveillance]\nnacp = 12\n", "aircraft[0].surveillance.nacp"),
        ("", "[aircraft.surveillance]\nfoo = 1\n", "aircraft[0].surveillance.foo: unknown"),
        (
            TOP,
            '[aircraft.surveillance]\nown_source = "broadcast"\n',  # inherits own sigma 3 m
            "aircraft[0].surveillance: expected a consistent",
        ),
    ],
)
def test_bad_table_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], top: str, own: str, where: str
) -> None:
    path = _write(tmp_path, top=top, own=own)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert str(path) in err and where in err, err


# ---------------------------------------------------------------------------------------
# Symmetry under noise: the incompatible-sense metric


def test_senses_of_a_head_on() -> None:
    """0 west flying east, 1 east flying west. Right of each line of sight: 0 south, 1 north."""
    rel = np.zeros((2, 2, 3))
    rel[0, 1] = [10_000.0, 0.0, 0.0]
    rel[1, 0] = [-10_000.0, 0.0, 0.0]
    south, north, up, down = [0, -1, 0], [0, 1, 0], [0, 0, 1], [0, 0, -1]

    def forces(f01: list[int], f10: list[int]) -> np.ndarray:
        f = np.zeros((2, 2, 3))
        f[0, 1], f[1, 0] = f01, f10
        return f

    coop = np.array([True, True])
    both_right = forces(south, north)
    assert horizontal_sense(both_right, rel)[OFF].tolist() == [1.0, 1.0]
    assert not incompatible_senses(horizontal_sense(both_right, rel), None, coop).any.any()
    into_each_other = forces(south, south)  # 0 turns right, 1 turns left: both go south
    flags = incompatible_senses(horizontal_sense(into_each_other, rel), None, coop)
    assert flags.horizontal[OFF].all() and flags.pairs() == 1
    assert not incompatible_senses(
        horizontal_sense(into_each_other, rel), None, [True, False]
    ).any.any()
    both_climb = forces(up, up)
    flags = incompatible_senses(horizontal_sense(both_climb, rel), vertical_sense(both_climb), coop)
    assert flags.vertical[OFF].all() and not flags.horizontal.any()
    opposite = forces(up, down)
    assert not incompatible_senses(np.zeros((2, 2)), vertical_sense(opposite), coop).any.any()


vec = arrays(np.float64, (4, 4, 3), elements=st.floats(-1e3, 1e3))


@settings(max_examples=200, deadline=None)
@given(force=vec, pos=arrays(np.float64, (4, 3), elements=st.floats(-1e5, 1e5)))
def test_antisymmetric_forces_are_never_incompatible(force: np.ndarray, pos: np.ndarray) -> None:
    """Coordinated forces, F_ji = -F_ij, seen over a common line of sight: never flagged."""
    f = force - np.swapaxes(force, 0, 1)
    rel = pos[None, :, :] - pos[:, None, :]
    flags = incompatible_senses(horizontal_sense(f, rel), vertical_sense(f), np.ones(4, bool))
    assert not flags.any.any()
    # ... and equal forces (both pushed the same way) always are, where they push at all
    same = force + np.swapaxes(force, 0, 1)
    sh, sv = horizontal_sense(same, rel), vertical_sense(same)
    flags = incompatible_senses(sh, sv, np.ones(4, bool))
    assert np.array_equal(flags.horizontal, (sh != 0) & ~np.eye(4, dtype=bool))
    assert np.array_equal(flags.vertical, (sv != 0) & ~np.eye(4, dtype=bool))


# ---------------------------------------------------------------------------------------
# Batches: several scenarios at once, each with exactly its own numbers


def _same(a: Picture, b: Picture) -> None:
    for name in ("own_pos_m", "own_vel_mps", "pos_m", "vel_mps", "valid", "age_s"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.tobytes() == y.tobytes() or np.array_equal(x, y, equal_nan=True), name


def test_a_batch_flies_each_scenario_as_alone() -> None:
    n = 4
    configs = [
        SurveillanceConfig(nacp=8, nacv=2, correlation_s=30.0, latency_s=1.0),
        None,  # perfect
        [SurveillanceConfig(drop_probability=0.3, range_m=30 * NM, warmup_s=5.0)] * 3
        + [SurveillanceConfig(nacp=9, own_source=OwnSource.BROADCAST, update_s=0.7)],
        SurveillanceConfig(own_position_sigma_m=4.0, own_velocity_sigma_mps=0.1),
    ]
    seeds = [3, 4, 5, 3]
    pos0, vel = _ring(n)
    shift = np.arange(4)[:, None, None] * np.array([500.0, -300.0, 10.0])
    batch = Surveillance.batch(configs, n, seeds, cycle_s=1.0)
    alone = [Surveillance(c, n, s, cycle_s=1.0) for c, s in zip(configs, seeds, strict=True)]
    rows = np.arange(4)
    for k in range(60):
        truth = pos0[None] + shift + vel[None] * k
        vel_b = np.broadcast_to(vel, truth.shape)
        if k == 30:  # scenarios 1 and 3 finish
            rows = np.array([0, 2])
            batch.keep([0, 2])
        pic = batch.step(float(k), truth[rows], vel_b[rows])
        for b, r in enumerate(rows):
            one = alone[r].step(float(k), truth[r], vel)
            _same(pic.scenario(b), one)
        if k < 30:
            assert pic.pos_m[1].tobytes() == np.broadcast_to(truth[1], (n, n, 3)).tobytes()


def test_generated_traffic_takes_the_scenario_table(tmp_path: Path) -> None:
    p = tmp_path / "poly.toml"
    p.write_text(
        'model = "pointmass"\n[generator]\nkind = "polygon"\nn = 8\n'
        "[surveillance]\nnacp = 9\nnacv = 3\nlatency_s = 1.0\n",
        encoding="utf-8",
    )
    s = load_scenario(p)
    assert s.surveillance_configs() == (SurveillanceConfig(nacp=9, nacv=3, latency_s=1.0),) * 8
    assert main(["validate", str(p)]) == 0


def test_every_key_is_documented() -> None:
    from acas_fdm.io.scenario_file import SURVEILLANCE_KEYS

    readme = (ROOT / "scenarios" / "README.md").read_text(encoding="utf-8")
    for key in SURVEILLANCE_KEYS:
        assert f"\n{key} = " in readme, key
