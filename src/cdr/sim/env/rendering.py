"""Pictures of an episode like the paper's figures 1 and 6: trails, protected zones, the target.

The renderer draws the state it is given, as Gymnasium's classic-control renderers do: it knows
nothing of :class:`cdr.sim.env.ConflictEnv`, so a recorded episode can be drawn without one.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from PIL import Image, ImageDraw

from cdr.common.config import WorldConfig

BACKGROUND = (255, 255, 255)
OWNSHIP = (31, 119, 180)
INTRUDER = (148, 103, 189)
ZONE = (214, 39, 40)
TARGET = (110, 110, 110)

#: Half the arm of the target's cross, and the radii of the intruder and ownship dots, px.
TARGET_ARM_PX = 10
INTRUDER_DOT_PX = 4
OWNSHIP_DOT_PX = 5


def render_frame(
    world: WorldConfig,
    target: tuple[float, float],
    own_xy: ArrayLike,
    intruder_xy: ArrayLike,
    intruder_active: ArrayLike,
) -> np.ndarray:
    """Return an episode so far as a ``(height, width, 3)`` uint8 picture of the canvas.

    Positions are in the world frame (px, y up), one row per decision boundary so far, the last
    row being now: ``own_xy`` is ``(k, 2)``, ``intruder_xy`` ``(k, m, 2)`` and
    ``intruder_active`` ``(k, m)`` (whether each intruder was on the canvas then). Drawn: the
    target as a grey cross; each intruder's trail over the rows where it was on the canvas, and
    for those on the canvas now a dot and the protected zone of radius ``world.separation_px``;
    the ownship's trail and a dot at its position now.
    """
    own = np.asarray(own_xy, dtype=np.float64).reshape(-1, 2)
    intruders = np.asarray(intruder_xy, dtype=np.float64)
    active = np.asarray(intruder_active, dtype=bool)
    if len(own) == 0 or intruders.shape[:1] != own.shape[:1] or active.shape != intruders.shape[:2]:
        raise ValueError(
            f"expected own_xy (k, 2), intruder_xy (k, m, 2) and intruder_active (k, m) with "
            f"k >= 1, got {own.shape}, {intruders.shape} and {active.shape}"
        )
    width, height = round(world.width), round(world.height)
    img = Image.new("RGB", (width, height), BACKGROUND)
    draw = ImageDraw.Draw(img)

    def px(x: float, y: float) -> tuple[float, float]:
        return float(x), float(world.height - y)

    # Target: a grey cross, as in the paper's figure 6.
    tx, ty = px(*target)
    arm = TARGET_ARM_PX
    draw.line([(tx - arm, ty - arm), (tx + arm, ty + arm)], fill=TARGET, width=3)
    draw.line([(tx - arm, ty + arm), (tx + arm, ty - arm)], fill=TARGET, width=3)

    # Intruders: their path so far, and a protected zone of radius R around each active one.
    for i in range(intruders.shape[1]):
        pts = [px(x, y) for x, y in intruders[active[:, i], i]]
        if len(pts) > 1:
            draw.line(pts, fill=INTRUDER, width=2)
    r, dot = world.separation_px, INTRUDER_DOT_PX
    for (x, y), on in zip(intruders[-1], active[-1], strict=True):
        if not on:
            continue
        cx, cy = px(x, y)
        draw.ellipse([cx - r, cy - r, cx + r, cy + r], outline=ZONE, width=1)
        draw.ellipse([cx - dot, cy - dot, cx + dot, cy + dot], fill=INTRUDER)

    # Ownship: its trail and its current position.
    trail = [px(x, y) for x, y in own]
    if len(trail) > 1:
        draw.line(trail, fill=OWNSHIP, width=2)
    ox, oy = trail[-1]
    dot = OWNSHIP_DOT_PX
    draw.ellipse([ox - dot, oy - dot, ox + dot, oy + dot], fill=OWNSHIP)
    return np.asarray(img, dtype=np.uint8).copy()
