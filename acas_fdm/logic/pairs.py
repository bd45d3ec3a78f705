"""Which intruders each aircraft's pair slots hold: every aircraft (dense) or only those
near it (sparse neighbour lists), one code path for the maths.

Every pair array of the logic is (..., N, K): own aircraft ``i``, slot ``k``. In the
**dense** layout ``K = N`` and slot ``k`` is aircraft ``k`` (the diagonal masked out):
the arrays are the classic all-pairs ones, built by broadcasting. In the **sparse**
layout slot ``k`` of aircraft ``i`` holds its ``k``-th neighbour (ascending index),
``K`` is the largest neighbour count and the unused slots are padded with ``i`` itself,
masked out like the diagonal. A pair's functions only ever read the two aircraft of the
pair, and every sum over intruders runs along the slot axis, so a sparse layout that
holds every pair within range gives the same commands as the dense one (the same terms
in the same order; the slots it leaves out are pairs beyond range, whose forces are 0).

``oth(a)`` gives each slot its intruder's value of a per-aircraft array, ``own(a)`` the
own aircraft's (broadcast), ``transpose(x)`` each slot the value of the reverse pair
``(j, i)`` of a pair array. A batch of independent runs has its batch shape in front;
the sparse indices are flat over the batch's aircraft and never cross runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]
B = NDArray[np.bool_]
I64 = NDArray[np.int64]
G = TypeVar("G", bound=np.generic)


@lru_cache(maxsize=64)
def _offdiag(n: int) -> B:
    """(N, N) True off the diagonal (cached: read-only, shared)."""
    out = ~np.eye(n, dtype=bool)
    out.flags.writeable = False
    return out


@dataclass(frozen=True, slots=True)
class Layout:
    """The pair slots of every aircraft; ``index`` None is the dense layout."""

    n: int  # aircraft per run
    index: I64 | None = None  # (..., N, K) flat index (over the batch) of each slot's intruder
    valid: B | None = None  # (..., N, K) the slot holds an intruder
    reverse: I64 | None = None  # (..., N, K) flat index (over the pair slots) of (j, i)

    @property
    def dense(self) -> bool:
        return self.index is None

    @property
    def k(self) -> int:
        """Slots per aircraft."""
        return self.n if self.index is None else int(self.index.shape[-1])

    @property
    def offdiag(self) -> B:
        """(N, N) off the diagonal, or (..., N, K) the slots in use."""
        if self.valid is None:
            return _offdiag(self.n)
        return self.valid

    def oth(self, a: NDArray[G]) -> NDArray[G]:
        """Per-aircraft ``a`` (..., N) as each slot's intruder's: (..., 1, N) or (..., N, K)."""
        if self.index is None:
            return a[..., None, :]
        return np.take(a, self.index)  # (``take`` reads the flattened array: faster than [])

    def oth3(self, a: F64) -> F64:
        """Per-aircraft vectors ``a`` (..., N, 3) as each slot's intruder's."""
        if self.index is None:
            return a[..., None, :, :]
        return np.take(a.reshape(-1, a.shape[-1]), self.index, axis=0)

    def dot_oth(self, pair: F64, a: F64) -> F64:
        """``pair[i, k] . a[intruder of slot k]``: (..., N, K) from pair vectors (..., N, K, 3)
        and per-aircraft vectors ``a`` (..., N, 3)."""
        if self.index is None:
            return np.einsum("...ijk,...jk->...ij", pair, a)
        return np.einsum("...ijk,...ijk->...ij", pair, self.oth3(a))

    def transpose(self, x: NDArray[G]) -> NDArray[G]:
        """Pair array ``x`` (..., N, K) read at the reverse pair of each slot."""
        if self.index is None:
            return x.swapaxes(-1, -2)
        if self.reverse is None:
            raise ValueError("a compacted layout has no reverse pairs")
        return np.take(x, self.reverse)


def dense(n: int) -> Layout:
    return Layout(n)


def from_pairs(first: I64, second: I64, batch_shape: tuple[int, ...], n: int) -> Layout:
    """The sparse layout of the unordered pairs ``(first[p], second[p])`` (flat aircraft
    indices over the batch, ``run * n + i``; each pair once, never across runs): both
    directions, each aircraft's neighbours in ascending order."""
    total = math.prod(batch_shape) * n
    m = len(first)
    src = np.concatenate([first, second], dtype=np.int64)
    dst = np.concatenate([second, first], dtype=np.int64)
    # Each directed pair's code is unique: sorting the codes sorts by (src, dst).
    order = np.argsort(src * total + dst)
    src, dst = src[order], dst[order]
    deg = np.bincount(src, minlength=total)
    k = max(int(deg.max()) if len(deg) else 0, 1)
    start = np.cumsum(deg) - deg
    # The flat slot (over the batch's aircraft times k) of each sorted pair.
    flat = src * k + (np.arange(2 * m, dtype=np.int64) - start[src])
    index = np.repeat(np.arange(total, dtype=np.int64), k)
    index[flat] = dst
    valid = np.zeros(total * k, dtype=bool)
    valid[flat] = True
    # The reverse of the pair at ``order[e]`` of the unsorted list is at ``order[e] +- m``.
    where = np.empty(2 * m, dtype=np.int64)
    where[order] = np.arange(2 * m, dtype=np.int64)
    reverse = np.arange(total * k, dtype=np.int64)
    reverse[flat] = flat[where[(order + m) % (2 * m)]] if m else flat
    shape = (*batch_shape, n, k)
    return Layout(
        n,
        index=index.reshape(shape),
        valid=valid.reshape(shape),
        reverse=reverse.reshape(shape),
    )
