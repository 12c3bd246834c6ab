"""Geometric baselines over the environment's four actions: fly direct, or resolve with MVP.

Both policies read the true traffic picture (:meth:`cdr.sim.env.ConflictEnv.traffic`) instead of an
observation, and answer with one of the environment's actions (:class:`cdr.sim.env.Action`):

| Action       | Heading after the action             |
|--------------|--------------------------------------|
| 0 ``KEEP``   | the current heading                  |
| 1 ``LEFT``   | current heading + 30 degrees         |
| 2 ``RIGHT``  | current heading - 30 degrees         |
| 3 ``DIRECT`` | the bearing from ownship to target   |

:class:`DirectPolicy` flies straight for the target and never resolves: it measures how many
conflicts a scenario set holds. :class:`MVPPolicy` is the Modified Voltage Potential resolution
of the BlueSky open ATM simulator, snapped to the four actions: the reference a learned policy
has to beat. :class:`PlannerPolicy` searches simple manoeuvres against the same picture, intruders
predicted in a straight line: how far the others are from what the four actions allow.

None of them changes speed: under ``env.actions = "heading_speed"`` they fly exactly as under the
paper's four actions.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cdr.common.config import (
    ALTITUDE_ACTION_SETS,
    MVP_MARGIN_FACTOR,
    VerticalConfig,
    WorldConfig,
)
from cdr.common.names import BASELINES, BASELINES_ERRATUM
from cdr.sim import geometry, mvp, vertical
from cdr.sim.env import TURN_DEG, Action, Traffic
from cdr.sim.mvp import mvp_velocity_change

#: The 3-D world's MVP variants (docs/vertical.md, Baselines): vertical resolution only, and
#: the horizontal and vertical resolution together; ``mvp`` resolves horizontally there.
BASELINES_3D = ("mvp_vertical", "mvp_both")
#: How MVP resolves: with heading actions, with climb and descend, or with both.
MVP_RESOLUTIONS = ("horizontal", "vertical", "both")
#: Vertical MVP climbs or descends when the vertical-speed change it wants exceeds this share
#: of the climb rate; a smaller change is too small for a level change to follow it.
VERTICAL_SNAP_FRACTION = 1.0 / 3.0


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


def _bearing_deg(traffic: Traffic) -> float:
    """Return the bearing from the ownship to its target, degrees (DIRECT's heading)."""
    return float(
        np.degrees(np.arctan2(traffic.target_y - traffic.own_y, traffic.target_x - traffic.own_x))
    )


class MVPPolicy:
    """Modified Voltage Potential conflict resolution (Hoekstra), snapped to the four actions.

    The resolution of BlueSky's ``bluesky/traffic/asas/mvp.py`` (Hoekstra, van Gent and
    Ruigrok, "Designing for safety: the 'free flight' air traffic management concept", 2002,
    after Eby's voltage potential, 1994), horizontal, heading only, intruders not manoeuvring:

    1. Detection: every *active* intruder whose straight track, against the ownship's current
       velocity, enters the separation minimum ``R = world.separation_px`` within
       ``world.lookahead_steps`` (:func:`cdr.sim.geometry.in_conflict`) is in conflict.
    2. Resolution: the ownship's velocity changes of :func:`mvp_velocity_change`, one per
       conflict, are summed and added to the current velocity; the heading of the result is the
       resolution heading.
    3. Action: the action whose heading (table in :mod:`cdr.sim.baselines`) is nearest to the
       resolution heading; ties go to the lower action number.

    With no conflict on the current heading the policy resumes its route: ``DIRECT`` if heading
    for the target would itself be conflict-free, otherwise ``KEEP`` (keep the current,
    conflict-free heading). This resume rule is this study's choice: BlueSky resumes navigation
    once its conflict pairs are past their CPA, which with 30-degree steps would turn the ownship
    back into the conflict it has just left.

    Deviations from BlueSky: the speed is fixed, so only the heading of the resolution velocity
    is used; |tcpa| is floored at :data:`cdr.sim.mvp.MIN_TCPA_STEPS`; and by default BlueSky's
    "erratum" factor, which enlarges the change for an intruder still outside the margin zone so
    that the new relative track is tangent to it (:func:`mvp_velocity_change`), is not applied:
    the study's MVP, which its committed results were flown with. ``erratum=True`` applies it, as
    BlueSky does (``make_baseline``'s ``mvp_erratum`` and ``mvp_turn_erratum``). It lengthens
    the change without turning it, so with one intruder it can only make a turn of a heading
    that nearest snapping kept: it does so in about 1% of random single-intruder conflicts,
    more the closer the conflict (``tests/test_baselines.py``).

    ``margin_factor`` is BlueSky's ``resofach`` (its default is 1.05): the CPA is pushed to
    ``margin_factor * R``. ``turn_in_conflict`` (off by default, this study's variant) answers
    every detected conflict with a turn, the one of ``LEFT`` and ``RIGHT`` nearest to the resolution
    heading: heading-only MVP's resolution heading lies within 15 degrees of the current heading
    whenever the change it wants is mostly a change of speed, and nearest snapping then keeps
    the heading until the conflict is too close to resolve. ``erratum`` is passed to
    :func:`mvp_velocity_change` wherever MVP resolves horizontally, in 2-D and in 3-D
    (``resolve`` ``"horizontal"`` and ``"both"``).
    """

    def __init__(
        self,
        world: WorldConfig,
        margin_factor: float = MVP_MARGIN_FACTOR,
        turn_in_conflict: bool = False,
        vertical_world: VerticalConfig | None = None,
        resolve: str = "horizontal",
        erratum: bool = False,
    ) -> None:
        if margin_factor < 1.0:
            raise ValueError(f"margin_factor must be >= 1, got {margin_factor}")
        if resolve not in MVP_RESOLUTIONS:
            raise ValueError(f"resolve must be one of {MVP_RESOLUTIONS}, got {resolve!r}")
        if resolve != "horizontal" and vertical_world is None:
            raise ValueError(f"resolve={resolve!r} needs a 3-D world (vertical_world)")
        self.world = world
        self.margin_factor = float(margin_factor)
        self.turn_in_conflict = bool(turn_in_conflict)
        self.vertical_world = vertical_world
        self.resolve = resolve
        self.erratum = bool(erratum)

    def _relative(
        self, traffic: Traffic, heading_deg: ArrayLike
    ) -> tuple[NDArray[np.float64], ...]:
        """Return ``(dx, dy, dvx, dvy)`` of the active intruders if the ownship flew a heading.

        With ``k`` headings the arrays are ``k x m`` (one row per heading, ``m`` active intruders).
        """
        on = traffic.intruder_active
        return mvp.relative_tracks(
            traffic.own_x,
            traffic.own_y,
            traffic.own_speed,
            heading_deg,
            traffic.intruder_x[on],
            traffic.intruder_y[on],
            traffic.intruder_vx[on],
            traffic.intruder_vy[on],
        )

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
        return mvp.resolution_heading_deg(
            traffic.own_heading_deg,
            traffic.own_speed,
            rel,
            conflict,
            self.world.separation_px,
            self.margin_factor,
            self.erratum,
        )

    def resolution_heading(self, traffic: Traffic) -> float | None:
        """Return the MVP resolution heading in degrees, or ``None`` without a conflict."""
        rel = tuple(a[0] for a in self._relative(traffic, [traffic.own_heading_deg]))
        conflict = geometry.in_conflict(*rel, self.world.separation_px, self.world.lookahead_steps)
        return self._resolution(traffic, rel, conflict) if conflict.any() else None

    def act(self, traffic: Traffic) -> Action:
        """Return the action nearest to the MVP resolution, or the resume action
        (:func:`cdr.sim.mvp.choose_heading`, which the cooperative intruders fly too)."""
        if traffic.own_altitude_ft is not None:
            return self._act_3d(traffic)
        on = traffic.intruder_active
        return Action(
            mvp.choose_heading(
                traffic.own_x,
                traffic.own_y,
                traffic.own_heading_deg,
                traffic.own_speed,
                _bearing_deg(traffic),
                traffic.intruder_x[on],
                traffic.intruder_y[on],
                traffic.intruder_vx[on],
                traffic.intruder_vy[on],
                self.world.separation_px,
                self.world.lookahead_steps,
                TURN_DEG,
                self.margin_factor,
                self.turn_in_conflict,
                self.erratum,
            )
        )

    def _nearest_heading_action(self, heading: float, bearing: float, wanted: float) -> Action:
        """Return the heading action nearest to the ``wanted`` heading (degrees): a turn only
        where :attr:`turn_in_conflict` says so. Ties go to the first, in the order KEEP, LEFT,
        RIGHT, DIRECT."""
        return Action(
            mvp.nearest_heading(heading, bearing, wanted, TURN_DEG, self.turn_in_conflict)
        )

    def _first_losses(
        self, traffic: Traffic, rel: tuple[np.ndarray, ...], own_vz: float, own_level: float
    ) -> np.ndarray:
        """Return when each active intruder would first be in a 3-D loss of separation within
        the look-ahead (``inf``: never), the ownship flying ``own_vz`` to ``own_level`` and
        levelling off there (it knows its own clearance); the intruders keep their vertical
        speeds, as BlueSky's state-based detection assumes."""
        w, vw = self.world, self.vertical_world
        on = traffic.intruder_active
        level = own_level if own_vz != 0.0 else np.nan
        track = vertical.VerticalTrack.of(
            traffic.own_altitude_ft,
            own_vz,
            level,
            traffic.intruder_altitude_ft[on],
            traffic.intruder_vertical_speed[on],
            np.nan,
        )
        return vertical.first_loss_on_interval(
            *rel, track, w.separation_px, vw.vertical_separation_ft, 0.0, w.lookahead_steps
        )

    def _act_3d(self, traffic: Traffic) -> Action:
        """MVP in a 3-D world: detect in 3-D, resolve as :attr:`resolve` says, then resume
        (the cruise level first, then the route)."""
        w, vw = self.world, self.vertical_world
        if vw is None:
            raise ValueError(
                "MVP was given a 3-D traffic picture but no vertical_world: make it with "
                "make_baseline(name, world, env.vertical)"
            )
        heading, bearing = traffic.own_heading_deg, _bearing_deg(traffic)
        h_sep = vw.vertical_separation_ft
        rel = self._relative(traffic, [heading, bearing])
        vz, level = traffic.own_vertical_speed, traffic.own_level_ft
        t_los = self._first_losses(traffic, rel, vz, level)  # one row per heading
        conflict = np.isfinite(t_los)
        row = tuple(a[0] for a in rel)
        if not conflict[0].any():
            back = self._resume_level(traffic, row)
            if back is not None:
                return back
            return Action(mvp.resume(conflict[1]))
        if self.resolve == "horizontal":
            wanted = self._resolution(traffic, row, conflict[0])
            return self._nearest_heading_action(heading, bearing, wanted)
        rate = float(vw.per_step(vw.climb_rate_fpm))
        on = traffic.intruder_active
        c = conflict[0]
        dz = (traffic.intruder_altitude_ft[on] - traffic.own_altitude_ft)[c]
        dvz = (traffic.intruder_vertical_speed[on] - vz)[c]
        dvz_own = vertical.mvp_vertical_change(
            dz, dvz, h_sep, t_los[0][c], w.lookahead_steps, self.margin_factor
        ).sum()
        if self.resolve == "vertical":
            if dvz_own > VERTICAL_SNAP_FRACTION * rate:
                return Action.CLIMB
            if dvz_own < -VERTICAL_SNAP_FRACTION * rate:
                return Action.DESCEND
            return Action.KEEP
        # Both: the action whose velocity is nearest to MVP's, each part over its own minimum.
        own_dvx, own_dvy = mvp_velocity_change(
            *(a[c] for a in row), w.separation_px, self.margin_factor, self.erratum
        )
        hx, hy = geometry.heading_vector(heading)
        want = np.array(
            [
                traffic.own_speed * hx + own_dvx.sum(),
                traffic.own_speed * hy + own_dvy.sum(),
                vz + dvz_own,
            ]
        )
        actions = (Action.KEEP, Action.LEFT, Action.RIGHT, Action.DIRECT, Action.CLIMB,
                   Action.DESCEND)  # fmt: skip
        headings = np.array([*mvp.choice_headings(heading, bearing, TURN_DEG), heading, heading])
        ux, uy = geometry.heading_vector(headings)
        speeds = np.array([vz] * 4 + [rate, -rate])
        scale = np.array([w.separation_px, w.separation_px, h_sep])
        got = np.stack([traffic.own_speed * ux, traffic.own_speed * uy, speeds], axis=1)
        return actions[int(np.argmin((((got - want) / scale) ** 2).sum(axis=1)))]

    def _resume_level(self, traffic: Traffic, row: tuple[np.ndarray, ...]) -> Action | None:
        """Return the command back toward the cruise level when the ownship is off it and the
        way back (levelling off at the cruise level) is conflict-free; None otherwise, or when
        MVP resolves horizontally only."""
        if self.resolve == "horizontal" or traffic.own_level_ft == traffic.own_cruise_ft:
            return None
        vw = self.vertical_world
        up = traffic.own_cruise_ft > traffic.own_level_ft
        rate = float(vw.per_step(vw.climb_rate_fpm))
        back = self._first_losses(traffic, row, rate if up else -rate, traffic.own_cruise_ft)
        if np.isfinite(back).any():
            return None
        return Action.CLIMB if up else Action.DESCEND


# --------------------------------------------------------------------------------------------
# The planner
# --------------------------------------------------------------------------------------------

#: The predicted closest approach must keep this factor times the separation minimum: BlueSky's
#: resolution margin ``resofach`` (default 1.05), as in :class:`MVPPolicy`; a plan that grazes R
#: leaves no room for an intruder that appears later.
MARGIN_FACTOR = MVP_MARGIN_FACTOR


def candidate_plans(
    max_start: int = 2, max_turns: int = 5, max_hold: int = 4
) -> Iterator[tuple[Action, ...]]:
    """Yield the searched action prefixes, least deviation first; each ends heading for the target.

    The empty prefix (head for the target now) comes first, then ``start`` (0 to ``max_start``)
    decisions of ``DIRECT`` or ``KEEP``, a turn of 1 to ``max_turns`` decisions and a hold of 0
    to ``max_hold``; then holding the current heading for 1 to ``max_hold`` decisions. The family
    of :func:`cdr.sim.feasibility.manoeuvres`, with ``KEEP`` leads, which a plan re-made after a
    turn
    needs to carry on with it.
    """
    seen: set[tuple[Action, ...]] = set()
    plans: list[tuple[Action, ...]] = [()]
    for start in range(max_start + 1):
        for lead in (Action.DIRECT, Action.KEEP):
            for turn in (Action.LEFT, Action.RIGHT):
                for turns in range(1, max_turns + 1):
                    for hold in range(max_hold + 1):
                        plans.append((lead,) * start + (turn,) * turns + (Action.KEEP,) * hold)
    plans += [(Action.KEEP,) * hold for hold in range(1, max_hold + 1)]
    for plan in plans:
        if plan not in seen:
            seen.add(plan)
            yield plan


#: The 3-D planner's level changes: up to this many decisions of KEEP before one (8 decisions
#: are 64 steps) ...
VERTICAL_LEAD_DECISIONS = 8
#: Arrival times closer than this (steps) tie in the 3-D planner's choice.
_TIE_STEPS = 1e-6
#: ... and a hold of up to this many at the other level before the way back (12 decisions, 96
#: steps): a lead and a hold that together span a conflict anywhere in the 120-step look-ahead,
#: with its loss-of-separation window (up to about 30 steps) and a level change (12) to spare.
VERTICAL_HOLD_DECISIONS = 12


def vertical_plans(
    max_lead: int = VERTICAL_LEAD_DECISIONS, max_hold: int = VERTICAL_HOLD_DECISIONS
) -> Iterator[tuple[Action, ...]]:
    """Yield the 3-D planner's vertical prefixes, heading kept, earliest and shortest first:
    0 to ``max_lead`` decisions of KEEP, a level up or down, held for 0 to ``max_hold``
    decisions, then back; and, from another level, 0 to ``max_hold`` decisions of KEEP, then a
    level up or down (the way back, where it leads to the cruise level). A plan that does not
    end levelled off at the cruise level is never clear (:meth:`PlannerPolicy.plan`)."""
    for lead in range(max_lead + 1):
        for hold in range(max_hold + 1):
            for first, back in ((Action.CLIMB, Action.DESCEND), (Action.DESCEND, Action.CLIMB)):
                yield (Action.KEEP,) * lead + (first,) + (Action.KEEP,) * hold + (back,)
    for hold in range(max_hold + 1):
        for move in (Action.CLIMB, Action.DESCEND):
            yield (Action.KEEP,) * hold + (move,)


@dataclass(frozen=True)
class PlanChoice:
    """The plan :meth:`PlannerPolicy.plan` chose and what it predicted for it."""

    plan: tuple[Action, ...]
    """The action prefix; the empty one heads for the target at once."""
    clear: bool
    """Whether the plan is predicted to keep ``margin_factor * R`` and to stay on the canvas."""
    min_separation: float
    """The predicted smallest distance to any active intruder, px (+inf without one)."""
    time_to_target: float
    """The predicted flight time to the target's radius, steps."""

    @property
    def action(self) -> Action:
        """Return the plan's first action (``DIRECT`` for the empty plan)."""
        return self.plan[0] if self.plan else Action.DIRECT


class PlannerPolicy:
    """Receding-horizon search over simple manoeuvres, intruders predicted in a straight line.

    The study's ceiling. :func:`cdr.sim.feasibility.find_manoeuvre` flies simple manoeuvres in the
    environment itself and finds a clear one for almost every scenario, but it knows the whole
    future (every intruder, spawned or not). This policy searches the same family of manoeuvres
    from what a state-based method knows at a decision, the traffic picture MVP reads
    (:class:`cdr.sim.env.Traffic`), and re-plans at every decision:

    1. Candidates (:func:`candidate_plans`): head for the target at once; or lead with
       ``start`` decisions of ``DIRECT`` or of ``KEEP``, turn the same way (+-30 degrees) for
       ``turns`` decisions, hold that heading for ``hold`` decisions; every plan then heads for the
       target, which it flies in a straight line.
    2. Prediction: the *active* intruders fly straight at their current velocity until they leave
       the canvas; intruders not yet spawned are unknown. Every plan is a polyline, and the smallest
       distance to each intruder over each straight segment is exact (closest point of approach,
       :func:`cdr.sim.geometry.min_distance_on_interval`), for all plans x segments x intruders at
       once.
    3. Choice: among the plans that stay on the canvas and keep every predicted distance at or
       above ``margin_factor * R``, the one that reaches the target soonest (at constant speed the
       least extra path too); ties go to the plan listed first, the least deviation. Without such a
       plan, the one with the largest predicted minimum separation. The plan's first action is
       returned.

    The planner never changes speed: under ``env.actions = "heading_speed"`` it uses the four
    heading actions only.

    ``world`` gives the decision length, the separation minimum, the target radius and the
    canvas; ``max_start``, ``max_turns`` and ``max_hold`` bound :func:`candidate_plans`
    (``max_turns = 5`` and ``max_hold = 4`` are :mod:`cdr.sim.feasibility`'s search; ``max_start =
    2``
    gives 255 plans, ~1 ms a decision with 4 intruders and ~1.7 ms with 8; on 300 generated
    4-intruder scenarios it has the success and CRR of ``max_start = 4`` (455 plans) at a third
    of the cost); a plan is clear when its predicted closest approach keeps ``margin_factor * R``.
    """

    def __init__(
        self,
        world: WorldConfig,
        max_start: int = 2,
        max_turns: int = 5,
        max_hold: int = 4,
        margin_factor: float = MARGIN_FACTOR,
        vertical_world: VerticalConfig | None = None,
        vertical_actions: bool = False,
        max_level_lead: int = VERTICAL_LEAD_DECISIONS,
        max_level_hold: int = VERTICAL_HOLD_DECISIONS,
    ) -> None:
        if margin_factor < 1.0:
            raise ValueError(f"margin_factor must be >= 1, got {margin_factor}")
        for name, value in (("max_start", max_start), ("max_turns", max_turns)):
            if value < 0:
                raise ValueError(f"{name} must be >= 0, got {value}")
        if max_hold < 0:
            raise ValueError(f"max_hold must be >= 0, got {max_hold}")
        self.world = world
        self.margin_factor = float(margin_factor)
        self.vertical_world = vertical_world
        self.plans = list(candidate_plans(max_start, max_turns, max_hold))
        self._climbs = bool(vertical_actions)
        if vertical_actions:
            if vertical_world is None:
                raise ValueError("vertical_actions (CLIMB, DESCEND) need a 3-D world")
            self.plans += list(vertical_plans(max_level_lead, max_level_hold))
        n, k = len(self.plans), max(len(p) for p in self.plans)
        # Each prefix decision flies base + offset degrees: the base is the current heading, or
        # (DIRECT leads) the bearing to the target from where the decision starts, which stays
        # the same while the ownship flies along it.
        self._from_bearing = np.zeros((n, k), dtype=bool)
        self._offset_deg = np.zeros((n, k))
        self._flown = np.zeros((n, k), dtype=bool)
        #: Flight levels each prefix decision commands, up (+1) or down (-1).
        self._level_step = np.zeros((n, k))
        for i, plan in enumerate(self.plans):
            from_bearing, offset = False, 0.0
            for j, a in enumerate(plan):
                # CLIMB, DESCEND and a return to the cruise level keep the heading (KEEP's).
                if a == Action.DIRECT:
                    from_bearing, offset = True, 0.0
                elif a == Action.LEFT:
                    offset += TURN_DEG
                elif a == Action.RIGHT:
                    offset -= TURN_DEG
                self._from_bearing[i, j], self._offset_deg[i, j] = from_bearing, offset
                self._level_step[i, j] = (a == Action.CLIMB) - (a == Action.DESCEND)
            self._flown[i, : len(plan)] = True

    def _polylines(self, traffic: Traffic) -> dict[str, np.ndarray]:
        """Return every plan's flight as straight segments (plans x segments): start points,
        velocities, start times and durations, and the time to the target."""
        w = self.world
        speed, step = traffic.own_speed, float(w.steps_per_action)
        ox, oy, tx, ty = traffic.own_x, traffic.own_y, traffic.target_x, traffic.target_y
        bearing = float(np.degrees(np.arctan2(ty - oy, tx - ox)))
        heading = np.where(self._from_bearing, bearing, traffic.own_heading_deg) + self._offset_deg
        hx, hy = geometry.heading_vector(heading)
        dur = np.where(self._flown, step, 0.0)
        # Prefix segments: start points and start times (plans x decisions).
        fx, fy = speed * hx * dur, speed * hy * dur
        x0 = ox + np.cumsum(fx, axis=1) - fx
        y0 = oy + np.cumsum(fy, axis=1) - fy
        t0 = np.cumsum(dur, axis=1) - dur
        # The last segment: from the prefix's end straight to the target's radius.
        ex, ey = x0[:, -1] + fx[:, -1], y0[:, -1] + fy[:, -1]
        te = t0[:, -1] + dur[:, -1]
        gap = np.hypot(tx - ex, ty - ey)
        final = np.maximum(gap - w.target_radius_px, 0.0) / speed
        ux, uy = (tx - ex) / np.maximum(gap, 1e-12), (ty - ey) / np.maximum(gap, 1e-12)
        return {
            "x": np.column_stack([x0, ex]),
            "y": np.column_stack([y0, ey]),
            "vx": np.column_stack([speed * hx, speed * ux]),
            "vy": np.column_stack([speed * hy, speed * uy]),
            "t": np.column_stack([t0, te]),
            "dur": np.column_stack([dur, final]),
            "time_to_target": te + final,
        }

    def _relative_tracks(self, traffic: Traffic, seg: dict[str, np.ndarray]):
        """Return each active intruder's relative track per plan x segment x intruder, from
        each segment's start, and the window it is on the canvas: ``(dx, dy, dvx, dvy, end)``."""
        w = self.world
        on = traffic.intruder_active
        ix, iy = traffic.intruder_x[on], traffic.intruder_y[on]
        ivx, ivy = traffic.intruder_vx[on], traffic.intruder_vy[on]
        gone = geometry.time_to_exit_box(ix, iy, ivx, ivy, w.width, w.height)
        t = seg["t"][..., None]
        dx = ix + ivx * t - seg["x"][..., None]
        dy = iy + ivy * t - seg["y"][..., None]
        dvx = ivx - seg["vx"][..., None]
        dvy = ivy - seg["vy"][..., None]
        end = np.minimum(seg["dur"][..., None], gone - t)
        return dx, dy, dvx, dvy, end

    def plan(self, traffic: Traffic) -> PlanChoice:
        """Return the chosen plan for the current decision and its prediction."""
        if traffic.own_altitude_ft is not None and self.vertical_world is None:
            raise ValueError(
                "the planner was given a 3-D traffic picture but no vertical_world: make it "
                "with make_baseline('planner', world, env.vertical, env.actions)"
            )
        w = self.world
        seg = self._polylines(traffic)
        time_to_target = seg["time_to_target"]
        seg_x, seg_y = seg["x"], seg["y"]
        on_canvas = ((seg_x >= 0) & (seg_x <= w.width) & (seg_y >= 0) & (seg_y <= w.height)).all(1)
        arrives = np.ones(len(self.plans), dtype=bool)
        if traffic.intruder_active.any():
            dx, dy, dvx, dvy, end = self._relative_tracks(traffic, seg)
            if traffic.own_altitude_ft is None:
                _, d = geometry.min_distance_on_interval(dx, dy, dvx, dvy, 0.0, end)
            else:
                track, arrives = self._vertical_tracks(traffic, seg)
                d = vertical.min_distance_in_band(
                    dx, dy, dvx, dvy, track, self.vertical_world.vertical_separation_ft, 0.0, end
                )
            min_sep = d.min(axis=(1, 2))
        else:
            min_sep = np.full(len(self.plans), np.inf)
            if traffic.own_altitude_ft is not None:
                _, arrives = self._vertical_tracks(traffic, seg)
        clear = on_canvas & arrives & (min_sep >= self.margin_factor * w.separation_px)
        if clear.any() and self._climbs:
            # A level change kept on the route ties with flying it level, up to the rounding
            # of its segments: the first plan listed within a rounding of the soonest, so
            # that the planner climbs only when flying level is not clear.
            soonest = np.where(clear, time_to_target, np.inf)
            best = int(np.argmax(soonest <= soonest.min() + _TIE_STEPS))
        elif clear.any():
            best = int(np.argmin(np.where(clear, time_to_target, np.inf)))
        else:
            fallback = on_canvas & arrives if (on_canvas & arrives).any() else on_canvas
            best = int(np.argmax(np.where(fallback, min_sep, -1.0) if fallback.any() else min_sep))
        return PlanChoice(
            plan=self.plans[best],
            clear=bool(clear[best]),
            min_separation=float(min_sep[best]),
            time_to_target=float(time_to_target[best]),
        )

    def _vertical_tracks(self, traffic: Traffic, seg: dict[str, np.ndarray]):
        """Return each plan's vertical track per segment and intruder (the ownship's commanded
        levels flown at the climb rate with level-offs; the intruders' with theirs, at their
        cleared levels), and whether the plan reaches the target at the cruise level."""
        vw = self.vertical_world
        rate = float(vw.per_step(vw.climb_rate_fpm))
        spacing, band = vw.level_spacing_ft, vw.altitude_band_ft
        cruise = traffic.own_cruise_ft
        n, k = self._offset_deg.shape
        # The commanded level during each prefix decision, and after the prefix.
        level = np.empty((n, k + 1))
        current = np.full(n, traffic.own_level_ft)
        for j in range(k):
            wanted = current + self._level_step[:, j] * spacing
            inside = np.abs(wanted - cruise) <= band + 1e-6  # beyond the bounds: KEEP
            current = np.where(inside, wanted, current)
            level[:, j] = current
        level[:, k] = current
        # The ownship's altitude at each segment's start, flying toward its level.
        z = np.empty((n, k + 1))
        z_now = np.full(n, traffic.own_altitude_ft)
        for j in range(k + 1):
            z[:, j] = z_now
            gap = level[:, j] - z_now
            move = np.minimum(np.abs(gap), rate * seg["dur"][:, j])
            z_now = z_now + np.sign(gap) * move
        own_vz = np.where(np.abs(level - z) > 1e-6, np.sign(level - z) * rate, 0.0)
        own_level = np.where(own_vz != 0.0, level, np.nan)
        # Levelled off at the cruise level on arrival: the environment's success needs it.
        arrives = (np.abs(z_now - cruise) <= 1e-6) & (level[:, k] == cruise)
        on = traffic.intruder_active
        iz, ivz = traffic.intruder_altitude_ft[on], traffic.intruder_vertical_speed[on]
        ilevel = traffic.intruder_level_ft[on]
        t_off = vertical.level_off_time(iz, ivz, np.where(ivz != 0.0, ilevel, np.nan))
        t = seg["t"][..., None]
        iz_t = iz + ivz * np.minimum(t, t_off)
        ivz_t = np.where(t < t_off, ivz, 0.0)
        track = vertical.VerticalTrack.of(
            z[..., None],
            own_vz[..., None],
            own_level[..., None],
            iz_t,
            ivz_t,
            np.where(ivz_t != 0.0, ilevel, np.nan),
        )
        return track, arrives

    def act(self, traffic: Traffic) -> Action:
        """Return the first action of the best plan from the current traffic picture."""
        return self.plan(traffic).action


def make_baseline(
    name: str,
    world: WorldConfig,
    vertical_world: VerticalConfig | None = None,
    actions: str = "heading",
) -> DirectPolicy | MVPPolicy | PlannerPolicy:
    """Return the baseline called ``name`` (one of :data:`BASELINES` and
    :data:`BASELINES_ERRATUM`, or in a 3-D world :data:`BASELINES_3D`) for ``world`` (and its
    ``vertical_world``).

    ``mvp`` is BlueSky's MVP snapped to the nearest of the four actions, as the study specifies;
    ``mvp_turn`` answers every detected conflict with the +-30 degree turn nearest to MVP's
    heading (snapping often rounds MVP's small heading change to "keep heading"); ``planner``
    is the receding-horizon search of :class:`PlannerPolicy`, from the same traffic picture.
    ``mvp_erratum`` and ``mvp_turn_erratum`` are ``mvp`` and ``mvp_turn`` with BlueSky's erratum
    factor (``MVPPolicy(erratum=True)``, :func:`mvp_velocity_change`): MVP as BlueSky computes
    it since 2019, which the default ``mvp`` leaves out.
    In 3-D, ``mvp`` and ``mvp_turn`` (with or without the erratum) detect in 3-D and resolve
    horizontally, ``mvp_vertical`` vertically and ``mvp_both`` both ways
    (:meth:`MVPPolicy._act_3d`); the planner predicts in 3-D and, with an altitude action set
    (``actions``), also searches level changes.
    """
    climbs = actions in ALTITUDE_ACTION_SETS
    erratum = name in BASELINES_ERRATUM
    plain = name.removesuffix("_erratum") if erratum else name
    if name == "direct":
        return DirectPolicy()
    if plain == "mvp":
        return MVPPolicy(world, vertical_world=vertical_world, erratum=erratum)
    if plain == "mvp_turn":
        return MVPPolicy(
            world, turn_in_conflict=True, vertical_world=vertical_world, erratum=erratum
        )
    if name in BASELINES_3D:
        if vertical_world is None or not climbs:
            raise ValueError(
                f"baseline {name!r} climbs and descends: it needs a 3-D world and an altitude "
                f"action set, got env.actions {actions!r}"
            )
        return MVPPolicy(world, vertical_world=vertical_world, resolve=name.removeprefix("mvp_"))
    if name == "planner":
        return PlannerPolicy(world, vertical_world=vertical_world, vertical_actions=climbs)
    raise ValueError(
        f"unknown baseline {name!r}; expected one of {BASELINES}, with BlueSky's erratum "
        f"{BASELINES_ERRATUM} (3-D: {BASELINES_3D})"
    )
