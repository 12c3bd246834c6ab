"""Observation builders: the paper's stacked frames and positions, and the ego-centric modes.

The frame stacks keep their stack in a preallocated buffer and shift it in place (one
``memmove`` of the older entries), never with ``np.roll``, which allocates a new array every step.

The ego-centric modes (``ego_image``, ``ssd``, ``ego_positions``) use the ownship's frame:
``forward`` along its heading and ``left`` 90 degrees counter-clockwise of it (the package's
mathematical convention turned with the ownship). Images show forward up and left on the left.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from gymnasium import spaces

from cdr.common.config import (
    IMAGE_OBSERVATIONS,
    ObservationConfig,
    VerticalConfig,
    WorldConfig,
    is_image_observation,
)
from cdr.sim.env.ssd import (
    quadratic_basis,
    velocity_grid,
    velocity_obstacles,
    velocity_obstacles_between,
)
from cdr.sim.vertical import VerticalTrack, band_windows

__all__ = ["IMAGE_OBSERVATIONS", "is_image_observation"]


class Motion(NamedTuple):
    """What the ego-centric modes need besides positions (the paper's modes ignore it)."""

    heading: float
    """Ownship heading, rad, counter-clockwise from +x."""
    speed: float
    """Ownship speed, px/step."""
    intruder_vx: np.ndarray
    """Intruder velocities, px/step, world frame."""
    intruder_vy: np.ndarray
    own_deviation_ft: float = 0.0
    """3-D world only (zero in 2-D), as the three below: the ownship's altitude minus its
    cruise level, feet."""
    own_vertical_speed: float = 0.0
    """Ownship vertical speed, feet per step."""
    intruder_dz_ft: np.ndarray | None = None
    """Intruder altitudes relative to the ownship, feet."""
    intruder_dvz: np.ndarray | None = None
    """Intruder vertical speeds relative to the ownship, feet per step."""
    vertical_options: tuple[VerticalTrack, ...] | None = None
    """The intruders' relative altitude tracks after DESCEND, KEEP and CLIMB (the 3-D SSD)."""


class ImageObservation:
    """The paper's state: the current frame and the ``n_frames - 1`` before it, ``(n, H, W)``.

    Frames are drawn directly at ``H x W`` (drawing the 600 x 800 canvas and resizing costs about
    fifty times more): each element is a filled square of side ``2 * marker_half_size + 1``
    pixels, in its own grey level, the ownship drawn last so it is always visible. North is up.
    """

    def __init__(self, obs: ObservationConfig, world: WorldConfig) -> None:
        self.n, self.h, self.w = obs.n_frames, obs.image_height, obs.image_width
        self.half = obs.marker_half_size
        self.own_level = obs.ownship_intensity
        self.intruder_level = obs.intruder_intensity
        self.target_level = obs.target_intensity
        self.sx = self.w / world.width
        self.sy = self.h / world.height
        self.world_h = world.height
        self.frames = np.zeros((self.n, self.h, self.w), dtype=np.uint8)
        self.space = spaces.Box(0, 255, shape=(self.n, self.h, self.w), dtype=np.uint8)

    def _mark(self, frame: np.ndarray, x: float, y: float, level: int) -> None:
        col = min(max(int(x * self.sx), 0), self.w - 1)
        row = min(max(int((self.world_h - y) * self.sy), 0), self.h - 1)
        h = self.half
        frame[max(row - h, 0) : row + h + 1, max(col - h, 0) : col + h + 1] = level

    def _draw(self, frame: np.ndarray, own, target, ix, iy, active) -> None:
        frame.fill(0)
        self._mark(frame, target[0], target[1], self.target_level)
        for x, y, on in zip(ix, iy, active, strict=True):
            if on:
                self._mark(frame, x, y, self.intruder_level)
        self._mark(frame, own[0], own[1], self.own_level)

    def reset(self, own, target, ix, iy, active, motion: Motion | None = None) -> np.ndarray:
        """Return the first observation: the initial frame repeated ``n`` times."""
        self._draw(self.frames[-1], own, target, ix, iy, active)
        self.frames[:-1] = self.frames[-1]
        return self.frames.copy()

    def step(self, own, target, ix, iy, active, motion: Motion | None = None) -> np.ndarray:
        """Return the observation after pushing a new frame onto the stack."""
        self.frames[:-1] = self.frames[1:]
        self._draw(self.frames[-1], own, target, ix, iy, active)
        return self.frames.copy()


class PositionObservation:
    """The paper's baseline state: x-y positions over the last ``n_frames`` steps, flattened.

    Each frame is ``[own_x, own_y, target_x, target_y, (x_i, y_i, present_i) * max_intruders]``,
    positions scaled to ``[-1, 1]`` (``2 x / width - 1``, ``2 y / height - 1``). With
    ``positions_frame="relative"`` the target's and intruders' entries are instead their offsets
    from the ownship, ``(x - own_x) / width`` and ``(y - own_y) / height`` (also in
    ``[-1, 1]``), so that a conflict's geometry does not depend on where on the canvas it
    happens. Slots of intruders that are absent (not spawned yet, gone off the canvas, or beyond
    this scenario's count) are zero with ``present_i = 0``, so one network serves any number of
    intruders.
    """

    def __init__(self, obs: ObservationConfig, world: WorldConfig, n_intruders: int) -> None:
        if n_intruders > obs.max_intruders:
            raise ValueError(
                f"n_intruders ({n_intruders}) exceeds observation.max_intruders "
                f"({obs.max_intruders}) of the positions observation"
            )
        self.n, self.m = obs.n_frames, n_intruders
        self.per_frame = 4 + 3 * obs.max_intruders
        self.ax, self.ay = 2.0 / world.width, 2.0 / world.height
        self.relative = obs.positions_frame == "relative"
        self.buf = np.zeros((self.n, self.per_frame), dtype=np.float32)
        self.space = spaces.Box(-1.0, 1.0, shape=(self.n * self.per_frame,), dtype=np.float32)
        m = n_intruders
        self._xs = slice(4, 4 + 3 * m, 3)
        self._ys = slice(5, 5 + 3 * m, 3)
        self._present = slice(6, 6 + 3 * m, 3)

    def _fill(self, row: np.ndarray, own, target, ix, iy, active) -> None:
        ax, ay = self.ax, self.ay
        row[0] = own[0] * ax - 1.0
        row[1] = own[1] * ay - 1.0
        if self.relative:
            # Offsets in units of half the canvas' size: (x - own_x) / width.
            ax, ay = 0.5 * ax, 0.5 * ay
            bx, by = own[0] * ax, own[1] * ay
        else:
            bx = by = 1.0
        row[2] = target[0] * ax - bx
        row[3] = target[1] * ay - by
        row[self._xs] = [
            min(max(x * ax - bx, -1.0), 1.0) if on else 0.0
            for x, on in zip(ix, active, strict=True)
        ]
        row[self._ys] = [
            min(max(y * ay - by, -1.0), 1.0) if on else 0.0
            for y, on in zip(iy, active, strict=True)
        ]
        row[self._present] = active

    def reset(self, own, target, ix, iy, active, motion: Motion | None = None) -> np.ndarray:
        """Return the first observation: the initial positions repeated ``n`` times."""
        self.buf.fill(0.0)
        self._fill(self.buf[-1], own, target, ix, iy, active)
        self.buf[:-1] = self.buf[-1]
        return self.buf.reshape(-1).copy()

    def step(self, own, target, ix, iy, active, motion: Motion | None = None) -> np.ndarray:
        """Return the observation after pushing the new positions onto the stack."""
        self.buf[:-1] = self.buf[1:]
        self._fill(self.buf[-1], own, target, ix, iy, active)
        return self.buf.reshape(-1).copy()


def _to_ego(dx, dy, heading: float):
    """Return world offsets ``(dx, dy)`` in the ownship's frame, ``(forward, left)``."""
    c, s = math.cos(heading), math.sin(heading)
    return dx * c + dy * s, dy * c - dx * s


class _EgoFrames:
    """A stack of ``n_frames`` ``uint8`` frames drawn by :meth:`_draw` from the ownship's view."""

    def __init__(self, n: int, h: int, w: int, channels: int = 1) -> None:
        self.n, self.h, self.w = n, h, w
        # A frame of several channels (the 3-D world's) is one (channels, h, w) block of the
        # stack; the observation lists the frames' channels in order, (n * channels, h, w).
        shape = (n, h, w) if channels == 1 else (n, channels, h, w)
        self.frames = np.zeros(shape, dtype=np.uint8)
        self.space = spaces.Box(0, 255, shape=(n * channels, h, w), dtype=np.uint8)

    def _draw(self, frame, own, target, ix, iy, active, motion: Motion) -> None:
        raise NotImplementedError

    def _square(self, frame: np.ndarray, row: float, col: float, level: int) -> None:
        r, c, k = math.floor(row), math.floor(col), self.half
        if -k <= r < self.h + k and -k <= c < self.w + k:
            frame[max(r - k, 0) : r + k + 1, max(c - k, 0) : c + k + 1] = level

    def reset(self, own, target, ix, iy, active, motion: Motion) -> np.ndarray:
        """Return the first observation: the initial frame repeated ``n`` times."""
        self._draw(self.frames[-1], own, target, ix, iy, active, motion)
        self.frames[:-1] = self.frames[-1]
        return self.frames.reshape(self.space.shape).copy()

    def step(self, own, target, ix, iy, active, motion: Motion) -> np.ndarray:
        """Return the observation after pushing a new frame onto the stack."""
        self.frames[:-1] = self.frames[1:]
        self._draw(self.frames[-1], own, target, ix, iy, active, motion)
        return self.frames.reshape(self.space.shape).copy()


class EgoImageObservation(_EgoFrames):
    """The paper's frame stack drawn from the ownship: centred, heading up, ``(n, H, W)``.

    The scale is fixed, ``k = min(H, W) / (2 * ego_view_radius_px)`` pixels per canvas px, so the
    same encounter gives the same picture wherever it happens on the canvas. Elements are the
    paper's squares in the paper's grey levels; the ownship is at the centre of pixel
    ``(H // 2, W // 2)`` (a pixel's centre, so that a target straight ahead is not drawn on
    either side of a pixel boundary by rounding).
    Intruders out of view are not drawn; the target, when out of view, is drawn on the view's
    border in its direction. The area outside the canvas is filled with ``edge_intensity``, so
    leaving the airspace is visible.
    """

    def __init__(self, obs: ObservationConfig, world: WorldConfig) -> None:
        super().__init__(obs.n_frames, obs.image_height, obs.image_width)
        self.half = obs.marker_half_size
        self.own_level = obs.ownship_intensity
        self.intruder_level = obs.intruder_intensity
        self.target_level = obs.target_intensity
        self.edge_level = obs.edge_intensity
        self.k = min(self.h, self.w) / (2.0 * obs.ego_view_radius_px)
        self.world_w, self.world_h = world.width, world.height
        # Ego coordinates (canvas px) of the pixel centres: forward per row, left per column.
        self.row0, self.col0 = self.h // 2 + 0.5, self.w // 2 + 0.5
        self.row_fwd = (self.h // 2 - np.arange(self.h)) / self.k
        self.col_left = (self.w // 2 - np.arange(self.w)) / self.k
        # The farthest offset, in pixels, that is still in view on every side.
        self.reach_px = ((self.h - 1) / 2, (self.w - 1) / 2)
        self.corners = [(f, lf) for f in self.row_fwd[[0, -1]] for lf in self.col_left[[0, -1]]]
        # Every row a scan line can give: _edge_rows[first, last] is a row whose columns
        # first..last - 1 are on the canvas (0) and the others off it (W + 1 by W + 1 rows).
        cols = np.arange(self.w)
        bounds = np.arange(self.w + 1)
        off = (cols < bounds[:, None, None]) | (cols > bounds[None, :, None] - 1)
        self._edge_rows = np.where(off, np.uint8(obs.edge_intensity), np.uint8(0))

    def _pixel(self, fwd: float, left: float) -> tuple[float, float]:
        return self.row0 - fwd * self.k, self.col0 - left * self.k

    def _in_canvas(self, x: float, y: float) -> bool:
        return 0.0 <= x <= self.world_w and 0.0 <= y <= self.world_h

    def _draw_edges(self, frame: np.ndarray, ox: float, oy: float, heading: float) -> bool:
        """Draw the area outside the canvas over all of ``frame``; return whether any is in view."""
        c, s = math.cos(heading), math.sin(heading)
        # The canvas is convex: when the view's four corner pixels are on it, so is all of it.
        if all(self._in_canvas(ox + f * c - lf * s, oy + f * s + lf * c) for f, lf in self.corners):
            return False
        # Along row r (forward f_r) the pixel at `left` L is at x = ox + c f_r - s L and
        # y = oy + s f_r + c L: each pair of edges leaves an interval of L per row (a scan line).
        lo_x, hi_x = self._interval(ox, c, -s, self.world_w)
        lo_y, hi_y = self._interval(oy, s, c, self.world_h)
        # Column c is at L = (W // 2 - c) / k: the canvas holds columns first..last - 1 of a row.
        mid = self.w // 2
        # (np.minimum and np.maximum: np.clip costs twice as much on 84 values.)
        first = np.maximum(np.minimum(np.ceil(mid - np.minimum(hi_x, hi_y) * self.k), self.w), 0)
        last = np.maximum(
            np.minimum(np.floor(mid + 1 - np.maximum(lo_x, lo_y) * self.k), self.w), 0
        )
        frame[:] = self._edge_rows[first.astype(np.intp), last.astype(np.intp)]
        return True

    def _interval(
        self, o: float, along: float, slope: float, top: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Return, per row, the ``left`` interval on which ``0 <= o + along f + slope L <= top``."""
        if abs(slope) < 1e-12:
            a = o + along * self.row_fwd
            on = (a >= 0.0) & (a <= top)
            return np.where(on, -np.inf, np.inf), np.where(on, np.inf, -np.inf)
        # L = (bound - o - along f) / slope, the bounds swapped when slope < 0.
        first, last = (0.0, top) if slope > 0 else (top, 0.0)
        step = -along / slope
        return (first - o) / slope + step * self.row_fwd, (last - o) / slope + step * self.row_fwd

    def _target_pixel(self, own, target, heading: float) -> tuple[float, float]:
        """Return the target's pixel: out of view, on the view's border in its direction."""
        fwd, left = _to_ego(target[0] - own[0], target[1] - own[1], heading)
        # Out of view: shrink the offset onto the view's border, keeping its direction.
        reach = max(abs(fwd) * self.k / self.reach_px[0], abs(left) * self.k / self.reach_px[1])
        if reach >= 1.0:
            fwd, left = fwd / (reach * 1.0001), left / (reach * 1.0001)
        return self._pixel(fwd, left)

    def _draw(self, frame, own, target, ix, iy, active, motion: Motion) -> None:
        ox, oy = own
        heading = motion.heading
        if not self._draw_edges(frame, ox, oy, heading):
            frame.fill(0)
        self._square(frame, *self._target_pixel(own, target, heading), self.target_level)
        for x, y, on in zip(ix, iy, active, strict=True):
            if on:
                fwd, left = _to_ego(x - ox, y - oy, heading)
                self._square(frame, *self._pixel(fwd, left), self.intruder_level)
        self._square(frame, self.row0, self.col0, self.own_level)


class SsdObservation(_EgoFrames):
    """The solution space diagram, stacked like the paper's frames: ``(n, S, S)`` ``uint8``.

    Each frame is the ownship's velocity plane in its own frame (forward up, left on the left)
    over ``+-max_speed_px_per_step`` on both axes, ``S = ssd_size_px`` pixels a side. A pixel is
    ``intruder_intensity`` when its velocity (at the pixel's centre) is in some intruder's
    velocity obstacle (:mod:`cdr.sim.env.ssd`: flying it, with the intruders straight on, loses
    separation within ``world.lookahead_steps``), else 0. The current velocity is a square of
    ``ownship_intensity``, and the velocity towards the target at the current speed one of
    ``target_intensity``. The stack shows how the obstacles move between decisions.
    """

    def __init__(self, obs: ObservationConfig, world: WorldConfig) -> None:
        super().__init__(obs.n_frames, obs.ssd_size_px, obs.ssd_size_px)
        self.half = obs.marker_half_size
        self.own_level = obs.ownship_intensity
        self.obstacle_level = obs.intruder_intensity
        self.target_level = obs.target_intensity
        self.v_max = obs.max_speed_px_per_step
        self.separation, self.lookahead = world.separation_px, world.lookahead_steps
        self.v_fwd, self.v_left = velocity_grid(self.h, self.v_max)
        self.basis = quadratic_basis(self.v_fwd, self.v_left)
        self.px_per_speed = self.h / (2.0 * self.v_max)

    def _pixel(self, v_fwd: float, v_left: float) -> tuple[float, float]:
        return (self.v_max - v_fwd) * self.px_per_speed, (self.v_max - v_left) * self.px_per_speed

    def _ego_traffic(self, own, ix, iy, active, motion: Motion):
        """Return the on-canvas intruders' positions and velocities in the ownship's frame,
        ``(px, py, wx, wy)``, and their indices."""
        c, s = math.cos(motion.heading), math.sin(motion.heading)
        ox, oy = own
        px, py, wx, wy, seen = [], [], [], [], []
        tracks = zip(
            ix, iy, motion.intruder_vx.tolist(), motion.intruder_vy.tolist(), active, strict=True
        )
        for i, (x, y, vx, vy, on) in enumerate(tracks):
            if on:
                px.append((x - ox) * c + (y - oy) * s)
                py.append((y - oy) * c - (x - ox) * s)
                wx.append(vx * c + vy * s)
                wy.append(vy * c - vx * s)
                seen.append(i)
        return (px, py, wx, wy), seen

    def obstacles(self, own, ix, iy, active, motion: Motion) -> np.ndarray:
        """Return the ``(S, S)`` mask of velocities inside some intruder's velocity obstacle."""
        (px, py, wx, wy), _ = self._ego_traffic(own, ix, iy, active, motion)
        mask = velocity_obstacles(self.basis, px, py, wx, wy, self.separation, self.lookahead)
        return mask.reshape(self.h, self.w)

    def _draw(self, frame, own, target, ix, iy, active, motion: Motion) -> None:
        self._draw_diagram(frame, self.obstacles(own, ix, iy, active, motion), own, target, motion)

    def _draw_diagram(self, frame, mask: np.ndarray, own, target, motion: Motion) -> None:
        """Draw one diagram: the obstacles of ``mask``, the target's and the current velocity."""
        frame.fill(0)
        np.copyto(frame, self.obstacle_level, where=mask)
        fwd, left = _to_ego(target[0] - own[0], target[1] - own[1], motion.heading)
        d = math.hypot(fwd, left)
        if d > 0.0:
            v = motion.speed / d
            self._square(frame, *self._pixel(fwd * v, left * v), self.target_level)
        self._square(frame, *self._pixel(motion.speed, 0.0), self.own_level)


#: Features of each intruder slot of ``ego_positions``, in order.
EGO_INTRUDER_FEATURES = (
    "present",
    "forward",
    "left",
    "distance",
    "cos_bearing",
    "sin_bearing",
    "dv_forward",
    "dv_left",
)
#: Features of the target in ``ego_positions`` (they come first).
EGO_TARGET_FEATURES = ("distance", "cos_bearing", "sin_bearing")
#: What the 3-D world adds (docs/vertical.md): after the target's, the ownship's ...
EGO_OWN_VERTICAL_FEATURES = ("deviation_from_cruise", "vertical_speed")
#: ... and after each intruder's, its relative altitude and vertical speed.
EGO_INTRUDER_VERTICAL_FEATURES = ("relative_altitude", "relative_vertical_speed")


class EgoPositionObservation:
    """bluesky-gym HorizontalCR's state: the traffic in the ownship's frame, one frame, float32.

    ``[target distance, cos, sin of its bearing]`` then, per slot of ``max_intruders``, the
    :data:`EGO_INTRUDER_FEATURES`: present (1/0), the relative position (forward, left),
    distance, cos and sin of the bearing (counter-clockwise from the heading) and the intruder's
    velocity relative to the ownship (forward, left). Present intruders fill the first slots,
    nearest first; the other slots are zero. Lengths are divided by the canvas diagonal,
    velocities by ``2 * max_speed_px_per_step``, and everything is clipped to [-1, 1]. The
    relative velocities say where the traffic goes, so no frames are stacked.

    In a 3-D world (``vertical``, as bluesky-gym's vertical environment has) the target's
    features are followed by :data:`EGO_OWN_VERTICAL_FEATURES` and each intruder's by
    :data:`EGO_INTRUDER_VERTICAL_FEATURES`: heights divided by the altitude bounds'
    half-width (``altitude_band_ft``, 2,000 ft), vertical speeds by twice the ownship's climb
    rate.
    """

    def __init__(
        self,
        obs: ObservationConfig,
        world: WorldConfig,
        n_intruders: int,
        vertical: VerticalConfig | None = None,
    ) -> None:
        if n_intruders > obs.max_intruders:
            raise ValueError(
                f"n_intruders ({n_intruders}) exceeds observation.max_intruders "
                f"({obs.max_intruders}) of the ego_positions observation"
            )
        self.vertical = vertical is not None
        own = len(EGO_TARGET_FEATURES) + self.vertical * len(EGO_OWN_VERTICAL_FEATURES)
        k = len(EGO_INTRUDER_FEATURES) + self.vertical * len(EGO_INTRUDER_VERTICAL_FEATURES)
        n = own + k * obs.max_intruders
        self.length_scale = 1.0 / math.hypot(world.width, world.height)
        self.speed_scale = 1.0 / (2.0 * obs.max_speed_px_per_step)
        if vertical is not None:
            self.height_scale = 1.0 / vertical.altitude_band_ft
            self.climb_scale = 1.0 / (2.0 * vertical.per_step(vertical.climb_rate_fpm))
        self.buf = np.zeros(n, dtype=np.float32)
        self.slots = self.buf[own:].reshape(obs.max_intruders, k)
        self.space = spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float32)

    def _fill(self, own, target, ix, iy, active, motion: Motion) -> np.ndarray:
        L, V = self.length_scale, self.speed_scale
        c, s = math.cos(motion.heading), math.sin(motion.heading)
        ox, oy = own
        dx, dy = target[0] - ox, target[1] - oy
        fwd, left = dx * c + dy * s, dy * c - dx * s
        d = math.hypot(fwd, left)
        self.buf[:3] = (d * L, fwd / d, left / d) if d > 0.0 else (0.0, 1.0, 0.0)
        if self.vertical:
            self.buf[3:5] = (
                motion.own_deviation_ft * self.height_scale,
                motion.own_vertical_speed * self.climb_scale,
            )
            vertical = [
                (dz * self.height_scale, dvz * self.climb_scale)
                for dz, dvz in zip(
                    motion.intruder_dz_ft.tolist(), motion.intruder_dvz.tolist(), strict=True
                )
            ]
        else:
            vertical = [()] * len(ix)
        # With 1-8 intruders plain floats cost less than numpy's per-call overhead.
        own_vx, own_vy = motion.speed * c, motion.speed * s
        rows = []
        tracks = zip(
            ix,
            iy,
            motion.intruder_vx.tolist(),
            motion.intruder_vy.tolist(),
            active,
            vertical,
            strict=True,
        )
        for x, y, vx, vy, on, up in tracks:
            if not on:
                continue
            dx, dy = x - ox, y - oy
            fwd, left = dx * c + dy * s, dy * c - dx * s
            d = math.hypot(fwd, left)
            dvx, dvy = vx - own_vx, vy - own_vy
            cos_b, sin_b = (fwd / d, left / d) if d > 0.0 else (1.0, 0.0)
            dv_fwd, dv_left = (dvx * c + dvy * s) * V, (dvy * c - dvx * s) * V
            rows.append((d, 1.0, fwd * L, left * L, d * L, cos_b, sin_b, dv_fwd, dv_left, *up))
        rows.sort(key=lambda r: r[0])
        self.slots.fill(0.0)
        if rows:
            self.slots[: len(rows)] = [r[1:] for r in rows]
        np.clip(self.buf, -1.0, 1.0, out=self.buf)
        return self.buf.copy()

    def reset(self, own, target, ix, iy, active, motion: Motion) -> np.ndarray:
        """Return the observation at the episode's start."""
        return self._fill(own, target, ix, iy, active, motion)

    def step(self, own, target, ix, iy, active, motion: Motion) -> np.ndarray:
        """Return the observation after a decision."""
        return self._fill(own, target, ix, iy, active, motion)


class SsdSetSpace(spaces.Box):
    """The ``ssd_set`` observation's space: one flat ``float32`` Box that holds the diagram's
    frames (scaled to [0, 1]) and then the ``ego_positions`` vector (target, then the intruders'
    slots), with the layout as attributes, so that a network can split it
    (:class:`cdr.agents.networks.SsdSetExtractor`). One Box, not a ``Dict``: SB3's n-step replay
    buffer refuses ``Dict`` observations.

    :param frames: the diagram's stacked frames.
    :param size: the diagram's side, px.
    :param own: the target's features before the slots (:data:`EGO_TARGET_FEATURES`).
    :param slots: the intruder slots (``observation.max_intruders``).
    :param slot_features: features per slot (:data:`EGO_INTRUDER_FEATURES`: ``present`` first).
    """

    def __init__(self, frames: int, size: int, own: int, slots: int, slot_features: int) -> None:
        self.frames, self.size, self.own = frames, size, own
        self.slots, self.slot_features = slots, slot_features
        self.image_length = frames * size * size
        n = self.image_length + own + slots * slot_features
        super().__init__(-1.0, 1.0, shape=(n,), dtype=np.float32)

    def __repr__(self) -> str:
        return (
            f"SsdSetSpace(frames={self.frames}, size={self.size}, own={self.own}, "
            f"slots={self.slots}, slot_features={self.slot_features})"
        )

    def __eq__(self, other: object) -> bool:
        layout = ("frames", "size", "own", "slots", "slot_features")
        return isinstance(other, SsdSetSpace) and all(
            getattr(self, k) == getattr(other, k) for k in layout
        )

    __hash__ = spaces.Box.__hash__


class SsdSetObservation:
    """The ceiling's ``attention`` option's state (issue 25): the solution space diagram
    (:class:`SsdObservation`'s frames, divided by 255) beside the set of intruders as
    ``ego_positions`` shows them (:class:`EgoPositionObservation`: the target, then one slot per
    intruder, nearest first, ``present`` 1 or 0), in one flat ``float32`` vector
    (:class:`SsdSetSpace`). The diagram's CNN and an encoder over the present slots read it
    (:class:`cdr.agents.networks.SsdSetExtractor`); the slots are ``observation.max_intruders``,
    so that runs trained on 1-4 intruders are tested on 6 and 8."""

    def __init__(self, obs: ObservationConfig, world: WorldConfig, n_intruders: int) -> None:
        self.ssd = SsdObservation(obs, world)
        self.ego = EgoPositionObservation(obs, world, n_intruders)
        self.space = SsdSetSpace(
            obs.n_frames,
            obs.ssd_size_px,
            len(EGO_TARGET_FEATURES),
            obs.max_intruders,
            len(EGO_INTRUDER_FEATURES),
        )

    def _join(self, image: np.ndarray, ego: np.ndarray) -> np.ndarray:
        out = np.empty(self.space.shape, dtype=np.float32)
        np.multiply(image.reshape(-1), np.float32(1.0 / 255.0), out=out[: self.space.image_length])
        out[self.space.image_length :] = ego
        return out

    def reset(self, own, target, ix, iy, active, motion: Motion) -> np.ndarray:
        """Return the observation at the episode's start."""
        args = (own, target, ix, iy, active, motion)
        return self._join(self.ssd.reset(*args), self.ego.reset(*args))

    def step(self, own, target, ix, iy, active, motion: Motion) -> np.ndarray:
        """Return the observation after a decision."""
        args = (own, target, ix, iy, active, motion)
        return self._join(self.ssd.step(*args), self.ego.step(*args))


# --------------------------------------------------------------------------------------------
# The 3-D world's image modes (docs/vertical.md, "Observations")
# --------------------------------------------------------------------------------------------

#: Grey level of "at the ownship's altitude" in an altitude channel (0 is "nothing here").
LEVEL_INTENSITY = 128
#: Grey levels above and below :data:`LEVEL_INTENSITY` that span the altitude scale.
_ALTITUDE_SPAN = 127


def altitude_intensity(dz_ft: float, scale_ft: float) -> int:
    """Return an altitude channel's grey level for an element ``dz_ft`` above the ownship:
    ``128 + 127 clip(dz / scale, -1, 1)``, 1 to 255 (0 stays "nothing here")."""
    return LEVEL_INTENSITY + round(_ALTITUDE_SPAN * min(max(dz_ft / scale_ft, -1.0), 1.0))


class ImageObservation3D(ImageObservation):
    """The paper's frames in a 3-D world: each frame has two channels, ``(2 n, H, W)``.

    Channel 0 is the paper's frame (identity by grey level). Channel 1 draws the same
    markers with each element's altitude relative to the ownship
    (:func:`altitude_intensity` over ``altitude_band_ft``, 2,000 ft): an intruder's, the
    target's (the cruise level's: it tells the ownship how far off its level it is) and the
    ownship's own (128), 0 elsewhere. A top view alone would make vertical resolution
    invisible; frame differences show the climbs.
    """

    def __init__(self, obs: ObservationConfig, world: WorldConfig, vertical: VerticalConfig):
        super().__init__(obs, world)
        self.scale = vertical.altitude_band_ft
        self.frames = np.zeros((self.n, 2, self.h, self.w), dtype=np.uint8)
        self.space = spaces.Box(0, 255, shape=(2 * self.n, self.h, self.w), dtype=np.uint8)

    def _draw_3d(self, frame, own, target, ix, iy, active, motion: Motion) -> None:
        self._draw(frame[0], own, target, ix, iy, active)
        altitude = frame[1]
        altitude.fill(0)
        own_dz = -motion.own_deviation_ft  # the cruise level, relative to the ownship
        self._mark(altitude, target[0], target[1], altitude_intensity(own_dz, self.scale))
        dz = motion.intruder_dz_ft.tolist()
        for x, y, on, up in zip(ix, iy, active, dz, strict=True):
            if on:
                self._mark(altitude, x, y, altitude_intensity(up, self.scale))
        self._mark(altitude, own[0], own[1], LEVEL_INTENSITY)

    def reset(self, own, target, ix, iy, active, motion: Motion | None = None) -> np.ndarray:
        """Return the first observation: the initial frame repeated ``n`` times."""
        self._draw_3d(self.frames[-1], own, target, ix, iy, active, motion)
        self.frames[:-1] = self.frames[-1]
        return self.frames.reshape(self.space.shape).copy()

    def step(self, own, target, ix, iy, active, motion: Motion | None = None) -> np.ndarray:
        """Return the observation after pushing a new frame onto the stack."""
        self.frames[:-1] = self.frames[1:]
        self._draw_3d(self.frames[-1], own, target, ix, iy, active, motion)
        return self.frames.reshape(self.space.shape).copy()


class PositionObservation3D(PositionObservation):
    """The paper's x-y positions in a 3-D world: each frame adds the altitudes at its end.

    A frame is the 2-D one (:class:`PositionObservation`) followed by ``1 + max_intruders``
    entries: the ownship's deviation from its cruise level, then each intruder slot's altitude
    relative to the ownship, both over ``altitude_band_ft`` (2,000 ft) clipped to ``[-1, 1]``
    (the ego features' height scale); an absent slot is 0, as its positions are. So the MLP
    can tell a level intruder from one 2,000 ft above, and see its own climb.
    """

    def __init__(
        self, obs: ObservationConfig, world: WorldConfig, n_intruders: int, vertical: VerticalConfig
    ) -> None:
        super().__init__(obs, world, n_intruders)
        self.height_scale = 1.0 / vertical.altitude_band_ft
        self._own_dz = self.per_frame
        self._dz = slice(self.per_frame + 1, self.per_frame + 1 + n_intruders)
        self.per_frame += 1 + obs.max_intruders
        self.buf = np.zeros((self.n, self.per_frame), dtype=np.float32)
        self.space = spaces.Box(-1.0, 1.0, shape=(self.n * self.per_frame,), dtype=np.float32)

    def _fill_3d(self, row: np.ndarray, own, target, ix, iy, active, motion: Motion) -> None:
        self._fill(row, own, target, ix, iy, active)
        k = self.height_scale
        row[self._own_dz] = min(max(motion.own_deviation_ft * k, -1.0), 1.0)
        row[self._dz] = [
            min(max(dz * k, -1.0), 1.0) if on else 0.0
            for dz, on in zip(motion.intruder_dz_ft.tolist(), active, strict=True)
        ]

    def reset(self, own, target, ix, iy, active, motion: Motion | None = None) -> np.ndarray:
        """Return the first observation: the initial positions repeated ``n`` times."""
        self.buf.fill(0.0)
        self._fill_3d(self.buf[-1], own, target, ix, iy, active, motion)
        self.buf[:-1] = self.buf[-1]
        return self.buf.reshape(-1).copy()

    def step(self, own, target, ix, iy, active, motion: Motion | None = None) -> np.ndarray:
        """Return the observation after pushing the new positions onto the stack."""
        self.buf[:-1] = self.buf[1:]
        self._fill_3d(self.buf[-1], own, target, ix, iy, active, motion)
        return self.buf.reshape(-1).copy()


class EgoImageObservation3D(EgoImageObservation):
    """The ego-centric frames in a 3-D world: two channels per frame, ``(2 n, H, W)``.

    Channel 0 is the 2-D ego frame (:class:`EgoImageObservation`); channel 1 draws the same
    markers at the same pixels with each element's altitude relative to the ownship, as
    :class:`ImageObservation3D`'s second channel does: the target's (the cruise level's), each
    intruder's in view, and the ownship's own (128) at the centre; 0 elsewhere (the area off
    the canvas too).
    """

    def __init__(self, obs: ObservationConfig, world: WorldConfig, vertical: VerticalConfig):
        super().__init__(obs, world)
        self.scale = vertical.altitude_band_ft
        _EgoFrames.__init__(self, obs.n_frames, obs.image_height, obs.image_width, channels=2)

    def _draw(self, frame, own, target, ix, iy, active, motion: Motion) -> None:
        super()._draw(frame[0], own, target, ix, iy, active, motion)
        altitude = frame[1]
        altitude.fill(0)
        heading = motion.heading
        cruise = altitude_intensity(-motion.own_deviation_ft, self.scale)
        self._square(altitude, *self._target_pixel(own, target, heading), cruise)
        dz = motion.intruder_dz_ft.tolist()
        for x, y, on, up in zip(ix, iy, active, dz, strict=True):
            if on:
                fwd, left = _to_ego(x - own[0], y - own[1], heading)
                self._square(altitude, *self._pixel(fwd, left), altitude_intensity(up, self.scale))
        self._square(altitude, self.row0, self.col0, LEVEL_INTENSITY)


class SsdObservation3D(SsdObservation):
    """The solution space diagram in a 3-D world: three diagrams per frame, ``(3 n, S, S)``.

    The diagrams are the ownship's velocity plane after DESCEND, KEEP and CLIMB (one flight
    level, at the climb rate, levelling off there; a command beyond the altitude bounds is
    KEEP's diagram). In each, an intruder is an obstacle only over the windows of the
    look-ahead in which it would be inside the vertical band
    (:func:`cdr.sim.vertical.band_windows` of that vertical profile,
    :func:`cdr.sim.env.ssd.velocity_obstacles_between`): a velocity is marked when flying it,
    with that vertical command, loses 3-D separation within the look-ahead. So the agent sees
    what a climb or a descent would change.
    """

    def __init__(self, obs: ObservationConfig, world: WorldConfig, vertical: VerticalConfig):
        super().__init__(obs, world)
        _EgoFrames.__init__(self, obs.n_frames, obs.ssd_size_px, obs.ssd_size_px, channels=3)
        self.half_height = vertical.vertical_separation_ft

    def _draw(self, frame, own, target, ix, iy, active, motion: Motion) -> None:
        (px, py, wx, wy), seen = self._ego_traffic(own, ix, iy, active, motion)
        for k, track in enumerate(motion.vertical_options):
            lo, hi, inside = band_windows(track, self.half_height, 0.0, self.lookahead)
            rows = [
                (px[j], py[j], wx[j], wy[j], lo[i, piece], hi[i, piece])
                for j, i in enumerate(seen)
                for piece in range(lo.shape[-1])
                if inside[i, piece]
            ]
            columns = list(zip(*rows, strict=True)) if rows else [[]] * 6
            mask = velocity_obstacles_between(self.basis, *columns[:4], self.separation,
                                              *columns[4:])  # fmt: skip
            self._draw_diagram(frame[k], mask.reshape(self.h, self.w), own, target, motion)
