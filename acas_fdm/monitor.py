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
from acas_fdm.logic.params import SEPARATION_TOLERANCE_M, LogicParams
from acas_fdm.units import DEG, FPM, FT

F64 = NDArray[np.float64]
B = NDArray[np.bool_]
I64 = NDArray[np.int64]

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

    def insert(self, at: NDArray[np.intp]) -> None:
        """New pairs (columns) before the columns ``at``."""
        self.open = np.insert(self.open, at, False, axis=1)
        self.start_s = np.insert(self.start_s, at, 0.0, axis=1)
        self.min_h_m = np.insert(self.min_h_m, at, np.inf, axis=1)
        self.min_v_m = np.insert(self.min_v_m, at, np.inf, axis=1)


_PAIR_FIELDS = (
    ("min_h_m", np.inf),
    ("min_h_time_s", np.nan),
    ("min_v_m", np.inf),
    ("min_v_time_s", np.nan),
    ("min_dist_m", np.inf),
    ("min_dist_time_s", np.nan),
    ("min_h_2v0_m", np.inf),
)


class SeparationMonitor:
    """Vectorised over a batch of independent runs (``runs``, all with ``n`` aircraft) and
    their pairs i < j; arrays are (runs, pairs). Python only touches pairs whose state
    changes. Run ``b`` of the batch is row ``b``; :meth:`select` drops finished runs.

    Dense (default): every pair, from the start. ``sparse``: only the pairs that have
    come within the pair layout's slots (the logic's range) in some run of the batch,
    added as they do (columns kept in (i, j) order, the dense order), and updated only
    while they are in it: a pair's minima are those of the cycles it spent within range,
    an event still open when it leaves is closed then. Memory grows with the pairs that
    ever met, not N^2. Losses of separation and NMAC cannot be missed as long as the
    range exceeds h0 plus what the pair closes in a cycle (checked by the caller)."""

    def __init__(self, params: LogicParams, n: int, runs: int = 1, sparse: bool = False) -> None:
        self.params = params
        self.n = n
        self.sparse = sparse
        if sparse:
            self.iu, self.ju = np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        else:
            self.iu, self.ju = np.triu_indices(n, k=1)
        m = len(self.iu)
        self.kinds = {k: _KindState(runs, m) for k in KINDS}
        self.events: list[list[Event]] = [[] for _ in range(runs)]
        # Per pair: min horizontal while vertically closer than v0, min vertical while
        # horizontally closer than h0, min slant distance; and when. Min horizontal while
        # vertically closer than 2 v0 (continuous): the pair never came near (nuisance:
        # kept 2 h0 horizontally or 2 v0 vertically) when >= 2 h0.
        for name, init in _PAIR_FIELDS:
            setattr(self, name, np.full((runs, m), init))
        self.min_h_m: F64
        self.min_h_time_s: F64
        self.min_v_m: F64
        self.min_v_time_s: F64
        self.min_dist_m: F64
        self.min_dist_time_s: F64
        self.min_h_2v0_m: F64
        self._prev_pos: F64 | None = None  # the positions of the last update
        self._set_rows(self.iu, self.ju)
        self._prev_t = 0.0

    def _set_rows(self, iu: NDArray[np.int64], ju: NDArray[np.int64]) -> None:
        """Every pair three times, for the LoS, NMAC and 2 v0 vertical limits."""
        m = len(iu)
        self._iu2 = np.concatenate([iu, iu, iu])
        self._ju2 = np.concatenate([ju, ju, ju])
        p = self.params
        # A vertical distance within SEPARATION_TOLERANCE_M of a limit counts as at the
        # limit, which is not a loss (logic/params.py): without it two aircraft level at
        # adjacent flight levels lost separation on some pairs of levels (FL290 / FL300).
        self._limits = (
            np.concatenate([np.full(m, p.v0_m), np.full(m, NMAC_V_M), np.full(m, 2.0 * p.v0_m)])
            - SEPARATION_TOLERANCE_M
        )

    def counts(self, run: int = 0) -> dict[str, int]:
        """Number of events of each kind so far in a run (open ones included)."""
        return {k: int(st.count[run]) for k, st in self.kinds.items()}

    def pairs_in_state(
        self, kind: str, run: int = 0, among: NDArray[np.bool_] | None = None
    ) -> int:
        """Distinct pairs of a run that were ever in this state; with ``among`` (a flag per
        aircraft of the run), only the pairs with at least one flagged aircraft."""
        closed = {(e.i, e.j) for e in self.events[run] if e.kind == kind}
        st = self.kinds[kind]
        still = {(int(self.iu[k]), int(self.ju[k])) for k in np.flatnonzero(st.open[run])}
        pairs = closed | still
        if among is None:
            return len(pairs)
        return sum(1 for i, j in pairs if among[i] or among[j])

    def select(self, keep: NDArray[np.intp]) -> None:
        """Keep only the runs ``keep`` (row indices, in their new order)."""
        for st in self.kinds.values():
            st.select(keep)
        self.events = [self.events[b] for b in keep]
        for name, _ in _PAIR_FIELDS:
            setattr(self, name, getattr(self, name)[keep])
        if self._prev_pos is not None:
            self._prev_pos = self._prev_pos[keep]

    def _upper_slots(self, pp: PairParameters) -> tuple[I64, B]:
        """The intruder ``j`` (within its run) of every slot of a sparse layout, (runs, N,
        K), and which slots hold a pair i < j."""
        lay = pp.layout
        assert lay.index is not None and lay.valid is not None
        runs = lay.index.shape[0]
        j = lay.index - (np.arange(runs, dtype=np.int64) * self.n)[:, None, None]
        return j, lay.valid & (j > np.arange(self.n, dtype=np.int64)[None, :, None])

    def _current(self, pp: PairParameters) -> NDArray[np.int64]:
        """Sparse: the codes ``i * n + j`` (i < j) of the pairs in the layout's slots in
        any run, sorted, added to the known pairs if new."""
        n = self.n
        j, upper = self._upper_slots(pp)
        i = np.broadcast_to(np.arange(n, dtype=np.int64)[None, :, None], j.shape)
        codes = np.unique(i[upper] * n + j[upper])
        known = self.iu * n + self.ju
        new = codes[~np.isin(codes, known, assume_unique=True)]
        if len(new):
            at = np.searchsorted(known, new)
            self.iu = np.insert(self.iu, at, new // n)
            self.ju = np.insert(self.ju, at, new % n)
            for st in self.kinds.values():
                st.insert(at)
            for name, init in _PAIR_FIELDS:
                setattr(self, name, np.insert(getattr(self, name), at, init, axis=1))
        return codes

    def _protection_sparse(self, pp: PairParameters, codes: NDArray[np.int64]) -> B:
        """(runs, pairs of ``codes``) inside a protection volume, from a sparse layout's
        slots (pairs out of them are beyond range: in none)."""
        p = self.params
        j, upper = self._upper_slots(pp)
        inside = (pp.tau < p.tau0_s) | (pp.s < p.s0_s) | (pp.d < p.h0_m)
        b, ii, k = np.nonzero(upper & inside)
        out = np.zeros((j.shape[0], len(codes)), dtype=bool)
        out[b, np.searchsorted(codes, ii * self.n + j[b, ii, k])] = True
        return out

    def update(self, time_s: float, pos_m: F64, pp: PairParameters) -> list[list[Event]]:
        """Feed one cycle's state (``pos_m`` (runs, N, 3), ``pp`` of (runs, N, K) pair
        arrays); returns, per run, the events that closed at this cycle."""
        p = self.params
        cols: NDArray[np.intp] | None = None
        if self.sparse:
            codes = self._current(pp)
            cols = np.searchsorted(self.iu * self.n + self.ju, codes)
            iu, ju = self.iu[cols], self.ju[cols]
            self._set_rows(iu, ju)
        else:
            iu, ju = self.iu, self.ju
        m = len(iu)
        # LoS (v0), NMAC (100 ft) and 2 v0 in one pass: every pair three times (rows k,
        # m + k, 2 m + k), one vertical limit per row.
        r1_both = pos_m[:, self._ju2] - pos_m[:, self._iu2]
        if self._prev_pos is None:
            r0_both = r1_both
        else:
            r0_both = self._prev_pos[:, self._ju2] - self._prev_pos[:, self._iu2]
        t_prev = self._prev_t if self._prev_pos is not None else time_s
        both_h, both_t = min_horizontal_while_vertical(r0_both, r1_both, self._limits)
        los_h, nmac_h = both_h[:, :m], both_h[:, m : 2 * m]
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

        def field(name: str) -> F64:
            a: F64 = getattr(self, name)
            return a if cols is None else a[:, cols]

        def store(name: str, value: F64) -> None:
            if cols is None:
                setattr(self, name, value)
            else:
                getattr(self, name)[:, cols] = value

        store("min_h_2v0_m", np.minimum(field("min_h_2v0_m"), both_h[:, 2 * m :]))
        min_h = field("min_h_m")
        better = los_h < min_h
        store("min_h_m", np.where(better, los_h, min_h))
        store(
            "min_h_time_s",
            np.where(better, t_prev + t_los * (time_s - t_prev), field("min_h_time_s")),
        )
        min_v = field("min_v_m")
        better = (h1 < p.h0_m) & (v1 < min_v)
        store("min_v_m", np.where(better, v1, min_v))
        store("min_v_time_s", np.where(better, time_s, field("min_v_time_s")))
        min_d = field("min_dist_m")
        better = dist < min_d
        store("min_dist_m", np.where(better, dist, min_d))
        store("min_dist_time_s", np.where(better, time_s, field("min_dist_time_s")))

        # Inside a protection volume (p < p0 for tau, s or d), at the pairs i < j only.
        if pp.layout.dense:
            prot = (
                (pp.tau[:, iu, ju] < p.tau0_s)
                | (pp.s[:, iu, ju] < p.s0_s)
                | (pp.d[:, iu, ju] < p.h0_m)
            )
        else:
            prot = self._protection_sparse(pp, codes if cols is not None else iu * self.n + ju)
        flags = {
            "los": (los_h < p.h0_m, los_h, v_los),
            "nmac": (nmac_h < NMAC_H_M, nmac_h, v_nmac),
            "protection": (prot, h1, v1),
        }
        closed: list[list[Event]] = [[] for _ in self.events]
        for kind in KINDS:
            now, mh, mv = flags[kind]
            st = self.kinds[kind]
            if cols is not None:
                # Every known pair: those out of the slots are not in any state now.
                full = np.zeros(st.open.shape, dtype=bool)
                full[:, cols] = now
                now = full
                mh_full = np.full(st.open.shape, np.inf)
                mh_full[:, cols] = mh
                mv_full = np.full(st.open.shape, np.inf)
                mv_full[:, cols] = mv
                mh, mv = mh_full, mv_full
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
        self._prev_pos = pos_m.copy()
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
