"""The vertical half of a 3-D episode: altitudes, climbs, level-offs, and what they do to
separation over a decision (docs/vertical.md).

:class:`~cdr.sim.env.ConflictEnv` keeps the horizontal motion exactly as in 2-D and asks this
class what the third dimension changes: the ownship's commanded flight level (CLIMB and
DESCEND), the intruders' climbs and level-offs, the first 3-D collision in a decision, the
horizontal distance kept while inside the vertical band, and whether the ownship is at its
cruise level. Times are simulation steps from the episode's start, heights feet, vertical
speeds feet per step.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from cdr.common.config import VerticalConfig
from cdr.sim import vertical
from cdr.sim.scenarios_3d import Scenario3D

#: Altitudes within this of a level count as at it (feet): stored values are rounded to 1e-6.
_LEVEL_TOL_FT = 1e-6


class VerticalMotion:
    """The ownship's and the intruders' altitudes in one episode."""

    def __init__(self, cfg: VerticalConfig) -> None:
        self.cfg = cfg
        self._rate = float(cfg.per_step(cfg.climb_rate_fpm))

    def reset(self, s: Scenario3D, spawn: np.ndarray) -> None:
        """Start an episode: the ownship level at its cruise level, the intruders' profiles
        referred to ``t = 0`` (a climb extended back before its spawn step)."""
        self.cruise = float(s.own_altitude_ft)
        self.z, self.vz, self.level = self.cruise, 0.0, self.cruise
        self.changes = 0
        vz = np.asarray(self.cfg.per_step(np.asarray(s.intruder_vz_fpm, dtype=np.float64)))
        self._ivz = vz
        self._iz0 = s.intruder_altitude_ft - vz * spawn
        moving = vz != 0.0
        self._ilevel = np.where(moving, s.intruder_level_ft, np.nan)
        self._ioff = vertical.level_off_time(self._iz0, vz, self._ilevel)
        self._tracks: dict[float, vertical.VerticalTrack] = {}
        self._tracks_at: tuple[float, float] | None = None

    # ----------------------------------------------------------------------------------------
    # The ownship's commands
    # ----------------------------------------------------------------------------------------

    def can_move(self, up: bool) -> bool:
        """Return whether one more level up (or down) stays inside the altitude bounds."""
        step = self.cfg.level_spacing_ft if up else -self.cfg.level_spacing_ft
        return abs(self.level + step - self.cruise) <= self.cfg.altitude_band_ft + _LEVEL_TOL_FT

    def command(self, up: bool) -> None:
        """CLIMB (``up``) or DESCEND: the next flight level up or down from the commanded one,
        at the climb rate. A level beyond the altitude bounds changes nothing (the KEEP it
        becomes)."""
        if not self.can_move(up):
            return
        self.level += self.cfg.level_spacing_ft if up else -self.cfg.level_spacing_ft
        self.changes += 1
        self._aim()

    def _speed_toward(self, levels: np.ndarray) -> np.ndarray:
        """Return the ownship's vertical speed toward each of ``levels``: the climb rate, 0
        once there."""
        gap = levels - self.z
        return np.where(np.abs(gap) <= _LEVEL_TOL_FT, 0.0, np.copysign(self._rate, gap))

    def _aim(self) -> None:
        self.vz = float(self._speed_toward(np.asarray(self.level)))

    def advance(self, dt: float) -> None:
        """Fly ``dt`` steps: climb or descend toward the commanded level, level off there."""
        if self.vz == 0.0:
            return
        t_off = (self.level - self.z) / self.vz
        if dt >= t_off:
            self.z, self.vz = self.level, 0.0
        else:
            self.z += self.vz * dt

    def at_cruise(self) -> bool:
        """Return whether the ownship is at its cruise level: within the tolerance, level."""
        return self.vz == 0.0 and abs(self.z - self.cruise) < self.cfg.cruise_tolerance_ft

    # ----------------------------------------------------------------------------------------
    # The intruders, relative to the ownship
    # ----------------------------------------------------------------------------------------

    def intruder_altitudes(self, t: float) -> np.ndarray:
        """Return each intruder's altitude at step ``t`` (feet)."""
        return self._iz0 + self._ivz * np.minimum(t, self._ioff)

    def intruder_levels(self, t: float) -> np.ndarray:
        """Return the level each intruder flies to (its altitude once level), feet."""
        moving = (t < self._ioff) & ~np.isnan(self._ilevel)
        return np.where(moving, self._ilevel, self.intruder_altitudes(t))

    def intruder_vertical_speeds(self, t: float) -> np.ndarray:
        """Return each intruder's vertical speed at step ``t`` (feet per step)."""
        return np.where(t < self._ioff, self._ivz, 0.0)

    def track(self, t: float) -> vertical.VerticalTrack:
        """Return each intruder's altitude relative to the ownship over the decision that
        starts at step ``t`` (time measured from its start), with both level-offs."""
        return self._tracks_toward(t, (self.level,))[0]

    def option_tracks(self, t: float) -> tuple[vertical.VerticalTrack, ...]:
        """Return :meth:`track` as it would be after DESCEND, KEEP and CLIMB (in that order;
        a command beyond the altitude bounds is the KEEP it becomes): the 3-D SSD's three
        diagrams."""
        spacing = self.cfg.level_spacing_ft
        levels = [
            self.level + step * spacing if step and self.can_move(up=step > 0) else self.level
            for step in (-1, 0, 1)
        ]
        return self._tracks_toward(t, levels)

    def _tracks_toward(
        self, t: float, levels: Sequence[float]
    ) -> tuple[vertical.VerticalTrack, ...]:
        """Return :meth:`track` with the ownship commanded to each of ``levels``.

        A decision asks for the same tracks several times (its collision and its distance in
        the band, and the observation after it for the diagrams): each is made once per step
        and ownship altitude, all the missing levels in one batch.
        """
        if self._tracks_at != (t, self.z):
            self._tracks, self._tracks_at = {}, (t, self.z)
        missing = [level for level in dict.fromkeys(levels) if level not in self._tracks]
        if missing:
            own_level = np.asarray(missing)[:, None]
            own_vz = self._speed_toward(own_level)
            ivz = self.intruder_vertical_speeds(t)
            batch = vertical.VerticalTrack.of(
                self.z,
                own_vz,
                np.where(own_vz != 0.0, own_level, np.nan),
                self.intruder_altitudes(t),
                ivz,
                np.where(ivz != 0.0, self._ilevel, np.nan),
            )
            self._tracks.update((level, batch[k]) for k, level in enumerate(missing))
        return tuple(self._tracks[level] for level in levels)

    def first_collision(self, t: float, segments: np.ndarray, radius: float) -> float:
        """Return the first time in the decision (from its start) at which a pair breaks
        both collision minima; ``+inf`` if none. ``segments``: ``M x 6`` rows ``(dx, dy, dvx,
        dvy, lo, hi)``, an empty window ``lo > hi`` for an intruder off the canvas."""
        dx, dy, dvx, dvy, lo, hi = segments.T
        hit = vertical.first_loss_on_interval(
            dx, dy, dvx, dvy, self.track(t), radius, self.cfg.vertical_collision_ft, lo, hi
        )
        return float(np.min(hit)) if hit.size else math.inf

    def distance_in_band(self, t: float, segments: np.ndarray) -> np.ndarray:
        """Return each intruder's smallest horizontal distance over its window while inside
        the vertical band (``+inf`` when it never is); rows as :meth:`first_collision`'s."""
        dx, dy, dvx, dvy, lo, hi = segments.T
        return vertical.min_distance_in_band(
            dx, dy, dvx, dvy, self.track(t), self.cfg.vertical_separation_ft, lo, hi
        )

    def in_band(self, t: float) -> np.ndarray:
        """Return whether each intruder is inside the vertical band at step ``t``."""
        return np.abs(self.intruder_altitudes(t) - self.z) < self.cfg.vertical_separation_ft
