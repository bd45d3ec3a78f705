"""A passive intruder's tie by the side the own aircraft is turning to
(``[logic] passive_tie_by_turn_mps2``): cooperative pairs untouched, the tie only, and the
chatter it ends (mixdev seed 20715: a B747 overtaking a passive A320 on a track 7 degrees
off, the sense flipping between the predicted miss's side and the rules of the air)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
from hypothesis import given, settings
from hypothesis import strategies as st

from acas_fdm.cli import main
from acas_fdm.logic.params import LogicParams
from acas_fdm.logic.resolve import Traffic, avoidance
from acas_fdm.logic.sliding import MODE_TIE
from acas_fdm.units import KT, NM

ROOT = Path(__file__).resolve().parents[1]
PARAMS = LogicParams()
TURN = replace(PARAMS, passive_tie_by_turn_mps2=0.1)


@st.composite
def fleet(draw: st.DrawFn) -> Traffic:
    """Three to five aircraft within 20 NM and 1000 ft, any equipage, any accelerations."""
    n = draw(st.integers(3, 5))
    f = lambda lo, hi: draw(st.floats(lo, hi, allow_nan=False))  # noqa: E731
    pos = [[f(-20, 20) * NM, f(-20, 20) * NM, 10000.0 + f(-300, 300)] for _ in range(n)]
    vel = []
    for _ in range(n):
        hdg, spd = f(0.0, 2 * np.pi), f(300.0, 500.0) * KT
        vel.append([spd * np.sin(hdg), spd * np.cos(hdg), 0.0])
    acc = [[f(-1.5, 1.5), f(-1.5, 1.5), 0.0] for _ in range(n)]
    return Traffic(
        pos_m=np.array(pos),
        vel_mps=np.array(vel),
        acc_mps2=np.array(acc),
        cooperative=np.array([True] + [draw(st.booleans()) for _ in range(n - 1)]),
        address=np.arange(1, n + 1),
    )


@settings(max_examples=300, deadline=None)
@given(fleet())
def test_only_the_ties_of_passive_intruders_change(traffic: Traffic) -> None:
    """Every pair force of a cooperative intruder, and of a passive one out of a tie, is the
    same; a changed one is the tie's force mirrored along the sliding line, on the side of
    the own aircraft's acceleration."""
    n = len(traffic.pos_m)
    u = np.full(n, 3.0)
    off, on = avoidance(traffic, PARAMS, u), avoidance(traffic, TURN, u)
    changed = np.any(off.pair_force != on.pair_force, axis=-1)
    passive = ~traffic.cooperative[None, :]
    assert not np.any(changed & ~passive)
    assert not np.any(changed & (off.mode != MODE_TIE))
    for i, j in zip(*np.nonzero(changed), strict=True):
        a = traffic.acc_mps2[i, :2]
        # The horizontal force now has a share along the own acceleration's side.
        f_on, f_off = on.pair_force[i, j, :2], off.pair_force[i, j, :2]
        assert np.dot(f_on - f_off, a) > 0.0


def _overtake(acc_east_mps2: float) -> Traffic:
    """A cooperative aircraft at 426 kt 2.6 NM behind a passive one at 400 kt on a track 7
    degrees off, both level: the predicted miss's side is a tie (found by a search of the
    offsets)."""
    v1, v2 = 426.0 * KT, 400.0 * KT
    h1, h2 = np.radians(148.0), np.radians(155.0)
    return Traffic(
        pos_m=np.array([[0.0, 0.0, 8000.0], [0.75 * NM, -2.5 * NM, 8000.0]]),
        vel_mps=np.array(
            [[v1 * np.sin(h1), v1 * np.cos(h1), 0.0], [v2 * np.sin(h2), v2 * np.cos(h2), 0.0]]
        ),
        acc_mps2=np.array([[acc_east_mps2, 0.0, 0.0], [0.0, 0.0, 0.0]]),
        cooperative=np.array([True, False]),
        address=np.array([1, 2]),
    )


def test_a_tie_follows_the_turn_and_without_one_the_rules_of_the_air() -> None:
    """Not turning (acceleration under the threshold): the option changes nothing. Turning
        either way: the force is on the side of the turn (the tie's own, or the other side of the
    sliding line; the repulsive share is the same on both)."""
    u = np.full(2, 3.0)
    base = avoidance(_overtake(0.0), PARAMS, u)
    assert base.mode[0, 1] == MODE_TIE
    for acc in (0.0, 0.05, -0.05):
        t = _overtake(acc)
        np.testing.assert_array_equal(
            avoidance(t, TURN, u).pair_force, avoidance(t, PARAMS, u).pair_force
        )
    east, west = avoidance(_overtake(0.5), TURN, u), avoidance(_overtake(-0.5), TURN, u)
    assert east.pair_force[0, 1, 0] > 0.0 > west.pair_force[0, 1, 0]
    # One of the two is the tie's own side (the rules of the air), bit for bit.
    same = [np.array_equal(x.pair_force, base.pair_force) for x in (east, west)]
    assert sorted(same) == [False, True]


ENCOUNTER = (ROOT / "scenarios" / "encounter-mixed.toml").read_text()


def _fly(tmp_path: Path, extra: str) -> tuple[pd.DataFrame, pd.DataFrame]:
    text = ENCOUNTER.replace("seed = 10000", "seed = 20715")
    text = text.replace("range_nm = 40.0", "range_nm = 40.0\n" + extra)
    path = tmp_path / f"m{len(extra)}.toml"
    path.write_text(text)
    out = tmp_path / f"o{len(extra)}"
    assert main(["fly", str(path), "--out", str(out), "--quiet"]) == 0
    run = pd.read_csv(out / "run.csv").set_index("key")["value"]
    return pd.read_csv(out / "summary.csv"), run


def test_the_overtaking_chatter_ends(tmp_path: Path) -> None:
    """mixdev seed 20715: without the option the sense flips 35 times and the pair loses
    separation (3.98 NM); with it, half the reversals and 4.4 NM."""
    summary, run = _fly(tmp_path, "")
    assert int(run["los_pairs_equipped"]) == 1
    assert summary["bank_reversals"].max() >= 30
    summary_t, run_t = _fly(tmp_path, "passive_tie_by_turn_mps2 = 0.1")
    assert int(run_t["los_pairs_equipped"]) == 0
    assert float(run_t["min_sep_nm"]) > 4.0
    assert summary_t["bank_reversals"].max() < summary["bank_reversals"].max()
