"""Tests for the direct and MVP baselines on hand-made traffic, and of MVP against BlueSky's."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cdr.common.config import VerticalConfig, WorldConfig
from cdr.sim import geometry
from cdr.sim.baselines import (
    BASELINES,
    BASELINES_ERRATUM,
    DirectPolicy,
    MVPPolicy,
    make_baseline,
)
from cdr.sim.env import Action, Traffic
from cdr.sim.mvp import HEAD_ON_FRACTION, mvp_velocity_change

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


# --------------------------------------------------------------------------------------------
# BlueSky's MVP, ported line for line: the oracle of mvp_velocity_change
# --------------------------------------------------------------------------------------------

#: BlueSky's default horizontal protected zone (5 NM in metres) stands for this world's R: the
#: oracle runs in BlueSky's units, so that its head-on guard is BlueSky's own 10 m.
BLUESKY_RPZ_M = 9260.0
M_PER_PX = BLUESKY_RPZ_M / WORLD.separation_px


def bluesky_detect(ownu, ownv, intu, intv, dx, dy):
    """Return BlueSky's ``(qdr, dist, tcpa)`` of one pair, as ``StateBased.detect`` computes them
    (``bluesky/traffic/asas/statebased.py``, TUDelft-CNS-ATM/bluesky at 22fdf9e): ``dx, dy``
    the intruder's position east and north of the ownship (m), velocities in m per step.
    BlueSky's matrices hold ``du[i, j]`` = ownship ``j``'s minus ownship ``i``'s east speed,
    so that for the pair (ownship ``i``, intruder ``j``) ``du`` is the intruder's minus the
    ownship's, as here."""
    qdr = np.degrees(np.arctan2(dx, dy))
    dist = np.sqrt(dx * dx + dy * dy)
    du = intu - ownu
    dv = intv - ownv
    dv2 = du * du + dv * dv
    dv2 = np.where(np.abs(dv2) < 1e-6, 1e-6, dv2)  # limit lower absolute value
    tcpa = -(du * dx + dv * dy) / dv2
    return qdr, dist, tcpa


def bluesky_mvp(own_v, int_v, qdr, dist, tcpa, rpz, resofach, erratum):
    """Return BlueSky's ownship resolution ``(dv_east, dv_north)`` of one conflict pair: the
    horizontal part of ``MVP.MVP`` in ``bluesky/traffic/asas/mvp.py`` (at 22fdf9e) line for
    line, then ``resolve``'s ``dv[idx1] = dv[idx1] - dv_mvp``. Both aircraft at one altitude;
    ``erratum=False`` is the same code with the erratum's branch never taken."""
    rpz_m = np.max(np.array([rpz, rpz]) * resofach)
    # Convert qdr from degrees to radians
    qdr = np.radians(qdr)
    # Relative position vector between id1 and id2
    drel = np.array([np.sin(qdr) * dist, np.cos(qdr) * dist, 0.0])
    # Write velocities as vectors and find relative velocity vector
    v1 = np.array([own_v[0], own_v[1], 0.0])
    v2 = np.array([int_v[0], int_v[1], 0.0])
    vrel = v2 - v1
    # Find horizontal distance at the tcpa (min horizontal distance)
    dcpa = drel + vrel * tcpa
    dabsH = np.sqrt(dcpa[0] * dcpa[0] + dcpa[1] * dcpa[1])
    # Compute horizontal intrusion
    iH = rpz_m - dabsH
    # Exception handlers for head-on conflicts
    if dabsH <= 10.0:
        dabsH = 10.0
        dcpa[0] = drel[1] / dist * dabsH
        dcpa[1] = -drel[0] / dist * dabsH
    # If intruder is outside the ownship PZ, then apply extra factor
    if erratum and rpz_m < dist and dabsH < dist:
        erratum_ = np.cos(np.arcsin(rpz_m / dist) - np.arcsin(dabsH / dist))
        dv1 = ((rpz_m / erratum_ - dabsH) * dcpa[0]) / (abs(tcpa) * dabsH)
        dv2 = ((rpz_m / erratum_ - dabsH) * dcpa[1]) / (abs(tcpa) * dabsH)
    else:
        dv1 = (iH * dcpa[0]) / (abs(tcpa) * dabsH)
        dv2 = (iH * dcpa[1]) / (abs(tcpa) * dabsH)
    dv_mvp = np.array([dv1, dv2, 0.0])
    dv = np.zeros(3) - dv_mvp
    return dv[0], dv[1]


def conflict_geometries(
    rng: np.random.Generator,
    n: int,
    *,
    head_on_share: float = 0.0,
    own_heading: float | None = None,
) -> dict[str, np.ndarray]:
    """Return ``n`` random conflicts (px, px/step): the ownship at 2.5 px/step, each intruder at
    2-3.5 px/step (ScenarioConfig's defaults), headings uniform (the ownship's fixed where
    ``own_heading`` says); the CPA ``tcpa`` ~ U(1, look-ahead) steps ahead at a miss distance
    ~ U(0, R) on either side, and a ``head_on_share`` of them head-on (half at miss 0, half below
    the head-on floor). ``tcpa >= 1`` keeps clear of the study's |tcpa| floor, where BlueSky
    divides by zero."""
    own_h = rng.uniform(0.0, 360.0, n) if own_heading is None else np.full(n, own_heading)
    int_h = rng.uniform(0.0, 360.0, n)
    int_s = rng.uniform(2.0, 3.5, n)
    own_vx, own_vy = geometry.heading_vector(own_h)
    own_vx, own_vy = 2.5 * own_vx, 2.5 * own_vy
    int_vx, int_vy = geometry.heading_vector(int_h)
    int_vx, int_vy = int_s * int_vx, int_s * int_vy
    dvx, dvy = int_vx - own_vx, int_vy - own_vy
    speed = np.hypot(dvx, dvy)
    tcpa = rng.uniform(1.0, WORLD.lookahead_steps, n)
    miss = rng.uniform(-WORLD.separation_px, WORLD.separation_px, n)
    k = int(head_on_share * n)
    miss[: k // 2] = 0.0
    miss[k // 2 : k] = rng.uniform(0.0, 0.9 * HEAD_ON_FRACTION * WORLD.separation_px, k - k // 2)
    dx = miss * -dvy / speed - dvx * tcpa
    dy = miss * dvx / speed - dvy * tcpa
    return {"dx": dx, "dy": dy, "own_vx": own_vx, "own_vy": own_vy, "vx": int_vx, "vy": int_vy}


@pytest.mark.parametrize("erratum", [False, True])
def test_mvp_change_matches_bluesky_line_for_line(erratum):
    g = conflict_geometries(np.random.default_rng(25), 4000, head_on_share=0.1)
    dx, dy = g["dx"], g["dy"]
    dvx, dvy = g["vx"] - g["own_vx"], g["vy"] - g["own_vy"]
    got = np.stack(mvp_velocity_change(dx, dy, dvx, dvy, WORLD.separation_px, 1.05, erratum))
    want = []
    for i in range(len(dx)):
        own_v = (g["own_vx"][i] * M_PER_PX, g["own_vy"][i] * M_PER_PX)
        int_v = (g["vx"][i] * M_PER_PX, g["vy"][i] * M_PER_PX)
        qdr, dist, tcpa = bluesky_detect(*own_v, *int_v, dx[i] * M_PER_PX, dy[i] * M_PER_PX)
        want.append(bluesky_mvp(own_v, int_v, qdr, dist, tcpa, BLUESKY_RPZ_M, 1.05, erratum))
    want = np.array(want).T / M_PER_PX
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    # Every branch was met: head-on, the erratum's, and an intruder inside the margin zone.
    tcpa, dcpa = geometry.cpa(dx, dy, dvx, dvy)
    dist = np.hypot(dx, dy)
    head_on = dcpa <= HEAD_ON_FRACTION * WORLD.separation_px
    assert head_on.sum() >= 300
    assert ((dist > R_MARGIN) & ~head_on).sum() >= 3000
    assert (dist <= R_MARGIN).sum() >= 20


def test_erratum_makes_the_new_relative_track_tangent_to_the_margin_zone():
    # A 3-4-5 geometry with R_m = 80 px (separation 80, no margin): the intruder at (80, 60),
    # 100 px away, closing along -x at 4 px/step: tcpa = 20, d_cpa = (0, 60). The plain change
    # pushes the CPA out to 80: (80 - 60) / 20 = 1 px/step south; the new relative track
    # (-4, 1) from (80, 60) then passes |80 * 1 + 60 * 4| / sqrt(17) = 77.6 px away: inside.
    d, v = (np.array([80.0]), np.array([60.0])), (np.array([-4.0]), np.array([0.0]))
    plain = mvp_velocity_change(*d, *v, 80.0, 1.0)
    np.testing.assert_allclose(plain, [[0.0], [-1.0]], atol=1e-12)
    # The erratum: e = cos(asin(80/100) - asin(60/100)) = 0.6 * 0.8 + 0.8 * 0.6 = 0.96, the CPA
    # goes to 80 / 0.96 = 83.33: (83.33 - 60) / 20 = 7/6 px/step south, 7/6 of the plain change.
    fixed = mvp_velocity_change(*d, *v, 80.0, 1.0, erratum=True)
    np.testing.assert_allclose(fixed, [[0.0], [-7.0 / 6.0]], atol=1e-12)
    # The new track (-4, 7/6) passes (80 * 7/6 + 240) / (25/6) = 80 px away: tangent to R_m.
    miss = [geometry.cpa(*d, v[0] - dvx, v[1] - dvy)[1][0] for dvx, dvy in (plain, fixed)]
    assert miss == pytest.approx([320.0 / np.sqrt(17.0), 80.0])


def test_erratum_puts_every_corrected_miss_distance_at_the_margin():
    # The property behind the formula, on random conflicts: wherever the erratum applies (the
    # intruder outside R_m, not head-on), the new relative track misses by exactly R_m, where
    # the plain change misses by less.
    g = conflict_geometries(np.random.default_rng(7), 2000)
    dx, dy = g["dx"], g["dy"]
    dvx, dvy = g["vx"] - g["own_vx"], g["vy"] - g["own_vy"]
    keep = (np.hypot(dx, dy) > R_MARGIN) & (geometry.cpa(dx, dy, dvx, dvy)[1] > 1.0)
    dx, dy, dvx, dvy = dx[keep], dy[keep], dvx[keep], dvy[keep]
    for erratum in (False, True):
        own_dvx, own_dvy = mvp_velocity_change(dx, dy, dvx, dvy, 40.0, erratum=erratum)
        tcpa, miss = geometry.cpa(dx, dy, dvx - own_dvx, dvy - own_dvy)
        assert np.all(tcpa > 0)
        if erratum:
            np.testing.assert_allclose(miss, R_MARGIN, rtol=1e-9)
        else:
            assert np.all(miss < R_MARGIN)


#: A stationary intruder 42 px ahead and 31.5 px to the left of an ownship at 2.5 px/step: the
#: 3-4-5 geometry at R_m = 42 (D = 52.5, |d_cpa| = 31.5, tcpa = 42 / 2.5 = 16.8, e = 0.96).
#: Plain MVP: (42 - 31.5) / 16.8 = 0.625 px/step south, a heading of -atan(0.625 / 2.5) =
#: -14.04 degrees, nearer to 0 than to -30: KEEP. With the erratum: (42 / 0.96 - 31.5) / 16.8 =
#: 0.729 px/step, -atan(0.729 / 2.5) = -16.26 degrees: RIGHT.
OBSTACLE = (442.0, 331.5, 0.0, 0.0)


def test_erratum_turns_where_plain_mvp_keeps_the_heading():
    t = traffic([OBSTACLE], speed=2.5)
    plain, fixed = MVPPolicy(WORLD), MVPPolicy(WORLD, erratum=True)
    assert 360.0 - plain.resolution_heading(t) == pytest.approx(np.degrees(np.arctan(0.25)))
    assert 360.0 - fixed.resolution_heading(t) == pytest.approx(
        np.degrees(np.arctan((42.0 / 0.96 - 31.5) / 16.8 / 2.5))
    )
    assert (plain.act(t), fixed.act(t)) == (Action.KEEP, Action.RIGHT)
    # The erratum lengthens the change and keeps its side: mvp_turn turns right either way.
    assert MVPPolicy(WORLD, turn_in_conflict=True, erratum=True).act(t) is Action.RIGHT


def test_erratum_reaches_mvp_in_a_3d_world():
    # The same obstacle at the ownship's cruise level, all level: MVP detects in 3-D and
    # resolves horizontally, with the erratum as in 2-D.
    level = 30000.0
    t = dataclasses.replace(
        traffic([OBSTACLE], speed=2.5),
        own_altitude_ft=level,
        own_vertical_speed=0.0,
        own_level_ft=level,
        own_cruise_ft=level,
        intruder_altitude_ft=np.array([level]),
        intruder_vertical_speed=np.array([0.0]),
        intruder_level_ft=np.array([level]),
    )
    vertical_world = VerticalConfig()
    assert MVPPolicy(WORLD, vertical_world=vertical_world).act(t) is Action.KEEP
    assert MVPPolicy(WORLD, vertical_world=vertical_world, erratum=True).act(t) is Action.RIGHT


def test_erratum_changes_a_share_of_snapped_actions_from_keep_to_a_turn():
    # 20,000 single-intruder conflicts (conflict_geometries), the ownship heading 0 for a target
    # dead ahead, so that DIRECT is KEEP's heading. The erratum only lengthens MVP's change
    # (R_m / e >= R_m along the same d_cpa), so the resolution heading moves away from the
    # current one on its own side: a snapped action can only go from KEEP to the turn on that
    # side. When written, 1.04% of the actions differed (208 of 20,000, x86-64): 1.9% with
    # tcpa < 60 steps, 0.2% beyond, all from KEEP, half to LEFT and half to RIGHT.
    g = conflict_geometries(np.random.default_rng(20_000), 20_000, own_heading=0.0)
    dx, dy, vx, vy = g["dx"], g["dy"], g["vx"], g["vy"]
    pictures = [
        traffic([(400.0 + a, 300.0 + b, c, d)], speed=2.5)
        for a, b, c, d in zip(dx, dy, vx, vy, strict=True)
    ]
    plain, fixed = MVPPolicy(WORLD), MVPPolicy(WORLD, erratum=True)
    off = np.array([plain.act(t) for t in pictures])
    on = np.array([fixed.act(t) for t in pictures])
    changed = off != on
    assert 0.005 < changed.mean() < 0.03
    assert set(off[changed]) == {Action.KEEP}
    for i in np.flatnonzero(changed):
        wanted = fixed.resolution_heading(pictures[i])
        assert on[i] == (Action.LEFT if wanted < 180.0 else Action.RIGHT)
    # Only an intruder outside the margin zone is corrected, and the correction fades with its
    # distance (e -> 1): close conflicts change far more often than distant ones.
    assert np.all(np.hypot(dx, dy)[changed] > R_MARGIN)
    tcpa = geometry.cpa(dx, dy, vx - 2.5, vy)[0]
    assert changed[tcpa < 60.0].mean() > 3 * changed[tcpa >= 60.0].mean()
    # mvp_turn's side never changes with one intruder.
    turn = MVPPolicy(WORLD, turn_in_conflict=True)
    turn_fixed = MVPPolicy(WORLD, turn_in_conflict=True, erratum=True)
    assert all(turn.act(t) is turn_fixed.act(t) for t in pictures[:2000])


def test_make_baseline_builds_the_erratum_versions_of_mvp_and_mvp_turn():
    assert BASELINES_ERRATUM == ("mvp_erratum", "mvp_turn_erratum")
    for name, turns in (("mvp_erratum", False), ("mvp_turn_erratum", True)):
        policy = make_baseline(name, WORLD)
        assert isinstance(policy, MVPPolicy) and policy.world is WORLD
        assert policy.erratum and policy.turn_in_conflict is turns
    assert not make_baseline("mvp", WORLD).erratum
    assert not make_baseline("mvp_turn", WORLD).erratum
    t = traffic([OBSTACLE], speed=2.5)
    assert make_baseline("mvp_erratum", WORLD).act(t) is Action.RIGHT
    assert make_baseline("mvp", WORLD).act(t) is Action.KEEP
    # Only the two MVP baselines have an erratum version; an unknown name is refused by name.
    for name in ("direct_erratum", "planner_erratum", "mvp_erratum_turn"):
        with pytest.raises(ValueError, match=rf"'{name}'.*\('mvp_erratum', 'mvp_turn_erratum'\)"):
            make_baseline(name, WORLD)
