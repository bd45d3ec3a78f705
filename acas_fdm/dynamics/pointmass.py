"""Point-mass dynamics with an envelope: the paper's own setting, and the fast path.

Each aircraft is a point with a ground track, a horizontal speed, a vertical speed and
a bank angle. Within a cycle, integrated in fixed sub-steps:
- bank moves towards its setpoint at most at the roll rate;
- turn rate ``g tan(bank) / V`` (coordinated turn, no wind);
- vertical speed moves towards its setpoint at most at the vertical-acceleration bound;
- speed moves towards its setpoint at most at the longitudinal-acceleration bound;
- no aircraft climbs above its type's ceiling: one that would ends the cycle at the
  ceiling, its climb stopped (the guidance's altitude capture normally levels it off
  below, so this is a backstop).
``tas_mps`` is taken as the horizontal speed (the difference at airliner climb rates
is below 0.3 %).

In wind (:meth:`PointMassDynamics.set_wind`) the point moves with the air mass: heading,
speed and turn rate are relative to the air, and each sub-step adds the wind to the
position, so the ground velocity is the air velocity plus the wind. The aircraft's inertia
is the ground's, as the 6-DOF's is: a wind that changes along the path (climbing or
descending through layers) leaves the ground velocity as it was and changes the air velocity
(speed and heading relative to the air) by the opposite, which the speed and bank loops then
fly back; within a cycle the wind of its start altitude is used. The state reports the wind
at each aircraft in ``extra`` (its air data).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from acas_fdm.dynamics.base import Envelope, FleetState, InitialState, Setpoints
from acas_fdm.units import G0
from acas_fdm.wind import WIND_EAST, WIND_NORTH, Wind

F64 = NDArray[np.float64]


class PointMassDynamics:
    def __init__(self, *, substep_s: float = 0.5) -> None:
        self.substep_s = substep_s
        self.pos = np.zeros((0, 3))
        self.heading = np.zeros(0)
        self.speed = np.zeros(0)
        self.vz = np.zeros(0)
        self.bank = np.zeros(0)
        self.ceiling = np.zeros(0)
        self.wind: Wind | None = None

    def set_wind(self, wind: Wind | None) -> None:
        """Fly in ``wind`` from now on (None: still air, no wind keys in the state)."""
        self.wind = wind

    def reset(self, initial: list[InitialState], envelopes: list[Envelope]) -> FleetState:
        self.pos = np.array([s.pos_m for s in initial], dtype=float).reshape(-1, 3)
        self.heading = np.array([s.heading_rad for s in initial], dtype=float)
        self.speed = np.array([s.tas_mps for s in initial], dtype=float)
        self.vz = np.array([s.vs_mps for s in initial], dtype=float)
        self.bank = np.zeros(len(initial))
        self.roll_rate = np.array([e.roll_rate_rad_s for e in envelopes], dtype=float)
        self.vert_acc = np.array([e.vert_accel_max_mps2 for e in envelopes], dtype=float)
        self.long_acc = np.array([e.long_accel_max_mps2 for e in envelopes], dtype=float)
        self.ceiling = np.array([e.ceiling_m for e in envelopes], dtype=float)
        return self.state()

    def step(self, setpoints: Setpoints, cycle_s: float) -> FleetState:
        n_sub = max(1, round(cycle_s / self.substep_s))
        dt = cycle_s / n_sub
        n = len(self.bank)
        # 1. Bank, speed and vertical speed of every sub-step, rows of one (3, N) array
        # (element-wise the same arithmetic as three arrays). They stop moving once at
        # their setpoints: after the first all-zero step the values are a fixed point of
        # the update (signed zeros included: x + 0 is never -0 there), the rest copies.
        lim = np.stack([self.roll_rate * dt, self.long_acc * dt, self.vert_acc * dt])
        neg_lim = -lim
        sp = np.stack([setpoints.bank_rad, setpoints.tas_mps, setpoints.vs_mps])
        traj = np.empty((n_sub + 1, 3, n))  # [k]: at the start of sub-step k
        traj[0] = (self.bank, self.speed, self.vz)
        step = np.empty((3, n))
        mx, mn = np.maximum, np.minimum
        for k in range(n_sub):
            np.subtract(sp, traj[k], out=step)
            mn(step, lim, out=step)
            mx(step, neg_lim, out=step)
            np.add(traj[k], step, out=traj[k + 1])
            if not step.any():
                traj[k + 2 :] = traj[k + 1]
                break
        bank, speed, vz = traj[1:, 0], traj[1:, 1], traj[1:, 2]  # (n_sub, N) each
        # 2. Turn rates, headings (a running sum wrapped into [0, 2 pi)) and positions
        # (running sums of the sub-step increments), all sub-steps at once.
        turn = np.tan(bank)
        turn *= G0
        turn /= mx(speed, 1.0)
        heading = self._headings(turn * dt)  # (n_sub + 1, N)
        half_dt = 0.5 * dt  # 0.5 * x * dt == x * (0.5 * dt) exactly (power of 2)
        mid = turn * half_dt
        mid += heading[:-1]
        inc = np.empty((n_sub + 1, 3, n))
        inc[0] = self.pos.T
        np.sin(mid, out=inc[1:, 0])
        np.cos(mid, out=inc[1:, 1])
        inc[1:, :2] *= speed[:, None, :]
        inc[1:, :2] *= dt
        np.add(traj[:-1, 2], vz, out=inc[1:, 2])
        inc[1:, 2] *= half_dt
        w_start = None if self.wind is None else self._drift(inc[1:], dt)
        self.pos = np.add.accumulate(inc, axis=0)[-1].T.copy()
        self.heading = heading[-1].copy()
        self.bank, self.speed, self.vz = traj[-1].copy()
        above = self.pos[:, 2] > self.ceiling
        if above.any():
            self.pos[:, 2] = np.where(above, self.ceiling, self.pos[:, 2])
            self.vz = np.where(above, np.minimum(self.vz, 0.0), self.vz)
        if w_start is not None and self.wind is not None and not self.wind.uniform:
            self._shear(w_start)
        return self.state()

    def _drift(self, inc: F64, dt: float) -> F64:
        """Add the air mass's motion at the cycle's start altitude to the sub-step
        increments ``inc`` (n_sub, 3, N); return that wind (N, 2)."""
        assert self.wind is not None
        w = self.wind.velocity_mps(self.pos[:, 2])  # (N, 2)
        inc[:, 0] += w[:, 0] * dt
        inc[:, 1] += w[:, 1] * dt
        return w

    def _shear(self, w_start: F64) -> None:
        """The wind changed from ``w_start`` over the cycle (a new altitude): the ground
        velocity is kept, the air velocity changes by the opposite."""
        assert self.wind is not None
        dw = self.wind.velocity_mps(self.pos[:, 2]) - w_start
        ve = self.speed * np.sin(self.heading) - dw[:, 0]
        vn = self.speed * np.cos(self.heading) - dw[:, 1]
        self.speed = np.sqrt(ve * ve + vn * vn)
        self.heading = np.mod(np.arctan2(ve, vn), 2.0 * np.pi)

    def _headings(self, turn_dt: F64) -> F64:
        """Headings at the start of every sub-step and at the end, ``h[k + 1] =
        mod(h[k] + turn_dt[k], 2 pi)``: one running sum when it stays inside [0, 2 pi)
        (where the wrap changes nothing), else sub-step by sub-step."""
        two_pi = 2.0 * np.pi
        h = np.empty((len(turn_dt) + 1, len(self.heading)))
        h[0] = self.heading
        h[1:] = turn_dt
        np.add.accumulate(h, axis=0, out=h)
        if not (np.signbit(h[1:]).any() or (h[1:] >= two_pi).any()):
            return h
        h[0] = self.heading
        for k, t in enumerate(turn_dt):
            np.mod(h[k] + t, two_pi, out=h[k + 1])
        return h

    def keep(self, rows: NDArray[np.intp]) -> FleetState:
        """Keep only the aircraft ``rows`` (the runs of a batch still flying)."""
        names = ("pos", "heading", "speed", "vz", "bank", "roll_rate", "vert_acc", "long_acc")
        for name in (*names, "ceiling"):
            setattr(self, name, getattr(self, name)[rows])
        return self.state()

    def state(self) -> FleetState:
        vel = np.stack(
            [self.speed * np.sin(self.heading), self.speed * np.cos(self.heading), self.vz], axis=-1
        )
        extra = {"load_factor": 1.0 / np.cos(self.bank)}
        if self.wind is not None:
            w = self.wind.velocity_mps(self.pos[:, 2])
            vel[:, :2] += w
            extra[WIND_EAST] = w[:, 0].copy()
            extra[WIND_NORTH] = w[:, 1].copy()
        return FleetState(
            pos_m=self.pos.copy(), vel_mps=vel, bank_rad=self.bank.copy(), extra=extra
        )

    def close(self) -> None:
        return None
