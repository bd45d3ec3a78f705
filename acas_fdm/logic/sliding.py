"""Conflict resolution: the direction of the force each pair exerts (paper 4.2 and 5.2).

The sliding force lies in the plane tangent to the equipotential through own aircraft
(``F . grad U = 0``) and has norm ``U``. Which tangent direction:

Passive intruder (paper 4.2):
1. own aircraft climbing/descending towards the intruder (``|v_z| >`` threshold): the
   negated projection of its vertical velocity (or acceleration) onto the tangent
   plane: level off first;
2. otherwise along ``l = grad U x z`` (tangent plane meets horizontal plane), signed by
   own horizontal velocity (or acceleration) projected on ``l``; a tie (no projection)
   follows the rules of the air: turn right of own heading.

Cooperative intruder (paper 5.2), forces symmetrical by construction (``F_ji = -F_ij``),
each computed by its own aircraft from what both observe:
- exactly one climbs/descends towards the other: that one levels off, the other gets
  the opposite force;
- both do: both level off, signed by the vertical *relative* velocity;
- otherwise along ``l``, signed by the *relative* horizontal velocity (or acceleration)
  ``v_i - v_j``, which flips sign with ``l`` when ``j`` computes; a tie uses a tie-break
  both sides compute identically (:class:`TieBreak`).

For the pair (j, i) every quantity used here is the exact negation (or the same value)
of the one for (i, j), so the antisymmetry holds in floating point, not just in theory.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from acas_fdm.logic.pairs import Layout, dense
from acas_fdm.logic.params import LevelOff, LogicParams, SignBy, TieBreak

F64 = NDArray[np.float64]
B = NDArray[np.bool_]
I64 = NDArray[np.int64]

# Mode of each pair's force, as recorded in reports.
MODE_NONE, MODE_HORIZONTAL, MODE_TIE, MODE_LEVEL_OFF, MODE_REPULSIVE = 0, 1, 2, 3, 4
MODE_VERTICAL = 5  # the baselines' vertical resolution (logic/mvp.py)
MODE_NAMES = ("none", "horizontal", "tie", "level_off", "repulsive", "vertical")

_EPS = 1e-9
TIE_AHEAD = 0.1  # share of the own track in the rules-of-the-air tie-break


@dataclass(frozen=True, slots=True)
class Directions:
    unit: F64  # (N, N, 3) unit force direction for own aircraft i due to intruder j
    mode: I64  # (N, N) MODE_* of each pair
    # (N, N) the vertical speed a level-off cancels: the climber's own, or the relative
    # one when both climb/descend towards each other (same value for (i, j) and (j, i)).
    level_speed_mps: F64


def _readonly(values: list[float]) -> F64:
    out = np.array(values)
    out.flags.writeable = False
    return out


_EX, _EZ = _readonly([1.0, 0.0, 0.0]), _readonly([0.0, 0.0, 1.0])


def _sign(x: F64) -> F64:
    out = np.sign(x)
    return out if out.dtype == np.float64 else out.astype(float)


def _norm(v: F64) -> F64:
    """``np.linalg.norm(v, axis=-1)`` for 3-vectors: the same values, fewer calls."""
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    return np.sqrt(x * x + y * y + z * z)


def _unit(v: F64) -> tuple[F64, F64]:
    norm = _norm(v)
    safe = np.where(norm > _EPS, norm, 1.0)[..., None]
    return v / safe, norm


def signing_vectors(vel_mps: F64, acc_mps2: F64, params: LogicParams) -> F64:
    """Per aircraft, the vector that signs the direction: velocity, or acceleration
    (falling back on velocity component-wise where the acceleration is zero)."""
    if params.sign_by is not SignBy.ACCELERATION:
        return vel_mps
    h_acc = np.linalg.norm(acc_mps2[..., :2], axis=-1, keepdims=True) > 1e-6
    v_acc = np.abs(acc_mps2[..., 2:3]) > 1e-6
    out = np.empty_like(vel_mps)
    out[..., :2] = np.where(h_acc, acc_mps2[..., :2], vel_mps[..., :2])
    out[..., 2:] = np.where(v_acc, acc_mps2[..., 2:], vel_mps[..., 2:])
    return out


def right_of_heading(vel_mps: F64) -> F64:
    """(N, 3) unit horizontal vector to the right of each aircraft's ground track."""
    right = np.stack([vel_mps[..., 1], -vel_mps[..., 0], np.zeros(vel_mps.shape[:-1])], axis=-1)
    return _unit(right)[0]


def sliding_directions(
    normal: F64,
    r: F64,
    vel_mps: F64,
    acc_mps2: F64,
    cooperative: B,
    address: I64,
    params: LogicParams,
    layout: Layout | None = None,
    vel_oth: F64 | None = None,
    acc_oth: F64 | None = None,
    plan_vel_mps: F64 | None = None,
) -> Directions:
    """Unit sliding direction of every pair; ``normal`` (N, K, 3) is the unit gradient of
    the dominating potential, ``r`` (N, K, 3) the relative positions, ``cooperative`` the
    equipage per aircraft, ``layout`` the pair slots (default dense); ``vel_oth``,
    ``acc_oth`` (..., N, K, 3): each receiver's picture of its intruders' velocity and
    acceleration, if not the truth (surveillance); ``plan_vel_mps`` (..., N, 3): the own
    velocities of the predicted miss against passive intruders, if not the present ones
    (``LogicParams.passive_miss_by_plan``)."""
    lay = dense(vel_mps.shape[-2]) if layout is None else layout
    pair_shape = normal.shape[:-1]  # (..., N, K)
    ez = _EZ
    # Own (N, 1) and intruder (1, N) or (N, K) operands broadcast against the pair arrays.
    coop = lay.oth(cooperative)
    own_lower = address[..., :, None] < lay.oth(address)

    # l = grad U x z: horizontal, in the tangent plane; right of the line of sight.
    l_raw = np.stack([normal[..., 1], -normal[..., 0], np.zeros(pair_shape)], axis=-1)
    l_hat, l_norm = _unit(l_raw)
    right = right_of_heading(vel_mps)
    # Degenerate gradient (vertical): any horizontal direction is tangent.
    keep = l_norm > 1e-9
    if not keep.all():  # (rare: else every l stands)
        fallback = np.where(
            coop[..., None],
            np.where(own_lower[..., None], 1.0, -1.0) * _EX,
            right[..., :, None, :],
        )
        l_hat = np.where(keep[..., None], l_hat, fallback)

    sv = signing_vectors(vel_mps, acc_mps2, params)
    sv_h = sv.copy()
    sv_h[..., 2] = 0.0
    # The intruders' velocities, read once (the truth: through the layout).
    v_oth = lay.oth3(vel_mps) if vel_oth is None else vel_oth
    if vel_oth is None or acc_oth is None:
        sv_oth = v_oth if sv is vel_mps else lay.oth3(sv)
    else:
        sv_oth = signing_vectors(vel_oth, acc_oth, params)
    sv_oth_h = sv_oth.copy()
    sv_oth_h[..., 2] = 0.0
    rel_h = sv_h[..., :, None, :] - sv_oth_h  # i minus j
    hv = np.where(coop[..., None], rel_h, sv_h[..., :, None, :])
    proj = np.einsum("...ijk,...ijk->...ij", l_hat, hv)
    hv_norm = _norm(hv)
    tie = np.abs(proj) <= params.tie_tolerance * hv_norm
    tie |= hv_norm <= 1e-6

    # Tie-breaks.
    # Right of heading, and a little ahead: where l runs along the own track (an intruder
    # abeam), "right" alone decides nothing and its sign would be rounding's; the small
    # share of the track makes the rule decide there too (ahead), and moves its own
    # indecision to l at atan(0.1) off the lateral, a configuration nothing singles out.
    track = np.stack([-right[..., 1], right[..., 0], right[..., 2]], axis=-1)
    rule_dir = right + TIE_AHEAD * track
    rules_of_air = _sign(np.einsum("...ijk,...ik->...ij", l_hat, rule_dir))
    coop_tie: F64 | float
    if params.tie_break is TieBreak.LOS_RIGHT:
        coop_tie = 1.0
    else:
        # The lower address follows the rules of the air, the other mirrors it.
        own_rule = np.einsum("...ijk,...ik->...ij", l_hat, right)
        oth_rule = -lay.dot_oth(l_hat, right)
        coop_tie = _sign(np.where(own_lower, own_rule, oth_rule))
    tie_sign = np.where(coop, coop_tie, rules_of_air)
    tie_sign = np.where(tie_sign == 0.0, 1.0, tie_sign)
    by_miss: B | bool = params.sign_by is SignBy.MISS
    by_los = params.sign_by in (SignBy.LOS_RIGHT, SignBy.LOS_SIDE)
    if by_miss or (params.passive_by_miss and by_los):
        # Every pair is signed below (by the line of sight or by the miss): no sign from
        # the projection (the tie-break's array stands in, overwritten everywhere).
        h_sign = tie_sign
    else:
        h_sign = np.where(tie, tie_sign, _sign(proj))
    if params.sign_by is SignBy.LOS_RIGHT:
        h_sign = np.where(coop, 1.0, h_sign)
    elif params.sign_by is SignBy.LOS_SIDE:
        # l . (r x z) = l_x r_y - l_y r_x: odd in (i, j) twice over, so even.
        side = _sign(l_hat[..., 0] * r[..., 1] - l_hat[..., 1] * r[..., 0])
        h_sign = np.where(coop, np.where(side == 0.0, 1.0, side), h_sign)
    if params.sign_by is SignBy.MISS or params.passive_by_miss:
        w = v_oth - vel_mps[..., :, None, :]
        if plan_vel_mps is not None:
            # Against a passive intruder: the miss of the own plan, not of the manoeuvre.
            w = np.where(coop[..., None], w, v_oth - plan_vel_mps[..., :, None, :])
        m_sign, m_tie = _miss_signs(l_hat, r, w, tie_sign, params)
        if params.passive_tie_by_turn_mps2 > 0.0:
            # A passive intruder's tie: the side the own aircraft is turning to, if it is.
            a_h = acc_mps2[..., :, None, :2]
            turn = l_hat[..., 0] * a_h[..., 0] + l_hat[..., 1] * a_h[..., 1]
            by_turn = m_tie & ~coop & (np.abs(turn) > params.passive_tie_by_turn_mps2)
            m_sign = np.where(by_turn, _sign(turn), m_sign)
        by_miss = True if params.sign_by is SignBy.MISS else ~coop
        h_sign = np.where(by_miss, m_sign, h_sign)
        tie = np.where(by_miss, m_tie, tie)
    horizontal = h_sign[..., None] * l_hat

    # Vertical: climbing or descending towards the other.
    vz = vel_mps[..., 2]
    dz = r[..., 2]  # z_j - z_i
    thr: F64 | float = params.vs_threshold_mps
    if params.vertical_split_rate_mps > 0.0:
        # With the vertical split on, moving vertically at the split rate is not
        # "climbing or descending" towards a cooperative intruder: the split, not a
        # level-off, handles the vertical conflicts of cooperative pairs.
        thr = np.where(coop, max(params.vs_threshold_mps, params.split_vs_threshold_mps), thr)
    # Within a metre of the other's level counts as towards it (crossing through it),
    # so that rounding of the altitudes never flips the rule.
    level = np.abs(dz) <= 1.0
    vz_oth = v_oth[..., 2]  # (the layout's ``oth(vz)`` with the truth)
    vz_own = vz[..., :, None]
    toward_own = ((vz_own * dz > 0.0) | level) & (np.abs(vz_own) > thr)
    toward_oth = ((vz_oth * (-dz) > 0.0) | level) & (np.abs(vz_oth) > thr)
    szv = sv[..., 2]
    s_own = _sign(szv)[..., :, None]
    szv_oth = sv_oth[..., 2]
    s_oth = _sign(szv_oth)
    s_rel = _sign(szv[..., :, None] - szv_oth)
    pez_norm: F64 | None = None
    pez_hat: F64 = ez  # LevelOff.VERTICAL: e_z itself (norm 1)
    if params.level_off is LevelOff.TANGENT:
        pez = ez - normal[..., 2:3] * normal
        pez_hat, pez_norm = _unit(pez)
    # Force = -sigma * P e_z (level off) for own; +sigma_oth * P e_z if the other levels off.
    v_coef = np.where(
        coop,
        np.where(
            toward_own & toward_oth,
            -s_rel,
            np.where(toward_own, -s_own, np.where(toward_oth, s_oth, 0.0)),
        ),
        np.where(toward_own, -s_own, 0.0),
    )
    vertical_ok = v_coef != 0.0
    if pez_norm is not None:
        vertical_ok &= pez_norm > 1e-6
    vertical = v_coef[..., None] * pez_hat

    avz = np.abs(vz)
    # Exactly one climbs: the other is pushed the opposite way, but never past the
    # climbing threshold itself (else it becomes a climber towards the aircraft beyond
    # it, and so on down a cascade); both sides compute the same cap.
    room_own = np.maximum(thr - avz[..., :, None], 0.0)  # (N, N) or (N, 1): i's room
    avz_oth = np.abs(vz_oth)
    room_oth = np.maximum(thr - avz_oth, 0.0)  # j's room
    level_speed = np.where(
        toward_own & toward_oth,
        np.abs(vz_own - vz_oth),
        np.where(
            toward_own,
            np.minimum(avz[..., :, None], room_oth),
            np.where(toward_oth, np.minimum(avz_oth, room_own), 0.0),
        ),
    )
    unit = np.where(vertical_ok[..., None], vertical, horizontal)
    mode = np.where(vertical_ok, MODE_LEVEL_OFF, np.where(tie, MODE_TIE, MODE_HORIZONTAL))
    return Directions(unit=unit, mode=mode.astype(np.int64), level_speed_mps=level_speed)


# A pair whose horizontal relative speed is under 1 mm/s is static: its closest approach is
# now (a CPA time of r.w / |w|^2 would be hundreds of years ahead, and its position rounding).
STATIC_W2 = 1e-6


def cpa_offset(r: F64, w: F64) -> tuple[F64, F64]:
    """(x, y) of where j will be relative to i at their horizontal closest point of approach
    (straight lines, ``r = x_j - x_i``, ``w = v_j - v_i``; now if they are parting or static)."""
    rx, ry, wx, wy = r[..., 0], r[..., 1], w[..., 0], w[..., 1]
    ww = wx * wx + wy * wy
    moving = ww > STATIC_W2
    t_cpa = np.where(moving, np.maximum(-(rx * wx + ry * wy) / np.where(moving, ww, 1.0), 0.0), 0.0)
    return rx + wx * t_cpa, ry + wy * t_cpa


def _miss_signs(l_hat: F64, r: F64, w: F64, tie_sign: F64, params: LogicParams) -> tuple[F64, B]:
    """(N, N) sign of ``l`` that moves own aircraft i away from where j will be, relative
    to i, at their horizontal closest point of approach (straight-line prediction; now if
    they are parting), and where that is a tie (the predicted miss is within
    ``tie_tolerance`` of along the line of ``l``'s normal, or under a metre): there the
    tie-break ``tie_sign`` decides. Odd in (i, j): ``m`` and ``l`` both change sign."""
    mx, my = cpa_offset(r, w)  # j relative to i at the CPA (w: v_j - v_i)
    m_norm = np.sqrt(mx * mx + my * my)
    # Away from j's predicted position: along -m.
    proj = -(l_hat[..., 0] * mx + l_hat[..., 1] * my)
    tie = (np.abs(proj) <= params.tie_tolerance * m_norm) | (m_norm <= 1.0)
    return np.where(tie, tie_sign, _sign(proj)), tie


def split_senses(r: F64, address: I64, layout: Layout | None = None) -> F64:
    """(N, N) vertical sense of the vertical split of own aircraft i against j: +1 (up)
    when above j, -1 when below, an exact tie (within a metre) by address, the lower one
    down. ``split_senses(r, a)[j, i] == -split_senses(r, a)[i, j]``."""
    dz = r[..., 2]  # z_j - z_i
    lay = dense(address.shape[-1]) if layout is None else layout
    own_lower = address[..., :, None] < lay.oth(address)
    return np.where(np.abs(dz) <= 1.0, np.where(own_lower, -1.0, 1.0), -_sign(dz))
