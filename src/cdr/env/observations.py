"""Observation builders: stacked frames drawn at the observation's resolution, stacked positions.

Both keep their stack in a preallocated buffer and shift it in place (one ``memmove`` of the
older entries), never with ``np.roll``, which allocates a new array every step.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from cdr.config import ObservationConfig, WorldConfig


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

    def reset(self, own, target, ix, iy, active) -> np.ndarray:
        """Return the first observation: the initial frame repeated ``n`` times."""
        self._draw(self.frames[-1], own, target, ix, iy, active)
        self.frames[:-1] = self.frames[-1]
        return self.frames.copy()

    def step(self, own, target, ix, iy, active) -> np.ndarray:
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

    def reset(self, own, target, ix, iy, active) -> np.ndarray:
        """Return the first observation: the initial positions repeated ``n`` times."""
        self.buf.fill(0.0)
        self._fill(self.buf[-1], own, target, ix, iy, active)
        self.buf[:-1] = self.buf[-1]
        return self.buf.reshape(-1).copy()

    def step(self, own, target, ix, iy, active) -> np.ndarray:
        """Return the observation after pushing the new positions onto the stack."""
        self.buf[:-1] = self.buf[1:]
        self._fill(self.buf[-1], own, target, ix, iy, active)
        return self.buf.reshape(-1).copy()
