"""Conflict detection: the parameters tau, s, d of every pair, their potentials, the
dominating potential and its analytic gradient with respect to own position.

Pairwise arrays are (N, K) (or (N, K, 3)); entry ``[i, k]`` is own aircraft ``i`` looking
at the intruder ``j`` of its slot ``k``: ``r = x_j - x_i``, ``w = v_j - v_i``. In the dense
layout ``K = N``, ``j = k`` and the diagonal is masked out; in a sparse one the slots hold
the aircraft's neighbours only (logic/pairs.py), the unused slots masked out likewise.
Every function also takes a batch of independent runs: per-aircraft arrays (..., N[, 3]),
pair arrays (..., N, N[, 3]), reductions over the intruders along the pair axes only, so a
run's values do not depend on the batch it is in.

Readings (DESIGN.md section 2):
- scaled distance ``d = sqrt(r^T D r)``, ``D = diag(1, 1, rho^2)``, ``rho = h0 / v0``;
- virtual collision time ``tau = -d^2 / (r^T D w)`` for closing pairs only;
- time spacing ``s = min>0(s_i, s_j)`` with ``s_i = d^2 / (r^T D v_i)`` (time for ``i`` to
  reach ``j``'s position if ``j`` stood still) and ``s_j = -d^2 / (r^T D v_j)`` likewise
  for ``j``: symmetric in ``i, j``, small in overtaking, large in head-on;
- potential ``U^p = eta_p (p0 / (p - p0) - p0 / (p1 - p0))`` in the reaction volume
  ``p0 < p <= p1 = k p0`` (dimensionless bracket, so ``U`` is an acceleration in m/s^2),
  saturated at the aircraft's avoidance-acceleration limit, which is also its value in
  the protection volume ``p <= p0``; ``U = max(U^tau, U^s, U^d)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from acas_fdm.logic.pairs import Layout, dense
from acas_fdm.logic.params import LogicParams

F64 = NDArray[np.float64]
B = NDArray[np.bool_]
I64 = NDArray[np.int64]

TAU, S, DIST = 0, 1, 2  # index of each parameter in the stacked arrays
TERM_NAMES = ("tau", "s", "d")


@dataclass(frozen=True, slots=True)
class PairParameters:
    """tau, s, d of every pair and what the gradients need. Non-finite tau / s means the
    criterion does not apply (not closing / nobody moving towards the other)."""

    r: F64  # (N, N, 3) x_j - x_i
    w: F64  # (N, N, 3) v_j - v_i
    dr: F64  # (N, N, 3) D r
    d2: F64  # (N, N) squared scaled distance
    d: F64  # (N, N)
    q: F64  # (N, N) r^T D w
    p_own: F64  # (N, N) r^T D v_i
    p_oth: F64  # (N, N) r^T D v_j
    tau: F64  # (N, N)
    s: F64  # (N, N)
    s_own_active: B  # (N, N) s comes from s_i (own motion), else from s_j
    offdiag: B  # (N, N) off the diagonal, or (..., N, K) the slots in use (and tracked)
    layout: Layout
    vel_oth: F64  # (..., N, K, 3) (or a broadcast view) the intruder's velocity as seen by i
    # (..., N, K) w^T D w, where computed with the pairs (None: computed where needed)
    wdw: F64 | None = None


@dataclass(frozen=True, slots=True)
class Perceived:
    """Each receiver's own picture of the intruders in its pair slots (surveillance: its
    tracks, not the truth), (..., N, K[, 3]) in the layout's slots. Slots without a track
    (``valid`` False) are masked out like the diagonal."""

    pos_m: F64
    vel_mps: F64
    acc_mps2: F64
    valid: B


# The constant vectors of each parameter set, computed once (read-only): keyed by the
# object (held, so that its id is not reused), a few sets at a time.
_CONSTANTS: dict[int, tuple[LogicParams, F64, F64, F64]] = {}


def _readonly(values: list[float]) -> F64:
    out = np.array(values, dtype=float)
    out.flags.writeable = False
    return out


def _constants(params: LogicParams) -> tuple[LogicParams, F64, F64, F64]:
    """(params, diag(D), p0, eta) of ``params``, each (3,) over (tau, s, d) or (x, y, z)."""
    hit = _CONSTANTS.get(id(params))
    if hit is not None and hit[0] is params:
        return hit
    if len(_CONSTANTS) >= 16:
        _CONSTANTS.clear()
    hit = (
        params,
        _readonly([1.0, 1.0, params.rho**2]),
        _readonly([params.tau0_s, params.s0_s, params.h0_m]),
        _readonly([params.eta_tau_mps2, params.eta_s_mps2, params.eta_d_mps2]),
    )
    _CONSTANTS[id(params)] = hit
    return hit


def scale_vector(params: LogicParams) -> F64:
    """diag(D) = (1, 1, rho^2) (read-only, shared)."""
    return _constants(params)[1]


def dot3(ax: F64, ay: F64, az: F64, bx: F64, by: F64, bz: F64) -> F64:
    """``a . b`` of 3-vectors given by their components, bit for bit the numbers of
    ``np.einsum("...k,...k->...", a, b)`` on vectors contiguous along k (as the pair
    arrays are): its two-lane loop sums ``(a_x b_x + a_z b_z) + a_y b_y`` onto a 0.0
    (which makes a -0.0 +0.0)."""
    return ((ax * bx + az * bz) + ay * by) + 0.0


def w_dw(pp: PairParameters, params: LogicParams) -> F64:
    """(..., N, K) w^T D w of every pair (``pp.wdw`` if it was computed with them)."""
    if pp.wdw is not None:
        return pp.wdw
    return np.einsum("...ijk,...ijk->...ij", pp.w * scale_vector(params), pp.w)


def pair_parameters(
    pos_m: F64,
    vel_mps: F64,
    params: LogicParams,
    layout: Layout | None = None,
    perceived: Perceived | None = None,
) -> PairParameters:
    """The three significant parameters (paper 3.1) for every ordered pair of the
    ``layout`` (default: dense, all pairs): from the true states of both aircraft, or,
    with ``perceived``, from each receiver's own picture of its intruders (``pos_m``,
    ``vel_mps`` then being each aircraft's estimate of its own state)."""
    lay = dense(pos_m.shape[-2]) if layout is None else layout
    dvec = scale_vector(params)
    if perceived is None:
        pos_oth, vel_oth = lay.oth3(pos_m), lay.oth3(vel_mps)
        offdiag = lay.offdiag
    else:
        offdiag = perceived.valid & lay.offdiag
        ok = offdiag[..., None]
        pos_oth = np.where(ok, perceived.pos_m, pos_m[..., :, None, :])
        vel_oth = np.where(ok, perceived.vel_mps, vel_mps[..., :, None, :])
    r = pos_oth - pos_m[..., :, None, :]
    w = vel_oth - vel_mps[..., :, None, :]
    dr = r * dvec
    # The dot products by components (``dot3``: einsum's numbers, fewer calls); D r is
    # (r_x, r_y, rho^2 r_z) exactly, as is D w.
    rx, ry, rz, drz = r[..., 0], r[..., 1], r[..., 2], dr[..., 2]
    wx, wy, wz = w[..., 0], w[..., 1], w[..., 2]
    d2 = dot3(rx, ry, drz, rx, ry, rz)
    d = np.sqrt(d2)
    q = dot3(rx, ry, drz, wx, wy, wz)
    vx, vy, vz = vel_mps[..., :, None, 0], vel_mps[..., :, None, 1], vel_mps[..., :, None, 2]
    p_own = dot3(rx, ry, drz, vx, vy, vz)
    p_oth = dot3(rx, ry, drz, vel_oth[..., 0], vel_oth[..., 1], vel_oth[..., 2])
    wdw = dot3(wx, wy, wz * dvec[2], wx, wy, wz)
    with np.errstate(all="ignore"):
        tau = np.where((q < 0.0) & offdiag, -d2 / q, np.inf)
        s_own = np.where((p_own > 0.0) & offdiag, d2 / p_own, np.inf)
        s_oth = np.where((p_oth < 0.0) & offdiag, -d2 / p_oth, np.inf)
    s_own_active = s_own <= s_oth
    s = np.minimum(s_own, s_oth)
    return PairParameters(
        r=r,
        w=w,
        dr=dr,
        d2=d2,
        d=d,
        q=q,
        p_own=p_own,
        p_oth=p_oth,
        tau=tau,
        s=s,
        s_own_active=s_own_active,
        offdiag=offdiag,
        layout=lay,
        vel_oth=vel_oth,
        wdw=wdw,
    )


def minima(params: LogicParams) -> F64:
    """p0 of (tau, s, d): the protection volume."""
    return _constants(params)[2]


def etas(params: LogicParams) -> F64:
    """eta of (tau, s, d) (read-only, shared)."""
    return _constants(params)[3]


def stacked(pp: PairParameters) -> F64:
    """(N, N, 3) array of (tau, s, d)."""
    return np.stack([pp.tau, pp.s, pp.d], axis=-1)


def protection(pp: PairParameters, params: LogicParams) -> B:
    """(N, N, 3) which criterion is inside its protection volume (p < p0): a conflict."""
    return (stacked(pp) < minima(params)) & pp.offdiag[..., None]


def pair_ratio(params: LogicParams, range_m: F64 | None) -> float | F64:
    """k = p1 / p0 of every pair: ``params.ratio()``, or per run of a batch from its
    detection range ``range_m`` (the batch shape), as (..., 1, 1) to broadcast over the
    (..., N, N) pair arrays."""
    if range_m is None:
        return params.ratio()
    return np.asarray(params.ratio_at(range_m), dtype=float)[..., None, None]


def planes(pp: PairParameters) -> F64:
    """(3, ..., N, K) array of (tau, s, d): each parameter a contiguous plane (the
    elementwise maths of the three terms runs over whole planes, not over rows of 3)."""
    return np.stack([pp.tau, pp.s, pp.d])


def _per_plane(v: F64, ndim: int) -> F64:
    """(3,) values as (3, 1, ..., 1), to broadcast over (3, ...) planes of ``ndim`` axes."""
    return v.reshape(3, *([1] * ndim))


def potential_terms(
    pp: PairParameters, params: LogicParams, eta_scale: F64, range_m: F64 | None = None
) -> F64:
    """(N, N, 3) unsaturated potentials U^tau, U^s, U^d; +inf inside the protection
    volume, 0 beyond the threshold. ``eta_scale`` (N, N) multiplies eta per pair (the
    passive factor); ``range_m`` the detection range of each run of a batch (default
    ``params.range_m``). (A view of the planes :func:`_potential_terms` computes.)"""
    return np.moveaxis(potential_term_planes(pp, params, eta_scale, range_m), 0, -1)


def potential_term_planes(
    pp: PairParameters, params: LogicParams, eta_scale: F64, range_m: F64 | None = None
) -> F64:
    """The planes (3, ..., N, K) of :func:`potential_terms` (``eta_scale`` may be any shape
    that broadcasts against the pair arrays, with as many axes)."""
    k = pair_ratio(params, range_m)
    x = planes(pp) / _per_plane(minima(params), pp.d.ndim)
    with np.errstate(divide="ignore", invalid="ignore"):
        return _potential_terms(x, pp, k, eta_scale, etas(params))


def _potential_terms(x: F64, pp: PairParameters, k: float | F64, eta_scale: F64, eta_p: F64) -> F64:
    """(3, ..., N, K) planes of :func:`potential_terms` given ``x = p / p0`` (planes),
    the ratio ``k`` (a scalar or (..., 1, 1)) and ``eta_p = etas(params)``;
    floating-point errors ignored by the caller. Where ``k <= 1`` there is no reaction
    volume: ``(x > 1) & (x <= k)`` never holds and U is 0 outside the protection volume."""
    eta = _per_plane(eta_p, eta_scale.ndim) * eta_scale
    raw = eta * (1.0 / (x - 1.0) - 1.0 / (k - 1.0))
    u = np.where((x > 1.0) & (x <= k), raw, 0.0)
    u = np.where(x <= 1.0, np.inf, u)
    return np.where(pp.offdiag, u, 0.0)


@dataclass(frozen=True, slots=True)
class Potential:
    u: F64  # (N, N) U_ij, saturated at the own aircraft's limit; 0 on the diagonal
    u_raw: F64  # (N, N) before saturation (+inf in the protection volume)
    dominant: I64  # (N, N) index (TAU, S, DIST) of the dominating term
    grad: F64  # (N, N, 3) gradient of the dominating potential wrt own position (NaN
    # inside the protection volume, where U is infinite before saturation)
    normal: F64  # (N, N, 3) unit vector along that gradient (defined inside too)
    active: B  # (N, N) U_ij > 0


def dominant_term(terms: F64, pp: PairParameters, params: LogicParams) -> I64:
    """Index of the dominating term: the deepest inside protection, else the largest U."""
    x = stacked(pp) / minima(params)
    return _dominant_term(np.moveaxis(terms, -1, 0), np.moveaxis(x, -1, 0))


def _dominant_term(terms: F64, x: F64) -> I64:
    """:func:`dominant_term` given the planes (3, ...) of the terms and of ``x = p / p0``:
    ``argmin`` / ``argmax`` over the three (the first of equals), by comparisons."""
    inside = x <= 1.0
    a = np.where(inside, x, np.inf)  # never NaN (a NaN x is not inside)
    first = a[1] < a[0]
    deepest = np.where(a[2] < np.where(first, a[1], a[0]), 2, np.where(first, 1, 0))
    b = np.where(inside, 0.0, terms)
    if np.isnan(b).any():
        largest = np.argmax(b, axis=0)  # (a NaN is the largest, as argmax has it)
    else:
        first = b[1] > b[0]
        largest = np.where(b[2] > np.where(first, b[1], b[0]), 2, np.where(first, 1, 0))
    return np.where(inside.any(axis=0), deepest, largest)


def parameter_gradients(pp: PairParameters, params: LogicParams, vel_mps: F64) -> F64:
    """(N, N, 3, 3): gradient of tau, s, d with respect to own position x_i.

    With ``q = r^T D w``: ``grad tau = 2 D r / q - d^2 D w / q^2`` (not along the line of
    sight; guarded as q -> 0 near closest approach). ``s`` uses whichever of ``s_i``,
    ``s_j`` is active. ``grad d = -D r / d``. Written so that the (j, i) entry is
    exactly the negation of the (i, j) entry in floating point.
    """
    with np.errstate(all="ignore"):
        return _parameter_gradients(pp, params, vel_mps)


def _parameter_gradients(pp: PairParameters, params: LogicParams, vel_mps: F64) -> F64:
    return np.stack(_gradients(pp, params, vel_mps), axis=-2)


def _gradients(pp: PairParameters, params: LogicParams, vel_mps: F64) -> tuple[F64, F64, F64]:
    """Gradients of tau, s, d (each (N, N, 3)); errors ignored by the caller."""
    dvec = scale_vector(params)
    dr = pp.dr
    d2 = pp.d2[..., None]
    dw = pp.w * dvec
    wnorm = np.sqrt(w_dw(pp, params))
    guard = params.grad_guard * pp.d * wnorm
    q = np.where(np.abs(pp.q) < guard, -guard, pp.q)
    q = np.where(q == 0.0, -1.0, q)[..., None]
    two_dr = 2.0 * dr
    g_tau = (two_dr * q - d2 * dw) / (q * q)
    dv = vel_mps * dvec
    dv_own = dv[..., :, None, :]  # broadcast over j
    dv_oth = pp.vel_oth * dvec  # the intruder's
    p_own = np.where(pp.p_own == 0.0, 1.0, pp.p_own)[..., None]
    p_oth = np.where(pp.p_oth == 0.0, -1.0, pp.p_oth)[..., None]
    g_s_own = -(two_dr * p_own - d2 * dv_own) / (p_own * p_own)
    g_s_oth = (two_dr * p_oth - d2 * dv_oth) / (p_oth * p_oth)
    g_s = np.where(pp.s_own_active[..., None], g_s_own, g_s_oth)
    dsafe = np.where(pp.d == 0.0, 1.0, pp.d)[..., None]
    g_d = -dr / dsafe
    return g_tau, g_s, g_d


def potential(
    pp: PairParameters,
    params: LogicParams,
    vel_mps: F64,
    eta_scale: F64,
    u_max_mps2: F64,
    visible: B,
    range_m: F64 | None = None,
    gradients: bool = True,
) -> Potential:
    """U_ij (saturated at own ``u_max_mps2`` (N,)) and the gradient of its dominating
    term. Invisible pairs (beyond the range) have U = 0. ``range_m``: the detection range
    of each run of a batch (default ``params.range_m``). ``gradients`` False: the values
    only (``grad`` and ``normal`` then hold no slot)."""
    with np.errstate(all="ignore"):
        return _potential(pp, params, vel_mps, eta_scale, u_max_mps2, visible, range_m, gradients)


@dataclass(frozen=True, slots=True)
class PotentialValues:
    """What :func:`potential` computes before the gradients, kept so that the gradients
    of some pairs only (a sparse layout's avoiding pairs) can be computed from it."""

    p_all: F64  # (3, ..., N, K) the planes of (tau, s, d)
    x: F64  # (3, ..., N, K) p / p0
    terms: F64  # (3, ..., N, K) unsaturated U^tau, U^s, U^d
    dominant: I64  # (..., N, K)
    u_raw: F64  # (..., N, K)
    u: F64  # (..., N, K)


def _potential(
    pp: PairParameters,
    params: LogicParams,
    vel_mps: F64,
    eta_scale: F64,
    u_max_mps2: F64,
    visible: B,
    range_m: F64 | None,
    gradients: bool = True,
) -> Potential:
    """:func:`potential`, floating-point errors ignored by the caller."""
    v = potential_values(pp, params, eta_scale, u_max_mps2, visible, range_m)
    if not gradients:
        empty = np.zeros((*v.u.shape[:-1], 0, 3))
        return Potential(
            u=v.u, u_raw=v.u_raw, dominant=v.dominant, grad=empty, normal=empty, active=v.u > 0.0
        )
    grad, normal = potential_gradients(pp, params, vel_mps, eta_scale, v)
    return Potential(
        u=v.u, u_raw=v.u_raw, dominant=v.dominant, grad=grad, normal=normal, active=v.u > 0.0
    )


def potential_values(
    pp: PairParameters,
    params: LogicParams,
    eta_scale: F64,
    u_max_mps2: F64,
    visible: B,
    range_m: F64 | None,
) -> PotentialValues:
    """The values of :func:`potential` (no gradients); floating-point errors ignored by
    the caller."""
    p_all = planes(pp)
    p0_all, eta_p = minima(params), etas(params)
    x = p_all / _per_plane(p0_all, pp.d.ndim)
    terms = _potential_terms(x, pp, pair_ratio(params, range_m), eta_scale, eta_p)
    dom = _dominant_term(terms, x)
    u_raw = _pick(dom, terms)
    u_raw = np.where(visible, u_raw, 0.0)
    u = np.minimum(u_raw, u_max_mps2[..., :, None])
    return PotentialValues(p_all=p_all, x=x, terms=terms, dominant=dom, u_raw=u_raw, u=u)


def potential_gradients(
    pp: PairParameters,
    params: LogicParams,
    vel_mps: F64,
    eta_scale: F64,
    v: PotentialValues,
) -> tuple[F64, F64]:
    """The gradient of the dominating potential and the (blended) unit normal, from the
    values ``v`` of the same pairs; floating-point errors ignored by the caller.

    The three terms' gradients are stacked (..., 3, 3) and their unit normals computed
    at once (each the same numbers as one term's alone); where the dominating term's
    gradient is not finite, the distance term's is used."""
    p0_all, eta_p = minima(params), etas(params)
    dom = v.dominant
    grads = np.stack(_gradients(pp, params, vel_mps), axis=-2)  # (..., term, xyz)
    ok = np.asarray(np.isfinite(grads).all(axis=-1))  # (..., term)
    units = _unit_normal(grads)
    # The dominating term's rows of (..., 3, 3) arrays, read by flat index.
    at = np.arange(0, 3 * dom.size, 3, dtype=np.int64) + dom.reshape(-1)

    def dominating(a: F64) -> F64:
        return np.take(a.reshape(-1, 3), at, axis=0).reshape(*dom.shape, 3)

    if ok.all():  # (the usual case: the dominating term's rows as they are)
        g_p, normal = dominating(grads), dominating(units)
    else:
        # Where a guarded denominator still overflowed, fall back on the distance gradient.
        ok_p = np.take(ok, at).reshape(*dom.shape, 1)
        g_p = np.where(ok_p, dominating(grads), grads[..., DIST, :])
        normal = np.where(ok_p, dominating(units), units[..., DIST, :])
    # dU/dp < 0 everywhere in the reaction volume: grad U points along -grad p.
    p = _pick(dom, v.p_all)
    p0 = p0_all[dom]
    eta = eta_p[dom] * eta_scale
    du_dp = np.where(p > p0, -eta * p0 / (p - p0) ** 2, np.nan)
    grad = du_dp[..., None] * g_p
    if params.normal_blend > 0.0:
        normal = _blended_normal(normal, v.terms, v.x, units, ok, params.normal_blend)
    return grad, normal


def _unit_normal(g: F64) -> F64:
    """-g / |g| (0 where g is 0): the unit normal along the gradient of U."""
    gx, gy, gz = g[..., 0], g[..., 1], g[..., 2]
    norm = np.sqrt(gx * gx + gy * gy + gz * gz)[..., None]  # |g|
    return np.where(norm > 0.0, -g / np.where(norm > 0.0, norm, 1.0), 0.0)


def _blended_normal(normal: F64, terms: F64, x: F64, units: F64, ok: B, blend: float) -> F64:
    """The normal as a weighted mean of the terms' unit normals (``units`` (..., 3, 3),
    each used where its gradient is finite: ``ok`` (..., 3)), each weighted by how close
    it is to dominating: 1 for the dominating term, falling linearly to 0 at a relative
    gap of ``blend`` (in U outside the protection volume, in p / p0 inside it; ``terms``
    and ``x`` as planes (3, ...)).

    U = max(U^tau, U^s, U^d) has a kink where two terms cross: the dominating term's
    gradient, alone, jumps there (a sign decided at a threshold, and chatter in flight);
    the blend is continuous. Weights are symmetric in (i, j) and each term's normal is
    odd, so the pair's normals stay exact negations."""
    # (The reductions over the three planes as two binary operations each: the same.)
    le = x <= 1.0
    inside = le[TAU] | le[S] | le[DIST]
    x_min = np.minimum(np.minimum(x[TAU], x[S]), x[DIST])
    fin = np.where(np.isfinite(terms), terms, 0.0)
    u_top = np.maximum(np.maximum(fin[TAU], fin[S]), fin[DIST])
    with np.errstate(all="ignore"):
        w_in = 1.0 - (x - x_min) / (blend * x_min)
        w_out = np.where(u_top > 0.0, 1.0 - (u_top - terms) / (blend * u_top), 0.0)
    w = np.clip(np.where(inside, w_in, w_out), 0.0, 1.0)
    w = np.where(np.isfinite(w), w, 0.0)
    shares = units if ok.all() else np.where(ok[..., None], units, 0.0)  # (..., term, xyz)
    # Summed term by term from 0, as one term's share after another.
    total = 0.0 + w[TAU][..., None] * shares[..., TAU, :]
    total = total + w[S][..., None] * shares[..., S, :]
    total = total + w[DIST][..., None] * shares[..., DIST, :]
    tx, ty, tz = total[..., 0], total[..., 1], total[..., 2]
    norm = np.sqrt(tx * tx + ty * ty + tz * tz)[..., None]
    # Opposed normals cancelling (or no weight at all): keep the dominating one.
    return np.where(norm > 1e-6, total / np.where(norm > 1e-6, norm, 1.0), normal)


def _pick(dom: I64, values: F64) -> F64:
    """(..., N, K) entry of the planes ``values`` (3, ..., N, K) at the dominating term."""
    return np.where(dom == TAU, values[TAU], np.where(dom == S, values[S], values[DIST]))
