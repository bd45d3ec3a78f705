"""The resulting command of every aircraft: attractive force plus the sum of the pair
forces of the selected resolver (``sff``, ``repulsive`` or ``none``), or the attractive
force with the avoidance of a baseline (``mvp``, ``vo``: logic/mvp.py, logic/vo.py)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from acas_fdm.logic import mvp, vo
from acas_fdm.logic.attractive import (
    attraction_direction,
    attractive_force,
    desired_vertical_speed,
)
from acas_fdm.logic.field import (
    DIST,
    TAU,
    PairParameters,
    Perceived,
    Potential,
    PotentialValues,
    S,
    dot3,
    pair_parameters,
    potential,
    potential_gradients,
    potential_term_planes,
    potential_values,
    scale_vector,
    w_dw,
)
from acas_fdm.logic.pairs import G, Layout, dense
from acas_fdm.logic.params import (
    SEPARATION_TOLERANCE_M,
    AlongReaim,
    BandOnPlan,
    FleeBy,
    LevelOff,
    LogicParams,
    Resolver,
    Saturation,
    SignBy,
)
from acas_fdm.logic.sliding import (
    MODE_LEVEL_OFF,
    MODE_NONE,
    MODE_REPULSIVE,
    cpa_offset,
    sliding_directions,
    split_senses,
)

F64 = NDArray[np.float64]
B = NDArray[np.bool_]
I64 = NDArray[np.int64]


@dataclass(frozen=True, slots=True, kw_only=True)
class Traffic:
    """The traffic picture every aircraft receives, as ADS-B would give it (all aircraft
    at once, SI, simulation frame). Accelerations are estimated from the velocity
    history by the receiver, identically for own aircraft and intruders."""

    pos_m: F64  # (N, 3)
    vel_mps: F64  # (N, 3)
    acc_mps2: F64  # (N, 3)
    cooperative: B  # (N,) equipped with the same logic
    address: I64  # (N,) 24-bit addresses
    # Each receiver's own tracks of its intruders (surveillance, in the pair layout's
    # slots); None: every aircraft sees the truth. With it, pos/vel/acc above are each
    # aircraft's estimate of its own state.
    perceived: Perceived | None = None
    # (N,) each aircraft's broadcast target altitude (intent: where its present climb or
    # descent ends), NaN where none is broadcast; None: no intent at all. Used with
    # ``LogicParams.use_intent``.
    intent_alt_m: F64 | None = None
    # (N, 3) the velocity each aircraft's plan asks for now (own information, not
    # broadcast), for ``LogicParams.passive_miss_by_plan``; None: not used.
    plan_vel_mps: F64 | None = None
    # (N, 3) the velocity each cooperative aircraft's plan asks for now, as it broadcasts
    # it (its course to the next waypoint at the planned speed; the planned or present
    # vertical speed: ``LogicParams.release_plan_vertical``), for
    # ``LogicParams.release_crowd_on_plan``; None: not used.
    intent_vel_mps: F64 | None = None
    # (N, 2) the horizontal acceleration along its own track each aircraft can fly now,
    # forward and backward (>= 0, its speed range and thrust), for
    # ``LogicParams.reaim_along``; None: not used.
    along_room_mps2: F64 | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class Plan:
    """What the attractive force pulls towards, per aircraft."""

    target_m: F64  # (N, 3) next waypoint
    has_target: B  # (N,) False once the route is flown (hold track and altitude)
    speed_mps: F64  # (N,) planned speed
    planned_vs_mps: F64  # (N,) planned climb/descent rate magnitude
    leg_start_m: F64 | None = None  # (N, 2) start of the current leg (east, north)
    # (N,) altitude of the planned vertical profile now, and where the route started: the
    # vertical band spans the planned altitudes between them.
    planned_alt_m: F64 | None = None
    start_alt_m: F64 | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class Avoidance:
    force: F64  # (N, 3) summed avoidance force per aircraft
    pair_force: F64  # (N, N, 3) force on i due to j
    mode: I64  # (N, N) MODE_* per pair
    pairs: PairParameters
    potential: Potential
    visible: B  # (N, N) within the detection range
    # (N, N) pairs kept apart vertically (``release_vertical_gap``; None: off), and the
    # pairs whose vertical gap the own aircraft must not close (at least v0 apart now and
    # within the horizontal window: :func:`vertical_gap_kept`)
    separated: B | None = None
    gap_held: B | None = None


def _norm3(v: F64) -> F64:
    """``np.linalg.norm(v, axis=-1)`` of 3-vectors: the same values, fewer calls."""
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    return np.sqrt(x * x + y * y + z * z)


def visibility(pos_m: F64, params: LogicParams, range_m: F64 | None = None) -> B:
    """Intruders within the detection range R (slant distance); never oneself.
    ``range_m``: R of each run of a batch (default ``params.range_m``)."""
    r = pos_m[..., None, :, :] - pos_m[..., :, None, :]
    n = pos_m.shape[-2]
    return _visible(r, params, ~np.eye(n, dtype=bool), range_m)


def _visible(r: F64, params: LogicParams, offdiag: B, range_m: F64 | None) -> B:
    """:func:`visibility` from the relative positions ``r`` (N, N, 3)."""
    limit = params.range_m if range_m is None else np.asarray(range_m)[..., None, None]
    return (_norm3(r) <= limit) & offdiag


def avoidance(
    traffic: Traffic,
    params: LogicParams,
    u_max_mps2: F64,
    range_m: F64 | None = None,
    layout: Layout | None = None,
) -> Avoidance:
    """Pair forces of the resolver in ``params.resolver``; passive aircraft do not avoid.

    A batch of independent runs: every array of ``traffic`` and ``u_max_mps2`` with the
    batch shape in front, ``range_m`` each run's detection range (default
    ``params.range_m``); the forces on a run's aircraft are summed over its own
    intruders only (the pair axis), so they do not depend on the batch. ``layout``: which
    intruders each aircraft's pair slots hold (default all: logic/pairs.py); a sparse one
    must hold every pair within range."""
    pos, vel = traffic.pos_m, traffic.vel_mps
    lay = dense(pos.shape[-2]) if layout is None else layout
    pair_shape = (*pos.shape[:-1], lay.k)  # (..., N, K)
    pp = pair_parameters(pos, vel, params, lay, traffic.perceived)
    visible = _visible(pp.r, params, pp.offdiag, range_m)
    eta_scale = np.where(lay.oth(traffic.cooperative), 1.0, params.passive_factor)
    eta_scale = np.broadcast_to(eta_scale, pair_shape)
    # A sparse layout computes the directions at the avoiding pairs only (compacted): the
    # other pairs' forces are 0 whatever their direction, and each pair's numbers are its
    # own, so the commands are the same.
    compact = not lay.dense and traffic.perceived is None
    if compact:
        with np.errstate(all="ignore"):
            values = potential_values(pp, params, eta_scale, u_max_mps2, visible, range_m)
        empty = np.zeros((*pair_shape[:-1], 0, 3))
        pot = Potential(
            u=values.u,
            u_raw=values.u_raw,
            dominant=values.dominant,
            grad=empty,
            normal=empty,
            active=values.u > 0.0,
        )
    else:
        pot = potential(pp, params, vel, eta_scale, u_max_mps2, visible, range_m)
    avoiding = pot.active & traffic.cooperative[..., :, None]
    if params.ignore_diverging:
        # Diverging beyond rounding: q > guard * d * |D w| (a tangent pair at closest
        # approach, q ~ 0, is still avoided).
        dw = np.sqrt(w_dw(pp, params))
        avoiding &= pp.q <= params.grad_guard * pp.d * dw
    levels = release_levels(traffic, pp, params)
    separated, gap_held = (
        vertical_gap_kept(pp, params, vel, traffic) if params.release_vertical_gap else (None, None)
    )
    plan_pp = _plan_pairs(traffic, pp, params) if params.uses_plan_intent else None
    fade = release(pp, pp, pot.u_raw, visible, params, levels, separated, plan_pp)
    extra_blend = None
    if params.crowd_blend_rad != 0.0 and params.resolver is Resolver.SFF:
        seen = visible.sum(axis=-1) > params.crowd_blend_visible
        crowd = seen[..., :, None] | lay.oth(seen)
        extra_blend = np.where(crowd, params.crowd_blend_rad, 0.0)
    if fade is not None:
        avoiding &= fade > 0.0
    if not avoiding.any():
        # Nobody avoids: every pair force is zero whatever its direction.
        if compact:
            zeros = np.zeros((*pair_shape, 3))
            pot = replace(pot, grad=zeros, normal=zeros)
        return Avoidance(
            force=np.zeros(pos.shape),
            pair_force=np.zeros((*pair_shape, 3)),
            mode=np.full(pair_shape, MODE_NONE, dtype=np.int64),
            pairs=pp,
            potential=pot,
            visible=visible,
            separated=separated,
            gap_held=gap_held,
        )
    if not compact:
        pair_force, mode = _pair_forces(
            pp, pot, lay, traffic, params, u_max_mps2, avoiding, fade, pair_shape, extra_blend
        )
        force = pair_force.sum(axis=-2)  # over the intruders j of each own aircraft i
    else:
        pair_force, mode, normal, grad = _avoiding_pairs_only(
            traffic,
            params,
            u_max_mps2,
            lay,
            pp,
            values,
            eta_scale,
            avoiding,
            fade,
            pair_shape,
            extra_blend,
        )
        force = pair_force.sum(axis=-2)  # the same sums as without compaction
        pot = Potential(
            u=pot.u,
            u_raw=pot.u_raw,
            dominant=pot.dominant,
            grad=grad,
            normal=normal,
            active=pot.active,
        )
    if params.saturation in (Saturation.SUM, Saturation.URGENCY):
        norm = _norm3(force)[..., None]
        cap = u_max_mps2[..., None]
        force = np.where(norm > cap, force * cap / np.where(norm > 0.0, norm, 1.0), force)
    if params.reaim_along is not AlongReaim.NONE and traffic.along_room_mps2 is not None:
        force = reaim_along(
            force,
            pair_force,
            pp,
            traffic.vel_mps,
            traffic.along_room_mps2,
            params,
            traffic.cooperative,
            lay,
        )
    return Avoidance(
        force=force,
        pair_force=pair_force,
        mode=mode,
        pairs=pp,
        potential=pot,
        visible=visible,
        separated=separated,
        gap_held=gap_held,
    )


def reaim_along(
    force_mps2: F64,
    pair_force_mps2: F64,
    pp: PairParameters,
    vel_mps: F64,
    room_mps2: F64,
    params: LogicParams,
    cooperative: B,
    layout: Layout,
) -> F64:
    """Each aircraft's summed force with the along-track part it cannot fly turned across
    its track (``LogicParams.reaim_along``). The excess ``e`` of the along-track part over
    ``[-room[1], room[0]]`` (times ``reaim_share``) is shared among the pairs by their
    forces' along-track parts ``w_j`` (with ``reaim_passive_only``, the passive intruders'
    shares only: the rest stays along the track) and each share turned across the track to
    pair j's side, ``c . (-m_j) / max(|m_j|, m_tie)`` plus the rules of the air's right turn
    ``1 - |m_j| / m_tie`` under ``m_tie`` (``m_j``: where j will be, relative to the own
    aircraft, at the closest point of approach). The horizontal norm is capped at the
    force's own; an aircraft with nothing to turn (or not moving) keeps its force bit for
    bit. The pairs are read at the aircraft with an excess only (any batch shape)."""
    k = pair_force_mps2.shape[-2]
    flat = force_mps2.reshape(-1, 3)
    vel = np.broadcast_to(vel_mps, force_mps2.shape).reshape(-1, 3)
    room = np.broadcast_to(room_mps2, (*force_mps2.shape[:-1], 2)).reshape(-1, 2)
    vx, vy = vel[:, 0], vel[:, 1]
    speed = np.sqrt(vx * vx + vy * vy)
    safe = np.where(speed > 1.0, speed, 1.0)
    tx, ty = vx / safe, vy / safe  # own track; right of it: (ty, -tx)
    fx, fy = flat[:, 0], flat[:, 1]
    f_t = fx * tx + fy * ty
    kept = np.minimum(np.maximum(f_t, -room[:, 1]), room[:, 0])
    excess = (f_t - kept) * params.reaim_share  # signed, along the track
    (rows,) = np.nonzero((excess != 0.0) & (speed > 1.0))
    if rows.size == 0:
        return force_mps2
    tx, ty, fx, fy, f_t, excess = tx[rows], ty[rows], fx[rows], fy[rows], f_t[rows], excess[rows]
    f_c = fx * ty - fy * tx

    def at(a: NDArray[G], extra: tuple[int, ...]) -> NDArray[G]:
        full = np.broadcast_to(a, (*force_mps2.shape[:-1], k, *extra))
        return np.take(full.reshape(-1, k, *extra), rows, axis=0)

    pf = at(pair_force_mps2, (3,))
    r, w = at(pp.r, (3,)), at(pp.w, (3,))
    weight = np.abs(pf[..., 0] * tx[:, None] + pf[..., 1] * ty[:, None])
    total = weight.sum(axis=-1)
    if params.reaim_passive_only:
        weight = np.where(at(layout.oth(cooperative), ()), 0.0, weight)
    mx, my = cpa_offset(r, w)  # j relative to the own aircraft at the CPA
    m_norm = np.sqrt(mx * mx + my * my)
    if params.reaim_miss_h0 > 0.0:
        weight = np.where(m_norm < params.reaim_miss_h0 * params.h0_m, weight, 0.0)
    m_tie = params.reaim_tie_h0 * params.h0_m
    away = -(mx * ty[:, None] - my * tx[:, None]) + np.maximum(m_tie - m_norm, 0.0)
    side = np.where(weight > 0.0, away / np.maximum(m_norm, max(m_tie, 1e-9)), 0.0)
    div = np.where(total > 0.0, total, 1.0)
    share = weight.sum(axis=-1) / div  # of the excess turned
    sense = (weight * side).sum(axis=-1) / div  # share x the mean side of those pairs
    a_t = f_t - excess * share
    a_c = f_c + np.abs(excess) * sense
    norm = np.sqrt(fx * fx + fy * fy)
    size = np.sqrt(a_t * a_t + a_c * a_c)
    shrink = np.where(size > norm, norm / np.where(size > 0.0, size, 1.0), 1.0)
    a_t, a_c = a_t * shrink, a_c * shrink
    turned = share > 0.0
    out = flat.copy()
    out[rows, 0] = np.where(turned, a_t * tx + a_c * ty, fx)
    out[rows, 1] = np.where(turned, a_t * ty - a_c * tx, fy)
    return out.reshape(force_mps2.shape)


def _avoiding_pairs_only(
    traffic: Traffic,
    params: LogicParams,
    u_max_mps2: F64,
    lay: Layout,
    pp: PairParameters,
    values: PotentialValues,
    eta_scale: F64,
    avoiding: B,
    fade: F64 | None,
    pair_shape: tuple[int, ...],
    extra_blend: F64 | None = None,
) -> tuple[F64, I64, F64, F64]:
    """:func:`_pair_forces`, the normals and gradients of a sparse layout's avoiding pairs,
    computed at those pairs only and put back in their slots (0 and ``MODE_NONE``
    elsewhere).

    The avoiding pairs become the "aircraft" of one run with one slot each (their rows;
    a run, not a batch of one-aircraft runs: arrays of fewer axes are faster): row p is
    a copy of its own aircraft, its slot points at a row holding a copy of its intruder:
    one of the rows the intruder owns, or, for an intruder that owns none (a passive
    one, say), a row appended after the pairs' (with no slot in use). Every number of a
    pair is computed from the two aircraft alone, as in the layout, so the values are
    the same, without the padding of the slots (the layout's K is the largest count of
    neighbours, often several times the mean): the pair parameters and the potentials'
    values (``pp``, ``values``, of the whole layout) are read at the avoiding pairs, the
    gradients and directions computed there. The appended rows' pair values are copies
    of the first avoiding pair's (finite; no slot of theirs is in use, their results are
    dropped)."""
    assert lay.index is not None
    k = pair_shape[-1]
    n_all = math.prod(pair_shape[:-1])  # aircraft of the batch
    (flat_pair,) = np.nonzero(avoiding.reshape(-1))
    owner = flat_pair // k
    intruder = np.take(lay.index, flat_pair)
    n_rows = len(owner)
    # A row of each aircraft: one of its own pairs', else (an intruder only) appended.
    row_of = np.full(n_all, -1, dtype=np.int64)
    row_of[owner] = np.arange(n_rows, dtype=np.int64)
    lacking = np.zeros(n_all, dtype=bool)
    lacking[intruder] = True
    lacking &= row_of < 0
    extra_own = np.flatnonzero(lacking)
    n_extra = len(extra_own)
    row_of[extra_own] = np.arange(n_rows, n_rows + n_extra, dtype=np.int64)
    rows = n_rows + n_extra
    own = np.concatenate([owner, extra_own])
    sel = np.concatenate([flat_pair, np.zeros(n_extra, dtype=np.int64)])

    def per_row(a: NDArray[G]) -> NDArray[G]:
        extra = a.shape[len(pair_shape) - 1 :]
        if a.shape[: len(pair_shape) - 1] != pair_shape[:-1]:
            a = np.broadcast_to(a, pair_shape[:-1] + extra)
        return np.take(a.reshape(n_all, *extra), own, axis=0)  # (rows, ...)

    def at_rows(x: NDArray[G]) -> NDArray[G]:
        """Pair array ``x`` (pair_shape, ...) at the rows' pairs: (rows, 1, ...)."""
        extra = x.shape[len(pair_shape) :]
        return np.take(x.reshape(n_all * k, *extra), sel, axis=0).reshape(rows, 1, *extra)

    index = np.arange(rows, dtype=np.int64)
    index[:n_rows] = np.take(row_of, intruder)
    in_use = np.zeros(rows, dtype=bool)
    in_use[:n_rows] = True
    rows_lay = Layout(rows, index=index[:, None], valid=in_use[:, None])
    vel_rows = per_row(traffic.vel_mps)
    t_rows = Traffic(
        pos_m=per_row(traffic.pos_m),
        vel_mps=vel_rows,
        acc_mps2=per_row(traffic.acc_mps2),
        cooperative=per_row(traffic.cooperative),
        address=per_row(traffic.address),
        plan_vel_mps=None if traffic.plan_vel_mps is None else per_row(traffic.plan_vel_mps),
    )
    # The float pair scalars and planes, read at the rows' pairs with one gather (each a
    # contiguous (rows, 1) plane of the result).
    scalars = [pp.d2, pp.q, pp.p_own, pp.p_oth, values.u_raw, values.u, eta_scale]
    if pp.wdw is not None:
        scalars.append(pp.wdw)
    if fade is not None:
        scalars.append(np.broadcast_to(fade, pair_shape))
    if extra_blend is not None:
        scalars.append(extra_blend)
    parts = [*values.p_all, *values.x, *values.terms, *scalars]
    got = np.take(np.stack(parts).reshape(len(parts), n_all * k), sel, axis=1)
    got = got.reshape(len(parts), rows, 1)
    p_all_r, x_r, terms_r = got[0:3], got[3:6], got[6:9]
    d2_r, q_r, p_own_r, p_oth_r, u_raw_r, u_r, eta_r = got[9:16]
    wdw_r = None if pp.wdw is None else got[16]
    n_tail = (fade is not None) + (extra_blend is not None)
    fade_r = None if fade is None else got[len(parts) - n_tail]
    blend_r = None if extra_blend is None else got[-1]
    pp_r = PairParameters(
        r=at_rows(pp.r),
        w=at_rows(pp.w),
        dr=at_rows(pp.dr),
        d2=d2_r,
        d=p_all_r[DIST],  # (the planes hold tau, s, d themselves)
        q=q_r,
        p_own=p_own_r,
        p_oth=p_oth_r,
        tau=p_all_r[TAU],
        s=p_all_r[S],
        s_own_active=at_rows(pp.s_own_active),
        offdiag=rows_lay.offdiag,
        layout=rows_lay,
        vel_oth=at_rows(pp.vel_oth),
        wdw=wdw_r,
    )
    v_r = PotentialValues(
        p_all=p_all_r,
        x=x_r,
        terms=terms_r,
        dominant=at_rows(values.dominant),
        u_raw=u_raw_r,
        u=u_r,
    )
    with np.errstate(all="ignore"):
        grad_r, normal_r = potential_gradients(pp_r, params, vel_rows, eta_r, v_r)
    pot_r = Potential(
        u=v_r.u,
        u_raw=v_r.u_raw,
        dominant=v_r.dominant,
        grad=grad_r,
        normal=normal_r,
        active=v_r.u > 0.0,
    )
    force_r, mode_r = _pair_forces(
        pp_r,
        pot_r,
        rows_lay,
        t_rows,
        params,
        per_row(u_max_mps2),
        rows_lay.offdiag,
        fade_r,
        (rows, 1),
        blend_r,
    )

    def put(values: NDArray[G], dtype: type) -> NDArray[G]:
        extra = values.shape[2:]
        out: NDArray[G] = np.zeros((n_all * k, *extra), dtype=dtype)  # (0 is MODE_NONE too)
        out[flat_pair] = values[:n_rows, 0]
        return out.reshape(*pair_shape, *extra)

    assert MODE_NONE == 0
    return (
        put(force_r, np.float64),
        put(mode_r, np.int64),
        put(pot_r.normal, np.float64),
        put(pot_r.grad, np.float64),
    )


def _pair_forces(
    pp: PairParameters,
    pot: Potential,
    lay: Layout,
    traffic: Traffic,
    params: LogicParams,
    u_max_mps2: F64,
    avoiding: B,
    fade: F64 | None,
    pair_shape: tuple[int, ...],
    extra_blend: F64 | None = None,
) -> tuple[F64, I64]:
    """The force on each own aircraft due to each intruder of its slots, and its mode
    (``MODE_NONE`` where it does not avoid)."""
    vel = traffic.vel_mps
    level_speed = np.zeros(pair_shape)
    if params.resolver is Resolver.NONE:
        unit = np.zeros((*pair_shape, 3))
        mode = np.full(pair_shape, MODE_NONE, dtype=np.int64)
    elif params.resolver is Resolver.REPULSIVE:
        unit = -pot.normal
        mode = np.full(pair_shape, MODE_REPULSIVE, dtype=np.int64)
    else:
        dirs = sliding_directions(
            pot.normal,
            pp.r,
            vel,
            traffic.acc_mps2,
            traffic.cooperative,
            traffic.address,
            params,
            lay,
            None if traffic.perceived is None else pp.vel_oth,
            None if traffic.perceived is None else traffic.perceived.acc_mps2,
            traffic.plan_vel_mps if params.passive_miss_by_plan else None,
        )
        unit, mode, level_speed = dirs.unit, dirs.mode, dirs.level_speed_mps
        adaptive = params.adaptive_blend_rad != 0.0 or params.passive_adaptive_blend_rad != 0.0
        if params.repulsive_blend_rad != 0.0 or adaptive or extra_blend is not None:
            # Flee horizontally (along -grad U, or away along the line of sight: ``flee_by``),
            # in the horizontal modes only.
            flee = -pp.r if params.flee_by is FleeBy.LOS else -pot.normal
            flee[..., 2] = 0.0
            fx, fy = flee[..., 0], flee[..., 1]
            norm = np.sqrt(fx * fx + fy * fy + 0.0)[..., None]  # |flee| (z component 0)
            flee = np.where(norm > 1e-9, flee / np.where(norm > 1e-9, norm, 1.0), 0.0)
            angle = np.full(pair_shape, params.repulsive_blend_rad)
            if adaptive:
                mean = vel[..., :, None, :2] + pp.vel_oth[..., :2]
                mnorm = np.linalg.norm(mean, axis=-1)
                lh = unit[..., :2]
                align = np.abs(np.einsum("...ijk,...ijk->...ij", lh, mean)) / np.where(
                    mnorm > 1e-6, mnorm, 1.0
                )
                gain = params.adaptive_blend_rad + np.where(
                    lay.oth(traffic.cooperative), 0.0, params.passive_adaptive_blend_rad
                )
                angle = angle + gain * np.where(mnorm > 1e-6, align, 0.0)
            elif extra_blend is None:
                angle = angle[..., :1, :1]  # one angle for all pairs: its cosine broadcasts
            if extra_blend is not None:
                angle = angle + extra_blend
            c, s = np.cos(angle)[..., None], np.sin(angle)[..., None]
            horizontal = (mode != MODE_LEVEL_OFF)[..., None]
            slide = unit
            unit = np.where(horizontal, c * unit + s * flee, unit)
            if params.sign_by is SignBy.MISS or params.passive_by_miss:
                unit = _not_towards_the_miss(unit, slide, pp, lay, traffic, params, horizontal)
    magnitude = pot.u
    if params.resolver is Resolver.SFF and params.level_off is LevelOff.VERTICAL:
        # Cap per cycle: a level-off force never exceeds what cancels the vertical
        # speed being levelled off within the vertical time constant (shared data:
        # both aircraft of a pair compute the same cap).
        # The climber's vertical speed only: the aircraft that receives the opposite
        # force never feeds its own induced motion back into the cap.
        cap = level_speed / params.att_vs_time_constant_s
        magnitude = np.where(mode == MODE_LEVEL_OFF, np.minimum(pot.u, cap), pot.u)
    if params.saturation is Saturation.URGENCY:
        raw = np.minimum(pot.u_raw, params.raw_cap_factor * u_max_mps2[..., :, None])
        magnitude = np.where(mode == MODE_LEVEL_OFF, magnitude, raw)
    if fade is not None:
        magnitude = magnitude * fade
    pair_force = np.where(avoiding[..., None], unit * magnitude[..., None], 0.0)
    return pair_force, np.where(avoiding, mode, MODE_NONE)


def _not_towards_the_miss(
    unit: F64, slide: F64, pp: PairParameters, lay: Layout, traffic: Traffic,
    params: LogicParams, horizontal: B,
) -> F64:  # fmt: skip
    """Full responsibility kept by the flee share: where a pair signed by the predicted miss
    (``passive_by_miss``: the passive intruders; ``sign_by = "miss"``: every pair) has a
    blended direction with a component towards where the intruder will be at the
    horizontal closest point of approach (the sliding part never has: its side is chosen
    so), that component is removed and the direction renormalised (the sliding direction
    itself if nothing is left). Deep inside the protection volume, 7 s before the closest
    approach, the flee share away from the intruder's present position can point towards
    its position at the closest approach (the property test found it). Odd in (i, j) as
    the rest: ``m`` and the direction both change sign. With ``passive_miss_by_plan`` the
    miss against a passive intruder is the own plan's, as its side is."""
    w = pp.w
    if params.passive_miss_by_plan and traffic.plan_vel_mps is not None:
        coop = lay.oth(traffic.cooperative)[..., None]
        w = np.where(coop, w, pp.vel_oth - traffic.plan_vel_mps[..., :, None, :])
    mx, my = cpa_offset(pp.r, w)  # j relative to i at the CPA
    m_norm = np.sqrt(mx * mx + my * my)
    safe = np.where(m_norm > 1.0, m_norm, 1.0)
    mx, my = mx / safe, my / safe
    along = unit[..., 0] * mx + unit[..., 1] * my
    by_miss = np.ones(along.shape, dtype=bool)
    if params.sign_by is not SignBy.MISS:
        by_miss = np.broadcast_to(~lay.oth(traffic.cooperative), along.shape)
    fix = horizontal[..., 0] & by_miss & (along > 0.0) & (m_norm > 1.0)
    if not fix.any():
        return unit
    px, py = unit[..., 0] - along * mx, unit[..., 1] - along * my
    p_norm = np.sqrt(px * px + py * py)
    ok = p_norm > 1e-9
    scale = np.where(ok, 1.0 / np.where(ok, p_norm, 1.0), 0.0)
    fixed = np.stack([px * scale, py * scale, np.zeros(along.shape)], axis=-1)
    fixed = np.where(ok[..., None], fixed, slide)
    return np.where(fix[..., None], fixed, unit)


# Below this vertical speed an aircraft counts as level (no levelling off to predict).
LEVEL_VS_MPS = 0.1


@dataclass(frozen=True, slots=True)
class Levels:
    """When each aircraft of every pair levels off at its broadcast target altitude, as
    the own aircraft sees it (s from now; inf: it does not, on the prediction), and the
    vertical speeds it levels off from: (..., N, 1) for the own aircraft, (..., N, K) for
    the intruder of each slot."""

    t_own_s: F64
    t_oth_s: F64
    vz_own_mps: F64
    vz_oth_mps: F64


def level_times(z_m: F64, vz_mps: F64, intent_alt_m: F64) -> F64:
    """Time until each aircraft reaches its target altitude ``intent_alt_m`` at its
    present vertical speed: finite only when it climbs or descends towards it; inf when it
    is level, moves away from it or broadcasts none (NaN)."""
    dz = intent_alt_m - z_m
    with np.errstate(invalid="ignore", divide="ignore"):
        toward = (dz * vz_mps > 0.0) & (np.abs(vz_mps) > LEVEL_VS_MPS)
        return np.where(toward, dz / np.where(toward, vz_mps, 1.0), np.inf)


def intent_levels(traffic: Traffic, pp: PairParameters) -> Levels | None:
    """The :class:`Levels` of every pair from the broadcast target altitudes of
    ``traffic`` (None without intent). With the truth, the intruder's values are its own
    (read through the layout), so that (i, j) and (j, i) see the same two times; with
    surveillance, the intruder's level time is from its track (position, velocity)."""
    intent = traffic.intent_alt_m
    if intent is None:
        return None
    lay = pp.layout
    z, vz = traffic.pos_m[..., 2], traffic.vel_mps[..., 2]
    t = level_times(z, vz, intent)
    if traffic.perceived is None:
        t_oth, vz_oth = lay.oth(t), lay.oth(vz)
    else:
        z_oth = traffic.pos_m[..., :, None, 2] + pp.r[..., 2]
        vz_oth = pp.vel_oth[..., 2]
        t_oth = level_times(z_oth, vz_oth, lay.oth(intent))
    shape = pp.d.shape
    return Levels(
        t_own_s=t[..., :, None],
        t_oth_s=np.broadcast_to(t_oth, shape),
        vz_own_mps=vz[..., :, None],
        vz_oth_mps=np.broadcast_to(vz_oth, shape),
    )


def release_levels(traffic: Traffic, pp: PairParameters, params: LogicParams) -> Levels | None:
    """The level-off times the release predicts each pair's miss with: the broadcast
    intent (``use_intent``), and at most ``release_vertical_horizon_s`` of climb or descent
    for any aircraft moving vertically (None: the straight lines)."""
    levels = intent_levels(traffic, pp) if params.use_intent else None
    h = params.release_vertical_horizon_s
    if h <= 0.0:
        return levels
    lay = pp.layout
    vz = traffic.vel_mps[..., 2]
    vz_oth = lay.oth(vz) if traffic.perceived is None else pp.vel_oth[..., 2]
    shape = pp.d.shape
    t_own = np.where(np.abs(vz) > LEVEL_VS_MPS, h, np.inf)[..., :, None]
    t_oth = np.broadcast_to(np.where(np.abs(vz_oth) > LEVEL_VS_MPS, h, np.inf), shape)
    if levels is None:
        return Levels(
            t_own_s=t_own,
            t_oth_s=t_oth,
            vz_own_mps=vz[..., :, None],
            vz_oth_mps=np.broadcast_to(vz_oth, shape),
        )
    return replace(
        levels,
        t_own_s=np.minimum(levels.t_own_s, t_own),
        t_oth_s=np.minimum(levels.t_oth_s, t_oth),
    )


def predicted_miss2(pp: PairParameters, params: LogicParams, levels: Levels | None = None) -> F64:
    """(N, K) squared scaled miss distance of every pair: the minimum over t >= 0 of
    ``d(t)^2``, on straight lines (``sqrt(d^2 - q^2 / (w^T D w))`` for a closing pair,
    ``d`` for a parting one), or with ``levels``, each aircraft flying straight until it
    levels off at its target altitude and level after (three pieces, each a quadratic in
    t, minimised in closed form). Symmetric in (i, j), bit for bit, with the truth."""
    if levels is None:
        wdw = w_dw(pp, params)
        closing = (pp.q < 0.0) & (wdw > 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(closing, pp.d2 - pp.q * pp.q / np.where(closing, wdw, 1.0), pp.d2)
    rho2 = params.rho**2
    rx, ry, rz = pp.r[..., 0], pp.r[..., 1], pp.r[..., 2]
    wx, wy, wz = pp.w[..., 0], pp.w[..., 1], pp.w[..., 2]
    t_a = np.minimum(levels.t_own_s, levels.t_oth_s)
    t_b = np.maximum(levels.t_own_s, levels.t_oth_s)
    # The relative vertical speed once the first one is level.
    wz1 = np.where(
        levels.t_own_s < levels.t_oth_s,
        levels.vz_oth_mps,
        np.where(levels.t_oth_s < levels.t_own_s, -levels.vz_own_mps, 0.0),
    )
    fa, fb = np.isfinite(t_a), np.isfinite(t_b)
    ta, tb = np.where(fa, t_a, 0.0), np.where(fb, t_b, 0.0)
    z_a = rz + wz * ta
    z_b = z_a + wz1 * (tb - ta)

    def piece(t0: F64 | float, length: F64 | float, z0: F64, vz: F64 | float) -> F64:
        px, py = rx + wx * t0, ry + wy * t0
        a = wx * wx + wy * wy + rho2 * vz * vz
        b = px * wx + py * wy + rho2 * z0 * vz
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.where(a > 0.0, -b / np.where(a > 0.0, a, 1.0), 0.0)
        u = np.minimum(np.maximum(u, 0.0), length)
        qx, qy, qz = px + wx * u, py + wy * u, z0 + vz * u
        return qx * qx + qy * qy + rho2 * qz * qz

    with np.errstate(invalid="ignore"):
        best = piece(0.0, t_a, rz, wz)
        best = np.minimum(best, np.where(fa, piece(ta, t_b - t_a, z_a, wz1), np.inf))
        best = np.minimum(best, np.where(fb, piece(tb, np.inf, z_b, 0.0), np.inf))
    return best


def _plan_pairs(traffic: Traffic, pp: PairParameters, params: LogicParams) -> PairParameters:
    """The pairs at their present positions (``pp.r``: the truth or each receiver's
    tracks) flying as their plans ask (``traffic.intent_vel_mps``, broadcast by the
    cooperative aircraft; a passive aircraft's plan is its present velocity), with what
    :func:`predicted_miss2` reads (d^2, q, w^T D w). (j, i) has ``-r`` and ``-w``: the
    same d^2, q and w^T D w bit for bit. Without any broadcast plan (``intent_vel_mps``
    None), every plan is the present velocity: ``pp`` itself."""
    if traffic.intent_vel_mps is None:
        return pp
    lay = pp.layout
    coop = traffic.cooperative[..., None]
    own = np.where(coop, traffic.intent_vel_mps, traffic.vel_mps)
    if traffic.perceived is None:
        oth = lay.oth3(own)
    else:
        # A broadcast plan where one is (the cooperative intruder's), else its track.
        oth = np.where(lay.oth(traffic.cooperative)[..., None], lay.oth3(own), pp.vel_oth)
    w = oth - own[..., :, None, :]
    rx, ry, drz = pp.r[..., 0], pp.r[..., 1], pp.dr[..., 2]
    wx, wy, wz = w[..., 0], w[..., 1], w[..., 2]
    q = dot3(rx, ry, drz, wx, wy, wz)
    wdw = dot3(wx, wy, wz * scale_vector(params)[2], wx, wy, wz)
    return replace(pp, w=w, q=q, vel_oth=oth, wdw=wdw)


def vertical_gap_kept(
    pp: PairParameters, params: LogicParams, vel_mps: F64, traffic: Traffic | None = None
) -> tuple[B, B]:
    """(N, K) pairs whose straight-line prediction keeps them at least v0 apart
    vertically (to ``SEPARATION_TOLERANCE_M``) over the whole time they are within
    ``max(release_miss_high, 1) * h0`` horizontally (from now on; a pair never that near
    horizontally is not one: the miss release is for it), and those with the pairs at
    least v0 apart now that will be within that window (whose gap nobody may close:
    :func:`vertical_gap_hold`). The vertical gap is linear in time, so the window's two
    ends decide. Symmetric in (i, j) bit for bit: (j, i) has ``-r``, ``-w``, the same
    window and the opposite gaps."""
    rx, ry, rz = pp.r[..., 0], pp.r[..., 1], pp.r[..., 2]
    wx, wy, wz = pp.w[..., 0], pp.w[..., 1], pp.w[..., 2]
    h = max(params.release_miss_high, 1.0) * params.h0_m
    a = wx * wx + wy * wy
    b = rx * wx + ry * wy
    c = rx * rx + ry * ry - h * h
    disc = b * b - a * c
    moving = a > 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.sqrt(np.maximum(disc, 0.0))
        t_in = np.where(moving, (-b - root) / np.where(moving, a, 1.0), 0.0)
        t_out = np.where(moving, (-b + root) / np.where(moving, a, 1.0), np.inf)
    # Within the horizontal window at some time from now on: now inside, or entering.
    near = np.where(moving, (disc > 0.0) & (t_out > 0.0), c < 0.0)
    t_in = np.maximum(t_in, 0.0)
    gap = params.v0_m - SEPARATION_TOLERANCE_M
    near &= pp.offdiag
    if params.release_gap_on_plan:
        # The altitude bands of the two plans at least v0 apart, however near they come
        # horizontally (far traffic at other levels is no crowd either); held, within the
        # window, against them and against traffic bound for a level v0 away.
        assert traffic is not None
        apart, bound_apart = _plan_bands_apart(traffic, pp, params, gap)
        separated = pp.offdiag & apart
        soon = near
        if params.release_gap_hold_s > 0.0:
            soon = near & (t_in <= params.release_gap_hold_s)
        return separated, (separated | bound_apart) & soon
    z_in = rz + wz * t_in
    # A window without end (no horizontal motion): kept apart only if not closing.
    z_out = np.where(np.isfinite(t_out), rz + wz * np.where(np.isfinite(t_out), t_out, 0.0), rz)
    stays = np.isfinite(t_out) | (rz * wz >= 0.0)
    same_side = ((z_in >= gap) & (z_out >= gap)) | ((z_in <= -gap) & (z_out <= -gap))
    separated = near & stays & same_side
    if params.release_gap_level_mps > 0.0:
        # Both level (the own vertical speed, and the intruder's as the own sees it).
        level = params.release_gap_level_mps
        own_level = np.abs(vel_mps[..., :, None, 2]) <= level
        separated &= own_level & (np.abs(pp.vel_oth[..., 2]) <= level)
    return separated, separated | (near & (np.abs(rz) >= gap))


def _plan_bands_apart(
    traffic: Traffic, pp: PairParameters, params: LogicParams, gap: float
) -> tuple[B, B]:
    """(N, K) pairs whose plans' altitude bands are at least ``gap`` apart: each
    aircraft's band spans its present altitude and its broadcast target altitude
    (``Traffic.intent_alt_m``: where its present climb or descent ends), and it must be
    level (``release_gap_level_mps``, at least ``LEVEL_VS_MPS``) or moving towards its
    target (then its band goes on ``release_gap_capture_m`` beyond the target: the
    capture's overshoot); an aircraft broadcasting no target (NaN, or no intent at all)
    or moving out of its band is nobody's pair here. And the pairs at least ``gap``
    apart now whose targets are at least ``gap`` apart the same way round (where each
    aircraft is bound for, whatever it does now: an aircraft that leaves its level to
    avoid a third one is still bound back to it). Symmetric in (i, j) bit for bit: (j, i)
    compares the same differences."""
    lay = pp.layout
    z, vz = traffic.pos_m[..., 2], traffic.vel_mps[..., 2]
    target = traffic.intent_alt_m if traffic.intent_alt_m is not None else np.full_like(z, np.nan)
    level = max(params.release_gap_level_mps, LEVEL_VS_MPS)
    capture = params.release_gap_capture_m

    def band(z_m: F64, vz_mps: F64, target_m: F64) -> tuple[F64, F64, B]:
        still = np.abs(vz_mps) <= level
        ok = np.isfinite(target_m) & (still | ((target_m - z_m) * vz_mps > 0.0))
        t = np.where(ok, target_m, z_m)
        # A climb or descent may overshoot its capture: the band goes on beyond it.
        t = t + np.where(still, 0.0, np.sign(vz_mps) * capture)
        return np.minimum(z_m, t), np.maximum(z_m, t), ok

    lo, hi, ok = band(z, vz, target)
    target_oth = lay.oth(target)
    if traffic.perceived is None:
        lo_oth, hi_oth, ok_oth = lay.oth(lo), lay.oth(hi), lay.oth(ok)
    else:
        z_oth = z[..., :, None] + pp.r[..., 2]
        lo_oth, hi_oth, ok_oth = band(z_oth, pp.vel_oth[..., 2], target_oth)
    lo_own, hi_own = lo[..., :, None], hi[..., :, None]
    apart = (lo_oth - hi_own >= gap) | (lo_own - hi_oth >= gap)
    rz = pp.r[..., 2]
    with np.errstate(invalid="ignore"):
        bound_apart = (np.abs(rz) >= gap) & (
            (target_oth - target[..., :, None]) * np.sign(rz) >= gap
        )
    return apart & ok[..., :, None] & ok_oth, bound_apart


def release(
    pp: PairParameters,
    judged: PairParameters,
    u_raw: F64,
    visible: B,
    params: LogicParams,
    levels: Levels | None = None,
    separated: B | None = None,
    plan: PairParameters | None = None,
) -> F64 | None:
    """(N, N) factor on each pair's force (:func:`release_fade` of the pairs ``judged``,
    the actual ones or as if flying level; ``levels``: with the intent), 1 for pairs in a
    crowd when ``release_isolated_only`` (with ``plan``, the pairs as their plans fly
    them: :func:`_plan_pairs`, the larger of the two fades there), 0 for the pairs
    ``separated`` (kept apart vertically: :func:`vertical_gap_kept`, crowd or not; they
    are nobody's threat); None when the release is off. Symmetric in (i, j)."""
    if separated is not None:
        rest = release(pp, judged, u_raw, visible & ~separated, params, levels, None, plan)
        return np.where(separated, 0.0, 1.0 if rest is None else rest)
    fade = release_fade(judged, params, levels)
    if fade is None or not params.release_isolated_only:
        return fade
    # Only a pair alone: neither aircraft has another threat (judged alike by both, from
    # the same picture). In a crowd, a pair released on its prediction is pushed back
    # into conflict by the forces of the others.
    threat = (u_raw > 0.0) & visible & pp.offdiag
    if params.ignore_diverging:
        # Not diverging beyond rounding, as the avoidance itself judges it: a pair flying
        # alike (w ~ 0, q the rounding of the positions) is not in or out of the crowd by
        # the sign of that rounding (a translation of 3 m flipped it: the property test).
        threat &= pp.q <= params.grad_guard * pp.d * np.sqrt(w_dw(pp, params))
    plan_fade = None if plan is None else release_fade(plan, params)
    if params.crowd_by_miss or (params.crowd_by_plan_miss and plan is not None):
        conflict = fade > 0.0  # only traffic it will conflict with
        if plan_fade is not None and params.crowd_by_plan_miss:
            conflict |= plan_fade > 0.0  # ... as it flies now or on the plans
        threat &= conflict
    count = threat.sum(axis=-1)
    others_own = count[..., :, None] - threat
    others_oth = pp.layout.oth(count) - pp.layout.transpose(threat)
    crowd = (others_own > 0) | (others_oth > 0)
    lo, hi = params.release_crowd_miss_low, params.release_crowd_miss_high
    if hi > lo:
        # The crowd's own release, with its wider margin.
        crowd_fade = release_fade(
            judged, replace(params, release_miss_low=lo, release_miss_high=hi), levels
        )
        assert crowd_fade is not None
        return np.where(crowd, crowd_fade, fade)
    if plan_fade is not None and params.release_crowd_on_plan:
        # Released in a crowd only if it misses on the plans too.
        return np.where(crowd, np.maximum(fade, plan_fade), fade)
    return np.where(crowd, 1.0, fade)


def release_fade(
    pp: PairParameters, params: LogicParams, levels: Levels | None = None
) -> F64 | None:
    """(N, N) factor on each pair's force from its predicted miss distance (see
    ``LogicParams.release_miss_low``), symmetric in (i, j); None when the release is off.

    The miss is :func:`predicted_miss2`'s: the scaled distance at the closest point of
    approach of the straight-line prediction, or with ``levels`` of the prediction where
    each aircraft levels off at its broadcast target altitude.
    """
    lo, hi = params.release_miss_low, params.release_miss_high
    if hi <= lo:
        return None
    miss = np.sqrt(np.maximum(predicted_miss2(pp, params, levels), 0.0))
    return np.clip((hi * params.h0_m - miss) / ((hi - lo) * params.h0_m), 0.0, 1.0)


def vertical_band(
    accel_mps2: F64,
    traffic: Traffic,
    plan: Plan,
    params: LogicParams,
    avo: Avoidance,
    held: B | None = None,
) -> F64:
    """The commands with their vertical part clipped so that the vertical speed they lead
    to keeps the aircraft within ``params.vertical_band_m`` of the altitudes its plan
    spans (between the route's start and the planned profile now): an avoidance climbs or
    descends at most that far beyond what the plan itself flies, is held at the edge, and
    returns when the attraction takes it back. Holding level while the plan climbs stays
    inside (it never goes further from the start than the plan), so the band never drives
    an aircraft towards a threat it holds for. The edge is approached at the altitude
    gain (plus the plan's own rate where the plan is the edge); beyond it the excursion
    stops growing and the attraction brings the aircraft back."""
    if params.vertical_band_m <= 0.0 or plan.planned_alt_m is None or plan.start_alt_m is None:
        return accel_mps2
    z = traffic.pos_m[..., 2]
    vz = traffic.vel_mps[..., 2]
    z_plan = plan.planned_alt_m
    # The planned profile's vertical speed now (as Routes flies it).
    vz_plan = desired_vertical_speed(plan.target_m[..., 2] - z_plan, plan.planned_vs_mps, params)
    gain = params.att_alt_gain_per_s
    band: F64 | float = params.vertical_band_m
    on_plan: B | bool = params.vertical_band_on_plan in (BandOnPlan.ALL, BandOnPlan.HOLD)
    if params.vertical_band_on_plan is BandOnPlan.UNHELD:
        on_plan = True if held is None else ~held
    if params.vertical_band_max_threats > 0:
        threat = (avo.potential.u_raw > 0.0) & avo.visible & (avo.pairs.q <= 0.0)
        if avo.separated is not None:
            threat &= ~avo.separated
        if params.crowd_by_miss:
            fade = release_fade(avo.pairs, params)
            if fade is not None:
                threat &= fade > 0.0
        crowd = threat.sum(axis=-1) > params.vertical_band_max_threats
        wide_crowd = params.vertical_band_crowd_m if params.vertical_band_crowd_m > 0.0 else np.inf
        band = np.where(crowd, wide_crowd, params.vertical_band_m)
        if params.vertical_band_on_plan is BandOnPlan.CROWD:
            on_plan = crowd
    if params.vertical_band_max_visible > 0:
        # An aircraft that sees more traffic than that (within the detection range, threat
        # or not) gets the wider band, or none.
        seen = avo.visible.sum(axis=-1) > params.vertical_band_max_visible
        wide = params.vertical_band_seen_m if params.vertical_band_seen_m > 0.0 else np.inf
        band = np.where(seen, np.maximum(band, wide), band)
        if params.vertical_band_on_plan is BandOnPlan.CROWD and wide < np.inf:
            on_plan = on_plan | seen
    z0 = plan.start_alt_m
    # The band's edges, and how fast they move (with the plan where it is the outer one;
    # around the planned profile now, both edges move with it). Beyond an edge the band
    # only stops the excursion from growing: the way back is the attraction's (a band
    # that appears as a crowd thins never forces a dive through it).
    hi = np.where(on_plan, z_plan, np.maximum(z0, z_plan)) + band
    lo = np.where(on_plan, z_plan, np.minimum(z0, z_plan)) - band
    vs_hi = np.where(on_plan | (z_plan > z0), vz_plan, 0.0) + gain * np.maximum(hi - z, 0.0)
    vs_lo = np.where(on_plan | (z_plan < z0), vz_plan, 0.0) + gain * np.minimum(lo - z, 0.0)
    if params.vertical_band_on_plan is BandOnPlan.HOLD:
        # The start's side never asks for more than a hold.
        vs_hi = np.where(z0 > z_plan, np.maximum(vs_hi, 0.0), vs_hi)
        vs_lo = np.where(z0 < z_plan, np.minimum(vs_lo, 0.0), vs_lo)
    t = params.att_vs_time_constant_s
    az = np.clip(accel_mps2[..., 2], (vs_lo - vz) / t, (vs_hi - vz) / t)
    out = accel_mps2.copy()
    out[..., 2] = az
    return out


def commands(
    traffic: Traffic,
    plan: Plan,
    params: LogicParams,
    u_max_mps2: F64,
    range_m: F64 | None = None,
    layout: Layout | None = None,
) -> tuple[F64, Avoidance]:
    """The acceleration command of every aircraft, ``a_i = F_att + sum_j F_ij`` (a batch
    of runs and the pair ``layout`` as in :func:`avoidance`; the baselines are dense
    only)."""
    course = None
    by_plan = params.passive_miss_by_plan or params.uses_plan_intent
    if by_plan and params.resolver is Resolver.SFF:
        # The attraction's course, once: for the attraction and for the plan's velocity.
        course = attraction_direction(
            traffic.pos_m,
            traffic.vel_mps,
            plan.target_m,
            plan.has_target,
            params,
            plan.leg_start_m,
        )
        planned = np.concatenate(
            [course * plan.speed_mps[..., None], traffic.vel_mps[..., 2:3]], axis=-1
        )
        if params.passive_miss_by_plan:
            traffic = replace(traffic, plan_vel_mps=planned)
        if params.uses_plan_intent:
            if params.release_plan_vertical:
                vz_plan = desired_vertical_speed(
                    plan.target_m[..., 2] - traffic.pos_m[..., 2], plan.planned_vs_mps, params
                )
                planned = np.concatenate([planned[..., :2], vz_plan[..., None]], axis=-1)
            traffic = replace(traffic, intent_vel_mps=planned)

    def attraction(p: LogicParams) -> F64:
        return attractive_force(
            traffic.pos_m,
            traffic.vel_mps,
            plan.target_m,
            plan.has_target,
            plan.speed_mps,
            plan.planned_vs_mps,
            p,
            plan.leg_start_m,
            course,
        )

    att = attraction(params)
    if params.resolver in (Resolver.MVP, Resolver.VO):
        if layout is not None and not layout.dense:
            raise ValueError("the mvp and vo baselines take the dense pair layout only")
        return baseline(traffic, plan, att, params, u_max_mps2, range_m)
    avo = avoidance(traffic, params, u_max_mps2, range_m, layout)
    att_max: F64 | float = params.att_accel_max_mps2
    att_avoiding: F64 | float = params.att_accel_avoiding_mps2
    if params.att_crowd_accel_max_mps2 > 0.0 and params.resolver is Resolver.SFF:
        seen = avo.visible.sum(axis=-1) > params.crowd_blend_visible
        if seen.any():
            crowd = replace(params, att_accel_max_mps2=params.att_crowd_accel_max_mps2)
            att_crowd = attraction(crowd)
            att = np.where(seen[..., None], att_crowd, att)
            att_max = np.where(seen, params.att_crowd_accel_max_mps2, att_max)
            att_avoiding = np.where(seen, params.att_crowd_accel_avoiding_mps2, att_avoiding)
    if (
        params.att_accel_avoiding_mps2 < params.att_accel_max_mps2
        and params.resolver is not Resolver.NONE
    ):
        threat = np.where(avo.pair_force.any(axis=-1), avo.potential.u, 0.0).max(axis=-1)
        level = np.clip(threat / u_max_mps2, 0.0, 1.0)
        cap = att_max - level * (att_max - att_avoiding)
        norm = _norm3(att)
        att = att * np.where(norm > cap, cap / np.where(norm > 0.0, norm, 1.0), 1.0)[..., None]
    held = None
    if (
        params.hold_level_when_threatened
        and params.resolver is not Resolver.NONE
        and (avo.mode != MODE_NONE).any()  # else no aircraft is threatened
    ):
        dz = avo.pairs.r[..., 2]  # z_j - z_i
        near = (np.abs(dz) < params.hold_level_band_m) & (np.abs(dz) >= params.hold_level_floor_m)
        vz = traffic.vel_mps[..., 2]
        if params.hold_level_closure_mps > 0.0:
            # Closing rates towards the threat (positive: the gap shrinks), from the demanded
            # vertical speed (the attraction's, before any hold) and from the present one.
            # The present rate is -w_z (own minus threat); the demanded one adds the
            # attraction's change of vertical speed, a_z T.
            rel = -avo.pairs.w[..., 2]
            change = att[..., :, None, 2] * params.att_vs_time_constant_s
            side = np.sign(dz)
            cut = params.hold_level_closure_mps
            moving = (side * (rel + change) > cut) | (side * rel > cut)
        else:
            moving = (dz * att[..., :, None, 2] > 0.0) | (dz * vz[..., :, None] > 0.0)
        if params.hold_level_miss_h0 > 0.0:
            # The predicted miss (scaled distance at the closest point of approach of the
            # straight lines, within ``split_cpa_horizon_s``), climbing or descending as
            # demanded and held level.
            r, w = avo.pairs.r, avo.pairs.w
            rho2 = params.rho * params.rho
            own = vz[..., :, None]
            demanded = own + att[..., :, None, 2] * params.att_vs_time_constant_s
            w_on = w[..., 2] + own - demanded
            w_held = w[..., 2] + own
            wh2 = w[..., 0] * w[..., 0] + w[..., 1] * w[..., 1]
            rwh = r[..., 0] * w[..., 0] + r[..., 1] * w[..., 1]
            rh2 = r[..., 0] * r[..., 0] + r[..., 1] * r[..., 1]

            def miss2(wz: F64) -> F64:
                ww = wh2 + rho2 * wz * wz
                rw = rwh + rho2 * r[..., 2] * wz
                tc = np.clip(-rw / np.where(ww > 0.0, ww, 1.0), 0.0, params.split_cpa_horizon_s)
                tc = np.where(ww > 0.0, tc, 0.0)
                dz = r[..., 2] + wz * tc
                return rh2 + 2.0 * rwh * tc + wh2 * tc * tc + rho2 * dz * dz

            m_on, m_held = miss2(w_on), miss2(w_held)
            limit = (params.hold_level_miss_h0 * params.h0_m) ** 2
            moving &= (m_on < limit) & (m_held > m_on)
        toward = ((avo.mode != MODE_NONE) & near & moving).any(axis=-1)
        toward &= traffic.cooperative
        held = toward
        hold = -traffic.vel_mps[..., 2] / params.att_vs_time_constant_s
        # The vertical-speed demand towards the threat is clamped to level flight.
        att = att.copy()
        att[..., 2] = np.where(toward, hold, att[..., 2])
    if params.vertical_split_rate_mps > 0.0 and params.resolver is Resolver.SFF:
        sense, splitting = vertical_split(traffic, avo, params, u_max_mps2, range_m)
        if splitting.any():
            vz = traffic.vel_mps[..., 2]
            target = sense * params.vertical_split_rate_mps
            if params.split_room_m > 0.0:
                lo, hi = _split_room(avo, params)
                target = np.minimum(np.maximum(target, lo), hi)
            demand = (target - vz) / params.att_vs_time_constant_s
            att = att.copy()
            att[..., 2] = np.where(splitting, demand, att[..., 2])
    out = vertical_band(att + avo.force, traffic, plan, params, avo, held)
    if avo.gap_held is not None and params.release_gap_hold and params.resolver is Resolver.SFF:
        out = vertical_gap_hold(out, traffic, params, avo)
    return out, avo


def vertical_gap_hold(
    accel_mps2: F64, traffic: Traffic, params: LogicParams, avo: Avoidance
) -> F64:
    """The commands with their vertical part clipped so that a cooperative aircraft never
    closes the vertical gap to traffic at least v0 above or below it that will come
    within the horizontal window of ``release_vertical_gap`` (in the detection range):
    towards it at most half the altitude gain times the gap beyond v0 (both may close in
    at once), so not at all at exactly v0 (two aircraft at adjacent flight levels both
    hold their levels while they cross; each decides alone, from the same pair). Away
    from it, and horizontally, free; a pair already within v0 is the avoidance's."""
    assert avo.gap_held is not None
    sep = avo.gap_held & avo.visible
    sep &= traffic.cooperative[..., :, None]
    if not sep.any():
        return accel_mps2
    # Half the gain: both aircraft of a pair may close in on each other at once.
    lo, hi = _room_bounds(sep, avo.pairs.r[..., 2], params.v0_m, 0.5 * params.att_alt_gain_per_s)
    vz = traffic.vel_mps[..., 2]
    t = params.att_vs_time_constant_s
    out = accel_mps2.copy()
    out[..., 2] = np.clip(accel_mps2[..., 2], (lo - vz) / t, (hi - vz) / t)
    return out


def baseline(
    traffic: Traffic,
    plan: Plan,
    att: F64,
    params: LogicParams,
    u_max_mps2: F64,
    range_m: F64 | None = None,
) -> tuple[F64, Avoidance]:
    """The command of a baseline resolver (``mvp``, ``vo``) with its :class:`Avoidance`:
    the pair parameters and visibility as for the force fields (the monitor's protection
    volumes), the baseline's change as ``force`` / ``pair_force``, and as the pair's
    "potential" ``u`` the acceleration it demands for that intruder (the reports' threat
    column). None of the force fields' extras (hold, split, vertical band) applies."""
    pp = pair_parameters(traffic.pos_m, traffic.vel_mps, params, None, traffic.perceived)
    visible = _visible(pp.r, params, pp.offdiag, range_m)
    # The velocity the plan asks for: the attraction's target, before its cap.
    full = attractive_force(
        traffic.pos_m,
        traffic.vel_mps,
        plan.target_m,
        plan.has_target,
        plan.speed_mps,
        plan.planned_vs_mps,
        replace(params, att_accel_max_mps2=1e12),
        plan.leg_start_m,
    )
    v_des = traffic.vel_mps + full * mvp.time_constants(params)
    if params.resolver is Resolver.MVP:
        res = mvp.resolve(
            pp.r,
            pp.w,
            traffic.vel_mps,
            v_des,
            att,
            traffic.cooperative,
            traffic.address,
            visible,
            params,
            u_max_mps2,
        )
    else:
        res = vo.resolve(
            pp.r,
            pp.w,
            traffic.vel_mps,
            v_des,
            att,
            traffic.cooperative,
            visible,
            params,
            u_max_mps2,
        )
    zeros = np.zeros(pp.r.shape)
    pot = Potential(
        u=res.demand,
        u_raw=res.demand,
        dominant=np.zeros(res.demand.shape, dtype=np.int64),
        grad=zeros,
        normal=zeros,
        active=res.demand > 0.0,
    )
    avo = Avoidance(
        force=res.force,
        pair_force=res.pair_force,
        mode=res.mode,
        pairs=pp,
        potential=pot,
        visible=visible,
    )
    return res.accel, avo


def vertical_split(
    traffic: Traffic,
    avo: Avoidance,
    params: LogicParams,
    u_max_mps2: F64,
    range_m: F64 | None = None,
) -> tuple[F64, B]:
    """The vertical split of every aircraft (see ``LogicParams.vertical_split_rate_mps``):
    its sense in [-1, 1] (the vertical speed demanded is ``sense`` times the split rate)
    and whether it splits at all.

    Which threats count, and how much, is judged as if every aircraft flew level: the
    split's own vertical motion must not change the set it is computed from (else an
    aircraft moving towards the threat above turns back towards the one below, and so
    on every cycle). Each pair's share is the same for (i, j) and (j, i) and its sense
    is odd, so two aircraft alone split in mirror image."""
    lay = avo.pairs.layout
    coop_oth = lay.oth(traffic.cooperative)
    r = avo.pairs.r
    rx, ry = r[..., 0], r[..., 1]
    h2 = rx * rx + ry * ry
    # Horizontal range rate times the range (same for (i, j) and (j, i); the same in level
    # flight).
    rdot_h = rx * avo.pairs.w[..., 0] + ry * avo.pairs.w[..., 1]
    # Every condition of a split but its potential's.
    candidate = (
        (avo.mode != MODE_LEVEL_OFF)
        # Near horizontally (a head-on pair that the sliding forces part by more than
        # this never splits) and not parting fast (a pair that has passed).
        & (h2 < params.vertical_split_near_m**2)
        & (rdot_h < params.vertical_split_diverging_mps * np.sqrt(h2))
        & (coop_oth | params.vertical_split_passive)
        & traffic.cooperative[..., :, None]
        & (np.abs(r[..., 2]) < params.vertical_split_band_m)
    )
    if avo.separated is not None:
        candidate &= ~avo.separated
    shape = traffic.pos_m.shape[:-1]
    if not candidate.any():
        # No pair can weigh: nobody splits (and no sense is computed).
        return np.zeros(shape), np.zeros(shape, dtype=bool)
    # Only the candidates can weigh, and what they weigh reads the rows of their two
    # aircraft only (each aircraft's crowd of level-flight threats): the rest is computed
    # on those rows alone (each a one-aircraft run of the layout's K slots, the same
    # numbers as in the whole layout), the others do not split.
    rows = _split_rows(traffic, avo, candidate, coop_oth, u_max_mps2, range_m, params)
    sense_r, total_r = _split_of_rows(rows, params)
    n_all = math.prod(shape)
    sense = np.zeros(n_all)
    sense[rows.aircraft] = sense_r.reshape(-1)
    total = np.zeros(n_all)
    total[rows.aircraft] = total_r.reshape(-1)
    return sense.reshape(shape), (total > 0.0).reshape(shape)


@dataclass(frozen=True, slots=True)
class _SplitRows:
    """The rows (aircraft) of the layout that the vertical split reads: the two aircraft
    of every candidate pair, each as a one-aircraft run (rows, 1) of its K slots; the
    slots' intruders (``pairs.layout``) point at these rows (correctly at the candidates,
    whose two aircraft are both here; at row 0 for an intruder that is not)."""

    aircraft: I64  # (rows,) flat index (over the batch) of each row's aircraft
    traffic: Traffic  # (rows, 1, ...)
    pairs: PairParameters  # (rows, 1, K, ...)
    visible: B  # (rows, 1, K)
    candidate: B  # (rows, 1, K)
    coop_oth: B  # (rows, 1, K)
    u_max_mps2: F64  # (rows, 1)
    range_m: F64 | None  # (rows,) each row's run's detection range


def _split_rows(
    traffic: Traffic,
    avo: Avoidance,
    candidate: B,
    coop_oth: B,
    u_max_mps2: F64,
    range_m: F64 | None,
    params: LogicParams,
) -> _SplitRows:
    """The :class:`_SplitRows` of the ``candidate`` pairs: only what the split reads (the
    pair parameters that do not depend on the vertical speeds, the level pairs' own are
    computed from them; the rest where ``split_passive_by_cpa`` reads it)."""
    pp, lay = avo.pairs, avo.pairs.layout
    pair_shape = candidate.shape  # (..., N, K)
    n, k = lay.n, pair_shape[-1]
    n_all = math.prod(pair_shape[:-1])
    (cand,) = np.nonzero(candidate.reshape(-1))
    owner = cand // k
    if lay.index is None:  # dense: slot k holds aircraft k of the run
        intruder = owner // n * n + cand % k
    else:
        intruder = np.take(lay.index, cand)
    mark = np.zeros(n_all, dtype=bool)
    mark[owner] = True
    mark[intruder] = True
    aircraft = np.flatnonzero(mark)
    m = len(aircraft)
    row_of = np.zeros(n_all, dtype=np.int64)
    row_of[aircraft] = np.arange(m, dtype=np.int64)

    def take_rows(a: NDArray[G], per_pair: bool = True) -> NDArray[G]:
        """Rows of a pair array (..., N, K, ...) (or of a per-aircraft one (..., N, ...))."""
        lead = pair_shape if per_pair else pair_shape[:-1]
        extra = a.shape[len(lead) :]
        if a.shape[: len(lead)] != lead:
            a = np.broadcast_to(a, (*lead, *extra))
        got = np.take(a.reshape(n_all, *lead[len(pair_shape) - 1 :], *extra), aircraft, axis=0)
        return got.reshape(m, 1, *got.shape[1:])

    if lay.index is None:
        run_base = (aircraft // n * n)[:, None]
        index = run_base + np.arange(k, dtype=np.int64)  # (m, K) flat over the batch
        rev = index * k + (aircraft % n)[:, None]
    else:
        assert lay.reverse is not None
        index = np.take(lay.index.reshape(n_all, k), aircraft, axis=0)
        rev = np.take(lay.reverse.reshape(n_all, k), aircraft, axis=0)
    # What the split sees: every visible pair but those kept apart vertically (no threat,
    # nobody's crowd).
    seen = avo.visible if avo.separated is None else avo.visible & ~avo.separated
    # The pair vectors and scalars in one gather, the masks in another (views of them).
    vel_oth = pp.vel_oth
    if vel_oth.shape != pp.r.shape:
        vel_oth = np.broadcast_to(vel_oth, pp.r.shape)
    floats = take_rows(
        np.concatenate([pp.r, pp.w, pp.dr, vel_oth, pp.d2[..., None], pp.d[..., None]], axis=-1)
    )
    masks = take_rows(np.stack(np.broadcast_arrays(seen, candidate, coop_oth, pp.offdiag), axis=-1))
    sub = Layout(
        1,
        index=np.take(row_of, index).reshape(m, 1, k),
        valid=masks[..., 3],
        reverse=(np.take(row_of, rev // k) * k + rev % k).reshape(m, 1, k),
    )
    nan = np.full((m, 1, k), np.nan)  # (the parameters the level pairs recompute)
    pairs = PairParameters(
        r=floats[..., 0:3],
        w=floats[..., 3:6],
        dr=floats[..., 6:9],
        d2=floats[..., 12],
        d=floats[..., 13],
        q=nan,
        p_own=nan,
        p_oth=nan,
        tau=nan,
        s=nan,
        s_own_active=masks[..., 3],
        offdiag=masks[..., 3],
        layout=sub,
        vel_oth=floats[..., 9:12],
    )
    vel_rows = take_rows(traffic.vel_mps, False)
    address = take_rows(traffic.address, False)
    if params.split_passive_by_cpa:
        perceived = traffic.perceived
        t_rows = Traffic(
            pos_m=take_rows(traffic.pos_m, False),
            vel_mps=vel_rows,
            acc_mps2=vel_rows,  # (not read)
            cooperative=take_rows(traffic.cooperative, False),
            address=address,
            perceived=None
            if perceived is None
            else Perceived(
                pos_m=take_rows(perceived.pos_m),
                vel_mps=take_rows(perceived.vel_mps),
                acc_mps2=take_rows(perceived.acc_mps2),
                valid=take_rows(perceived.valid),
            ),
            intent_alt_m=None
            if traffic.intent_alt_m is None
            else take_rows(traffic.intent_alt_m, False),
        )
    else:
        t_rows = Traffic(
            pos_m=vel_rows,  # (not read)
            vel_mps=vel_rows,
            acc_mps2=vel_rows,
            cooperative=mark,
            address=address,
        )
    range_rows = None
    if range_m is not None:
        runs = np.broadcast_to(np.asarray(range_m, dtype=float), pair_shape[:-2]).reshape(-1)
        range_rows = np.take(runs, aircraft // n)
    return _SplitRows(
        aircraft=aircraft,
        traffic=t_rows,
        pairs=pairs,
        visible=masks[..., 0],
        candidate=masks[..., 1],
        coop_oth=masks[..., 2],
        u_max_mps2=take_rows(u_max_mps2, False),
        range_m=range_rows,
    )


def _split_of_rows(rows: _SplitRows, params: LogicParams) -> tuple[F64, F64]:
    """(rows, 1) sense and total weight of the vertical split of each row's aircraft."""
    traffic, coop_oth, lay = rows.traffic, rows.coop_oth, rows.pairs.layout
    pp = _level_pairs(rows.pairs, traffic.vel_mps)
    eta_scale = np.where(coop_oth, 1.0, params.passive_factor)
    # U (saturated) in level flight: the largest term (+inf inside the protection volume)
    # capped at the limit, as in ``potential``, without the gradients.
    terms = potential_term_planes(pp, params, eta_scale, rows.range_m)
    # (The largest term, as ``terms.max(axis=0)`` gives it, in fewer calls.)
    top = np.maximum(np.maximum(terms[TAU], terms[S]), terms[DIST])
    u_top = np.where(rows.visible, top, 0.0)
    u_cap = rows.u_max_mps2[..., :, None]
    u_level = np.minimum(u_top, u_cap)
    applies = rows.candidate & (u_level >= params.vertical_split_level * u_cap)
    if not applies.any():
        # No pair weighs: nobody splits.
        zero = np.zeros(u_cap.shape[:-1])
        return zero, zero
    weight = np.where(applies, u_level, 0.0)
    # The release in level flight too, its crowds (who else threatens) included.
    fade = release(pp, pp, u_top, rows.visible, params)
    if fade is not None:
        weight = weight * fade
    total = weight.sum(axis=-1)  # over the intruders j
    # The weighted mean sense: +-1 against threats all on one side, about 0 between
    # threats above and below (hold there rather than chatter between them).
    senses = split_senses(pp.r, traffic.address, lay)
    if params.split_passive_by_cpa:
        senses = np.where(
            coop_oth, senses, _passive_cpa_senses(traffic, rows.pairs, params, senses)
        )
    full = senses
    if params.vertical_split_fade_m < params.vertical_split_band_m:
        fade = (params.vertical_split_band_m - np.abs(pp.r[..., 2])) / (
            params.vertical_split_band_m - params.vertical_split_fade_m
        )
        senses = senses * np.minimum(fade, 1.0)
    sense = (weight * senses).sum(axis=-1) / np.where(total > 0.0, total, 1.0)
    if params.split_toward_unfaded and senses is not full:
        # The pairs the split moves towards (their sense opposite to the mean) unfaded.
        senses = np.where(full * sense[..., :, None] < 0.0, full, senses)
        sense = (weight * senses).sum(axis=-1) / np.where(total > 0.0, total, 1.0)
    return sense, total


def _room_bounds(near: B, rz: F64, floor_m: float, gain_per_s: float) -> tuple[F64, F64]:
    """(N,) bounds ``lo <= 0 <= hi`` of a vertical speed towards the pairs ``near``
    (``rz = z_j - z_i``): towards each at most ``gain_per_s`` times its vertical gap
    beyond ``floor_m``, not at all within it (inf where no pair bounds)."""
    room = gain_per_s * np.maximum(np.abs(rz) - floor_m, 0.0)
    hi = np.where(near & (rz > 0.0), room, np.inf).min(axis=-1)
    lo = -np.where(near & (rz < 0.0), room, np.inf).min(axis=-1)
    return lo, hi


def _split_room(avo: Avoidance, params: LogicParams) -> tuple[F64, F64]:
    """(N,) bounds of the split's vertical speed (``LogicParams.split_room_m``): towards
    any visible aircraft within ``vertical_split_near_m`` horizontally, at most the altitude
    gain times its vertical gap beyond the room, and not at all within the room (no closing
    in on it; never forced away either: ``lo <= 0 <= hi``)."""
    pp = avo.pairs
    rx, ry, rz = pp.r[..., 0], pp.r[..., 1], pp.r[..., 2]
    near = avo.visible & (rx * rx + ry * ry < params.vertical_split_near_m**2)
    lo, hi = _room_bounds(near, rz, params.split_room_m, params.att_alt_gain_per_s)
    big = np.inf
    if params.split_room_max_near > 0:
        # In a denser crowd the split needs all the vertical room there is: no bounds.
        crowd = near.sum(axis=-1) > params.split_room_max_near
        hi, lo = np.where(crowd, big, hi), np.where(crowd, -big, lo)
    return lo, hi


def _passive_cpa_senses(traffic: Traffic, pp: PairParameters, params: LogicParams, now: F64) -> F64:
    """(N, K) split sense of the own aircraft away from where each intruder will be when
    the pair leaves close quarters (``LogicParams.split_passive_by_cpa``): the time the
    straight-line horizontal prediction leaves ``vertical_split_near_m``, at most
    ``split_cpa_horizon_s``, the intruder levelling off at its target altitude before
    that with intent; the own aircraft held where it is. ``now`` (the senses from the
    present altitudes) where the prediction puts the two within a metre."""
    rx, ry, rz = pp.r[..., 0], pp.r[..., 1], pp.r[..., 2]
    wx, wy = pp.w[..., 0], pp.w[..., 1]
    ww = wx * wx + wy * wy
    rw = rx * wx + ry * wy
    c = rx * rx + ry * ry - params.vertical_split_near_m**2
    disc = np.maximum(rw * rw - ww * c, 0.0)
    t_exit = (np.sqrt(disc) - rw) / np.where(ww > 1e-12, ww, 1.0)
    t = np.where(ww > 1e-12, t_exit, params.split_cpa_horizon_s)
    t = np.clip(t, 0.0, params.split_cpa_horizon_s)
    levels = intent_levels(traffic, pp) if params.use_intent else None
    if levels is not None:
        t = np.minimum(t, levels.t_oth_s)
    dz = rz + pp.vel_oth[..., 2] * t  # z_j - z_i then
    return np.where(np.abs(dz) <= 1.0, now, -np.sign(dz))


def _level_pairs(pp: PairParameters, vel_mps: F64) -> PairParameters:
    """``pair_parameters`` of the same positions with every vertical speed zeroed, reusing
    what does not depend on the velocities (r, D r, d) and the horizontal parts of the
    relative velocities (the same numbers)."""
    w = pp.w.copy()
    w[..., 2] = 0.0
    rx, ry = pp.r[..., 0], pp.r[..., 1]
    wx, wy = w[..., 0], w[..., 1]
    q = rx * wx + ry * wy  # r^T D w with w_z = 0
    p_own = rx * vel_mps[..., :, None, 0] + ry * vel_mps[..., :, None, 1]
    p_oth = rx * pp.vel_oth[..., 0] + ry * pp.vel_oth[..., 1]
    offdiag = pp.offdiag
    with np.errstate(all="ignore"):
        tau = np.where((q < 0.0) & offdiag, -pp.d2 / q, np.inf)
        s_own = np.where((p_own > 0.0) & offdiag, pp.d2 / p_own, np.inf)
        s_oth = np.where((p_oth < 0.0) & offdiag, -pp.d2 / p_oth, np.inf)
    return PairParameters(
        r=pp.r,
        w=w,
        dr=pp.dr,
        d2=pp.d2,
        d=pp.d,
        q=q,
        p_own=p_own,
        p_oth=p_oth,
        tau=tau,
        s=np.minimum(s_own, s_oth),
        s_own_active=s_own <= s_oth,
        offdiag=offdiag,
        layout=pp.layout,
        vel_oth=pp.vel_oth,
        # w^T D w of the level velocities (``w_dw``'s numbers: its z term is +0 here).
        wdw=wx * wx + wy * wy,
    )
