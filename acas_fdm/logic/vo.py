"""Baseline resolver ``vo``: velocity obstacles with reciprocal half-sharing (as ORCA,
van den Berg et al. 2008/2011), on sampled candidate velocities, same interface as
``mvp`` (an acceleration command per aircraft; batch-shaped arrays as in ``field.py``).

The velocity obstacle of intruder ``j`` for own aircraft ``i`` is the set of own
horizontal velocities for which the straight-line prediction loses the protected zone
enlarged by the margin (``vo_margin`` times h0 and v0) within ``vo_lookahead_s``
(the detection of ``mvp.conflict_window``; the vertical motion as it is). A cooperative
intruder is assumed to take half of the avoidance (reciprocity, as ORCA): a change
``dv`` of own velocity changes the relative velocity by ``2 dv`` (the intruder makes
the mirror change); a passive intruder flies on and own aircraft takes full
responsibility (``dv``).

Solution (**choice**: sampled, not ORCA's linear programme): candidate velocities are the
planned one, the current one and a grid of ``vo_headings`` headings evenly around the
planned track times ``vo_speeds`` speeds between ``vo_speed_min_factor`` and
``vo_speed_max_factor`` of the planned speed. When the planned velocity is inside an
obstacle, own aircraft flies the candidate outside every obstacle closest to its
*current* velocity (the smallest velocity change; the current one itself when it is free:
the resolution is held); a near tie between a left and a right candidate goes right
(``RIGHT_BIAS``: in the symmetric head-on both turn right, so their choices stay
reciprocal). Measured: picking the candidate closest to the *planned* velocity instead
chatters between the two sides of an obstacle and, in the 90-degree crossing, ends in
the two aircraft flying side by side within 3 NM. When no candidate is free: the least
penetrating one (the smallest largest intrusion ``1 - d_min / R`` over the intruders,
``d_min`` the predicted horizontal miss while vertically within the zone), then the
closest. The planned velocity outside every obstacle is the resume rule: the aircraft
goes back to its plan as soon as going back (the intruders making the mirror change) is
clear. Only the horizontal velocity is resolved; the vertical follows the plan.

The chosen velocity is flown as MVP flies its target, ``a = (v_c - v) / T``
(``mvp_time_constant_s``), capped at the avoidance acceleration limit. Aircraft whose
planned velocity is free fly the attraction exactly.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from acas_fdm.logic.mvp import Resolution, cap_norm, conflict_window
from acas_fdm.logic.params import LogicParams
from acas_fdm.logic.sliding import MODE_HORIZONTAL, MODE_NONE

F64 = NDArray[np.float64]
B = NDArray[np.bool_]
I64 = NDArray[np.int64]

RIGHT_BIAS = 1e-3  # cost added to left-turn candidates, relative to the planned speed
CHUNK = 1 << 20  # pair-candidate entries evaluated at once


def candidates(vel_h: F64, v_des_h: F64, params: LogicParams) -> tuple[F64, F64]:
    """(M, K, 2) candidate horizontal velocities of M aircraft (``vel_h``, ``v_des_h``
    (M, 2): current and planned) and (M, K) their cost: the distance to the current
    velocity, plus the right-turn bias. Candidate 0 is the planned velocity, 1 the
    current one."""
    speed = np.sqrt(v_des_h[..., 0] ** 2 + v_des_h[..., 1] ** 2)
    cur = np.sqrt(vel_h[..., 0] ** 2 + vel_h[..., 1] ** 2)
    # The planned track (the current one when the plan asks for no speed).
    ref = np.where((speed > 1.0)[..., None], v_des_h, vel_h)
    psi = np.arctan2(ref[..., 0], ref[..., 1])  # heading, clockwise from north
    base = np.where(speed > 1.0, speed, cur)
    n_h = max(int(params.vo_headings), 1)
    n_s = max(int(params.vo_speeds), 1)
    offsets = 2.0 * np.pi * np.arange(n_h) / n_h
    offsets = np.where(offsets > np.pi, offsets - 2.0 * np.pi, offsets)  # (-pi, pi]
    if n_s == 1:
        factors = np.array([1.0])
    else:
        factors = np.linspace(params.vo_speed_min_factor, params.vo_speed_max_factor, n_s)
    off = np.repeat(offsets, n_s)  # (G,)
    fac = np.tile(factors, n_h)
    hdg = psi[..., None] + off
    s = base[..., None] * fac
    grid = np.stack([s * np.sin(hdg), s * np.cos(hdg)], axis=-1)  # (M, G, 2)
    cand = np.concatenate([v_des_h[..., None, :], vel_h[..., None, :], grid], axis=-2)
    diff = cand - vel_h[..., None, :]
    cost = np.sqrt(diff[..., 0] ** 2 + diff[..., 1] ** 2)
    left = np.concatenate([np.zeros(2), off]) < 0.0
    cost = cost + np.where(left, RIGHT_BIAS * base[..., None], 0.0)
    return cand, cost


def _intrusion(r: F64, w: F64, lo: F64, hi: F64, radius_m: float) -> F64:
    """1 - d_min / R for the conflicts (lo < hi), 0 elsewhere; ``d_min`` the horizontal
    distance at its minimum over the window [lo, hi]."""
    rx, ry = r[..., 0], r[..., 1]
    wx, wy = w[..., 0], w[..., 1]
    a = wx * wx + wy * wy
    t_cpa = np.where(a > 1e-9, -(rx * wx + ry * wy) / np.where(a > 1e-9, a, 1.0), 0.0)
    t = np.clip(t_cpa, lo, np.maximum(lo, hi))
    t = np.where(np.isfinite(t), t, 0.0)
    x, y = rx + wx * t, ry + wy * t
    depth = 1.0 - np.sqrt(x * x + y * y) / radius_m
    return np.where(lo < hi, np.maximum(depth, 0.0) + 1e-12, 0.0)


def _worst(
    r_m: F64, w_m: F64, f_m: F64, seen: B, dv: F64, radius: float, height: float, look: float
) -> F64:
    """(M, K) the largest intrusion over the intruders of each candidate change ``dv``
    (M, K, 2) of M aircraft (``r_m``, ``w_m`` (M, N, 3), ``f_m`` the sharing factor and
    ``seen`` the visibility (M, N)); 0: the candidate is free."""
    w_c = np.empty((*r_m.shape[:-1], dv.shape[-2], 3))  # (M, N, K, 3)
    w_c[..., :2] = w_m[:, :, None, :2] - f_m[:, :, None, None] * dv[:, None, :, :]
    w_c[..., 2] = w_m[:, :, None, 2]
    r_c = r_m[:, :, None, :]
    lo, hi = conflict_window(r_c, w_c, radius, height, look)
    depth = np.where(seen[:, :, None], _intrusion(r_c, w_c, lo, hi, radius), 0.0)
    return np.asarray(depth.max(axis=-2))


def resolve(
    r: F64,
    w: F64,
    vel_mps: F64,
    v_des_mps: F64,
    att_mps2: F64,
    cooperative: B,
    visible: B,
    params: LogicParams,
    u_max_mps2: F64,
) -> Resolution:
    """The ``vo`` command of every aircraft (see the module's docstring); the arguments
    as :func:`acas_fdm.logic.mvp.resolve`'s."""
    radius = params.vo_margin * params.h0_m
    height = params.vo_margin * params.v0_m
    look = params.vo_lookahead_s
    n = vel_mps.shape[-2]
    factor = np.where(cooperative[..., None, :], 2.0, 1.0)  # (..., 1|N, N)
    factor = np.broadcast_to(factor, (*vel_mps.shape[:-1], n))
    own_coop = cooperative[..., :, None]
    # Is the planned velocity in an obstacle? (the change back to it, horizontal only)
    back = v_des_mps - vel_mps
    back[..., 2] = 0.0
    w_plan = w - factor[..., None] * back[..., :, None, :]
    lo, hi = conflict_window(r, w_plan, radius, height, look)
    blocked = (lo < hi) & visible & own_coop
    need = blocked.any(axis=-1)
    accel = att_mps2.copy()
    if need.any():
        idx = np.nonzero(need)  # the aircraft that must leave their plan
        vel_h = vel_mps[idx][:, :2]  # (M, 2)
        cand, cost = candidates(vel_h, v_des_mps[idx][:, :2], params)  # (M, K, 2), (M, K)
        dv = cand - vel_h[:, None, :]  # (M, K, 2)
        r_m, w_m, f_m, seen = r[idx], w[idx], factor[idx], visible[idx]  # (M, N[, 3])
        # In chunks of aircraft: (M, N, K, 3) arrays of a large batch would not fit.
        step = max(1, CHUNK // (n * cand.shape[-2]))
        worst = np.concatenate(
            [
                _worst(
                    r_m[k : k + step],
                    w_m[k : k + step],
                    f_m[k : k + step],
                    seen[k : k + step],
                    dv[k : k + step],
                    radius,
                    height,
                    look,
                )
                for k in range(0, len(dv), step)
            ]
        )  # (M, K)
        free = worst == 0.0
        any_free = free.any(axis=-1)
        pick_free = np.argmin(np.where(free, cost, np.inf), axis=-1)
        # No candidate is free: the least penetrating, then the closest to the plan.
        least = worst.min(axis=-1, keepdims=True)
        pick_least = np.argmin(np.where(worst <= least, cost, np.inf), axis=-1)
        pick = np.where(any_free, pick_free, pick_least)
        chosen = np.take_along_axis(cand, pick[:, None, None], axis=-2)[:, 0, :]  # (M, 2)
        a_h = np.zeros((len(pick), 3))
        a_h[:, :2] = (chosen - vel_h) / params.mvp_time_constant_s
        a_h, _ = cap_norm(a_h, u_max_mps2[idx])
        a_h[:, 2] = att_mps2[idx][:, 2]
        accel[idx] = a_h
    force = accel - att_mps2
    # Each obstacle's share of the change: the same for every blocking intruder.
    count = blocked.sum(axis=-1)
    share = np.where(blocked, 1.0 / np.where(count > 0, count, 1)[..., None], 0.0)
    pair_force = share[..., None] * force[..., :, None, :]
    px, py, pz = pair_force[..., 0], pair_force[..., 1], pair_force[..., 2]
    mode = np.where(blocked, MODE_HORIZONTAL, MODE_NONE).astype(np.int64)
    return Resolution(
        accel=accel,
        force=force,
        pair_force=pair_force,
        demand=np.sqrt(px * px + py * py + pz * pz),
        mode=mode,
    )
