"""Risk ratio, induced risk and bootstrap intervals (acas_fdm.risk), cross-checked on DEGAS.

The DEGAS sample results (tests/data/degas, see its README) are 10 000 encounters flown
without (nominal) and with (mitigated) avoidance; DEGAS's metrics code gives a weighted NMAC
risk ratio of about 0.127 and an induced risk ratio of about 0.023 on them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from acas_fdm.risk import (
    RiskSummary,
    bootstrap_ci,
    induced_risk,
    risk_ratio,
    summarise_risk,
    unresolved_risk,
)

DEGAS_DIR = Path(__file__).parent / "data" / "degas"

Bools = npt.NDArray[np.bool_]
Floats = npt.NDArray[np.float64]


def _degas_field(name: str, row: str) -> Floats:
    sio = pytest.importorskip("scipy.io")
    mat = sio.loadmat(DEGAS_DIR / f"{name}.mat")
    fields = [str(f[0]) for f in mat["fields"].ravel()]
    return np.asarray(mat["data"][fields.index(row)], dtype=np.float64)


@pytest.fixture(scope="module")
def degas() -> tuple[Bools, Bools, Floats]:
    """(NMAC mitigated, NMAC nominal, weights) of the DEGAS sample results."""
    sio = pytest.importorskip("scipy.io")
    assert np.array_equal(
        _degas_field("results_nom", "encId"), _degas_field("results_mit", "encId")
    )
    nom = _degas_field("results_nom", "nmac")
    mit = _degas_field("results_mit", "nmac")
    assert set(np.unique(nom)) <= {0.0, 1.0} and set(np.unique(mit)) <= {0.0, 1.0}
    w = np.asarray(sio.loadmat(DEGAS_DIR / "weights.mat")["weights"], dtype=np.float64).ravel()
    assert nom.shape == mit.shape == w.shape == (10_000,)
    return mit.astype(bool), nom.astype(bool), w


# --- (a) DEGAS cross-check -------------------------------------------------------------


def test_degas_risk_ratio_and_induced(degas: tuple[Bools, Bools, Floats]) -> None:
    mit, nom, w = degas
    assert (int(nom.sum()), int(mit.sum()), int((mit & ~nom).sum())) == (575, 68, 6)
    rr = risk_ratio(mit, nom, w)
    ind = induced_risk(mit, nom, w)
    print(f"DEGAS: risk ratio {rr:.6f}, induced {ind:.6f}")
    assert rr == pytest.approx(0.127, abs=0.002)
    assert ind == pytest.approx(0.023, abs=0.002)
    # The weights matter: unweighted the same flags give 0.118 and 0.010.
    assert risk_ratio(mit, nom) == pytest.approx(68 / 575)
    assert induced_risk(mit, nom) == pytest.approx(6 / 575)
    assert abs(risk_ratio(mit, nom) - rr) > 0.005
    assert rr == pytest.approx(ind + unresolved_risk(mit, nom, w), rel=1e-12)


def test_degas_nmac_field_agrees_with_miss_distances() -> None:
    # Separations at closest horizontal approach inside the NMAC cylinder imply the NMAC
    # flag: guards against reading the wrong row as "nmac".
    for name in ("results_nom", "results_mit"):
        nmac = _degas_field(name, "nmac").astype(bool)
        inside = (_degas_field(name, "hmd_ft") < 500.0) & (_degas_field(name, "vmd_ft") < 100.0)
        assert np.all(nmac[inside])
        assert inside.sum() >= 0.9 * nmac.sum()


def test_degas_summary(degas: tuple[Bools, Bools, Floats]) -> None:
    mit, nom, w = degas
    s = summarise_risk(mit, nom, w, n_boot=1000, seed=1)
    assert isinstance(s, RiskSummary)
    print(f"DEGAS: {s}")
    assert s.ci_low < s.ratio < s.ci_high
    assert 0.05 < s.ci_low and s.ci_high < 0.25
    assert s.induced == pytest.approx(induced_risk(mit, nom, w))
    assert s.unresolved == pytest.approx(unresolved_risk(mit, nom, w))
    assert (s.n_encounters, s.n_events_unequipped, s.n_events_equipped) == (10_000, 575, 68)


# --- (b) properties --------------------------------------------------------------------

N = st.integers(min_value=1, max_value=60)


@st.composite
def encounters(draw: st.DrawFn) -> tuple[Bools, Bools, Floats]:
    """Equipped/unequipped events with at least one unequipped event, and weights > 0."""
    n = draw(N)
    un = draw(hnp.arrays(np.bool_, n))
    un[draw(st.integers(0, n - 1))] = True
    eq = draw(hnp.arrays(np.bool_, n))
    w = draw(hnp.arrays(np.float64, n, elements=st.floats(min_value=1e-3, max_value=1e3)))
    return eq, un, w


@settings(max_examples=80, deadline=None)
@given(encounters())
def test_ratio_is_one_when_equipped_equals_unequipped(
    case: tuple[Bools, Bools, Floats],
) -> None:
    _, un, w = case
    assert risk_ratio(un, un, w) == pytest.approx(1.0, rel=1e-12)
    assert risk_ratio(un, un) == 1.0
    assert induced_risk(un, un, w) == 0.0


@settings(max_examples=80, deadline=None)
@given(encounters(), st.floats(min_value=1e-6, max_value=1e6))
def test_weight_scaling_changes_nothing(case: tuple[Bools, Bools, Floats], c: float) -> None:
    eq, un, w = case
    assert risk_ratio(eq, un, c * w) == pytest.approx(risk_ratio(eq, un, w), rel=1e-9, abs=1e-15)
    assert induced_risk(eq, un, c * w) == pytest.approx(
        induced_risk(eq, un, w), rel=1e-9, abs=1e-15
    )


@settings(max_examples=80, deadline=None)
@given(encounters(), st.floats(min_value=1e-3, max_value=1e3))
def test_uniform_weights_equal_none(case: tuple[Bools, Bools, Floats], c: float) -> None:
    eq, un, _ = case
    w = np.full(eq.shape, c)
    assert risk_ratio(eq, un, w) == pytest.approx(risk_ratio(eq, un), rel=1e-12, abs=1e-15)
    assert induced_risk(eq, un, w) == pytest.approx(induced_risk(eq, un), rel=1e-12, abs=1e-15)
    assert risk_ratio(eq, un) == pytest.approx(eq.sum() / un.sum(), rel=1e-15)
    assert induced_risk(eq, un) == pytest.approx((eq & ~un).sum() / un.sum(), rel=1e-15)


@settings(max_examples=80, deadline=None)
@given(encounters(), st.randoms(use_true_random=False))
def test_permutation_changes_nothing(case: tuple[Bools, Bools, Floats], rnd: object) -> None:
    eq, un, w = case
    perm = np.arange(eq.size)
    rnd.shuffle(perm)  # type: ignore[attr-defined]
    for f in (risk_ratio, induced_risk):
        assert f(eq[perm], un[perm], w[perm]) == pytest.approx(f(eq, un, w), rel=1e-12, abs=1e-15)


@settings(max_examples=80, deadline=None)
@given(encounters(), st.data())
def test_induced_is_zero_for_subset_and_bounded_by_ratio(
    case: tuple[Bools, Bools, Floats], data: st.DataObject
) -> None:
    eq, un, w = case
    keep = data.draw(hnp.arrays(np.bool_, eq.size))
    subset = un & keep
    assert induced_risk(subset, un, w) == 0.0
    assert induced_risk(subset, un) == 0.0
    assert risk_ratio(subset, un, w) <= 1.0 + 1e-12
    # In general: 0 <= induced <= ratio, and ratio = induced + unresolved.
    ind, rr = induced_risk(eq, un, w), risk_ratio(eq, un, w)
    assert 0.0 <= ind <= rr + 1e-12
    assert rr == pytest.approx(ind + unresolved_risk(eq, un, w), rel=1e-12, abs=1e-15)


def test_induced_counts_only_events_new_with_the_system() -> None:
    un = np.array([1, 1, 0, 0, 0], dtype=bool)
    eq = np.array([1, 0, 1, 1, 0], dtype=bool)
    w = np.array([1.0, 2.0, 3.0, 4.0, 100.0])
    assert risk_ratio(eq, un, w) == pytest.approx((1 + 3 + 4) / 3)
    assert induced_risk(eq, un, w) == pytest.approx((3 + 4) / 3)
    assert unresolved_risk(eq, un, w) == pytest.approx(1 / 3)
    # 0/1 integers are accepted as events.
    assert risk_ratio(eq.astype(int), un.astype(float), w) == risk_ratio(eq, un, w)


# --- (c) bootstrap ---------------------------------------------------------------------


def _synthetic(n: int, seed: int) -> tuple[Bools, Bools, Floats]:
    """Unequipped NMAC rate 0.3, 20 % of them remain equipped, 1 % induced; lognormal weights."""
    rng = np.random.default_rng(seed)
    un = rng.random(n) < 0.3
    eq = np.where(un, rng.random(n) < 0.2, rng.random(n) < 0.01)
    w = rng.lognormal(0.0, 0.5, n)
    return eq, un, w


def test_bootstrap_is_deterministic_by_seed() -> None:
    eq, un, w = _synthetic(500, 3)
    a = bootstrap_ci(risk_ratio, (eq, un), w, n_boot=500, seed=7)
    b = bootstrap_ci(risk_ratio, (eq, un), w, n_boot=500, seed=7)
    c = bootstrap_ci(risk_ratio, (eq, un), w, n_boot=500, seed=8)
    assert a == b
    assert a != c


def test_bootstrap_vectorised_equals_per_replicate() -> None:
    # The fast path for the module's statistics resamples exactly like the generic one.
    eq, un, w = _synthetic(300, 4)

    def generic(e: Bools, u: Bools, ww: Floats | None) -> float:
        return risk_ratio(e, u, ww)

    def generic_induced(e: Bools, u: Bools, ww: Floats | None) -> float:
        return induced_risk(e, u, ww)

    for fast, slow in ((risk_ratio, generic), (induced_risk, generic_induced)):
        for weights in (w, None):
            got = bootstrap_ci(fast, (eq, un), weights, n_boot=300, seed=2)
            want = bootstrap_ci(slow, (eq, un), weights, n_boot=300, seed=2)
            np.testing.assert_allclose(got, want, rtol=1e-12)


def test_bootstrap_equals_explicit_resampling_loop() -> None:
    # Reference: one index draw of n per replicate from the seeded generator, the same
    # indices for events and weights, NaN replicates dropped, percentile quantiles. n is
    # large enough that bootstrap_ci draws the replicates in several chunks.
    n, n_boot = 20_000, 450
    eq, un, w = _synthetic(n, 9)
    un[:] = False
    un[:40] = True
    eq = np.where(w > 1.5, un | eq, eq & ~un)  # events correlated with the weights
    rng = np.random.default_rng(11)
    reps = []
    for _ in range(n_boot):
        i = rng.integers(0, n, size=n)
        d = np.sum(w[i] * un[i])
        reps.append(np.sum(w[i] * eq[i]) / d if d > 0 else np.nan)
    r = np.asarray(reps)
    want = np.quantile(r[~np.isnan(r)], [0.05, 0.95])
    got = bootstrap_ci(risk_ratio, (eq, un), w, n_boot=n_boot, level=0.90, seed=11)
    np.testing.assert_allclose(got, want, rtol=1e-9)


def test_bootstrap_ci_contains_estimate_and_matches_normal_width() -> None:
    eq, un, w = _synthetic(2000, 5)
    rr = risk_ratio(eq, un, w)
    lo, hi = bootstrap_ci(risk_ratio, (eq, un), w, seed=0)
    assert lo < rr < hi
    lo90, hi90 = bootstrap_ci(risk_ratio, (eq, un), w, level=0.90, seed=0)
    assert lo <= lo90 < hi90 <= hi
    # Delta-method (ratio estimator) standard error as an independent scale check.
    d = np.sum(w * un)
    se = np.sqrt(np.sum((w * (eq - rr * un)) ** 2)) / d
    assert (hi - lo) / (2 * 1.959964 * se) == pytest.approx(1.0, abs=0.15)


def test_bootstrap_width_shrinks_as_inverse_sqrt_n() -> None:
    eq, un, w = _synthetic(8000, 6)
    small = slice(0, 2000)
    lo1, hi1 = bootstrap_ci(risk_ratio, (eq[small], un[small]), w[small], seed=0)
    lo4, hi4 = bootstrap_ci(risk_ratio, (eq, un), w, seed=0)
    ratio = (hi4 - lo4) / (hi1 - lo1)
    print(f"CI width ratio for 4x the encounters: {ratio:.3f}")
    assert 0.35 <= ratio <= 0.65


def test_bootstrap_ignores_nan_replicates() -> None:
    # One unequipped event in 20 encounters: about (19/20)^20 = 36 % of the resamples miss
    # it and are NaN; the rest are finite.
    un = np.zeros(20, dtype=bool)
    un[0] = True
    eq = np.zeros(20, dtype=bool)
    eq[[0, 5]] = True
    lo, hi = bootstrap_ci(risk_ratio, (eq, un), n_boot=400, seed=0)
    assert np.isfinite(lo) and np.isfinite(hi)
    assert 1.0 <= lo <= hi
    # No unequipped event at all: every replicate is NaN.
    lo, hi = bootstrap_ci(risk_ratio, (eq, np.zeros(20, dtype=bool)), n_boot=50)
    assert np.isnan(lo) and np.isnan(hi)


# --- (d) degenerate inputs -------------------------------------------------------------


def test_no_unequipped_events_gives_nan() -> None:
    eq = np.array([True, False, True])
    none = np.zeros(3, dtype=bool)
    assert np.isnan(risk_ratio(eq, none))
    assert np.isnan(induced_risk(eq, none, [1.0, 2.0, 3.0]))
    assert np.isnan(risk_ratio(none, none))
    # Events only on zero-weight encounters: zero denominator too.
    assert np.isnan(risk_ratio(eq, eq, [0.0, 1.0, 0.0]))
    assert np.isnan(risk_ratio([], []))
    s = summarise_risk(eq, none, n_boot=20)
    assert np.isnan(s.ratio) and np.isnan(s.ci_low) and np.isnan(s.ci_high)


def test_mismatched_or_invalid_inputs_raise() -> None:
    a = np.array([True, False, True])
    with pytest.raises(ValueError, match="encounter"):
        risk_ratio(a, a[:2])
    with pytest.raises(ValueError, match="encounter"):
        induced_risk(a[:2], a)
    with pytest.raises(ValueError, match="weights"):
        risk_ratio(a, a, [1.0, 2.0])
    with pytest.raises(ValueError, match="weights"):
        risk_ratio(a, a, [1.0, -2.0, 1.0])
    with pytest.raises(ValueError, match="weights"):
        risk_ratio(a, a, [1.0, np.nan, 1.0])
    with pytest.raises(ValueError, match="0/1"):
        risk_ratio([0, 2, 1], a)
    with pytest.raises(ValueError, match="1-D"):
        risk_ratio(np.ones((2, 3), dtype=bool), np.ones((2, 3), dtype=bool))
    with pytest.raises(ValueError, match="length"):
        bootstrap_ci(risk_ratio, (a, a[:2]))
    with pytest.raises(ValueError, match="weights"):
        bootstrap_ci(risk_ratio, (a, a), [1.0, 1.0])
    with pytest.raises(ValueError, match="n_boot"):
        bootstrap_ci(risk_ratio, (a, a), n_boot=0)
    with pytest.raises(ValueError, match="level"):
        bootstrap_ci(risk_ratio, (a, a), level=1.0)
