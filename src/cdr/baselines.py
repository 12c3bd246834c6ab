"""Geometric baselines over the environment's four actions: fly direct, or resolve with MVP.

Both policies read the true traffic picture (:meth:`cdr.env.ConflictEnv.traffic`) instead of an
observation, and answer with one of the environment's actions (:class:`cdr.env.Action`):

| Action       | Heading after the action             |
|--------------|--------------------------------------|
| 0 ``KEEP``   | the current heading                  |
| 1 ``LEFT``   | current heading + 30 degrees         |
| 2 ``RIGHT``  | current heading - 30 degrees         |
| 3 ``DIRECT`` | the bearing from ownship to target   |

:class:`DirectPolicy` flies straight for the target and never resolves: it measures how many
conflicts a scenario set holds. :class:`MVPPolicy` is the Modified Voltage Potential resolution
of the BlueSky open ATM simulator, snapped to the four actions: the reference a learned policy
has to beat.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cdr import geometry
from cdr.config import WorldConfig
from cdr.env import TURN_DEG, Action, Traffic

BASELINES = ("direct", "mvp", "mvp_turn")

#: BlueSky treats a conflict as head-on when the distance at CPA is at most 10 m, against its
#: default protected zone of 5 NM (9260 m); the same fraction of this world's separation minimum.
HEAD_ON_FRACTION = 10.0 / 9260.0
#: BlueSky divides by |tcpa| unguarded; at the closest point of a loss of separation that is a
#: division by zero. A floor of one step keeps the change finite and pointing the same way
#: (straight away from the intruder's closest point).
MIN_TCPA_STEPS = 1.0


class Baseline(Protocol):
    """A policy that picks an action from the true traffic picture."""

    def act(self, traffic: Traffic) -> Action:
        """Return the action for the current decision."""
        ...


class DirectPolicy:
    """Fly straight for the target whatever the traffic (``Action.DIRECT`` at every decision)."""

    def act(self, traffic: Traffic) -> Action:
        """Return ``Action.DIRECT``, head for the target."""
        return Action.DIRECT


def mvp_velocity_change(
    dx: NDArray[np.float64],
    dy: NDArray[np.float64],
    dvx: NDArray[np.float64],
    dvy: NDArray[np.float64],
    separation: float,
    margin_factor: float = 1.05,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the ownship's MVP velocity change ``(dvx_own, dvy_own)`` for each intruder (px/step).

    ``(dx, dy)`` is each intruder's position relative to the ownship and ``(dvx, dvy)`` its
    velocity relative to the ownship (the :mod:`cdr.geometry` convention). With the relative
    position at the closest point of approach ``d_cpa = d + dv tcpa`` (intruder minus ownship),
    MVP moves the predicted CPA radially out of the protected zone of radius
    ``R_m = margin_factor * separation`` within the time left until it::

        dv_mvp = (R_m - |d_cpa|) d_cpa / (|tcpa| |d_cpa|)

    and the ownship's change is ``-dv_mvp``, away from the intruder's closest point. For a
    head-on geometry (``|d_cpa| <= HEAD_ON_FRACTION * separation``) the direction of ``d_cpa`` is
    undefined and, as in BlueSky, the line of sight rotated 90 degrees clockwise takes its place:
    the ownship then turns counter-clockwise (left).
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
    scale = intrusion / np.maximum(np.abs(tcpa), MIN_TCPA_STEPS)
    return -scale * ux, -scale * uy


def _angle_between_deg(a: NDArray[np.float64], b: float) -> NDArray[np.float64]:
    """Return the absolute angle between headings ``a`` and ``b`` in degrees (0 to 180)."""
    return np.abs((np.asarray(a) - b + 180.0) % 360.0 - 180.0)


class MVPPolicy:
    """Modified Voltage Potential conflict resolution (Hoekstra), snapped to the four actions.

    The resolution of BlueSky's ``bluesky/traffic/asas/mvp.py`` (Hoekstra, van Gent and
    Ruigrok, "Designing for safety: the 'free flight' air traffic management concept", 2002,
    after Eby's voltage potential, 1994), horizontal, heading only, intruders not manoeuvring:

    1. Detection: every *active* intruder whose straight track, against the ownship's current
       velocity, enters the separation minimum ``R = world.separation_px`` within
       ``world.lookahead_steps`` (:func:`cdr.geometry.in_conflict`) is in conflict.
    2. Resolution: the ownship's velocity changes of :func:`mvp_velocity_change`, one per
       conflict, are summed and added to the current velocity; the heading of the result is the
       resolution heading.
    3. Action: the action whose heading (table in :mod:`cdr.baselines`) is nearest to the
       resolution heading; ties go to the lower action number.

    With no conflict on the current heading the policy resumes its route: ``DIRECT`` if heading
    for the target would itself be conflict-free, otherwise ``KEEP`` (keep the current,
    conflict-free heading). This resume rule is this study's choice: BlueSky resumes navigation
    once its conflict pairs are past their CPA, which with 30-degree steps would turn the ownship
    back into the conflict it has just left.

    Deviations from BlueSky: the speed is fixed, so only the heading of the resolution velocity
    is used; BlueSky's later "erratum" factor, which enlarges the change for an intruder still
    outside the zone (a distance of ``R_m`` at the old tcpa does not keep the new relative track
    out of the zone everywhere), is not applied, since the 30-degree action steps are far
    coarser than that refinement; |tcpa| is floored at :data:`MIN_TCPA_STEPS`.

    ``margin_factor`` is BlueSky's ``resofach`` (its default is 1.05): the CPA is pushed to
    ``margin_factor * R``. ``turn_in_conflict`` (off by default, this study's variant) answers
    every detected conflict with a turn, the one of ``LEFT`` and ``RIGHT`` nearest to the resolution
    heading: heading-only MVP's resolution heading lies within 15 degrees of the current heading
    whenever the change it wants is mostly a change of speed, and nearest snapping then keeps
    the heading until the conflict is too close to resolve.
    """

    def __init__(
        self, world: WorldConfig, margin_factor: float = 1.05, turn_in_conflict: bool = False
    ) -> None:
        if margin_factor < 1.0:
            raise ValueError(f"margin_factor must be >= 1, got {margin_factor}")
        self.world = world
        self.margin_factor = float(margin_factor)
        self.turn_in_conflict = bool(turn_in_conflict)

    def _relative(
        self, traffic: Traffic, heading_deg: ArrayLike
    ) -> tuple[NDArray[np.float64], ...]:
        """Return ``(dx, dy, dvx, dvy)`` of the active intruders if the ownship flew a heading.

        With ``k`` headings the arrays are ``k x m`` (one row per heading, ``m`` active intruders).
        """
        hx, hy = geometry.heading_vector(np.asarray(heading_deg, dtype=np.float64)[..., None])
        on = traffic.intruder_active
        dx = traffic.intruder_x[on] - traffic.own_x
        dy = traffic.intruder_y[on] - traffic.own_y
        dvx = traffic.intruder_vx[on] - traffic.own_speed * hx
        dvy = traffic.intruder_vy[on] - traffic.own_speed * hy
        return np.broadcast_to(dx, dvx.shape), np.broadcast_to(dy, dvy.shape), dvx, dvy

    def conflicts(self, traffic: Traffic, heading_deg: ArrayLike) -> NDArray[np.bool_]:
        """Return, per heading and active intruder, whether that heading leads to a conflict."""
        w = self.world
        return geometry.in_conflict(
            *self._relative(traffic, heading_deg), w.separation_px, w.lookahead_steps
        )

    def _resolution(
        self, traffic: Traffic, rel: tuple[NDArray[np.float64], ...], conflict: NDArray[np.bool_]
    ) -> float:
        """Return the MVP resolution heading (degrees) for the conflicts on the current heading."""
        dx, dy, dvx, dvy = (a[conflict] for a in rel)
        own_dvx, own_dvy = mvp_velocity_change(
            dx, dy, dvx, dvy, self.world.separation_px, self.margin_factor
        )
        hx, hy = geometry.heading_vector(traffic.own_heading_deg)
        vx = traffic.own_speed * hx + own_dvx.sum()
        vy = traffic.own_speed * hy + own_dvy.sum()
        return float(np.degrees(np.arctan2(vy, vx)) % 360.0)

    def resolution_heading(self, traffic: Traffic) -> float | None:
        """Return the MVP resolution heading in degrees, or ``None`` without a conflict."""
        rel = tuple(a[0] for a in self._relative(traffic, [traffic.own_heading_deg]))
        conflict = geometry.in_conflict(*rel, self.world.separation_px, self.world.lookahead_steps)
        return self._resolution(traffic, rel, conflict) if conflict.any() else None

    def act(self, traffic: Traffic) -> Action:
        """Return the action nearest to the MVP resolution, or the resume action."""
        heading = traffic.own_heading_deg
        bearing = float(
            np.degrees(
                np.arctan2(traffic.target_y - traffic.own_y, traffic.target_x - traffic.own_x)
            )
        )
        # One detection for both headings: row 0 the current one, row 1 the one to the target.
        rel = self._relative(traffic, [heading, bearing])
        conflict = geometry.in_conflict(*rel, self.world.separation_px, self.world.lookahead_steps)
        if not conflict[0].any():
            return Action.KEEP if conflict[1].any() else Action.DIRECT
        wanted = self._resolution(traffic, tuple(a[0] for a in rel), conflict[0])
        # Each action's heading, in the order of `actions`; ties go to the first.
        if self.turn_in_conflict:
            actions = (Action.LEFT, Action.RIGHT)
            options = np.array([heading + TURN_DEG, heading - TURN_DEG])
        else:
            actions = (Action.KEEP, Action.LEFT, Action.RIGHT, Action.DIRECT)
            options = np.array([heading, heading + TURN_DEG, heading - TURN_DEG, bearing])
        return actions[int(np.argmin(_angle_between_deg(options, wanted)))]


def make_baseline(name: str, world: WorldConfig) -> DirectPolicy | MVPPolicy:
    """Return the baseline called ``name`` (one of :data:`BASELINES`) for ``world``.

    ``mvp`` is BlueSky's MVP snapped to the nearest of the four actions, as the study specifies;
    ``mvp_turn`` answers every detected conflict with the +-30 degree turn nearest to MVP's
    heading (snapping often rounds MVP's small heading change to "keep heading").
    """
    if name == "direct":
        return DirectPolicy()
    if name == "mvp":
        return MVPPolicy(world)
    if name == "mvp_turn":
        return MVPPolicy(world, turn_in_conflict=True)
    raise ValueError(f"unknown baseline {name!r}; expected one of {BASELINES}")
