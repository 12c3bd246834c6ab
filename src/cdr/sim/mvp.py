"""MVP's horizontal resolution on the four heading actions: one definition for every aircraft.

The Modified Voltage Potential of BlueSky's ``bluesky/traffic/asas/mvp.py`` (Hoekstra, van Gent
and Ruigrok, 2002), heading only, snapped to the environment's heading actions. Two kinds of
aircraft fly it: the ownship under the baselines ``mvp`` and ``mvp_turn``
(:class:`cdr.sim.baselines.MVPPolicy`, which reads the environment's traffic picture), and the
intruders of the traffic kind ``cooperative`` (:class:`cdr.sim.traffic.CooperativeTraffic`,
each intruder resolving against every other aircraft). Both call :func:`choose_heading`, so that
"an intruder resolves as MVP would" means the same function, not a copy of it.

Positions are in px, velocities in px/step and headings in degrees in the mathematical
convention (0 = +x, counter-clockwise), as in :mod:`cdr.sim.geometry`. The heading choices are
numbered as the environment's first four actions (:class:`cdr.sim.env.Action`), which this
module, below the environment, cannot import: :data:`KEEP`, :data:`LEFT`, :data:`RIGHT` and
:data:`DIRECT`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cdr.common.config import MVP_MARGIN_FACTOR
from cdr.sim import geometry

#: BlueSky treats a conflict as head-on when the distance at CPA is at most 10 m, against its
#: default protected zone of 5 NM (9260 m); the same fraction of this world's separation minimum.
HEAD_ON_FRACTION = 10.0 / 9260.0
#: BlueSky divides by |tcpa| unguarded; at the closest point of a loss of separation that is a
#: division by zero. A floor of one step keeps the change finite and pointing the same way
#: (straight away from the intruder's closest point).
MIN_TCPA_STEPS = 1.0

#: The heading choices, numbered as the environment's actions ``KEEP``, ``LEFT`` (heading +
#: the turn), ``RIGHT`` (heading - the turn) and ``DIRECT`` (the bearing to the target).
KEEP, LEFT, RIGHT, DIRECT = 0, 1, 2, 3


def mvp_velocity_change(
    dx: NDArray[np.float64],
    dy: NDArray[np.float64],
    dvx: NDArray[np.float64],
    dvy: NDArray[np.float64],
    separation: float,
    margin_factor: float = MVP_MARGIN_FACTOR,
    erratum: bool = False,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the ownship's MVP velocity change ``(dvx_own, dvy_own)`` for each intruder (px/step).

    ``(dx, dy)`` is each intruder's position relative to the ownship and ``(dvx, dvy)`` its
    velocity relative to the ownship (the :mod:`cdr.sim.geometry` convention). With the relative
    position at the closest point of approach ``d_cpa = d + dv tcpa`` (intruder minus ownship),
    MVP moves the predicted CPA radially out of the protected zone of radius
    ``R_m = margin_factor * separation`` within the time left until it::

        dv_mvp = (R_m - |d_cpa|) d_cpa / (|tcpa| |d_cpa|)

    and the ownship's change is ``-dv_mvp``, away from the intruder's closest point. For a
    head-on geometry (``|d_cpa| <= HEAD_ON_FRACTION * separation``) the direction of ``d_cpa`` is
    undefined and, as in BlueSky, the line of sight rotated 90 degrees clockwise takes its place:
    the ownship then turns counter-clockwise (left).

    ``erratum`` (off by default: the study's MVP, which the committed results were flown with)
    applies the correction of BlueSky's ``MVP.MVP`` in ``bluesky/traffic/asas/mvp.py`` (its form
    since October 2019; TUDelft-CNS-ATM/bluesky commits b0b409f and 856ffb9). Pushing the CPA
    to ``R_m`` at the old tcpa does not keep the intruder out of the margin zone: the new
    relative track runs from the current position through that point, so it cuts into the
    circle of radius ``R_m`` (in the hand case of ``tests/test_baselines.py`` the new miss
    distance is 77.6 px against ``R_m`` = 80). The relative track has to turn by the angle
    between the old track and the tangent to the circle, both seen from the intruder's current
    distance ``D = |d|``, and the CPA point is pushed to ``R_m / e`` instead::

        e = cos(arcsin(R_m / D) - arcsin(|d_cpa| / D))
        dv_mvp = (R_m / e - |d_cpa|) d_cpa / (|tcpa| |d_cpa|)

    which makes the new relative track tangent to the margin circle (its miss distance is
    ``R_m``). As in BlueSky it applies only where ``R_m < D`` and ``|d_cpa| < D`` (an intruder
    outside the margin zone, whose arcsines exist); elsewhere the plain change stands. In a
    head-on geometry BlueSky has by then replaced ``|d_cpa|`` by its head-on floor (10 m, here
    ``HEAD_ON_FRACTION * separation``), and so does this function, in ``e`` and in the
    intrusion. ``e`` tends to 0 as the turn it needs nears 90 degrees (a near head-on intruder
    just outside ``R_m``): the change then grows without bound, as in BlueSky.
    """
    tcpa, dcpa = geometry.cpa(dx, dy, dvx, dvy)
    cx, cy = dx + dvx * tcpa, dy + dvy * tcpa
    dist = np.hypot(dx, dy)
    head_on = dcpa <= HEAD_ON_FRACTION * separation
    safe_dcpa = np.where(head_on, 1.0, dcpa)
    safe_dist = np.where(dist > 0.0, dist, 1.0)
    ux = np.where(head_on, dy / safe_dist, cx / safe_dcpa)
    uy = np.where(head_on, -dx / safe_dist, cy / safe_dcpa)
    intrusion = margin_factor * separation - dcpa
    if erratum:
        intrusion = _erratum_intrusion(intrusion, dcpa, dist, head_on, separation, margin_factor)
    scale = intrusion / np.maximum(np.abs(tcpa), MIN_TCPA_STEPS)
    return -scale * ux, -scale * uy


def _erratum_intrusion(
    intrusion: NDArray[np.float64],
    dcpa: NDArray[np.float64],
    dist: NDArray[np.float64],
    head_on: NDArray[np.bool_],
    separation: float,
    margin_factor: float,
) -> NDArray[np.float64]:
    """Return MVP's intrusion with BlueSky's erratum, ``R_m / e - |d_cpa|`` where it applies and
    the plain ``intrusion`` elsewhere (:func:`mvp_velocity_change`)."""
    r_m = margin_factor * separation
    # BlueSky's head-on guard has already floored |d_cpa| when the erratum reads it.
    d_h = np.where(head_on, HEAD_ON_FRACTION * separation, dcpa)
    outside = (r_m < dist) & (d_h < dist)
    safe_dist = np.where(outside, dist, 1.0)
    tangent = np.arcsin(np.where(outside, r_m / safe_dist, 0.0))
    track = np.arcsin(np.where(outside, d_h / safe_dist, 0.0))
    return np.where(outside, r_m / np.cos(tangent - track) - d_h, intrusion)


def angle_between_deg(a: ArrayLike, b: float) -> NDArray[np.float64]:
    """Return the absolute angle between headings ``a`` and ``b`` in degrees (0 to 180)."""
    return np.abs((np.asarray(a) - b + 180.0) % 360.0 - 180.0)


def relative_tracks(
    own_x: float,
    own_y: float,
    own_speed: float,
    heading_deg: ArrayLike,
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    vx: NDArray[np.float64],
    vy: NDArray[np.float64],
) -> tuple[NDArray[np.float64], ...]:
    """Return ``(dx, dy, dvx, dvy)`` of the others at ``(x, y)`` flying ``(vx, vy)``, relative
    to an aircraft at ``(own_x, own_y)`` flying ``own_speed`` on each of ``heading_deg``: with
    ``k`` headings, ``k x m`` arrays (one row per heading, ``m`` others)."""
    hx, hy = geometry.heading_vector(np.asarray(heading_deg, dtype=np.float64)[..., None])
    dx = x - own_x
    dy = y - own_y
    dvx = vx - own_speed * hx
    dvy = vy - own_speed * hy
    return np.broadcast_to(dx, dvx.shape), np.broadcast_to(dy, dvy.shape), dvx, dvy


def resolution_heading_deg(
    own_heading_deg: float,
    own_speed: float,
    rel: tuple[NDArray[np.float64], ...],
    conflict: NDArray[np.bool_],
    separation: float,
    margin_factor: float = MVP_MARGIN_FACTOR,
    erratum: bool = False,
) -> float:
    """Return MVP's resolution heading (degrees) for the conflicts ``conflict`` among the
    others of ``rel`` (one row of :func:`relative_tracks`, on the current heading): the
    heading of the current velocity plus the sum of :func:`mvp_velocity_change`'s changes."""
    dx, dy, dvx, dvy = (a[conflict] for a in rel)
    own_dvx, own_dvy = mvp_velocity_change(dx, dy, dvx, dvy, separation, margin_factor, erratum)
    hx, hy = geometry.heading_vector(own_heading_deg)
    vx = own_speed * hx + own_dvx.sum()
    vy = own_speed * hy + own_dvy.sum()
    return float(np.degrees(np.arctan2(vy, vx)) % 360.0)


def nearest_heading(
    heading_deg: float, bearing_deg: float, wanted_deg: float, turn_deg: float, turn_only: bool
) -> int:
    """Return the heading choice nearest to ``wanted_deg``: of ``KEEP``, ``LEFT``, ``RIGHT``
    and ``DIRECT`` (ties to the first), or with ``turn_only`` of ``LEFT`` and ``RIGHT``."""
    headings = choice_headings(heading_deg, bearing_deg, turn_deg)
    choices = (LEFT, RIGHT) if turn_only else (KEEP, LEFT, RIGHT, DIRECT)
    options = np.array([headings[c] for c in choices])
    return choices[int(np.argmin(angle_between_deg(options, wanted_deg)))]


def choice_headings(
    heading_deg: float, bearing_deg: float, turn_deg: float
) -> tuple[float, float, float, float]:
    """Return the heading (degrees) that each choice flies, indexed by the choice: ``KEEP``
    the current heading, ``LEFT`` it plus ``turn_deg``, ``RIGHT`` it minus ``turn_deg`` and
    ``DIRECT`` the bearing to the target."""
    return (heading_deg, heading_deg + turn_deg, heading_deg - turn_deg, bearing_deg)


def resume(route_conflict: NDArray[np.bool_]) -> int:
    """Return the choice of an aircraft with no conflict on its current heading, resuming its
    route: ``DIRECT`` where the heading to the target is itself conflict-free
    (``route_conflict``: the conflicts on it), otherwise ``KEEP``."""
    return KEEP if route_conflict.any() else DIRECT


def choose_heading(
    own_x: float,
    own_y: float,
    own_heading_deg: float,
    own_speed: float,
    bearing_deg: float,
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    vx: NDArray[np.float64],
    vy: NDArray[np.float64],
    separation: float,
    lookahead: float,
    turn_deg: float,
    margin_factor: float = MVP_MARGIN_FACTOR,
    turn_in_conflict: bool = False,
    erratum: bool = False,
) -> int:
    """Return MVP's heading choice for an aircraft among the others at ``(x, y)``.

    1. Detection: every other whose straight track, against the aircraft's current velocity,
       enters the separation minimum within ``lookahead`` steps is in conflict.
    2. Resolution: :func:`resolution_heading_deg` of those conflicts.
    3. The choice nearest to it (:func:`nearest_heading`; ``turn_in_conflict``: a turn).

    With no conflict on the current heading the aircraft resumes its route (:func:`resume`):
    ``DIRECT`` (toward ``bearing_deg``) if that heading would itself be conflict-free,
    otherwise ``KEEP``.
    """
    rel = relative_tracks(own_x, own_y, own_speed, [own_heading_deg, bearing_deg], x, y, vx, vy)
    conflict = geometry.in_conflict(*rel, separation, lookahead)
    if not conflict[0].any():
        return resume(conflict[1])
    wanted = resolution_heading_deg(
        own_heading_deg,
        own_speed,
        tuple(a[0] for a in rel),
        conflict[0],
        separation,
        margin_factor,
        erratum,
    )
    return nearest_heading(own_heading_deg, bearing_deg, wanted, turn_deg, turn_in_conflict)
