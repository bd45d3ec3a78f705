"""Manoeuvre stability (acas_fdm.monitor): bank and vertical-speed reversals counted with
hysteresis, per aircraft, in summary.csv and (the run's largest) in runs.csv."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from acas_fdm.io import load_scenario, parse_scenario
from acas_fdm.logic.params import Resolver
from acas_fdm.monitor import (
    BANK_REVERSAL_RAD,
    VS_REVERSAL_MPS,
    ManoeuvreMonitor,
    ReversalCounter,
    count_reversals,
)
from acas_fdm.scenario import Model
from acas_fdm.simulation import SUMMARY_COLUMNS, run
from acas_fdm.sweep import METRIC_COLUMNS
from acas_fdm.units import DEG, FPM

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def test_the_thresholds() -> None:
    assert BANK_REVERSAL_RAD == 5.0 * DEG
    assert VS_REVERSAL_MPS == 500.0 * FPM


def test_level_flight_and_noise_within_the_band_have_no_reversal() -> None:
    assert count_reversals(np.zeros(100), BANK_REVERSAL_RAD) == 0
    noise = 4.9 * DEG * np.sin(np.arange(200.0))  # +-4.9 deg: inside the band
    assert count_reversals(noise, BANK_REVERSAL_RAD) == 0


def test_an_s_turn_counts_its_reversals() -> None:
    deg = np.array(
        # right turn, back through the band to a left one (1), right again (2); a turn
        # that only relaxes into the band and goes on the same way is not a reversal
        [0, 3, 10, 20, 20, 6, 0, -4, -6, -20, -20, -3, 2, 8, 25, 4, 1, 12, 0]
    )
    assert count_reversals(deg * DEG, BANK_REVERSAL_RAD) == 2
    # reaching the threshold is not beyond it
    assert count_reversals(np.array([10.0, -5.0, 10.0, -5.0]) * DEG, BANK_REVERSAL_RAD) == 0


def test_a_climb_descend_sequence_counts_its_reversals() -> None:
    fpm = np.array(
        # climb, level off, descend (1), climb (2), wiggle within +-500, climb on, descend (3)
        [0, 1500, 1500, 0, 0, -1000, -1000, 600, 2000, 400, -400, 300, 800, -2500, 0]
    )
    assert count_reversals(fpm * FPM, VS_REVERSAL_MPS) == 3


def test_each_row_counts_alone_and_keep_selects_rows() -> None:
    series = np.array([[10.0, 0.0, -10.0], [-10.0, 0.0, 10.0], [10.0, 0.0, 10.0]]) * DEG
    assert count_reversals(series, BANK_REVERSAL_RAD).tolist() == [2, 0, 1]
    c = ReversalCounter(3, BANK_REVERSAL_RAD)
    c.update(series[0])
    rows = np.array([2, 0])
    c.keep(rows)  # the state goes with its row
    c.update(series[1, rows])
    c.update(series[2, rows])
    assert c.count.tolist() == [1, 2]
    m = ManoeuvreMonitor(2)
    m.update(np.array([0.1, 0.0]), np.array([0.0, 5.0]))
    m.update(np.array([-0.1, 0.0]), np.array([0.0, -5.0]))
    assert m.bank.count.tolist() == [1, 0] and m.vs.count.tolist() == [0, 1]


def test_the_columns() -> None:
    assert {"bank_reversals", "vs_reversals"} <= set(SUMMARY_COLUMNS)
    assert {"max_bank_reversals", "max_vs_reversals"} <= set(METRIC_COLUMNS)


def test_straight_level_flight_has_no_reversal(tmp_path: Path) -> None:
    doc = {
        "name": "straight",
        "duration_s": 300.0,
        "model": "pointmass",
        "aircraft": [
            {
                "id": "AC1",
                "type": "A320",
                "x_nm": 0.0,
                "y_nm": 0.0,
                "alt_ft": 33000.0,
                "speed_kt": 450.0,
                "route": [{"x_nm": 60.0, "y_nm": 0.0}],
            }
        ],
    }
    r = run(parse_scenario(doc, Path("straight.toml"), "straight"), out_dir=tmp_path)
    a = r.aircraft[0]
    assert (a.bank_reversals, a.vs_reversals) == (0, 0)
    assert (r.max_bank_reversals, r.max_vs_reversals) == (0, 0)
    summary = pd.read_csv(tmp_path / "summary.csv")
    assert summary[["bank_reversals", "vs_reversals"]].to_numpy().tolist() == [[0, 0]]


def test_an_avoidance_has_a_finite_count_of_reversals(tmp_path: Path) -> None:
    """The head-on: each turns right, back left to rejoin, right onto its track again,
    and (since issue 9's release stops the turn at 1.4-1.6 h0, inside the vertical split's
    8 NM) splits about 470 ft and comes back: one vertical-speed reversal each; the
    unequipped pair flies straight."""
    s = load_scenario(SCENARIOS / "headon.toml")
    sff = run(s, out_dir=tmp_path, model=Model.POINTMASS)
    assert [(a.bank_reversals, a.vs_reversals) for a in sff.aircraft] == [(2, 1), (2, 1)]
    assert sff.max_bank_reversals == 2 and sff.max_vs_reversals == 1
    summary = pd.read_csv(tmp_path / "summary.csv")
    assert summary["bank_reversals"].tolist() == [2, 2]
    none = run(replace(s, logic=replace(s.logic, resolver=Resolver.NONE)), model=Model.POINTMASS)
    assert none.max_bank_reversals == 0 and none.max_vs_reversals == 0
