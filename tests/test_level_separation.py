"""Traffic at adjacent flight levels: 1000 ft apart is separated, on every pair of levels.

Flight levels converted from feet are multiples of the 1000 ft minimum only to the
rounding (FL300 - FL290 is 304.7999999999993 m, FL310 - FL300 304.8000000000011 m): the
monitor counts a loss only below the limit by more than its tolerance, so two aircraft
level at adjacent levels passing overhead never lose separation, whichever the levels;
a 999 ft gap does.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd
import pytest

from acas_fdm.io import parse_scenario
from acas_fdm.logic.params import SEPARATION_TOLERANCE_M
from acas_fdm.simulation import run
from acas_fdm.units import FT, NM


def _crossing(fl_low: int, gap_ft: float) -> dict[str, Any]:
    """Two level aircraft head-on, one exactly overhead the other, unequipped."""

    def ac(name: str, x_nm: float, alt_ft: float) -> dict[str, Any]:
        return {
            "id": name,
            "type": "A320",
            "x_nm": x_nm,
            "y_nm": 0.0,
            "alt_ft": alt_ft,
            "speed_kt": 450.0,
            "route": [{"x_nm": -x_nm * 2.0, "y_nm": 0.0}],
        }

    return {
        "name": "levels",
        "duration_s": 400.0,
        "model": "pointmass",
        "resolver": "none",
        "aircraft": [ac("AC1", -25.0, fl_low * 100.0), ac("AC2", 25.0, fl_low * 100.0 + gap_ft)],
    }


@pytest.mark.parametrize("fl_low", [290, 300, 330, 370, 380])
def test_adjacent_flight_levels_are_separated(fl_low: int, tmp_path: Path) -> None:
    # the levels whose difference rounds below and above 304.8 m alike
    doc = _crossing(fl_low, 1000.0)
    r = run(parse_scenario(doc, Path("levels.toml"), "levels"), out_dir=tmp_path)
    assert r.los == 0 and r.nmac == 0
    # they did pass overhead, 1000 ft apart: the test is not vacuous
    pair = pd.read_csv(tmp_path / "pairs.csv").iloc[0]
    assert pair["min_dist_nm"] == pytest.approx(1000.0 * FT / NM, abs=1e-3)


@pytest.mark.parametrize("fl_low", [290, 300])
def test_999_ft_is_a_loss(fl_low: int, tmp_path: Path) -> None:
    doc = _crossing(fl_low, 999.0)
    r = run(parse_scenario(doc, Path("levels.toml"), "levels"), out_dir=tmp_path)
    assert r.los == 1 and r.nmac == 0


def test_the_tolerance_is_far_below_any_altitude_that_matters() -> None:
    assert 0.0 < SEPARATION_TOLERANCE_M < 1e-3 * FT
    # and above the rounding of flight levels in metres
    assert abs((300 * 100 * FT - 290 * 100 * FT) - 1000 * FT) < SEPARATION_TOLERANCE_M / 100
