"""Point-mass dynamics with an envelope: the paper's own setting, and the fast path.

Each aircraft is a point with a ground track, a horizontal speed, a vertical speed and
a bank angle. Within a cycle, integrated in fixed sub-steps:
- bank moves towards its setpoint at most at the roll rate;
- turn rate ``g tan(bank) / V`` (coordinated turn, no wind);
- vertical speed moves towards its setpoint at most at the vertical-acceleration bound;
- speed moves towards its setpoint at most at the longitudinal-acceleration bound.
``tas_mps`` is taken as the horizontal speed (the difference at airliner climb rates
is below 0.3 %).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from acas_fdm.dynamics.base import Envelope, FleetState, InitialState, Setpoints
from acas_fdm.units import G0

F64 = NDArray[np.float64]


class PointMassDynamics:
    def __init__(self, *, substep_s: float = 0.5) -> None:
        self.substep_s = substep_s
        self.pos = np.zeros((0, 3))
        self.heading = np.zeros(0)
        self.speed = np.zeros(0)
        self.vz = np.zeros(0)
        self.bank = np.zeros(0)

    def reset(self, initial: list[InitialState], envelopes: list[Envelope]) -> FleetState:
        self.pos = np.array([s.pos_m for s in initial], dtype=float).reshape(-1, 3)
        self.heading = np.array([s.heading_rad for s in initial], dtype=float)
        self.speed = np.array([s.tas_mps for s in initial], dtype=float)
        self.vz = np.array([s.vs_mps for s in initial], dtype=float)
        self.bank = np.zeros(len(initial))
        self.roll_rate = np.array([e.roll_rate_rad_s for e in envelopes], dtype=float)
        self.vert_acc = np.array([e.vert_accel_max_mps2 for e in envelopes], dtype=float)
        self.long_acc = np.array([e.long_accel_max_mps2 for e in envelopes], dtype=float)
        return self.state()

    def step(self, setpoints: Setpoints, cycle_s: float) -> FleetState:
        n_sub = max(1, round(cycle_s / self.substep_s))
        dt = cycle_s / n_sub
        # Per-substep limits, computed once per cycle (np.clip is slow on small arrays).
        # Bank, speed and vertical speed move together as the rows of one (3, N) array
        # (element-wise the same arithmetic as three separate arrays).
        lim = np.stack([self.roll_rate * dt, self.long_acc * dt, self.vert_acc * dt])
        neg_lim = -lim
        sp = np.stack([setpoints.bank_rad, setpoints.tas_mps, setpoints.vs_mps])
        bsv = np.stack([self.bank, self.speed, self.vz])
        bank, speed, vz = bsv  # views of the rows
        step = np.empty_like(bsv)
        vz_old = np.empty_like(vz)
        turn = np.empty_like(vz)
        mid = np.empty_like(vz)
        trig = np.empty((2, len(vz)))
        pos_t = self.pos[:, :2].T  # (2, N) view
        half_dt = 0.5 * dt  # 0.5 * turn * dt == turn * (0.5 * dt) exactly (power of 2)
        two_pi = 2.0 * np.pi
        mx, mn = np.maximum, np.minimum
        for _ in range(n_sub):
            vz_old[:] = vz
            np.subtract(sp, bsv, out=step)
            mn(step, lim, out=step)
            mx(step, neg_lim, out=step)
            bsv += step
            np.tan(bank, out=turn)
            turn *= G0
            turn /= mx(speed, 1.0)
            np.multiply(turn, half_dt, out=mid)
            mid += self.heading
            np.sin(mid, out=trig[0])
            np.cos(mid, out=trig[1])
            trig *= speed
            trig *= dt
            pos_t += trig
            vz_old += vz
            vz_old *= 0.5
            vz_old *= dt
            self.pos[:, 2] += vz_old
            turn *= dt
            turn += self.heading
            np.mod(turn, two_pi, out=self.heading)
        self.bank, self.speed, self.vz = bank.copy(), speed.copy(), vz.copy()
        return self.state()

    def state(self) -> FleetState:
        vel = np.stack(
            [self.speed * np.sin(self.heading), self.speed * np.cos(self.heading), self.vz], axis=-1
        )
        return FleetState(
            pos_m=self.pos.copy(),
            vel_mps=vel,
            bank_rad=self.bank.copy(),
            extra={"load_factor": 1.0 / np.cos(self.bank)},
        )

    def close(self) -> None:
        return None
