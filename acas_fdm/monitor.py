"""Separation monitor: losses of separation (ATC sense), protection-volume entries (the
paper's "conflict", tau and s included) and NMAC (ACAS sense), per pair, as events.

LoS and NMAC are checked continuously between two cycles under straight-line motion
of the relative position (a 10 s cycle moves a head-on pair by 4 km); the protection
volume is checked at the cycle samples.

Per aircraft, the stability of its manoeuvres (:class:`ManoeuvreMonitor`): reversals of
its bank and of its vertical speed, counted with hysteresis at the cycle samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from acas_fdm.logic.field import PairParameters
from acas_fdm.logic.params import LogicParams
from acas_fdm.units import DEG, FPM, FT

F64 = NDArray[np.float64]
B = NDArray[np.bool_]

NMAC_H_M = 500.0 * FT
NMAC_V_M = 100.0 * FT
KINDS = ("los", "protection", "nmac")
# Reversal thresholds: a bank reversal is a turn from beyond +5 deg of bank to beyond
# -5 deg or back; a vertical-speed reversal from beyond +500 ft/min to beyond -500 ft/min
# or back.
BANK_REVERSAL_RAD = 5.0 * DEG
VS_REVERSAL_MPS = 500.0 * FPM


def min_horizontal_while_vertical(r0: F64, r1: F64, v_limit_m: float | F64) -> tuple[F64, F64]:
    """For relative positions moving linearly from ``r0`` to ``r1`` (..., M, 3): the minimum
    horizontal distance over the part of the segment where |dz| < v_limit (inf where it
    never is), and the fraction of the segment where it occurs. ``v_limit_m`` is a
    scalar or one limit per row (M,)."""
    dz0 = r0[..., 2]
    ddz = r1[..., 2] - dz0
    with np.errstate(divide="ignore", invalid="ignore"):
        ta = (-v_limit_m - dz0) / ddz
        tb = (v_limit_m - dz0) / ddz
    moving = ddz != 0.0
    within0 = np.abs(dz0) < v_limit_m
    lo = np.where(moving, np.minimum(ta, tb), np.where(within0, 0.0, np.inf))
    hi = np.where(moving, np.maximum(ta, tb), np.where(within0, 1.0, -np.inf))
    # clip to [0, 1] (np.clip is slow on small arrays; same values, NaN included)
    lo = np.minimum(np.maximum(lo, 0.0), 1.0)
    hi = np.minimum(np.maximum(hi, 0.0), 1.0)
    ok = (lo < hi) | ((lo == hi) & (np.abs(dz0 + lo * ddz) < v_limit_m))
    h0x, h0y = r0[..., 0], r0[..., 1]
    dhx, dhy = r1[..., 0] - h0x, r1[..., 1] - h0y
    dh = np.stack([dhx, dhy], axis=-1)
    a = np.einsum("...j,...j->...", dh, dh)
    b = np.einsum("...j,...j->...", r0[..., :2], dh)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_star = np.where(a > 0.0, -b / a, 0.0)
    t = np.minimum(np.maximum(t_star, lo), hi)
    t = np.where(np.isfinite(t), t, 0.0)
    hx = h0x + t * dhx
    hy = h0y + t * dhy
    hmin = np.sqrt(hx * hx + hy * hy)
    return np.where(ok, hmin, np.inf), t


@dataclass(slots=True, kw_only=True)
class Event:
    kind: str
    i: int
    j: int
    start_s: float
    end_s: float
    min_h_m: float
    min_v_m: float
    closed: bool


class _KindState:
    """Open events of one kind, as (runs, pairs i < j) arrays."""

    def __init__(self, runs: int, m: int) -> None:
        self.open = np.zeros((runs, m), dtype=bool)
        self.start_s = np.zeros((runs, m))
        self.min_h_m = np.full((runs, m), np.inf)
        self.min_v_m = np.full((runs, m), np.inf)
        self.count = np.zeros(runs, dtype=np.int64)

    def select(self, keep: NDArray[np.intp]) -> None:
        self.open = self.open[keep]
        self.start_s = self.start_s[keep]
        self.min_h_m = self.min_h_m[keep]
        self.min_v_m = self.min_v_m[keep]
        self.count = self.count[keep]


class SeparationMonitor:
    """Vectorised over a batch of independent runs (``runs``, all with ``n`` aircraft) and
    their pairs i < j; arrays are (runs, pairs). Python only touches pairs whose state
    changes. Run ``b`` of the batch is row ``b``; :meth:`select` drops finished runs."""

    def __init__(self, params: LogicParams, n: int, runs: int = 1) -> None:
        self.params = params
        self.n = n
        self.iu, self.ju = np.triu_indices(n, k=1)
        m = len(self.iu)
        self.kinds = {k: _KindState(runs, m) for k in KINDS}
        self.events: list[list[Event]] = [[] for _ in range(runs)]
        # Per pair: min horizontal while vertically closer than v0, min vertical while
        # horizontally closer than h0, min slant distance; and when.
        self.min_h_m = np.full((runs, m), np.inf)
        self.min_h_time_s = np.full((runs, m), np.nan)
        self.min_v_m = np.full((runs, m), np.inf)
        self.min_v_time_s = np.full((runs, m), np.nan)
        self.min_dist_m = np.full((runs, m), np.inf)
        self.min_dist_time_s = np.full((runs, m), np.nan)
        self._prev_r: F64 | None = None  # the relative positions r1 of the last update
        # Min horizontal while vertically closer than 2 v0 (continuous): the pair never
        # came near (nuisance: kept 2 h0 horizontally or 2 v0 vertically) when >= 2 h0.
        self.min_h_2v0_m = np.full((runs, m), np.inf)
        # Every pair three times, for the LoS, NMAC and 2 v0 vertical limits.
        self._iu2 = np.concatenate([self.iu, self.iu, self.iu])
        self._ju2 = np.concatenate([self.ju, self.ju, self.ju])
        self._limits = np.concatenate(
            [np.full(m, params.v0_m), np.full(m, NMAC_V_M), np.full(m, 2.0 * params.v0_m)]
        )
        self._prev_t = 0.0

    def counts(self, run: int = 0) -> dict[str, int]:
        """Number of events of each kind so far in a run (open ones included)."""
        return {k: int(st.count[run]) for k, st in self.kinds.items()}

    def pairs_in_state(self, kind: str, run: int = 0) -> int:
        """Distinct pairs of a run that were ever in this state."""
        closed = {(e.i, e.j) for e in self.events[run] if e.kind == kind}
        st = self.kinds[kind]
        still = {(int(self.iu[k]), int(self.ju[k])) for k in np.flatnonzero(st.open[run])}
        return len(closed | still)

    def select(self, keep: NDArray[np.intp]) -> None:
        """Keep only the runs ``keep`` (row indices, in their new order)."""
        for st in self.kinds.values():
            st.select(keep)
        self.events = [self.events[b] for b in keep]
        for name in (
            "min_h_m",
            "min_h_time_s",
            "min_v_m",
            "min_v_time_s",
            "min_dist_m",
            "min_dist_time_s",
            "min_h_2v0_m",
        ):
            setattr(self, name, getattr(self, name)[keep])
        if self._prev_r is not None:
            self._prev_r = self._prev_r[keep]

    def update(self, time_s: float, pos_m: F64, pp: PairParameters) -> list[list[Event]]:
        """Feed one cycle's state (``pos_m`` (runs, N, 3), ``pp`` of (runs, N, N) pair
        arrays); returns, per run, the events that closed at this cycle."""
        iu, ju = self.iu, self.ju
        p = self.params
        m = len(iu)
        # LoS (v0), NMAC (100 ft) and 2 v0 in one pass: every pair three times (rows k,
        # m + k, 2 m + k), one vertical limit per row.
        r1_both = pos_m[:, self._ju2] - pos_m[:, self._iu2]
        r0_both = r1_both if self._prev_r is None else self._prev_r
        t_prev = self._prev_t if self._prev_r is not None else time_s
        both_h, both_t = min_horizontal_while_vertical(r0_both, r1_both, self._limits)
        los_h, nmac_h = both_h[:, :m], both_h[:, m : 2 * m]
        self.min_h_2v0_m = np.minimum(self.min_h_2v0_m, both_h[:, 2 * m :])
        t_los = both_t[:, :m]
        r1 = r1_both[:, :m]
        x1, y1, z1 = r1[..., 0], r1[..., 1], r1[..., 2]
        hh1 = x1 * x1 + y1 * y1
        h1 = np.sqrt(hh1)
        v1 = np.abs(z1)
        dist = np.sqrt(hh1 + z1 * z1)
        z0_both = r0_both[..., 2]
        v_both = np.abs(z0_both + both_t * (r1_both[..., 2] - z0_both))
        v_los, v_nmac = v_both[:, :m], v_both[:, m : 2 * m]

        better = los_h < self.min_h_m
        self.min_h_m = np.where(better, los_h, self.min_h_m)
        self.min_h_time_s = np.where(better, t_prev + t_los * (time_s - t_prev), self.min_h_time_s)
        better = (h1 < p.h0_m) & (v1 < self.min_v_m)
        self.min_v_m = np.where(better, v1, self.min_v_m)
        self.min_v_time_s = np.where(better, time_s, self.min_v_time_s)
        better = dist < self.min_dist_m
        self.min_dist_m = np.where(better, dist, self.min_dist_m)
        self.min_dist_time_s = np.where(better, time_s, self.min_dist_time_s)

        # Inside a protection volume (p < p0 for tau, s or d), at the pairs i < j only.
        prot = (
            (pp.tau[:, iu, ju] < p.tau0_s) | (pp.s[:, iu, ju] < p.s0_s) | (pp.d[:, iu, ju] < p.h0_m)
        )
        flags = {
            "los": (los_h < p.h0_m, los_h, v_los),
            "nmac": (nmac_h < NMAC_H_M, nmac_h, v_nmac),
            "protection": (prot, h1, v1),
        }
        closed: list[list[Event]] = [[] for _ in self.events]
        for kind in KINDS:
            now, mh, mv = flags[kind]
            st = self.kinds[kind]
            if not now.any() and not st.open.any():
                continue  # nothing open, nothing starts: no state changes
            starting = now & ~st.open
            st.count += starting.sum(axis=-1)
            st.start_s = np.where(starting, time_s, st.start_s)
            st.min_h_m = np.where(
                starting, mh, np.where(now, np.minimum(st.min_h_m, mh), st.min_h_m)
            )
            st.min_v_m = np.where(
                starting, mv, np.where(now, np.minimum(st.min_v_m, mv), st.min_v_m)
            )
            ending = st.open & ~now
            for b, k in zip(*np.nonzero(ending), strict=True):
                e = self._event(kind, int(b), int(k), time_s, closed=True)
                self.events[b].append(e)
                closed[b].append(e)
            st.open = now.copy()
        self._prev_r = r1_both
        self._prev_t = time_s
        return closed

    def _event(self, kind: str, run: int, k: int, end_s: float, *, closed: bool) -> Event:
        st = self.kinds[kind]
        return Event(
            kind=kind,
            i=int(self.iu[k]),
            j=int(self.ju[k]),
            start_s=float(st.start_s[run, k]),
            end_s=end_s,
            min_h_m=float(st.min_h_m[run, k]),
            min_v_m=float(st.min_v_m[run, k]),
            closed=closed,
        )

    def close_all(self, time_s: float, run: int = 0) -> list[Event]:
        """Events of a run still open at its end (end = last time, closed=False)."""
        out = []
        for kind in KINDS:
            st = self.kinds[kind]
            for k in np.flatnonzero(st.open[run]):
                e = self._event(kind, run, int(k), time_s, closed=False)
                self.events[run].append(e)
                out.append(e)
            st.open[run] = False
        return out


class ReversalCounter:
    """Sign reversals of one signal per row, with hysteresis: a reversal counts when the
    signal goes from beyond ``+threshold`` to beyond ``-threshold`` or back; what stays
    within the band (noise around zero, the start of a manoeuvre, a return to level)
    changes nothing."""

    def __init__(self, rows: int, threshold: float) -> None:
        self.threshold = threshold
        self.side = np.zeros(rows, dtype=np.int8)  # last side beyond the band, 0 if none yet
        self.count = np.zeros(rows, dtype=np.int64)

    def update(self, value: F64) -> None:
        side = np.where(value > self.threshold, 1, np.where(value < -self.threshold, -1, 0))
        side = side.astype(np.int8)
        self.count += (side != 0) & (self.side != 0) & (side != self.side)
        self.side = np.where(side != 0, side, self.side)

    def keep(self, rows: NDArray[np.intp]) -> None:
        self.side = self.side[rows]
        self.count = self.count[rows]


def count_reversals(samples: F64, threshold: float) -> NDArray[np.int64]:
    """Reversals (as :class:`ReversalCounter` counts them) of each column of ``samples``
    (T, rows), or of a single series (T,)."""
    x = np.asarray(samples, dtype=float)
    series = x.reshape(len(x), -1)
    counter = ReversalCounter(series.shape[1], threshold)
    for row in series:
        counter.update(row)
    return counter.count.reshape(x.shape[1:])


class ManoeuvreMonitor:
    """Per aircraft (rows of a batch): reversals of the bank (``bank_rad``, right wing down
    positive: the turn's sense, in both dynamics models) beyond :data:`BANK_REVERSAL_RAD`
    and of the vertical speed beyond :data:`VS_REVERSAL_MPS`, over the whole run (the
    plan's own turns and climb-descents count too: compare with the unequipped run)."""

    def __init__(self, rows: int) -> None:
        self.bank = ReversalCounter(rows, BANK_REVERSAL_RAD)
        self.vs = ReversalCounter(rows, VS_REVERSAL_MPS)

    def update(self, bank_rad: F64, vs_mps: F64) -> None:
        self.bank.update(bank_rad)
        self.vs.update(vs_mps)

    def keep(self, rows: NDArray[np.intp]) -> None:
        """Keep only the aircraft ``rows`` (the runs of a batch still flying)."""
        self.bank.keep(rows)
        self.vs.keep(rows)
