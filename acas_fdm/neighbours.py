"""The spatial index behind the sparse pair layout: every pair of aircraft within range.

The logic and the separation monitor only ever act on pairs within the detection range R
(beyond it a pair's force is 0, logic/resolve.py). Rebuilding the neighbour lists every
logic cycle from the positions of that cycle, with a k-d tree (``scipy.spatial.cKDTree``,
``query_pairs``: all pairs within a radius, in O(N log N + pairs)), and a radius a little
larger than R (``MARGIN_M`` plus a relative 1e-9, for the rounding of the tree's own
distance against the logic's), cannot miss a pair the logic sees: the logic then applies
its own exact range test to the pairs the tree returns. Nothing is carried from one cycle
to the next, so there is no staleness to bound.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from acas_fdm.logic.pairs import Layout, from_pairs

F64 = NDArray[np.float64]
I64 = NDArray[np.int64]

MARGIN_M = 1.0


def pairs_within(pos_m: F64, radius_m: float | F64) -> tuple[I64, I64]:
    """Flat indices (``run * N + i``, first < second) of the unordered pairs of each run
    of ``pos_m`` (..., N, 3) closer than ``radius_m`` (a scalar or one per run) plus the
    margin, in no particular order (``from_pairs`` sorts them)."""
    n = pos_m.shape[-2]
    flat = np.ascontiguousarray(pos_m).reshape(-1, n, 3)
    runs = flat.shape[0]
    if isinstance(radius_m, float | int):
        radii: list[float] | F64 = [float(radius_m)] * runs
    else:
        radii = np.broadcast_to(np.asarray(radius_m, dtype=float), pos_m.shape[:-2]).reshape(runs)
    firsts: list[I64] = []
    seconds: list[I64] = []
    for b in range(runs):
        tree = cKDTree(flat[b])
        found = tree.query_pairs(float(radii[b]) * (1.0 + 1e-9) + MARGIN_M, output_type="ndarray")
        firsts.append(found[:, 0].astype(np.int64) + b * n)
        seconds.append(found[:, 1].astype(np.int64) + b * n)
    if runs == 1:
        return firsts[0], seconds[0]
    first = np.concatenate(firsts) if firsts else np.zeros(0, dtype=np.int64)
    second = np.concatenate(seconds) if seconds else np.zeros(0, dtype=np.int64)
    return first, second


def layout_within(pos_m: F64, radius_m: float | F64) -> Layout:
    """The sparse layout of the pairs within ``radius_m`` (see :func:`pairs_within`)."""
    first, second = pairs_within(pos_m, radius_m)
    return from_pairs(first, second, pos_m.shape[:-2], pos_m.shape[-2])
