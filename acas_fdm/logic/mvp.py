"""Baseline resolver ``mvp``: state-based conflict detection and Hoekstra's Modified
Voltage Potential (MVP) resolution, as BlueSky flies it, written from the published method
(Hoekstra, Ruigrok, van Gent 2002; Hoekstra 2001), on the logic's interface: an
acceleration command per aircraft that the guidance turns into bank, vertical speed and
airspeed on either dynamics model.

Batch-shaped like the rest of the logic (``field.py``): per-aircraft arrays (..., N[, 3]),
pair arrays (..., N, N[, 3]) with entry ``[i, j]`` own aircraft ``i`` looking at intruder
``j``: ``r = x_j - x_i``, ``w = v_j - v_i``.

Detection: both aircraft extrapolated on straight lines; a conflict is a loss of the
protected zone enlarged by the margin factor (horizontal < ``mvp_margin`` h0 *and*
vertical < ``mvp_margin`` v0, the ATC sense) predicted within the look-ahead
(``mvp_lookahead_s``), or one now. (**choice**: BlueSky detects on the bare zone and
resolves to the enlarged one; with a velocity tracker instead of its instantaneous target,
the resolution would then stop at the bare zone's edge: detecting on the enlarged zone
flies it out to the margin.)

Resolution, for each conflict of own aircraft ``i`` with ``j``: the predicted closest
point of approach (CPA, horizontal, at ``t_cpa``) is the intruder's relative position
``m = r + w t_cpa``. MVP moves that point out of the protected zone enlarged by the
margin factor (``R = mvp_margin h0``) along ``m`` (the "voltage potential" repels the
predicted positions from each other): the relative velocity changes by ``delta m_hat /
t_cpa``, own velocity by the opposite. Outside the zone, ``delta`` is the exact
displacement that makes the new relative track tangent to the circle of radius ``R``
seen from the current position (``delta = L tan(asin(R / |r|) - asin(|m| / |r|))``, ``L``
the distance from the current position to the CPA), inside it ``R - |m|``. Vertically
(``mvp_mode`` vertical or both) the predicted vertical separation at the CPA is pushed
out to ``mvp_margin v0`` the same way. The changes of all conflicts of an aircraft add
(BlueSky's sum). An exact head-on (``|m|`` below ``TIE_M``) has no direction: own
aircraft moves right of its line of sight to the intruder (odd in (i, j): both turn right,
the rules of the air); an exact vertical tie sends the lower 24-bit address down.
Every quantity of the pair (j, i) is the negation (or the same value) of the one of
(i, j) in floating point, so a cooperative pair's changes are exactly opposite.

Sharing (**choice**, ``mvp_cooperative_share``): each aircraft of a cooperative pair
computes the full MVP displacement and flies ``share`` of it; 1 (default) is BlueSky's
horizontal behaviour (each flies the whole change, the pair resolves twice over, which
absorbs the manoeuvre's delay); 0.5 is an exact half each. Passive intruders do not
resolve; their cooperative neighbours take the whole change.

Command (**choice**, ``mvp_command``): the target velocity ``v + dv`` is flown as
``a = dv / T``, vertically with ``att_vs_time_constant_s`` (the guidance's vertical-speed
lead: its target is then ``v_z + dv_z``), horizontally
- ``tracker`` (default): a first-order tracker like the attraction, ``T =
  mvp_time_constant_s`` (5 s; the attraction's 20 s lets n = 32 lose separation), the
  whole capped at the aircraft's avoidance acceleration limit (0.3 g: a 17 degree bank);
- ``direct``, BlueSky's: the new velocity asked for at once (``T = DIRECT_S``, 1 s) and no
  avoidance cap, so that the guidance's envelope binds: the turn at the bank limit
  (25 degrees), the speed at its rate and range, each on its own (BlueSky's autopilot takes
  the track and speed of ``v + dv`` as targets and flies them at its bank limit and
  acceleration). On the point-mass polygon the tracker's weaker, slower turn is what lost
  separation (n = 16: 1.4 LoS pairs per run with it, 0 with ``direct``). With ``direct``
  the resume rule tests going back to the plan's own velocity (:func:`time_constants`).
The components MVP does not resolve (the vertical in ``horizontal`` mode) follow the plan
(the attraction).

Resume rule (stateless, so that the cycle is a pure function of the picture): an aircraft
with a conflict resolves; one with none but which would be in conflict if it went back
to its plan (own velocity the planned one, a cooperative intruder assumed to go back by
the mirror change, a passive one flying on) with an intruder it has not yet passed (the
pair still closing horizontally) or is within the protected zone of, holds its velocity
(the resolution is kept until past CPA); otherwise it follows the plan. BlueSky keeps a
list of resolved pairs instead; the test "the plan is clear" releases a pair when it is
past the CPA *and* clear, or earlier when the plan itself no longer conflicts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from acas_fdm.logic.params import LogicParams, MvpCommand, MvpMode, Resolver
from acas_fdm.logic.sliding import MODE_HORIZONTAL, MODE_NONE, MODE_TIE, MODE_VERTICAL

F64 = NDArray[np.float64]
B = NDArray[np.bool_]
I64 = NDArray[np.int64]

TIE_M = 10.0  # a predicted miss below this is an exact head-on (no direction of its own)
T_MIN_S = 1.0  # floor on the time to the CPA (pairs at or past it: push apart now)
# ``MvpCommand.DIRECT``: the time the horizontal change is asked in. Short against any cycle,
# so that the guidance's envelope (bank limit, speed rate) is what binds, as BlueSky's
# autopilot turns at its bank limit to the resolution track.
DIRECT_S = 1.0
_EPS = 1e-9


@dataclass(frozen=True, slots=True)
class Resolution:
    """What a baseline resolver gives per aircraft and per pair."""

    accel: F64  # (..., N, 3) the command (attraction where the resolver leaves it)
    force: F64  # (..., N, 3) the avoidance's part: accel minus the attraction
    pair_force: F64  # (..., N, N, 3) the share of each intruder in ``force``
    demand: F64  # (..., N, N) |pair_force|, capped like the command (0: no conflict)
    mode: I64  # (..., N, N) MODE_* of each pair


def conflict_window(
    r: F64, w: F64, radius_m: float, height_m: float, lookahead_s: float
) -> tuple[F64, F64]:
    """When the straight-line prediction of each pair is within the cylinder of
    ``radius_m`` x ``+-height_m``, clipped to ``[0, lookahead_s]``: a conflict where
    ``lo < hi`` (``lo == 0``: in it now). ``r``, ``w`` (..., 3), relative position and
    velocity; the same for (r, w) and (-r, -w)."""
    rx, ry, rz = r[..., 0], r[..., 1], r[..., 2]
    wx, wy, wz = w[..., 0], w[..., 1], w[..., 2]
    a = wx * wx + wy * wy
    b = rx * wx + ry * wy
    c = rx * rx + ry * ry - radius_m * radius_m
    disc = b * b - a * c
    moving = a > _EPS
    crosses = moving & (disc > 0.0)
    sq = np.sqrt(np.where(crosses, disc, 0.0))
    a_safe = np.where(moving, a, 1.0)
    inside_h = c < 0.0
    h_lo = np.where(crosses, (-b - sq) / a_safe, np.where(~moving & inside_h, -np.inf, np.inf))
    h_hi = np.where(crosses, (-b + sq) / a_safe, np.where(~moving & inside_h, np.inf, -np.inf))
    climbing = np.abs(wz) > _EPS
    wz_safe = np.where(climbing, wz, 1.0)
    t1 = (-height_m - rz) / wz_safe
    t2 = (height_m - rz) / wz_safe
    inside_v = np.abs(rz) < height_m
    v_lo = np.where(climbing, np.minimum(t1, t2), np.where(inside_v, -np.inf, np.inf))
    v_hi = np.where(climbing, np.maximum(t1, t2), np.where(inside_v, np.inf, -np.inf))
    lo = np.maximum(np.maximum(h_lo, v_lo), 0.0)
    hi = np.minimum(np.minimum(h_hi, v_hi), lookahead_s)
    return lo, hi


def plan_change(vel_mps: F64, v_des_mps: F64, components: F64) -> F64:
    """(..., N, 3) the velocity change that takes each aircraft back to its plan, in the
    resolved ``components`` (1 resolved, 0 left to the plan anyway)."""
    return (v_des_mps - vel_mps) * components


def engaged(
    r: F64,
    w: F64,
    back: F64,
    cooperative: B,
    visible: B,
    radius_m: float,
    height_m: float,
    lookahead_s: float,
    reciprocal: bool = True,
) -> B:
    """(..., N, N) pairs that would be in conflict if own aircraft went back to its plan by
    the change ``back`` (..., N, 3): a cooperative intruder assumed to make the mirror
    change (relative velocity ``w - 2 back``), a passive one to fly on (``w - back``)."""
    factor = np.where(cooperative[..., None, :], 2.0 if reciprocal else 1.0, 1.0)[..., None]
    w_plan = w - factor * back[..., :, None, :]
    lo, hi = conflict_window(r, w_plan, radius_m, height_m, lookahead_s)
    return (lo < hi) & visible


def components(params: LogicParams) -> F64:
    """(3,) which velocity components MVP resolves (the others follow the plan)."""
    if params.mvp_mode is MvpMode.HORIZONTAL:
        return np.array([1.0, 1.0, 0.0])
    if params.mvp_mode is MvpMode.VERTICAL:
        return np.array([0.0, 0.0, 1.0])
    return np.ones(3)


def time_constants(params: LogicParams) -> F64:
    """(3,) what ``logic/resolve.py`` multiplies the uncapped attraction by to get the
    planned velocity the resume rule tests going back to (``v + a_att * T``), s.

    ``MvpCommand.DIRECT`` (``resolver = "mvp"``): the attraction's own time constants, so
    that this is the plan's velocity exactly. Otherwise the tracker's (as since the
    baselines were written, and for VO, which reads the same): with the 5 s tracker and the
    attraction's 20 s, a velocity a quarter of the way back to the plan (kept: the tracker's
    measured tables are with it; with ``DIRECT``'s 1 s it would be a twentieth, and the
    resume rule would release at once: 6.0 LoS pairs per run at n = 32 instead of 0.5)."""
    if params.mvp_command is MvpCommand.DIRECT and params.resolver is Resolver.MVP:
        th = params.att_time_constant_s
        return np.array([th, th, params.att_vs_time_constant_s])
    return command_time_constants(params)


def command_time_constants(params: LogicParams) -> F64:
    """(3,) the time constants the velocity change is flown with, ``a = dv / T``, s: the
    tracker's ``mvp_time_constant_s`` or ``DIRECT_S`` horizontally; vertically
    ``att_vs_time_constant_s`` (the guidance's vertical-speed lead: the target is then
    ``v_z + dv_z``, BlueSky's)."""
    th = DIRECT_S if params.mvp_command is MvpCommand.DIRECT else params.mvp_time_constant_s
    return np.array([th, th, params.att_vs_time_constant_s])


def cap_norm(a: F64, cap: F64) -> tuple[F64, F64]:
    """``a`` (..., 3) scaled down to norm at most ``cap`` (...), and the factor applied."""
    x, y, z = a[..., 0], a[..., 1], a[..., 2]
    norm = np.sqrt(x * x + y * y + z * z)
    scale = np.where(norm > cap, cap / np.where(norm > 0.0, norm, 1.0), 1.0)
    return a * scale[..., None], scale


def mvp_velocity_changes(
    r: F64, w: F64, cooperative: B, address: I64, params: LogicParams
) -> tuple[F64, B]:
    """(..., N, N, 3) MVP velocity change of own aircraft ``i`` for its conflict with ``j``
    (every pair, conflicting or not: mask it), all components, the cooperative share
    applied; and (..., N, N) whether the horizontal direction came from the tie rule."""
    rx, ry, rz = r[..., 0], r[..., 1], r[..., 2]
    wx, wy, wz = w[..., 0], w[..., 1], w[..., 2]
    a = wx * wx + wy * wy
    moving = a > _EPS
    t_cpa = np.where(moving, -(rx * wx + ry * wy) / np.where(moving, a, 1.0), 0.0)
    t = np.maximum(t_cpa, T_MIN_S)
    mx, my = rx + wx * t, ry + wy * t  # the intruder relative to own at the CPA
    dm = np.sqrt(mx * mx + my * my)
    dist = np.sqrt(rx * rx + ry * ry)
    tie = dm < TIE_M
    # Unit vector along which the CPA point is pushed (own moves the opposite way); a tie
    # pushes it to the left of the line of sight, so that own moves right of it.
    d_safe = np.where(dist > 0.0, dist, 1.0)
    m_safe = np.where(tie, 1.0, dm)
    ux = np.where(tie, -ry / d_safe, mx / m_safe)
    uy = np.where(tie, rx / d_safe, my / m_safe)
    ux = np.where(dist > 0.0, ux, 0.0)
    uy = np.where(dist > 0.0, uy, 0.0)
    miss = np.where(tie, 0.0, dm)
    radius = params.mvp_margin * params.h0_m
    outside = dist > radius
    along = np.sqrt(np.maximum(dist * dist - miss * miss, 0.0))
    angle = np.arcsin(np.clip(radius / d_safe, 0.0, 1.0)) - np.arcsin(
        np.clip(miss / d_safe, 0.0, 1.0)
    )
    angle = np.clip(angle, 0.0, 0.5 * np.pi - 1e-3)
    delta = np.where(outside, along * np.tan(angle), radius - miss)
    delta = np.maximum(delta, 0.0)
    # Vertical: the predicted vertical separation at the CPA (at the look-ahead's end when
    # the pair does not move horizontally) pushed out to the margin.
    tv = np.where(moving, np.clip(t_cpa, T_MIN_S, params.mvp_lookahead_s), params.mvp_lookahead_s)
    zc = rz + wz * tv
    own_lower = address[..., :, None] < address[..., None, :]
    up = np.where(np.abs(zc) <= 1.0, np.where(own_lower, 1.0, -1.0), np.sign(zc))
    delta_z = np.maximum(params.mvp_margin * params.v0_m - np.abs(zc), 0.0)
    share = np.where(cooperative[..., None, :], params.mvp_cooperative_share, 1.0)
    dv = np.stack(
        [
            -share * delta / t * ux,
            -share * delta / t * uy,
            -share * up * delta_z / tv,
        ],
        axis=-1,
    )
    return dv, tie


def resolve(
    r: F64,
    w: F64,
    vel_mps: F64,
    v_des_mps: F64,
    att_mps2: F64,
    cooperative: B,
    address: I64,
    visible: B,
    params: LogicParams,
    u_max_mps2: F64,
) -> Resolution:
    """The ``mvp`` command of every aircraft (see the module's docstring). ``v_des_mps``
    (..., N, 3): the velocity the plan asks for (the attraction's target); ``att_mps2``:
    the attraction; ``visible`` (..., N, N): intruders within the detection range."""
    h0, v0 = params.mvp_margin * params.h0_m, params.mvp_margin * params.v0_m
    look = params.mvp_lookahead_s
    own_coop = cooperative[..., :, None]
    lo, hi = conflict_window(r, w, h0, v0, look)
    conflict = (lo < hi) & visible & own_coop
    comp = components(params)
    dv_pair, tie = mvp_velocity_changes(r, w, cooperative, address, params)
    dv_pair = np.where(conflict[..., None], dv_pair * comp, 0.0)
    resolving = conflict.any(axis=-1)
    # The resume rule: hold the velocity while going back to the plan would conflict with
    # an intruder not yet passed (or within the zone).
    back = plan_change(vel_mps, v_des_mps, comp)
    pending = engaged(r, w, back, cooperative, visible, h0, v0, look, params.mvp_resume_reciprocal)
    pending &= own_coop
    closing = r[..., 0] * w[..., 0] + r[..., 1] * w[..., 1] < 0.0
    in_zone = (r[..., 0] ** 2 + r[..., 1] ** 2 < h0 * h0) & (np.abs(r[..., 2]) < v0)
    holding = (pending & (closing | in_zone)).any(axis=-1) & ~resolving
    a_pair = dv_pair / command_time_constants(params)
    # DIRECT: no avoidance cap, the guidance bounds bank and speed separately (a cap on the
    # norm would shrink the turn with the slow-down the speed envelope refuses anyway).
    direct = params.mvp_command is MvpCommand.DIRECT
    cap = np.full_like(u_max_mps2, np.inf) if direct else u_max_mps2
    a_res, scale = cap_norm(a_pair.sum(axis=-2), cap)
    a_pair = a_pair * scale[..., None, None]
    own = np.expand_dims(resolving | holding, -1)
    accel = np.where(own, a_res + att_mps2 * (1.0 - comp), att_mps2)
    mode_dir = MODE_VERTICAL if params.mvp_mode is MvpMode.VERTICAL else MODE_HORIZONTAL
    tied = tie & (mode_dir == MODE_HORIZONTAL)
    mode = np.where(conflict, np.where(tied, MODE_TIE, mode_dir), MODE_NONE)
    ax, ay, az = a_pair[..., 0], a_pair[..., 1], a_pair[..., 2]
    return Resolution(
        accel=accel,
        force=accel - att_mps2,
        pair_force=a_pair,
        demand=np.sqrt(ax * ax + ay * ay + az * az),
        mode=mode.astype(np.int64),
    )
