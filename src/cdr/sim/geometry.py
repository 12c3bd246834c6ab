"""State-based conflict detection: closest point of approach, protected-zone crossings, events.

Pure numpy, no knowledge of gymnasium. Every function broadcasts over its arguments, so the same
call serves one intruder, all intruders of a scenario, or a batch of scenarios.

Conventions: ``(dx, dy)`` is the intruder's position *relative to the ownship* and
``(dvx, dvy)`` the intruder's velocity relative to the ownship, so the separation vector at time
``t`` (in the same unit as the velocities, here simulation steps) is ``(dx + dvx t, dy + dvy t)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

#: Relative speeds squared below this are treated as zero (parallel flight at equal speed).
_EPS_SPEED2 = 1e-12
#: Heading changes smaller than this (rad) are no change: stored scenarios are rounded to 1e-6,
#: so "head for the target" on the nominal route differs from the stored heading by ~1e-8 rad.
HEADING_TOL_RAD = 1e-6
_TWO_PI = 2.0 * math.pi


def cpa(
    dx: ArrayLike, dy: ArrayLike, dvx: ArrayLike, dvy: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Return ``(tcpa, dcpa)``: time to and distance at the closest point of approach.

    ``tcpa`` is negative when the aircraft are already diverging. With zero relative velocity the
    distance never changes: ``tcpa = 0`` and ``dcpa`` is the current distance.
    """
    dx, dy, dvx, dvy = (np.asarray(a, dtype=np.float64) for a in (dx, dy, dvx, dvy))
    dv2 = dvx * dvx + dvy * dvy
    moving = dv2 > _EPS_SPEED2
    tcpa = np.where(moving, -(dx * dvx + dy * dvy) / np.where(moving, dv2, 1.0), 0.0)
    dcpa = np.hypot(dx + dvx * tcpa, dy + dvy * tcpa)
    return tcpa, dcpa


def zone_crossing(
    dx: ArrayLike, dy: ArrayLike, dvx: ArrayLike, dvy: ArrayLike, radius: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Return ``(t_in, t_out)``: when the separation enters and leaves a circle of ``radius``.

    Solves ``|d + dv t| = radius``. Where the straight relative track never comes within
    ``radius`` (or the aircraft do not move relative to each other and are outside it),
    ``t_in = +inf`` and ``t_out = -inf``. Relative rest inside the circle gives
    ``(-inf, +inf)``. Times may be negative (the crossing lies in the past).
    """
    dx, dy, dvx, dvy, radius = (np.asarray(a, dtype=np.float64) for a in (dx, dy, dvx, dvy, radius))
    tcpa, dcpa = cpa(dx, dy, dvx, dvy)
    dv2 = dvx * dvx + dvy * dvy
    moving = dv2 > _EPS_SPEED2
    inside = dcpa < radius
    half = np.sqrt(np.maximum(radius * radius - dcpa * dcpa, 0.0) / np.where(moving, dv2, 1.0))
    t_in = np.where(inside, np.where(moving, tcpa - half, -np.inf), np.inf)
    t_out = np.where(inside, np.where(moving, tcpa + half, np.inf), -np.inf)
    return t_in, t_out


def in_conflict(
    dx: ArrayLike,
    dy: ArrayLike,
    dvx: ArrayLike,
    dvy: ArrayLike,
    separation: ArrayLike,
    lookahead: ArrayLike,
) -> NDArray[np.bool_]:
    """Return whether a loss of separation is predicted within ``lookahead``.

    The standard state-based test: ``dcpa < R``, the zone is not already behind
    (``t_out > 0``) and it is entered before the look-ahead ends (``t_in < lookahead``). An
    ongoing loss of separation is a conflict.
    """
    t_in, t_out = zone_crossing(dx, dy, dvx, dvy, separation)
    return (t_out > 0.0) & (t_in < np.asarray(lookahead, dtype=np.float64))


def min_distance_on_interval(
    dx: ArrayLike,
    dy: ArrayLike,
    dvx: ArrayLike,
    dvy: ArrayLike,
    t0: ArrayLike,
    t1: ArrayLike,
) -> tuple[FloatArray, FloatArray]:
    """Return ``(t_min, d_min)``: the smallest separation over ``t0 <= t <= t1`` and its time.

    This is the exact minimum of a straight relative track over a window, used to detect events
    that happen between two decisions. Empty windows (``t1 < t0``) give ``d_min = +inf``.
    """
    dx, dy, dvx, dvy, t0, t1 = (np.asarray(a, dtype=np.float64) for a in (dx, dy, dvx, dvy, t0, t1))
    tcpa, _ = cpa(dx, dy, dvx, dvy)
    t_min = np.clip(tcpa, t0, np.maximum(t0, t1))
    d_min = np.hypot(dx + dvx * t_min, dy + dvy * t_min)
    d_min = np.where(t1 >= t0, d_min, np.inf)
    return t_min, d_min


def first_entry_on_interval(
    dx: ArrayLike,
    dy: ArrayLike,
    dvx: ArrayLike,
    dvy: ArrayLike,
    radius: ArrayLike,
    t0: ArrayLike,
    t1: ArrayLike,
) -> FloatArray:
    """Return the first time in ``[t0, t1]`` at which the separation is below ``radius``.

    ``t0`` itself when already inside at ``t0``; the zone entry (the infimum of the times
    inside) when the window holds times after it; ``+inf`` when never inside within the window,
    a window that ends exactly at the entry included (there the separation only reaches
    ``radius``, it is not below it).
    """
    t_in, t_out = zone_crossing(dx, dy, dvx, dvy, radius)
    t0 = np.asarray(t0, dtype=np.float64)
    t1 = np.asarray(t1, dtype=np.float64)
    start = np.maximum(t_in, t0)
    inside_at_t0 = t_in < t0
    hit = (start < t_out) & (t1 >= t0) & ((start < t1) | inside_at_t0)
    return np.where(hit, start, np.inf)


def loss_of_separation(distance: ArrayLike, separation: ArrayLike) -> NDArray[np.bool_]:
    """Return whether ``distance`` is below the separation minimum (a loss of separation)."""
    return np.asarray(distance) < np.asarray(separation)


def collision(distance: ArrayLike, collision_radius: ArrayLike) -> NDArray[np.bool_]:
    """Return whether ``distance`` is below the collision radius."""
    return np.asarray(distance) < np.asarray(collision_radius)


def heading_vector(heading_deg: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Return the unit vector ``(cos, sin)`` of a heading in degrees (0 = +x, counter-clockwise)."""
    rad = np.deg2rad(np.asarray(heading_deg, dtype=np.float64))
    return np.cos(rad), np.sin(rad)


def heading_changed(delta_rad: float) -> bool:
    """Return whether a heading change of ``delta_rad`` (any size; wrapped to [-pi, pi)) is
    one: larger than :data:`HEADING_TOL_RAD`. The ownship's and the cooperative intruders'
    heading changes are counted by it."""
    return abs((delta_rad + math.pi) % _TWO_PI - math.pi) > HEADING_TOL_RAD


def time_to_exit_box(
    x: ArrayLike, y: ArrayLike, vx: ArrayLike, vy: ArrayLike, width: float, height: float
) -> FloatArray:
    """Return the time at which a point at ``(x, y)`` inside ``[0, W] x [0, H]`` leaves it.

    ``+inf`` for a point at rest. A point already outside gives ``0``.
    """
    x, y, vx, vy = (np.asarray(a, dtype=np.float64) for a in (x, y, vx, vy))
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(vx > 0, (width - x) / vx, np.where(vx < 0, -x / vx, np.inf))
        ty = np.where(vy > 0, (height - y) / vy, np.where(vy < 0, -y / vy, np.inf))
    outside = (x < 0) | (x > width) | (y < 0) | (y > height)
    return np.where(outside, 0.0, np.maximum(np.minimum(tx, ty), 0.0))


def straight_track(
    x: ArrayLike, y: ArrayLike, heading_deg: ArrayLike, speed: ArrayLike, t_ref: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Return ``(x0, y0, vx, vy)``: a straight track at ``(x, y)`` at time ``t_ref``, referred
    to ``t = 0``, so that its position at ``t`` is :func:`track_position` ``(x0, y0, vx, vy, t)``.

    ``heading_deg`` as in :func:`heading_vector`, ``speed`` in px per step. The arithmetic is the
    environment's, so positions computed from it equal the ones the environment flew, bit for bit.
    """
    x, y, speed, t_ref = (np.asarray(a, dtype=np.float64) for a in (x, y, speed, t_ref))
    vx, vy = heading_vector(heading_deg)
    vx, vy = vx * speed, vy * speed
    return x - vx * t_ref, y - vy * t_ref, vx, vy


def track_position(
    x0: ArrayLike, y0: ArrayLike, vx: ArrayLike, vy: ArrayLike, t: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Return the position ``(x0 + vx t, y0 + vy t)`` of a straight track at time ``t``."""
    x0, y0, vx, vy, t = (np.asarray(a, dtype=np.float64) for a in (x0, y0, vx, vy, t))
    return x0 + vx * t, y0 + vy * t


@dataclass(frozen=True)
class ClosestApproach:
    """Where a flown path came closest to each of ``M`` straight tracks (arrays of ``M``)."""

    t: FloatArray
    """Time of the closest approach (NaN: the path and the track never existed at once)."""
    distance: FloatArray
    """Separation then."""
    own_xy: FloatArray
    """``(M, 2)`` position on the path then."""
    other_xy: FloatArray
    """``(M, 2)`` position on the track then."""


def closest_approach_on_path(
    path: ArrayLike,
    x0: ArrayLike,
    y0: ArrayLike,
    vx: ArrayLike,
    vy: ArrayLike,
    t_on: ArrayLike,
    t_off: ArrayLike,
) -> ClosestApproach:
    """Return the exact closest approach of a piecewise-straight path to each straight track.

    ``path`` is an ``(n, 3)`` array of ``(t, x, y)`` vertices, flown at constant velocity between
    them (the ownship between two decisions). Track ``i`` is at ``(x0 + vx t, y0 + vy t)``
    (:func:`straight_track`) while ``t_on[i] <= t <= t_off[i]`` (an intruder from its spawn to
    its exit from the canvas). On each segment the minimum is :func:`min_distance_on_interval`
    over the part of the segment during which the track exists; the result is the smallest
    over the segments.
    """
    path = np.asarray(path, dtype=np.float64)
    x0, y0, vx, vy, t_on, t_off = (
        np.atleast_1d(np.asarray(a, dtype=np.float64)) for a in (x0, y0, vx, vy, t_on, t_off)
    )
    m = x0.shape[0]
    nan = np.full(m, np.nan)
    if path.ndim != 2 or path.shape[1] != 3 or path.shape[0] < 2:
        return ClosestApproach(nan, nan.copy(), np.full((m, 2), np.nan), np.full((m, 2), np.nan))
    t0, px, py = path[:-1, 0], path[:-1, 1], path[:-1, 2]
    dt = np.diff(path[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        pvx = np.where(dt > 0, np.diff(path[:, 1]) / dt, 0.0)
        pvy = np.where(dt > 0, np.diff(path[:, 2]) / dt, 0.0)
    # Segments along axis 0, tracks along axis 1.
    ox, oy = track_position(x0[None], y0[None], vx[None], vy[None], t0[:, None])
    tau, d = min_distance_on_interval(
        ox - px[:, None],
        oy - py[:, None],
        vx[None] - pvx[:, None],
        vy[None] - pvy[:, None],
        np.maximum(t_on[None] - t0[:, None], 0.0),
        np.minimum(t_off[None] - t0[:, None], dt[:, None]),
    )
    seg = np.argmin(d, axis=0)
    cols = np.arange(m)
    ok = np.isfinite(d[seg, cols])
    tau_best = tau[seg, cols]
    t_best = np.where(ok, t0[seg] + tau_best, np.nan)
    own = np.column_stack([px[seg] + pvx[seg] * tau_best, py[seg] + pvy[seg] * tau_best])
    other = np.column_stack(track_position(x0, y0, vx, vy, t_best))
    return ClosestApproach(
        t_best,
        np.where(ok, d[seg, cols], np.nan),
        np.where(ok[:, None], own, np.nan),
        np.where(ok[:, None], other, np.nan),
    )
