"""Tests for the direct and MVP baselines on hand-made traffic."""

from __future__ import annotations

import numpy as np
import pytest

from cdr.common.config import WorldConfig
from cdr.sim import geometry
from cdr.sim.baselines import (
    BASELINES,
    DirectPolicy,
    MVPPolicy,
    make_baseline,
    mvp_velocity_change,
)
from cdr.sim.env import Action, Traffic

WORLD = WorldConfig()  # R = 40 px, look-ahead 120 steps
R_MARGIN = 1.05 * WORLD.separation_px  # 42 px


def traffic(
    intruders: list[tuple[float, float, float, float]],
    own=(400.0, 300.0),
    heading=0.0,
    speed=2.0,
    target=(700.0, 300.0),
    active: list[bool] | None = None,
) -> Traffic:
    """Return a Traffic picture; each intruder is ``(x, y, vx, vy)``."""
    a = np.array(intruders, dtype=np.float64).reshape(-1, 4)
    return Traffic(
        own_x=own[0],
        own_y=own[1],
        own_heading_deg=heading,
        own_speed=speed,
        target_x=target[0],
        target_y=target[1],
        intruder_x=a[:, 0],
        intruder_y=a[:, 1],
        intruder_vx=a[:, 2],
        intruder_vy=a[:, 3],
        intruder_active=np.array(active if active is not None else [True] * len(a)),
    )


def test_direct_always_heads_for_the_target():
    t = traffic([(450.0, 300.0, -2.0, 0.0)])
    assert DirectPolicy().act(t) is Action.DIRECT


def test_mvp_change_for_an_offset_head_on_pushes_the_ownship_away():
    # Ownship east at 2 px/step, intruder 100 px ahead and 10 px to the left (north) flying west
    # at 2: closing at 4 px/step, tcpa = 25, the intruder passes 10 px north at CPA.
    dvx, dvy = mvp_velocity_change(
        np.array([100.0]), np.array([10.0]), np.array([-4.0]), np.array([0.0]), 40.0
    )
    # |dv| = (42 - 10) / 25 = 1.28 px/step, pointing south: away from the intruder.
    np.testing.assert_allclose(dvx, [0.0], atol=1e-12)
    np.testing.assert_allclose(dvy, [-1.28])


def test_mvp_change_for_an_exact_head_on_turns_left_as_bluesky():
    # Intruder 200 px dead ahead, closing at 5 px/step: tcpa = 40, dcpa = 0. BlueSky then takes
    # the line of sight rotated clockwise as d_cpa; the ownship moves the other way, north.
    dvx, dvy = mvp_velocity_change(
        np.array([200.0]), np.array([0.0]), np.array([-5.0]), np.array([0.0]), 40.0
    )
    np.testing.assert_allclose(dvx, [0.0], atol=1e-12)
    np.testing.assert_allclose(dvy, [42.0 / 40.0])


@pytest.mark.parametrize("seed", range(5))
def test_mvp_change_puts_the_old_cpa_at_the_margin_and_points_away(seed):
    rng = np.random.default_rng(seed)
    n = 200
    dx, dy = rng.uniform(-300, 300, n), rng.uniform(-300, 300, n)
    # Relative velocities aimed within the zone: every pair is in conflict, tcpa > 0.
    aim_x, aim_y = rng.uniform(-30, 30, n), rng.uniform(-30, 30, n)
    closing = rng.uniform(1.0, 6.0, n)
    dist = np.hypot(aim_x - dx, aim_y - dy)
    dvx, dvy = closing * (aim_x - dx) / dist, closing * (aim_y - dy) / dist
    tcpa, dcpa = geometry.cpa(dx, dy, dvx, dvy)
    keep = (tcpa > 1.0) & (dcpa < 40.0) & (np.hypot(dx, dy) > 60.0)
    dx, dy, dvx, dvy, tcpa, dcpa = (a[keep] for a in (dx, dy, dvx, dvy, tcpa, dcpa))
    own_dvx, own_dvy = mvp_velocity_change(dx, dy, dvx, dvy, 40.0)
    cx, cy = dx + dvx * tcpa, dy + dvy * tcpa
    # The ownship's change points away from where the intruder is at CPA ...
    assert np.all(own_dvx * cx + own_dvy * cy < 0)
    # ... and, applied, puts the intruder exactly R_margin away at the old tcpa.
    new_dvx, new_dvy = dvx - own_dvx, dvy - own_dvy
    np.testing.assert_allclose(np.hypot(dx + new_dvx * tcpa, dy + new_dvy * tcpa), R_MARGIN)
    # The predicted miss distance grows.
    assert np.all(geometry.cpa(dx, dy, new_dvx, new_dvy)[1] > dcpa)


def test_mvp_turns_away_from_an_offset_head_on_intruder():
    mvp = MVPPolicy(WORLD)
    # Intruder north of the track: dv = (0, -1.28), resolution heading atan2(-1.28, 2) = -32.6
    # degrees, nearest to the -30 degree action.
    north = traffic([(500.0, 310.0, -2.0, 0.0)])
    assert mvp.resolution_heading(north) == pytest.approx(np.degrees(np.arctan2(-1.28, 2.0)) % 360)
    assert mvp.act(north) is Action.RIGHT
    south = traffic([(500.0, 290.0, -2.0, 0.0)])
    assert mvp.act(south) is Action.LEFT


def test_mvp_passes_behind_a_crossing_intruder():
    # Intruder from the north crossing the track southbound at 2.5 px/step, 10 px ahead of a
    # collision course: d = (110, 100), dv = (-2.5, -2.5), tcpa = 42, d_cpa = (5, -5): it would
    # pass just ahead and to the right. The ownship's change is (-0.588, 0.588); the resolution
    # heading is atan2(0.588, 1.912) = 17.1 degrees, nearer to +30 than to 0: turn left, behind it.
    t = traffic([(510.0, 400.0, 0.0, -2.5)], speed=2.5)
    mvp = MVPPolicy(WORLD)
    assert mvp.resolution_heading(t) == pytest.approx(17.1, abs=0.05)
    assert mvp.act(t) is Action.LEFT


def test_mvp_resumes_only_when_the_target_heading_is_conflict_free():
    mvp = MVPPolicy(WORLD)
    # Ownship flying north after a resolution, target east. An intruder 100 px east flying west
    # at 2: on the current heading it passes 78 px away (no conflict), on the target heading it is
    # dead ahead. So keep the heading.
    t = traffic([(500.0, 300.0, -2.0, 0.0)], heading=90.0, speed=2.5, target=(600.0, 300.0))
    assert not mvp.conflicts(t, 90.0).any()
    assert mvp.conflicts(t, 0.0).all()
    assert mvp.act(t) is Action.KEEP
    # Once that intruder is gone (inactive), head for the target.
    gone = traffic(
        [(500.0, 300.0, -2.0, 0.0)], heading=90.0, speed=2.5, target=(600.0, 300.0), active=[False]
    )
    assert mvp.act(gone) is Action.DIRECT


def test_mvp_ignores_conflicts_beyond_the_lookahead():
    # Head-on from 1000 px at 4 px/step closing: entry into R at t = 240, beyond 120 steps.
    t = traffic([(1400.0, 305.0, -2.0, 0.0)], target=(1800.0, 300.0))
    assert MVPPolicy(WORLD).resolution_heading(t) is None
    assert MVPPolicy(WORLD).act(t) is Action.DIRECT


def test_mvp_sums_conflicts_of_several_intruders():
    # Two mirrored offset head-on intruders: the north one pushes south, the south one north;
    # the changes cancel and the resolution is the current heading.
    t = traffic([(500.0, 310.0, -2.0, 0.0), (500.0, 290.0, -2.0, 0.0)])
    heading = MVPPolicy(WORLD).resolution_heading(t)
    assert min(heading, 360.0 - heading) < 1e-9
    # With the south one not yet spawned, only the north one counts.
    t = traffic([(500.0, 310.0, -2.0, 0.0), (500.0, 290.0, -2.0, 0.0)], active=[True, False])
    assert MVPPolicy(WORLD).act(t) is Action.RIGHT


def test_turn_in_conflict_turns_where_nearest_snapping_keeps_the_heading():
    # Offset head-on from 400 px: tcpa = 100, dv = -(42 - 10) / 100 = -0.32 south, a resolution
    # heading of -9.1 degrees: nearest is to keep the heading, the variant turns right.
    t = traffic([(800.0, 310.0, -2.0, 0.0)], target=(1000.0, 300.0))
    assert MVPPolicy(WORLD).resolution_heading(t) == pytest.approx(360 - 9.09, abs=0.01)
    assert MVPPolicy(WORLD).act(t) is Action.KEEP
    assert MVPPolicy(WORLD, turn_in_conflict=True).act(t) is Action.RIGHT


def test_mvp_rejects_a_margin_below_one():
    with pytest.raises(ValueError, match="margin_factor"):
        MVPPolicy(WORLD, margin_factor=0.9)


def test_make_baseline_builds_each_name_and_names_the_allowed_ones():
    assert BASELINES == ("direct", "mvp", "mvp_turn", "planner")
    assert isinstance(make_baseline("direct", WORLD), DirectPolicy)
    mvp = make_baseline("mvp", WORLD)
    assert isinstance(mvp, MVPPolicy)
    assert mvp.world is WORLD
    assert not mvp.turn_in_conflict
    assert make_baseline("mvp_turn", WORLD).turn_in_conflict
    with pytest.raises(ValueError, match=r"'vo'.*\('direct', 'mvp', 'mvp_turn', 'planner'\)"):
        make_baseline("vo", WORLD)
