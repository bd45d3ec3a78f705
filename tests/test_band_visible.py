"""The vertical band by the traffic in sight (``[logic] vertical_band_max_visible``,
``vertical_band_seen_ft``; off): an aircraft that sees more aircraft than the limit within
the detection range gets the wider band (or none). Measured in docs/experiments.md, round
39. A two-aircraft encounter is never touched; with a third aircraft in sight the band's
edge moves out; off, nothing changes."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from acas_fdm.logic.params import LogicParams
from acas_fdm.logic.resolve import Plan, Traffic, avoidance, vertical_band
from acas_fdm.units import FT, KT, NM

PARAMS = LogicParams()
Z0 = 30000.0 * FT


def _band_climb(third: bool, params: LogicParams) -> float:
    """The vertical command left of a 5 m/s^2 climb demand by the band, for an aircraft
    900 ft above its (level) plan climbing at 10 m/s, with a head-on threat 20 NM ahead and,
    if ``third``, an aircraft 30 NM abeam flying the other way (in sight, no threat)."""
    v = 450.0 * KT
    pos = [[0.0, 0.0, Z0 + 900.0 * FT], [0.0, 20.0 * NM, Z0]]
    vel = [[0.0, v, 10.0], [0.0, -v, 0.0]]
    if third:
        pos.append([30.0 * NM, -10.0 * NM, Z0 + 4000.0 * FT])
        vel.append([0.0, -v, 0.0])
    n = len(pos)
    traffic = Traffic(
        pos_m=np.array(pos),
        vel_mps=np.array(vel),
        acc_mps2=np.zeros((n, 3)),
        cooperative=np.ones(n, dtype=bool),
        address=np.arange(1, n + 1),
    )
    plan = Plan(
        target_m=np.array([[0.0, 200.0 * NM, Z0]] * n),
        has_target=np.ones(n, dtype=bool),
        speed_mps=np.full(n, v),
        planned_vs_mps=np.full(n, 10.0),
        planned_alt_m=np.full(n, Z0),
        start_alt_m=np.full(n, Z0),
    )
    avo = avoidance(traffic, params, np.full(n, 3.0))
    demand = np.zeros((n, 3))
    demand[:, 2] = 5.0
    return float(vertical_band(demand, traffic, plan, params, avo)[0, 2])


def test_off_by_default() -> None:
    assert PARAMS.vertical_band_max_visible == 0 and PARAMS.vertical_band_seen_m == 0.0


@pytest.mark.parametrize("third", [False, True])
def test_the_band_holds_the_climb_at_its_edge(third: bool) -> None:
    # 900 ft up, 50 ft from the 950 ft edge, climbing at 10 m/s: the band asks to slow down.
    assert _band_climb(third, PARAMS) < 0.0


def test_a_two_aircraft_encounter_is_never_touched() -> None:
    on = replace(PARAMS, vertical_band_max_visible=1, vertical_band_seen_m=2000.0 * FT)
    assert _band_climb(False, on) == _band_climb(False, PARAMS)


def test_a_third_aircraft_in_sight_moves_the_edge_out() -> None:
    wide = replace(PARAMS, vertical_band_max_visible=1, vertical_band_seen_m=2000.0 * FT)
    none = replace(PARAMS, vertical_band_max_visible=1)
    gain, t = PARAMS.att_alt_gain_per_s, PARAMS.att_vs_time_constant_s
    # The 2000 ft edge, 1100 ft above: approached at the altitude gain.
    expected = (gain * 1100.0 * FT - 10.0) / t
    assert _band_climb(True, wide) == pytest.approx(expected)
    assert _band_climb(True, none) == 5.0  # no band: the demand as it is
    # Seeing two is within a limit of two: the shipped band.
    two = replace(wide, vertical_band_max_visible=2)
    assert _band_climb(True, two) == _band_climb(True, PARAMS)
