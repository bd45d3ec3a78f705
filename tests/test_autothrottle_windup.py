"""The JSBSim autothrottle does not wind up at a throttle stop (issue 9: the 6-DOF went
300-540 ft beyond the logic's 1000 ft vertical band that the point mass holds).

Its integral wound up at idle through a descent's overspeed and kept the throttle closed
30-40 s after the speed had fallen through its command: the airliner decelerated tens of
knots below it, and its vertical-speed PI lagged the ever larger lift it needed (a ramp:
-415 ft/min under a 0 ft/min command) into altitude that nothing took back."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

jsbsim = pytest.importorskip("jsbsim")

from acas_fdm.aircraft import load_type  # noqa: E402
from acas_fdm.dynamics import jsbsim_model as jm  # noqa: E402
from acas_fdm.dynamics.base import InitialState, Setpoints  # noqa: E402
from acas_fdm.geo import LocalFrame  # noqa: E402
from acas_fdm.io import load_scenario  # noqa: E402
from acas_fdm.scenario import Model  # noqa: E402
from acas_fdm.simulation import run  # noqa: E402
from acas_fdm.units import FPM, FT, KT  # noqa: E402

pytestmark = pytest.mark.jsbsim

DATA = Path(__file__).resolve().parent / "data"
FRAME = LocalFrame(45.0, 5.0)


def test_the_band_edge_holds_on_jsbsim(tmp_path: Path) -> None:
    """Encounter seed 35: the A320 descends away from a passive 737 to the band's edge,
    1000 ft below its level. Before: 1300 ft (the vertical speed drifted to -415 ft/min
    under a 0 ft/min command while the aircraft decelerated at idle after a Mach 0.88
    overspeed). After: 1039 ft (the band acts on the flown altitude and the PI still lags
    a slower deceleration a little: the point mass stops at 1000.0 ft)."""
    s = load_scenario(DATA / "band-edge-jsbsim.toml")
    r = run(s, out_dir=tmp_path, model=Model.JSBSIM)
    ac1 = next(a for a in r.aircraft if a.aircraft_id == "AC1")
    assert r.los == 0 and r.nmac == 0
    assert ac1.max_alt_excess_ft > 900.0, "the case must reach the band edge"
    assert ac1.max_alt_excess_ft < 1000.0 + 50.0, ac1.max_alt_excess_ft
    traj = pd.read_csv(tmp_path / "trajectory.csv")
    mach = traj.loc[traj["aircraft"] == "AC1", "mach"].max()
    assert mach < load_type("A320").envelope.mach_max + 0.01, f"overspeed to M{mach:.3f}"


@pytest.mark.parametrize("type_name", ["B747"])
def test_the_throttle_leaves_idle_when_the_speed_falls_through_its_command(
    type_name: str,
) -> None:
    """Descend 3000 ft/min for 120 s with the speed command held: the airliner overspeeds at
    idle. Level off: the speed comes back to its command and does not fall 10 kt below it
    (before the anti-windup: the throttle stayed closed and the speed undershot by tens of
    knots)."""
    alt_ft, mach = 32000.0, 0.76
    tas = jm.tas_for_mach(mach, alt_ft * FT)
    initial = [
        InitialState(
            aircraft_id="a",
            type_name=type_name,
            pos_m=(0.0, 0.0, alt_ft * FT),
            heading_rad=0.5,
            tas_mps=tas,
        )
    ]
    env = load_type(type_name).envelope
    speeds, throttle = [], []
    with jm.JSBSimDynamics(FRAME) as dyn:
        dyn.reset(initial, [env])
        for k in range(300):
            vs = -3000.0 * FPM if k < 120 else 0.0
            st = dyn.step(
                Setpoints(bank_rad=np.zeros(1), vs_mps=np.array([vs]), tas_mps=np.array([tas])),
                1.0,
            )
            speeds.append(st.extra["tas_mps"][0])
            throttle.append(st.extra["throttle"][0])
    assert min(throttle[:120]) < 0.01, f"{type_name}: the descent must reach idle"
    over = (np.array(speeds[:120]) - tas) / KT
    assert over.max() > 5.0, f"{type_name}: the descent must overspeed"
    under = (tas - np.array(speeds[120:])) / KT
    assert under.max() < 10.0, f"{type_name}: {under.max():.1f} kt below the command"
