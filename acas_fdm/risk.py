"""Safety metrics of an ACAS evaluation: risk ratio, induced risk and bootstrap intervals.

Each encounter of a Monte Carlo set is flown twice, once without the collision avoidance
system ("unequipped", DEGAS's *nominal* run) and once with it ("equipped", DEGAS's
*mitigated* run). Per encounter the evaluation records whether an event (typically an NMAC:
horizontal separation < 500 ft and vertical < 100 ft at the same time) happened in each run,
and the encounter carries a weight (its likelihood under the encounter model relative to the
distribution it was sampled from).

With events ``e_eq``, ``e_un`` in {0, 1} and weights ``w`` per encounter:

    risk ratio    = sum(w * e_eq) / sum(w * e_un)
    induced risk  = sum(w * e_eq * (1 - e_un)) / sum(w * e_un)

The induced risk is the part of the risk ratio due to events the system *caused*: NMACs of the
equipped run in encounters whose unequipped run had none. It follows DEGAS (MIT Lincoln
Laboratory, github.com/mit-ll/degas-core), ``code/metrics_code/metrics_calc/computeMetric.m``:
``induced = max(metric - metricNom, 0)`` and ``ratio_induced = P(induced) / P(metricNom)``,
both probabilities weighted and normalised by the same ``sum(w)``, which cancels. So the risk
ratio is the induced risk plus the share of unequipped events that remain (the *unresolved*
risk, ``sum(w * e_eq * e_un) / sum(w * e_un)``).

The functions are pure, take per-encounter 1-D arrays, and return NaN when the unequipped
event weight is zero (the ratio is undefined). ``bootstrap_ci`` gives a percentile bootstrap
interval over encounters.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

__all__ = [
    "RiskSummary",
    "bootstrap_ci",
    "induced_risk",
    "risk_ratio",
    "summarise_risk",
    "unresolved_risk",
]

ArrayLike = npt.ArrayLike
Statistic = Callable[..., float]

# Rows of resampled indices drawn at once by bootstrap_ci (memory: chunk * n * 8 bytes).
_CHUNK_ELEMENTS = 4_000_000


def _events(x: ArrayLike, name: str) -> npt.NDArray[np.bool_]:
    a = np.asarray(x)
    if a.ndim != 1:
        raise ValueError(f"{name} must be a 1-D array of per-encounter events, got shape {a.shape}")
    if a.dtype == np.bool_:
        return a
    if a.size and not (a.dtype.kind in "iuf" and np.all((a == 0) | (a == 1))):
        raise ValueError(f"{name} must hold booleans or 0/1 values")
    return a.astype(np.bool_)


def _weights(weights: ArrayLike | None, n: int) -> npt.NDArray[np.float64] | None:
    if weights is None:
        return None
    w = np.asarray(weights, dtype=np.float64)
    if w.ndim != 1:
        raise ValueError(f"weights must be a 1-D array, got shape {w.shape}")
    if w.shape[0] != n:
        raise ValueError(f"weights has {w.shape[0]} entries for {n} encounters")
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError("weights must be finite and non-negative")
    return w


def _pair(
    event_equipped: ArrayLike, event_unequipped: ArrayLike, weights: ArrayLike | None
) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_], npt.NDArray[np.float64] | None]:
    eq = _events(event_equipped, "event_equipped")
    un = _events(event_unequipped, "event_unequipped")
    if eq.shape != un.shape:
        raise ValueError(
            f"event_equipped ({eq.shape[0]}) and event_unequipped ({un.shape[0]}) "
            "must have one entry per encounter each"
        )
    return eq, un, _weights(weights, eq.shape[0])


def _ratio(num: npt.NDArray[np.float64], den: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """num / den elementwise, NaN where den == 0."""
    out = np.full(np.shape(num), np.nan)
    np.divide(num, den, out=out, where=den != 0)
    return out


def _weighted_sum(
    mask: npt.NDArray[np.bool_], w: npt.NDArray[np.float64] | None
) -> npt.NDArray[np.float64]:
    """Sum over the last axis of ``w`` where ``mask`` (count when ``w`` is None)."""
    if w is None:
        return np.asarray(np.count_nonzero(mask, axis=-1), dtype=np.float64)
    return np.asarray(np.sum(np.where(mask, w, 0.0), axis=-1), dtype=np.float64)


# Each statistic of this module is a ratio of weighted event sums; _TERMS gives the events
# of its numerator and denominator. The public functions and the vectorised bootstrap share it.
def _terms_risk(
    eq: npt.NDArray[np.bool_], un: npt.NDArray[np.bool_]
) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
    return eq, un


def _terms_induced(
    eq: npt.NDArray[np.bool_], un: npt.NDArray[np.bool_]
) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
    return eq & ~un, un


def _terms_unresolved(
    eq: npt.NDArray[np.bool_], un: npt.NDArray[np.bool_]
) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
    return eq & un, un


def _ratio_of_sums(
    terms: tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]],
    w: npt.NDArray[np.float64] | None,
) -> float:
    num, den = terms
    return float(_ratio(_weighted_sum(num, w), _weighted_sum(den, w)))


def risk_ratio(
    event_equipped: ArrayLike, event_unequipped: ArrayLike, weights: ArrayLike | None = None
) -> float:
    """Weighted risk ratio ``sum(w * e_eq) / sum(w * e_un)``; NaN when the denominator is 0.

    ``event_equipped[i]``/``event_unequipped[i]``: whether encounter ``i`` had the event
    (e.g. an NMAC) with/without the system (booleans or 0/1). ``weights``: non-negative
    per-encounter weights, None for all equal. Raises ValueError on mismatched lengths.
    """
    eq, un, w = _pair(event_equipped, event_unequipped, weights)
    return _ratio_of_sums(_terms_risk(eq, un), w)


def induced_risk(
    event_equipped: ArrayLike, event_unequipped: ArrayLike, weights: ArrayLike | None = None
) -> float:
    """Induced risk ``sum(w * e_eq * (1 - e_un)) / sum(w * e_un)``; NaN when denominator is 0.

    The weight of equipped events in encounters that had *no* unequipped event, over the
    weight of unequipped events: DEGAS's ``ratio_induced`` (``computeMetric.m``, with
    ``induced = max(metric - metricNom, 0)``) and the TCAS-evaluation convention. It is 0
    when the equipped events are a subset of the unequipped ones, and never exceeds the
    risk ratio (``risk_ratio = induced_risk + unresolved_risk``).
    """
    eq, un, w = _pair(event_equipped, event_unequipped, weights)
    return _ratio_of_sums(_terms_induced(eq, un), w)


def unresolved_risk(
    event_equipped: ArrayLike, event_unequipped: ArrayLike, weights: ArrayLike | None = None
) -> float:
    """Unresolved risk ``sum(w * e_eq * e_un) / sum(w * e_un)``: the share of unequipped
    events the system failed to remove (``risk_ratio - induced_risk``); NaN when undefined."""
    eq, un, w = _pair(event_equipped, event_unequipped, weights)
    return _ratio_of_sums(_terms_unresolved(eq, un), w)


_TERMS: dict[Callable[..., float], Callable[..., tuple[npt.NDArray[np.bool_], ...]]] = {
    risk_ratio: _terms_risk,
    induced_risk: _terms_induced,
    unresolved_risk: _terms_unresolved,
}


def bootstrap_ci(
    statistic: Statistic,
    arrays: Sequence[ArrayLike],
    weights: ArrayLike | None = None,
    *,
    n_boot: int = 2000,
    level: float = 0.95,
    seed: int = 0,
) -> tuple[float, float]:
    """Percentile bootstrap interval of ``statistic(*arrays, weights)`` over encounters.

    Each replicate resamples the encounter indices with replacement (n out of n), the same
    indices for every array and for the weights, and evaluates
    ``statistic(*resampled_arrays, resampled_weights)`` (``None`` stays ``None``). The
    interval is the ``(1 - level) / 2`` and ``(1 + level) / 2`` quantiles (linear
    interpolation) of the replicates; replicates that are NaN (e.g. no unequipped event in
    the resample) are left out, and both bounds are NaN when all are. Deterministic for a
    given ``seed`` (numpy PCG64). ``risk_ratio``, ``induced_risk`` and ``unresolved_risk``
    are evaluated for many replicates at once; any other callable is called per replicate.

    Raises ValueError when the arrays are not 1-D of one common length, ``n_boot < 1`` or
    ``level`` is not in (0, 1).
    """
    if n_boot < 1:
        raise ValueError(f"n_boot must be >= 1, got {n_boot}")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must be in (0, 1), got {level}")
    data = [np.asarray(a) for a in arrays]
    if not data:
        raise ValueError("bootstrap_ci needs at least one per-encounter array")
    for a in data:
        if a.ndim != 1:
            raise ValueError(f"per-encounter arrays must be 1-D, got shape {a.shape}")
    n = data[0].shape[0]
    if any(a.shape[0] != n for a in data):
        raise ValueError(f"per-encounter arrays differ in length: {[a.shape[0] for a in data]}")
    w = _weights(weights, n)
    if n == 0:
        return (float("nan"), float("nan"))

    terms = _TERMS.get(statistic)
    per_encounter: list[npt.NDArray[np.float64]] = []
    if terms is not None:
        # A ratio of weighted sums: each replicate is sum(num[idx]) / sum(den[idx]) with
        # the per-encounter weighted events num, den; one gather per term, no bool arrays.
        if len(data) != 2:
            raise ValueError(f"{statistic.__name__} takes two event arrays, got {len(data)}")
        eq, un, _ = _pair(data[0], data[1], None)
        for mask in terms(eq, un):
            per_encounter.append(mask.astype(np.float64) if w is None else np.where(mask, w, 0.0))

    rng = np.random.default_rng(seed)
    chunk = max(1, _CHUNK_ELEMENTS // n)
    reps = np.empty(n_boot)
    for start in range(0, n_boot, chunk):
        stop = min(start + chunk, n_boot)
        idx = rng.integers(0, n, size=(stop - start, n))
        if per_encounter:
            num, den = (np.sum(x[idx], axis=-1) for x in per_encounter)
            reps[start:stop] = _ratio(num, den)
        else:
            w_rs = None if w is None else w[idx]
            for k in range(stop - start):
                reps[start + k] = statistic(
                    *(a[idx[k]] for a in data), None if w_rs is None else w_rs[k]
                )
    valid = reps[~np.isnan(reps)]
    if valid.size == 0:
        return (float("nan"), float("nan"))
    alpha = 1.0 - level
    lo, hi = np.quantile(valid, [alpha / 2.0, 1.0 - alpha / 2.0])
    return (float(lo), float(hi))


@dataclass(frozen=True, slots=True, kw_only=True)
class RiskSummary:
    """Risk ratio with its bootstrap interval and its induced part, for one evaluation."""

    ratio: float
    ci_low: float
    ci_high: float
    induced: float
    level: float
    n_encounters: int
    n_events_equipped: int  # unweighted counts
    n_events_unequipped: int

    @property
    def unresolved(self) -> float:
        """Share of unequipped events that remain with the system (ratio - induced)."""
        return self.ratio - self.induced


def summarise_risk(
    event_equipped: ArrayLike,
    event_unequipped: ArrayLike,
    weights: ArrayLike | None = None,
    *,
    n_boot: int = 2000,
    level: float = 0.95,
    seed: int = 0,
) -> RiskSummary:
    """Risk ratio, its percentile-bootstrap interval (see ``bootstrap_ci``) and induced risk."""
    eq, un, w = _pair(event_equipped, event_unequipped, weights)
    lo, hi = bootstrap_ci(risk_ratio, (eq, un), w, n_boot=n_boot, level=level, seed=seed)
    return RiskSummary(
        ratio=risk_ratio(eq, un, w),
        ci_low=lo,
        ci_high=hi,
        induced=induced_risk(eq, un, w),
        level=level,
        n_encounters=int(eq.shape[0]),
        n_events_equipped=int(np.count_nonzero(eq)),
        n_events_unequipped=int(np.count_nonzero(un)),
    )
