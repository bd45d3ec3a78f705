"""Flight plans: which waypoint each aircraft flies to, and when it has flown its route.

A waypoint is captured when the aircraft is within ``capture_m`` of it or has passed
abeam (along-track distance to go on its leg <= 0); an intermediate waypoint is then
sequenced (the next leg starts at it). The final waypoint counts as the destination
*reached* when captured within ``capture_m`` horizontally or passed abeam within
``destination_tolerance_m``. Passed abeam farther out (pushed aside by an avoidance), it
is not given up: as an FMS would, the aircraft gets a *direct-to* leg from its present
position to it and flies there, and the reach time and the flown path are measured to
the point where it captures it (so the path deviation is over the route actually flown).

The orbit guard: a waypoint inside the aircraft's turn radius can be circled for ever,
passed abeam on every direct-to leg. On a direct-to leg, passing abeam within
``direct_to_tolerance_m`` (default 2 x ``capture_m``, 4 NM) counts as reached, and at most
``max_direct_to`` (3) direct-to legs are flown: the aircraft that passes abeam beyond the
tolerance on the last one has missed its destination (not reached; its path is measured
to the end of the run). Each direct-to leg starts where the previous one was passed, so
the guard bounds the detour to a few turns, whatever the run's length.

Once the route is flown (reached or missed) the aircraft holds the planned final course
(from the final leg's start through the final waypoint, not the course of a direct-to
leg) and the final waypoint's altitude.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from acas_fdm.logic.attractive import desired_vertical_speed
from acas_fdm.logic.params import LogicParams
from acas_fdm.logic.resolve import Plan
from acas_fdm.scenario import AircraftSpec

F64 = NDArray[np.float64]


class Routes:
    def __init__(
        self,
        specs: tuple[AircraftSpec, ...],
        params: LogicParams,
        *,
        capture_m: float = 2.0 * 1852.0,
        destination_tolerance_m: float = 2.0 * 1852.0,
        direct_to_tolerance_m: float | None = None,
        max_direct_to: int = 3,
    ) -> None:
        self.params = params
        self.capture_m = capture_m
        self.tol_m = destination_tolerance_m
        self.direct_tol_m = (
            2.0 * capture_m if direct_to_tolerance_m is None else direct_to_tolerance_m
        )
        self.max_direct_to = max_direct_to
        n = len(specs)
        m = max(len(s.route) for s in specs) if specs else 0
        self.wps = np.zeros((n, m, 3))
        self.count = np.array([len(s.route) for s in specs], dtype=np.int64)
        for i, s in enumerate(specs):
            for k, w in enumerate(s.route):
                self.wps[i, k] = (w.east_m, w.north_m, w.alt_m)
        self.start = np.array([s.pos_m for s in specs], dtype=float).reshape(n, 3)
        self.speed = np.array([s.speed_mps for s in specs], dtype=float)
        self.planned_vs = np.array([s.planned_vs_mps for s in specs], dtype=float)
        self.idx = np.zeros(n, dtype=np.int64)
        self._plan: Plan | None = None
        self.rows = np.arange(n)
        self.last = self.count - 1  # index of the final waypoint
        self.leg_start = self.start[:, :2].copy()
        self.done = np.zeros(n, dtype=bool)  # route flown (reached or missed)
        self.reached = np.zeros(n, dtype=bool)
        self.reached_time_s = np.full(n, np.nan)
        self.direct_to = np.zeros(n, dtype=np.int64)  # direct-to legs to the final waypoint
        self.hold_alt = np.zeros(n)
        self.alt_plan = self.start[:, 2].copy()  # shadow of the planned altitude profile
        legs = np.concatenate([self.start[:, None, :2], self.wps[:, :, :2]], axis=1)
        seg = np.linalg.norm(np.diff(legs, axis=1), axis=-1)
        mask = np.arange(m)[None, :] < self.count[:, None]
        self.planned_length_m = (seg * mask).sum(axis=1)
        # Where the planned final leg starts (the previous waypoint, or the start).
        self.final_leg_start = legs[np.arange(n), np.maximum(self.count - 1, 0)].copy()
        # The planned path over the ground, for the cross-track deviation: segment k from
        # legs[:, k] to legs[:, k + 1] (k < count), the final one continued as a ray (the
        # aircraft flies on along its final course).
        self.seg_a = legs[:, :-1].copy()
        self.seg_d = np.diff(legs, axis=1)
        self.seg_ok = mask
        self.seg_ray = np.arange(m)[None, :] == (self.count - 1)[:, None]

    def keep(self, rows: NDArray[np.intp]) -> None:
        """Keep only the aircraft ``rows`` (the runs of a batch still flying)."""
        for name in (
            "wps",
            "count",
            "start",
            "speed",
            "planned_vs",
            "idx",
            "last",
            "leg_start",
            "done",
            "reached",
            "reached_time_s",
            "direct_to",
            "hold_alt",
            "alt_plan",
            "planned_length_m",
            "final_leg_start",
            "seg_a",
            "seg_d",
            "seg_ok",
            "seg_ray",
        ):
            setattr(self, name, getattr(self, name)[rows])
        self.rows = np.arange(len(self.idx))
        self._plan = None

    def cross_track_m(self, pos_m: F64) -> F64:
        """Horizontal distance of each aircraft from its planned path (start, waypoints,
        then on along the final course): how far the avoidance moved it laterally."""
        rel = pos_m[:, None, :2] - self.seg_a
        dd = np.einsum("nkj,nkj->nk", self.seg_d, self.seg_d)
        f = np.einsum("nkj,nkj->nk", rel, self.seg_d) / np.where(dd > 0.0, dd, 1.0)
        f = np.maximum(f, 0.0)
        f = np.where(self.seg_ray, f, np.minimum(f, 1.0))
        off = rel - f[..., None] * self.seg_d
        dist = np.sqrt(np.einsum("nkj,nkj->nk", off, off))
        return np.min(np.where(self.seg_ok, dist, np.inf), axis=1, initial=np.inf)

    def target(self) -> F64:
        k = np.minimum(self.idx, self.last)
        return self.wps[self.rows, k]

    def update(self, time_s: float, pos_m: F64) -> F64:
        """Advance waypoints captured by the current positions (possibly several); give a
        direct-to leg to an aircraft that passed its final waypoint abeam out of tolerance.
        Returns, per aircraft, the distance still to go to the final waypoint when it was
        reached at this call (0 otherwise): the rest of the flown path."""
        rest = np.zeros(len(self.idx))
        for _ in range(int(self.count.max(initial=0))):
            active = ~self.done
            if not active.any():
                return rest
            tgt = self.target()[:, :2]
            to_go = tgt - pos_m[:, :2]
            dist = np.sqrt(to_go[:, 0] * to_go[:, 0] + to_go[:, 1] * to_go[:, 1])
            leg = tgt - self.leg_start
            leg_len = np.sqrt(leg[:, 0] * leg[:, 0] + leg[:, 1] * leg[:, 1])
            along = np.einsum("ij,ij->i", to_go, leg) / np.where(leg_len > 0, leg_len, 1.0)
            passed = (along <= 0.0) & (leg_len > 0)
            near = dist <= self.capture_m
            captured = active & (near | passed)
            if not captured.any():
                return rest
            self._plan = None  # the plan changes only here
            final = captured & (self.idx == self.last)
            tol = np.where(self.direct_to > 0, self.direct_tol_m, self.tol_m)
            ok = final & (near | (dist <= tol))
            retry = final & ~ok & (self.direct_to < self.max_direct_to)
            ended = final & ~retry  # reached, or missed for good
            rest = np.where(ok, dist, rest)
            self.reached |= ok
            self.reached_time_s = np.where(ok, time_s, self.reached_time_s)
            self.hold_alt = np.where(ended, self.target()[:, 2], self.hold_alt)
            self.done |= ended
            self.direct_to = np.where(retry, self.direct_to + 1, self.direct_to)
            moving = captured & ~final
            start = np.where(moving[:, None], tgt, self.leg_start)
            start = np.where(retry[:, None], pos_m[:, :2], start)  # direct-to from here
            self.leg_start = np.where(ended[:, None], self.final_leg_start, start)
            self.idx = np.where(moving, self.idx + 1, self.idx)
        return rest

    def plan(self) -> Plan:
        """Next waypoint; once the route is flown, a point far along the planned final
        course (the aircraft flies on along its plan, not along its current track).
        Kept (read-only arrays) until :meth:`update` captures a waypoint."""
        if self._plan is None:
            self._plan = self._new_plan()
        return self._plan

    def _new_plan(self) -> Plan:
        tgt = self.target().copy()
        leg = tgt[:, :2] - self.leg_start
        norm = np.sqrt(leg[:, 0] * leg[:, 0] + leg[:, 1] * leg[:, 1])[:, None]
        ahead = tgt[:, :2] + leg / np.where(norm > 0, norm, 1.0) * 1.0e6
        tgt[:, :2] = np.where(self.done[:, None] & (norm > 0), ahead, tgt[:, :2])
        tgt[:, 2] = np.where(self.done, self.hold_alt, tgt[:, 2])
        has_target = ~self.done | (norm[:, 0] > 0)
        leg_start = self.leg_start.copy()
        for a in (tgt, has_target, leg_start):
            a.flags.writeable = False
        return Plan(
            target_m=tgt,
            has_target=has_target,
            speed_mps=self.speed,
            planned_vs_mps=self.planned_vs,
            leg_start_m=leg_start,
        )

    def intent_altitude(self, pos_m: F64) -> F64:
        """Per aircraft, the target altitude it would broadcast (an ADS-B target-state
        report's selected altitude): where its present climb or descent along the route
        ends. From the next waypoint's altitude on, the run of waypoints that keep going
        the same way (up or down from the aircraft's altitude ``pos_m[:, 2]``); the held
        altitude once the route is flown."""
        k = np.minimum(self.idx, self.last)
        alt = self.wps[self.rows, k, 2].copy()
        sense = np.sign(alt - pos_m[:, 2])
        going = (sense != 0.0) & ~self.done
        for _ in range(int(self.count.max(initial=0))):
            nxt = np.minimum(k + 1, self.last)
            alt_next = self.wps[self.rows, nxt, 2]
            go_on = going & (nxt > k) & ((alt_next - alt) * sense > 0.0)
            if not go_on.any():
                break
            alt = np.where(go_on, alt_next, alt)
            k = np.where(go_on, nxt, k)
            going = go_on
        return np.where(self.done, self.hold_alt, alt)

    def advance_plan_altitude(self, cycle_s: float) -> None:
        """Fly the planned altitude profile alone (no avoidance) for one cycle."""
        tgt = self.plan().target_m[:, 2]
        vz = desired_vertical_speed(tgt - self.alt_plan, self.planned_vs, self.params)
        self.alt_plan = self.alt_plan + vz * cycle_s
