"""The attractive force: the paper's "effect of an autopilot" pulling each aircraft to
the next waypoint of its flight plan at the planned speed and altitude profile.

The paper never gives the law; this one is a first-order velocity tracker:
- horizontal: desired velocity = planned speed towards the next waypoint (or along the
  current track once the route is flown), ``a_h = (v_des - v_h) / T``;
- vertical: desired vertical speed = the planned rate towards the target altitude,
  reduced proportionally near it, ``a_z = (vz_des - v_z) / T_z``;
- the whole capped at ``att_accel_max_mps2``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from acas_fdm.logic.params import Attraction, LogicParams

F64 = NDArray[np.float64]
B = NDArray[np.bool_]


def desired_vertical_speed(alt_error_m: F64, planned_vs_mps: F64, params: LogicParams) -> F64:
    """Planned climb/descent rate towards the target, reduced proportionally near it."""
    demand = params.att_alt_gain_per_s * alt_error_m
    return np.clip(demand, -planned_vs_mps, planned_vs_mps)


def attractive_force(
    pos_m: F64,
    vel_mps: F64,
    target_m: F64,
    has_target: B,
    speed_mps: F64,
    planned_vs_mps: F64,
    params: LogicParams,
    leg_start_m: F64 | None = None,
    direction: F64 | None = None,
) -> F64:
    """(N, 3) attractive acceleration. ``target_m`` (N, 3) is the next waypoint (its
    altitude is the target altitude even when ``has_target`` is False). ``speed_mps`` is
    the ground speed wanted along the course (in wind, :func:`acas_fdm.simulation.plan_over_ground`
    makes it the one that flies the planned true airspeed)."""
    vh = vel_mps[..., :2]
    if direction is None:  # (N, 2): :func:`attraction_direction`, if the caller has it
        direction = attraction_direction(pos_m, vel_mps, target_m, has_target, params, leg_start_m)
    if params.att_course_error_max_rad < np.pi:
        direction = _clamp_course(direction, vel_mps[..., :2], params.att_course_error_max_rad)
    v_des = direction * speed_mps[..., None]
    a_h = (v_des - vh) / params.att_time_constant_s
    vz_des = desired_vertical_speed(target_m[..., 2] - pos_m[..., 2], planned_vs_mps, params)
    a_z = (vz_des - vel_mps[..., 2]) / params.att_vs_time_constant_s
    a = np.concatenate([a_h, a_z[..., None]], axis=-1)
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    norm = np.sqrt(ax * ax + ay * ay + az * az)[..., None]  # |a|
    cap = params.att_accel_max_mps2
    return np.where(norm > cap, a * (cap / np.where(norm > 0.0, norm, 1.0)), a)


def attraction_direction(
    pos_m: F64,
    vel_mps: F64,
    target_m: F64,
    has_target: B,
    params: LogicParams,
    leg_start_m: F64 | None = None,
) -> F64:
    """(N, 2) unit ground course the attraction pulls along: towards the next waypoint
    (along the leg, with an intercept, for ``Attraction.LEG``), the current track once
    the route is flown."""
    to_wp = target_m[..., :2] - pos_m[..., :2]
    dist = _norm2(to_wp)
    vh = vel_mps[..., :2]
    vh_norm = _norm2(vh)
    track = np.where(vh_norm > 1e-6, vh / np.where(vh_norm > 1e-6, vh_norm, 1.0), 0.0)
    towards = np.where(dist > 1e-6, to_wp / np.where(dist > 1e-6, dist, 1.0), track)
    if params.attraction is Attraction.LEG and leg_start_m is not None:
        towards = _leg_direction(pos_m[..., :2], leg_start_m, target_m[..., :2], towards, params)
    return np.where(has_target[..., None], towards, track)


def _clamp_course(direction: F64, vh: F64, max_rad: float) -> F64:
    """``direction`` (unit, (N, 2)) turned back towards the track of ``vh`` to at most
    ``max_rad`` from it, on its own side (an exact reversal: to the right)."""
    vx, vy = vh[..., 0], vh[..., 1]
    dx, dy = direction[..., 0], direction[..., 1]
    speed = np.sqrt(vx * vx + vy * vy)
    # |course error| > max_rad  <=>  cos(error) < cos(max_rad): one test, no angle.
    over = (speed > 1e-6) & (vx * dx + vy * dy < np.cos(max_rad) * speed)
    if not over.any():
        return direction
    tx, ty = vx / np.where(over, speed, 1.0), vy / np.where(over, speed, 1.0)
    cross = tx * dy - ty * dx  # > 0: the course is to the left of the track
    side = np.where(cross > 0.0, 1.0, -1.0)  # straight behind (cross 0): to the right
    c, s = np.cos(max_rad), np.sin(max_rad) * side
    clamped = np.stack([tx * c - ty * s, tx * s + ty * c], axis=-1)
    return np.where(over[..., None], clamped, direction)


def _norm2(v: F64) -> F64:
    """(N, 1) norms of the rows of ``v`` (N, 2): ``np.linalg.norm(v, axis=-1,
    keepdims=True)``, the same values, cheaper on small arrays."""
    return np.sqrt(v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1])[..., None]


def _leg_direction(
    pos_m: F64, leg_start_m: F64, target_m: F64, fallback: F64, params: LogicParams
) -> F64:
    """Course along the leg, turned back towards it by an intercept angle growing with
    the cross-track error (capped); straight at the waypoint where the leg is empty."""
    leg = target_m - leg_start_m
    length = np.linalg.norm(leg, axis=-1, keepdims=True)
    u = leg / np.where(length > 0.0, length, 1.0)
    rel = pos_m - leg_start_m
    right = np.stack([u[..., 1], -u[..., 0]], axis=-1)
    xtrack = np.einsum("...j,...j->...", rel, right)  # > 0: right of the leg
    angle = params.att_intercept_max_rad * np.clip(xtrack / params.att_intercept_scale_m, -1.0, 1.0)
    # Turn left (towards the leg) by `angle` when right of it.
    c, s = np.cos(angle), np.sin(angle)
    d = np.stack([u[..., 0] * c - u[..., 1] * s, u[..., 0] * s + u[..., 1] * c], axis=-1)
    # Close to the waypoint the leg direction and the point direction agree; past the
    # leg's end keep the point attractor.
    return np.where(length > 0.0, d, fallback)
