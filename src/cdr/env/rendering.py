"""Pictures of an episode like the paper's figures 1 and 6: trails, protected zones, the target."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from PIL import Image, ImageDraw

if TYPE_CHECKING:
    from cdr.env.conflict_env import ConflictEnv

BACKGROUND = (255, 255, 255)
OWNSHIP = (31, 119, 180)
INTRUDER = (148, 103, 189)
ZONE = (214, 39, 40)
TARGET = (110, 110, 110)


def render_frame(env: ConflictEnv) -> np.ndarray:
    """Return the current state as a ``(height, width, 3)`` uint8 picture of the canvas."""
    w = env.cfg.world
    width, height = round(w.width), round(w.height)
    img = Image.new("RGB", (width, height), BACKGROUND)
    draw = ImageDraw.Draw(img)

    def px(x: float, y: float) -> tuple[float, float]:
        return x, w.height - y

    # Target: a grey cross, as in the paper's figure 6.
    tx, ty = px(*env._target)
    arm = 10
    draw.line([(tx - arm, ty - arm), (tx + arm, ty + arm)], fill=TARGET, width=3)
    draw.line([(tx - arm, ty + arm), (tx + arm, ty - arm)], fill=TARGET, width=3)

    # Intruders: their path so far, and a protected zone of radius R around each active one.
    times = np.array([t for t, _, _ in env.trajectory])
    for i in range(env.n_intruders):
        seen = (times >= env._spawn[i]) & (times <= env._exit[i])
        pts = [
            px(env._ix0[i] + env._ivx[i] * t, env._iy0[i] + env._ivy[i] * t) for t in times[seen]
        ]
        if len(pts) > 1:
            draw.line(pts, fill=INTRUDER, width=2)
    ix, iy, active = env._intruders_at(env._t)
    r = w.separation_px
    for x, y, on in zip(ix, iy, active, strict=True):
        if not on:
            continue
        cx, cy = px(x, y)
        draw.ellipse([cx - r, cy - r, cx + r, cy + r], outline=ZONE, width=1)
        draw.ellipse([cx - 4, cy - 4, cx + 4, cy + 4], fill=INTRUDER)

    # Ownship: its trail and its current position.
    trail = [px(x, y) for _, x, y in env.trajectory]
    if len(trail) > 1:
        draw.line(trail, fill=OWNSHIP, width=2)
    ox, oy = px(env._x, env._y)
    draw.ellipse([ox - 5, oy - 5, ox + 5, oy + 5], fill=OWNSHIP)
    return np.asarray(img, dtype=np.uint8).copy()
