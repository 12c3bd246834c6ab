"""Conflict detection in three dimensions: a horizontal protected zone and a vertical band.

A loss of separation in 3-D needs both minima broken at once: the horizontal distance below
the horizontal minimum ``radius`` *and* the altitude difference below the vertical minimum
``half_height`` (both strict, as :func:`cdr.sim.geometry.loss_of_separation` is). With straight
horizontal tracks the horizontal part is the open interval of :func:`cdr.sim.geometry.
zone_crossing`; with a constant vertical speed the vertical part is the open interval in which
``|dz + dvz t| < half_height`` (:func:`band_crossing`); a conflict is their intersection, as in
BlueSky's state-based detection (``bluesky/traffic/asas/statebased.py``: the horizontal entry
and exit times intersected with the times of crossing the vertical band).

BlueSky assumes a constant vertical speed. An aircraft that climbs or descends to a flight
level and levels off there does not: its altitude is linear up to the level-off and constant
after. Each aircraft levels off at most once, so the altitude difference of a pair is linear on
at most three pieces (:class:`VerticalTrack`), and the exact first loss of separation is the
earliest over the pieces (:func:`first_loss_on_interval`).

Pure numpy, no knowledge of gymnasium, broadcasting as :mod:`cdr.sim.geometry` does.
Conventions as there: ``dz`` is the intruder's altitude *relative to the ownship* and ``dvz``
the intruder's vertical speed relative to the ownship; times are in simulation steps and
heights in one unit (the world's, for example feet) with vertical speeds in that unit per step.
The special cases: a vertical speed of zero (:data:`_EPS_RATE`) keeps the difference constant,
inside the band for all time or outside it for all time; a difference exactly at the minimum
is not a loss.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cdr.common.config import MVP_MARGIN_FACTOR
from cdr.sim.geometry import FloatArray, min_distance_on_interval, zone_crossing

#: Relative vertical speeds below this (height units per step) count as zero: the pair keeps
#: its altitude difference. (BlueSky instead replaces speeds below 1e-6 m/s by 1e-6 m/s, which
#: gives crossing times so far off that they act as never.)
_EPS_RATE = 1e-9


def band_crossing(
    dz: ArrayLike, dvz: ArrayLike, half_height: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Return ``(t_in, t_out)``: when the altitude difference enters and leaves the band.

    Solves ``|dz + dvz t| = half_height`` for a constant relative vertical speed. Level flight
    inside the band gives ``(-inf, +inf)``, level flight outside it (or exactly at its edge)
    ``(+inf, -inf)``, the same empty interval as :func:`cdr.sim.geometry.zone_crossing`'s.
    """
    dz, dvz, h = (np.asarray(a, dtype=np.float64) for a in (dz, dvz, half_height))
    moving = np.abs(dvz) > _EPS_RATE
    rate = np.where(moving, dvz, 1.0)
    a, b = (-h - dz) / rate, (h - dz) / rate
    inside = np.abs(dz) < h
    t_in = np.where(moving, np.minimum(a, b), np.where(inside, -np.inf, np.inf))
    t_out = np.where(moving, np.maximum(a, b), np.where(inside, np.inf, -np.inf))
    return t_in, t_out


def conflict_window(
    dx: ArrayLike,
    dy: ArrayLike,
    dvx: ArrayLike,
    dvy: ArrayLike,
    dz: ArrayLike,
    dvz: ArrayLike,
    radius: ArrayLike,
    half_height: ArrayLike,
) -> tuple[FloatArray, FloatArray]:
    """Return ``(t_in, t_out)``: the open interval in which both minima are broken, for
    constant velocities. Empty (``t_in >= t_out``) where the horizontal and the vertical
    intervals do not overlap; ``(+inf, -inf)`` where either never happens."""
    h_in, h_out = zone_crossing(dx, dy, dvx, dvy, radius)
    v_in, v_out = band_crossing(dz, dvz, half_height)
    t_in, t_out = np.maximum(h_in, v_in), np.minimum(h_out, v_out)
    empty = t_in >= t_out
    return np.where(empty, np.inf, t_in), np.where(empty, -np.inf, t_out)


def in_conflict(
    dx: ArrayLike,
    dy: ArrayLike,
    dvx: ArrayLike,
    dvy: ArrayLike,
    dz: ArrayLike,
    dvz: ArrayLike,
    separation: ArrayLike,
    vertical_separation: ArrayLike,
    lookahead: ArrayLike,
) -> NDArray[np.bool_]:
    """Return whether a 3-D loss of separation is predicted within ``lookahead`` (constant
    velocities): the window of :func:`conflict_window` is not behind and starts before the
    look-ahead ends. An ongoing loss of separation is a conflict."""
    t_in, t_out = conflict_window(dx, dy, dvx, dvy, dz, dvz, separation, vertical_separation)
    return (t_out > 0.0) & (t_in < np.asarray(lookahead, dtype=np.float64))


def loss_of_separation(
    distance: ArrayLike, dz: ArrayLike, separation: ArrayLike, vertical_separation: ArrayLike
) -> NDArray[np.bool_]:
    """Return whether both minima are broken: ``distance < separation`` and
    ``|dz| < vertical_separation``. The same rule, with the collision minima, is a collision."""
    return (np.asarray(distance) < np.asarray(separation)) & (
        np.abs(np.asarray(dz)) < np.asarray(vertical_separation)
    )


def level_off_time(altitude: ArrayLike, vertical_speed: ArrayLike, level: ArrayLike) -> FloatArray:
    """Return the time at which an aircraft reaches its flight ``level`` and levels off there.

    ``+inf`` for level flight or a level of NaN (no level-off: a constant vertical speed);
    ``0`` for an aircraft at its level. A vertical speed away from the level is refused
    (ValueError naming the first such altitude, speed and level): it never levels off, and
    an aircraft that should is misconfigured.
    """
    z, vz, level = (np.asarray(a, dtype=np.float64) for a in (altitude, vertical_speed, level))
    moving = np.abs(vz) > _EPS_RATE
    t = np.where(moving & ~np.isnan(level), (level - z) / np.where(moving, vz, 1.0), np.inf)
    away = t < 0.0
    if away.any():
        i = np.argwhere(away)[0]
        z0, v0, l0 = (np.broadcast_to(a, away.shape)[tuple(i)] for a in (z, vz, level))
        raise ValueError(
            f"an aircraft at altitude {z0:g} with vertical speed {v0:g} moves away from its "
            f"level {l0:g}: a vertical speed must point at the level it levels off at"
        )
    return t


@dataclass(frozen=True)
class VerticalTrack:
    """The altitude difference of a pair, linear on three pieces of time.

    Piece ``k`` holds for ``starts[k] <= t <= ends[k]`` (the first begins at ``-inf``, the
    last ends at ``+inf``; a piece is of zero length where the two level-offs coincide or one is
    at ``t = 0``, and empty where a level-off never comes, at ``+inf``), on which
    ``dz(t) = intercepts[k] + rates[k] t``. The last axis of each array is the piece.
    """

    starts: FloatArray
    ends: FloatArray
    intercepts: FloatArray
    rates: FloatArray

    @classmethod
    def of(
        cls,
        own_altitude: ArrayLike,
        own_vertical_speed: ArrayLike,
        own_level: ArrayLike,
        intruder_altitude: ArrayLike,
        intruder_vertical_speed: ArrayLike,
        intruder_level: ArrayLike,
    ) -> VerticalTrack:
        """Return the track of a pair at ``t = 0``: each aircraft climbs or descends at its
        vertical speed until its level (NaN: never levels off; see :func:`level_off_time`),
        then flies level."""
        z_o, vz_o, z_i, vz_i = (
            np.asarray(a, dtype=np.float64)
            for a in (own_altitude, own_vertical_speed, intruder_altitude, intruder_vertical_speed)
        )
        t_o = level_off_time(z_o, vz_o, own_level)
        t_i = level_off_time(z_i, vz_i, intruder_level)
        t_o, t_i, z_o, vz_o, z_i, vz_i = np.broadcast_arrays(t_o, t_i, z_o, vz_o, z_i, vz_i)
        first, second = np.minimum(t_o, t_i), np.maximum(t_o, t_i)

        def dz_rate(t: FloatArray) -> FloatArray:
            """The relative vertical speed on the piece that starts at ``t``."""
            return np.where(t_i > t, vz_i, 0.0) - np.where(t_o > t, vz_o, 0.0)

        def dz_at(t: FloatArray) -> FloatArray:
            """The altitude difference at a finite time ``t >= 0``."""
            own = z_o + vz_o * np.minimum(t, t_o)
            intruder = z_i + vz_i * np.minimum(t, t_i)
            return intruder - own

        rates = [dz_rate(np.full_like(first, -np.inf)), dz_rate(first), dz_rate(second)]
        # A piece that never begins (its level-off is at +inf) is empty: any line will do.
        finite_first = np.where(np.isfinite(first), first, 0.0)
        finite_second = np.where(np.isfinite(second), second, 0.0)
        intercepts = [
            z_i - z_o,
            dz_at(finite_first) - rates[1] * finite_first,
            dz_at(finite_second) - rates[2] * finite_second,
        ]
        starts = np.stack([np.full_like(first, -np.inf), first, second], axis=-1)
        ends = np.stack([first, second, np.full_like(first, np.inf)], axis=-1)
        return cls(starts, ends, np.stack(intercepts, axis=-1), np.stack(rates, axis=-1))

    def __getitem__(self, index: Any) -> VerticalTrack:
        """Return the tracks at ``index`` of the leading axes (a batch of tracks, sliced)."""
        return VerticalTrack(*(a[index] for a in (self.starts, self.ends, self.intercepts,
                                                   self.rates)))  # fmt: skip

    def dz(self, t: ArrayLike) -> FloatArray:
        """Return the altitude difference at times ``t`` (one per track, broadcast)."""
        t = np.asarray(t, dtype=np.float64)[..., None]
        piece = (t >= self.starts) & (t <= self.ends)
        first = np.argmax(piece, axis=-1)[..., None]
        intercept = np.take_along_axis(np.broadcast_to(self.intercepts, piece.shape), first, -1)
        rate = np.take_along_axis(np.broadcast_to(self.rates, piece.shape), first, -1)
        return (intercept + rate * t)[..., 0]


def first_loss_on_interval(
    dx: ArrayLike,
    dy: ArrayLike,
    dvx: ArrayLike,
    dvy: ArrayLike,
    track: VerticalTrack,
    radius: ArrayLike,
    half_height: ArrayLike,
    t0: ArrayLike,
    t1: ArrayLike,
) -> FloatArray:
    """Return the first time in ``[t0, t1]`` at which both minima are broken; ``+inf`` where
    they never are within the window.

    The horizontal tracks are straight (relative position and velocity at ``t = 0``), the
    vertical one is ``track`` (level-offs included). ``t0`` itself when the pair is already in
    a loss of separation at ``t0``. The same function gives collisions (with the collision
    minima) and, over ``[0, look-ahead]``, conflicts.
    """
    h_in, h_out = zone_crossing(dx, dy, dvx, dvy, radius)
    t0, t1 = (np.asarray(a, dtype=np.float64) for a in (t0, t1))
    h = np.asarray(half_height, dtype=np.float64)
    best: FloatArray = np.asarray(np.inf)
    for k in range(track.starts.shape[-1]):
        v_in, v_out = band_crossing(track.intercepts[..., k], track.rates[..., k], h)
        # The loss is the open interval (lo, hi) of both minima broken, on the closed piece
        # [a, b] of the window: empty unless max(lo, a) < hi, lo < b and a <= b. A pair that
        # only touches a minimum (a level-off exactly at it) is never in a loss.
        lo, hi = np.maximum(h_in, v_in), np.minimum(h_out, v_out)
        a, b = np.maximum(track.starts[..., k], t0), np.minimum(track.ends[..., k], t1)
        start = np.maximum(lo, a)
        hit = (start < hi) & (lo < b) & (a <= b)
        best = np.minimum(best, np.where(hit, start, np.inf))
    return best


def band_windows(
    track: VerticalTrack, half_height: ArrayLike, t0: ArrayLike, t1: ArrayLike
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """Return ``(lo, hi, inside)``: the windows ``[lo, hi]`` of ``[t0, t1]`` in which the pair
    is inside the vertical band (``|dz| < half_height``), one per piece of ``track`` (last
    axis), and whether each holds a time inside it.

    The band is open, so a pair that only touches its edge is never inside it; a window of
    zero length counts where its one instant is strictly inside (a window ``[t0, t0]``). The
    union of the windows marked ``inside`` is where the pair is inside the band.
    """
    t0, t1 = (np.asarray(a, dtype=np.float64)[..., None] for a in (t0, t1))
    v_in, v_out = band_crossing(track.intercepts, track.rates, np.asarray(half_height)[..., None])
    lo = np.maximum(np.maximum(v_in, track.starts), t0)
    hi = np.minimum(np.minimum(v_out, track.ends), t1)
    inside = (lo < hi) | ((lo == hi) & (v_in < lo) & (lo < v_out))
    return lo, hi, inside


def min_distance_in_band(
    dx: ArrayLike,
    dy: ArrayLike,
    dvx: ArrayLike,
    dvy: ArrayLike,
    track: VerticalTrack,
    half_height: ArrayLike,
    t0: ArrayLike,
    t1: ArrayLike,
) -> FloatArray:
    """Return the smallest horizontal distance over the times in ``[t0, t1]`` at which the
    pair is inside the vertical band (``|dz| < half_height``); ``+inf`` where it never is.

    The 3-D form of :func:`cdr.sim.geometry.min_distance_on_interval`: the separation that
    the proximity penalty and the loss-of-separation count see, since a pair outside the band
    is separated however close it is horizontally. The smallest distance is taken over the
    closure of each window of :func:`band_windows` (its infimum).
    """
    lo, hi, inside = band_windows(track, half_height, t0, t1)
    horizontal = (np.asarray(a, dtype=np.float64)[..., None] for a in (dx, dy, dvx, dvy))
    _, d = min_distance_on_interval(
        *horizontal, np.where(inside, lo, 0.0), np.where(inside, hi, 0.0)
    )
    return np.where(inside, d, np.inf).min(axis=-1)


def mvp_vertical_change(
    dz: ArrayLike,
    dvz: ArrayLike,
    vertical_separation: ArrayLike,
    t_los: ArrayLike,
    lookahead: ArrayLike,
    margin_factor: float = MVP_MARGIN_FACTOR,
    min_time_steps: float = 1.0,
) -> FloatArray:
    """Return the ownship's MVP vertical-speed change for each conflict (height units/step).

    The vertical part of BlueSky's ``MVP.MVP`` (``bluesky/traffic/asas/mvp.py``), with
    ``h_m = margin_factor * vertical_separation``, ``dz`` and ``dvz`` the intruder's relative
    altitude and vertical speed, and ``t_los`` the time to the loss of separation:

    * the intrusion is ``h_m`` for a pair that closes vertically, ``h_m - |dz|`` for level flight;
    * the time to solve it is ``|dz / dvz|`` (to the same altitude), or ``t_los`` for level
      flight and wherever ``|dz / dvz|`` exceeds the look-ahead (the intrusion is then ``h_m``);
    * the ownship's change is the intrusion over that time, in the sign of ``dvz``: it follows
      the intruder's vertical motion, which slows the pair's closing; BlueSky's
      "the aircraft with the higher climb or descent rate reduces it".

    Three choices of this study, where BlueSky's setting does not carry over:

    * BlueSky halves the vertical change because both aircraft resolve; here the intruders do
      not, so the ownship takes all of it.
    * For level flight BlueSky's change is always downward, even toward an intruder below;
      here it moves away from the intruder (up from one below or at the same level, down from
      one above).
    * A pair that already diverges vertically (a loss of separation in progress, or a
      horizontal conflict with the pair drifting apart in altitude) would, followed, be pushed
      together again; here the ownship moves away from the intruder, by what is left to the
      margin, ``h_m - |dz|``, over ``t_los``.

    The time to solve is at least
    ``min_time_steps`` (the 2-D MVP's floor on ``|tcpa|``), so that a pair crossing levels
    now gets a finite change.
    """
    dz, dvz, h, t_los, lookahead = (
        np.asarray(a, dtype=np.float64) for a in (dz, dvz, vertical_separation, t_los, lookahead)
    )
    h_m = margin_factor * h
    moving = np.abs(dvz) > _EPS_RATE
    closing = moving & (dz * dvz <= 0.0)
    t_level = np.abs(dz / np.where(moving, dvz, 1.0))  # to the same altitude
    in_time = closing & (t_level <= lookahead)
    t_solve = np.maximum(np.where(in_time, t_level, t_los), min_time_steps)
    rest = np.maximum(h_m - np.abs(dz), 0.0)
    intrusion = np.where(closing | ~moving & (t_los > lookahead), h_m, rest)
    away = np.where(dz > 0.0, -1.0, 1.0)
    return intrusion / t_solve * np.where(closing, np.sign(dvz), away)


__all__ = [
    "VerticalTrack",
    "band_crossing",
    "band_windows",
    "conflict_window",
    "first_loss_on_interval",
    "in_conflict",
    "level_off_time",
    "loss_of_separation",
    "min_distance_in_band",
    "mvp_vertical_change",
]
