"""The solution space diagram (SSD): which ownship velocities lead to a loss of separation.

Pure numpy, no knowledge of gymnasium. The construction is the velocity obstacle behind
BlueSky's SSD resolution (Hermes, Mulder, van Paassen, Boering and Huisman, "Solution-space-based
complexity analysis of the difficulty of aircraft merging tasks", 2009; the paper's reference
[11]), written here from its definition rather than from the cone's tangent lines:

an ownship velocity ``v`` is inside intruder ``i``'s obstacle when, with the intruder flying
straight at its current velocity ``w``, the separation ``d(t) = p - (v - w) t`` (``p`` the
intruder's position relative to the ownship) comes closer than ``R`` within the look-ahead:
``min over t in [0, T] of |p - (v - w) t| < R``.

With ``u = v - w``, ``f(t) = |d(t)|^2 - R^2 = a t^2 - 2 b t + c`` where ``a = |u|^2``,
``b = p . u`` and ``c = |p|^2 - R^2``. Its minimum over ``[0, T]`` lies at ``t = 0`` (``c``),
at ``t = T`` (``f(T)``) or at the vertex ``t = b / a`` when that lies inside, where it is
``c - b^2 / a``. So ``v`` is in the obstacle exactly when (up to boundaries, which have no area)

    c < 0  or  f(T) < 0  or  (0 < b < a T  and  b^2 - a c > 0),

four polynomials of degree at most two in ``v``: one matrix product evaluates them at every
pixel of the diagram for every intruder at once, with no division and no square root.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray


def velocity_grid(size: int, max_speed: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the velocities ``(v_fwd, v_left)`` at the centres of a ``size x size`` diagram.

    Two ``(size, size)`` arrays in px/step spanning ``+-max_speed``: row 0 is the fastest forward
    velocity (forward is up), column 0 the fastest to the left (left is left).
    """
    centres = (np.arange(size) + 0.5) * (2.0 * max_speed / size) - max_speed
    v_fwd = np.repeat(-centres[:, None], size, axis=1)
    v_left = np.repeat(-centres[None, :], size, axis=0)
    return v_fwd, v_left


# The rows of coefficients over [vx^2, vx vy, vy^2, vx, vy, 1] that both obstacles test, for an
# intruder at (x, y) relative to the ownship with velocity (u, v), pw = p . w, w2 = |w|^2 and
# c = |p|^2 - R^2: f(t) = a t^2 - 2 b t + c, with a = |v - w|^2 and b = p . (v - w) ...
def _f_row(t: float, x: float, y: float, u: float, v: float, pw: float, w2: float, c: float):
    return (t * t, 0.0, t * t, -2.0 * t * (t * u + x), -2.0 * t * (t * v + y),
            t * t * w2 + 2.0 * t * pw + c)  # fmt: skip


# ... a t - b (the closest approach, at b / a, comes before t) ...
def _before_row(t: float, x: float, y: float, u: float, v: float, pw: float, w2: float):
    return (t, 0.0, t, -2.0 * t * u - x, -2.0 * t * v - y, t * w2 + pw)


# ... and b^2 - a c (the closest approach is closer than R).
def _dip_row(x: float, y: float, u: float, v: float, pw: float, w2: float, c: float):
    return (x * x - c, 2.0 * x * y, y * y - c, 2.0 * (c * u - x * pw), 2.0 * (c * v - y * pw),
            pw * pw - c * w2)  # fmt: skip


def _inside_any(
    ends: NDArray[np.floating],
    after: NDArray[np.floating],
    before: NDArray[np.floating],
    dip: NDArray[np.floating],
) -> NDArray[np.bool_]:
    """Return, per velocity, whether some intruder's row has ``max(ends, min(after, before,
    dip)) > 0``: inside the zone at a window's end, or closest inside the window and closer
    than R. Each argument is ``(m, N)`` (one row per intruder or window); all are overwritten."""
    np.minimum(after, before, out=after)
    np.minimum(after, dip, out=after)
    np.maximum(ends, after, out=ends)
    return ends.max(axis=0) > 0.0


def velocity_obstacles(
    basis: NDArray[np.floating],
    px: Sequence[float],
    py: Sequence[float],
    wx: Sequence[float],
    wy: Sequence[float],
    separation: float,
    lookahead: float,
) -> NDArray[np.bool_]:
    """Return whether each velocity of ``basis`` is inside any intruder's velocity obstacle.

    ``basis`` is :func:`quadratic_basis` of the velocities tested, ``(6, N)``; ``(px, py)`` the
    intruders' positions relative to the ownship and ``(wx, wy)`` their velocities, ``m`` each,
    in the same frame as the velocities. Returns ``(N,)`` booleans: the union of the obstacles
    (all ``False`` with no intruder).
    """
    T, R2 = float(lookahead), float(separation) ** 2
    # Coefficients over [vx^2, vx vy, vy^2, vx, vy, 1] of f(T), b, a T - b and b^2 - a c, with
    # a = |v - w|^2 = [1, 0, 1, -2 wx, -2 wy, |w|^2] and b = p . (v - w) = [0, 0, 0, px, py, -p.w].
    # With 1-8 intruders these few scalars cost less in Python than in numpy calls.
    f_end, b_rows, before_T, dips = [], [], [], []
    for x, y, u, v in zip(px, py, wx, wy, strict=True):
        pw, w2 = x * u + y * v, u * u + v * v
        c = x * x + y * y - R2
        if c < 0.0:
            # Already closer than R: every velocity starts inside the zone (f(0) = c < 0).
            f_end.append((0.0, 0.0, 0.0, 0.0, 0.0, -1.0))
        else:
            f_end.append(_f_row(T, x, y, u, v, pw, w2, c))
        b_rows.append((0.0, 0.0, 0.0, x, y, -pw))
        before_T.append(_before_row(T, x, y, u, v, pw, w2))
        dips.append(_dip_row(x, y, u, v, pw, w2, c))
    m = len(f_end)
    if m == 0:
        return np.zeros(basis.shape[1], dtype=bool)
    # f(T) negated, so that every test reads "> 0": inside <=> max(-f(T), min(b, aT - b,
    # b^2 - a c)) > 0 for some intruder (the boundaries, where one is 0, have no area).
    coef = np.array(f_end + b_rows + before_T + dips, dtype=basis.dtype)
    coef[:m] *= -1.0
    return _inside_any(*(coef @ basis).reshape(4, m, -1))


def velocity_obstacles_between(
    basis: NDArray[np.floating],
    px: Sequence[float],
    py: Sequence[float],
    wx: Sequence[float],
    wy: Sequence[float],
    separation: float,
    t_from: Sequence[float],
    t_to: Sequence[float],
) -> NDArray[np.bool_]:
    """Return whether each velocity of ``basis`` comes closer than ``separation`` to some
    intruder at a time in that intruder's window ``[t_from, t_to]``.

    The 3-D SSD's obstacle (docs/vertical.md): an intruder counts only while it is inside the
    vertical band, so each row is one window of one intruder (an intruder may have several).
    :func:`velocity_obstacles` is the window ``[0, T]``. With ``t_a = t_from`` and
    ``t_b = t_to``, ``v`` is inside when ``f(t_a) < 0``, ``f(t_b) < 0``, or ``a t_a < b < a t_b``
    and ``b^2 - a c > 0``: each again a polynomial of degree two in ``v``.
    """
    R2 = float(separation) ** 2
    f_from, f_to, after_from, before_to, dips = [], [], [], [], []
    for x, y, u, v, ta, tb in zip(px, py, wx, wy, t_from, t_to, strict=True):
        pw, w2 = x * u + y * v, u * u + v * v
        c = x * x + y * y - R2
        f_from.append(_f_row(ta, x, y, u, v, pw, w2, c))
        f_to.append(_f_row(tb, x, y, u, v, pw, w2, c))
        after_from.append((-ta, 0.0, -ta, 2.0 * ta * u + x, 2.0 * ta * v + y, -pw - ta * w2))
        before_to.append(_before_row(tb, x, y, u, v, pw, w2))
        dips.append(_dip_row(x, y, u, v, pw, w2, c))
    m = len(dips)
    if m == 0:
        return np.zeros(basis.shape[1], dtype=bool)
    coef = np.array(f_from + f_to + after_from + before_to + dips, dtype=basis.dtype)
    coef[: 2 * m] *= -1.0  # f negated: every test reads "> 0"
    start_in, end_in, after, before, dip = (coef @ basis).reshape(5, m, -1)
    np.maximum(start_in, end_in, out=start_in)
    return _inside_any(start_in, after, before, dip)


def quadratic_basis(vx: NDArray[np.float64], vy: NDArray[np.float64]) -> NDArray[np.float32]:
    """Return ``[vx^2, vx vy, vy^2, vx, vy, 1]`` of flattened velocities, ``(6, N)`` float32."""
    vx, vy = np.ravel(vx), np.ravel(vy)
    return np.stack([vx * vx, vx * vy, vy * vy, vx, vy, np.ones_like(vx)]).astype(np.float32)
