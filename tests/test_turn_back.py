"""The attraction's course error clamp (``[logic] att_course_error_max_deg``, 90 by default):
a waypoint behind is turned towards as one at the clamp's angle would be, instead of braked
for (the velocity tracker's demand for a waypoint 170 degrees off the nose is nine tenths
braking). 180 is the plain tracker; within the clamp nothing changes; the clamped course is
continuous except at an exact reversal; the clamp commutes with rotations about the
vertical; and flown on a point mass, a missed waypoint is reached on a shorter detour."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
from hypothesis import given, settings
from hypothesis import strategies as st

from acas_fdm.cli import main
from acas_fdm.logic.attractive import _clamp_course, attractive_force
from acas_fdm.logic.params import LogicParams
from acas_fdm.units import KT, NM

PARAMS = replace(LogicParams(), att_course_error_max_rad=np.pi)  # the plain tracker
SPEED = 420.0 * KT


def _force(bearing_rad: float, params: LogicParams, dist_m: float = 20.0 * NM) -> np.ndarray:
    """The attraction on an aircraft flying north at 420 kt, its waypoint ``dist_m`` away
    at ``bearing_rad`` from north (clockwise), level."""
    pos = np.zeros((1, 3))
    vel = np.array([[0.0, SPEED, 0.0]])
    tgt = np.array([[dist_m * np.sin(bearing_rad), dist_m * np.cos(bearing_rad), 0.0]])
    return attractive_force(
        pos,
        vel,
        tgt,
        np.array([True]),
        np.array([SPEED]),
        np.array([10.0]),
        params,
        np.zeros((1, 2)),
    )[0]


def test_the_default_and_the_same_within_the_clamp() -> None:
    assert LogicParams().att_course_error_max_rad == np.pi / 2.0
    clamp = replace(PARAMS, att_course_error_max_rad=np.radians(90.0))
    for bearing_deg in (-89.0, -45.0, 0.0, 10.0, 60.0, 89.9):
        b = np.radians(bearing_deg)
        np.testing.assert_array_equal(_force(b, clamp), _force(b, PARAMS))


def test_a_waypoint_behind_is_turned_towards_not_braked_for() -> None:
    clamp = replace(PARAMS, att_course_error_max_rad=np.radians(90.0))
    for bearing_deg, side, gain in ((170.0, 1.0, 5.0), (-170.0, -1.0, 5.0), (135.0, 1.0, 1.5)):
        b = np.radians(bearing_deg)
        old, new = _force(b, PARAMS), _force(b, clamp)
        # East is the aircraft's right: the turn is towards the waypoint's side, and much
        # stronger than the tracker's; the braking is smaller.
        assert np.sign(new[0]) == side
        assert abs(new[0]) > gain * abs(old[0])
        assert new[1] > old[1]
        # The clamped course is the one 90 degrees off the track on the waypoint's side.
        d = _clamp_course(
            np.array([[np.sin(b), np.cos(b)]]), np.array([[0.0, SPEED]]), np.radians(90.0)
        )
        np.testing.assert_allclose(d[0], [side, 0.0], atol=1e-12)
    # An exact reversal turns right (east), as the tie-breaks of the logic do.
    assert _force(np.pi, clamp)[0] > 0.5


@settings(max_examples=300, deadline=None)
@given(
    st.floats(-np.pi, np.pi),
    st.floats(-np.pi, np.pi),
    st.floats(30.0, 179.0),
    st.floats(150.0, 260.0),
    st.floats(1.0 * NM, 60.0 * NM),
)
def test_the_clamp_commutes_with_rotations_and_bounds_the_course_error(
    heading: float, bearing: float, clamp_deg: float, speed: float, dist: float
) -> None:
    params = replace(PARAMS, att_course_error_max_rad=np.radians(clamp_deg))
    vel = np.array([[speed * np.sin(heading), speed * np.cos(heading), 0.0]])
    tgt = np.array([[dist * np.sin(bearing), dist * np.cos(bearing), 3000.0]])
    args = (np.array([True]), np.array([SPEED]), np.array([10.0]), params, np.zeros((1, 2)))
    a = attractive_force(np.zeros((1, 3)), vel, tgt, *args)[0]
    # Rotated about the vertical by an arbitrary angle, the force rotates with it.
    phi = 0.7317
    rot = np.array([[np.cos(phi), -np.sin(phi), 0.0], [np.sin(phi), np.cos(phi), 0.0], [0, 0, 1]])
    a_rot = attractive_force(np.zeros((1, 3)), vel @ rot.T, tgt @ rot.T, *args)[0]
    error = np.angle(np.exp(1j * (bearing - heading)))
    if abs(abs(error) - np.pi) > 1e-6:  # away from the exact reversal (a tie-break)
        np.testing.assert_allclose(a_rot, rot @ a, atol=1e-9)
    # The horizontal demand is (v_des - v) / T with v_des at most clamp_deg off the track.
    v_des = a[:2] * params.att_time_constant_s + vel[0, :2]
    uncapped = np.linalg.norm(a) < params.att_accel_max_mps2 - 1e-9
    if uncapped:
        off = np.angle(
            np.exp(1j * (np.arctan2(v_des[0], v_des[1]) - np.arctan2(vel[0, 0], vel[0, 1])))
        )
        assert abs(off) <= np.radians(clamp_deg) + 1e-9


@settings(max_examples=200, deadline=None)
@given(st.floats(1.0, 179.0), st.sampled_from([-1.0, 1.0]))
def test_the_clamped_course_is_continuous(bearing_deg: float, side: float) -> None:
    """A small move of the waypoint moves the demand a little: no jump at the clamp's edge
    (the only jump is the tie-break of an exact reversal)."""
    clamp = replace(PARAMS, att_course_error_max_rad=np.radians(90.0))
    b = np.radians(bearing_deg) * side
    step = np.radians(0.01)
    jump = np.linalg.norm(_force(b + step, clamp) - _force(b, clamp))
    assert jump < 0.01  # m/s^2


def test_a_missed_waypoint_is_reached_on_a_shorter_detour(tmp_path: Path) -> None:
    """An aircraft flying north with its destination 10 NM behind its right wing: with the clamp it
    turns back and reaches it; its flown path is shorter than the tracker's loop."""
    text = """
name = "missed"
duration_s = 1500.0
cycle_s = 5.0
model = "pointmass"

[[aircraft]]
id = "AC1"
type = "A320"
x_nm = 0.0
y_nm = 0.0
alt_ft = 30000.0
heading_deg = 0.0
speed_kt = 420.0
route = [{ x_nm = 8.0, y_nm = -6.0 }]
"""
    flown = {}
    for name, extra in (("tracker", "att_course_error_max_deg = 180.0\n"), ("clamp", "")):
        path = tmp_path / f"{name}.toml"
        logic = f'model = "pointmass"\n\n[logic]\n{extra}'
        path.write_text(text.replace('model = "pointmass"\n', logic))
        assert main(["fly", str(path), "--out", str(tmp_path / name), "--quiet"]) == 0
        s = pd.read_csv(tmp_path / name / "summary.csv")
        assert bool(s.reached.iloc[0]), name
        flown[name] = float(s.flown_nm.iloc[0])
    assert flown["clamp"] < flown["tracker"] - 1.0, flown
