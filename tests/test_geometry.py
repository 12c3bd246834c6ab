"""Tests of cdr.sim.geometry: hand-made encounters whose answers can be checked on paper, then
properties against a brute-force minimum over a fine time grid.

Convention of the module under test: ``(dx, dy)`` is the intruder relative to the ownship and
``(dvx, dvy)`` its relative velocity, so the separation at time ``t`` is ``d + dv t``.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from cdr.sim import geometry

# --------------------------------------------------------------------------------------------
# Hand-made encounters
# --------------------------------------------------------------------------------------------

#: Head-on: the intruder 200 px ahead, closing at 10 px/step. It meets the ownship at t = 20;
#: a 50 px zone is entered when 50 px apart (t = 15) and left 50 px later (t = 25).
HEAD_ON = {"dx": 200.0, "dy": 0.0, "dvx": -10.0, "dvy": 0.0}


def test_cpa_head_on():
    tcpa, dcpa = geometry.cpa(**HEAD_ON)
    assert tcpa == pytest.approx(20.0)
    assert dcpa == pytest.approx(0.0, abs=1e-12)


def test_cpa_crossing_at_right_angles():
    # Ownship flies east at 5 px/step from the origin; the intruder flies north at 5 px/step
    # from (100, -120). Relative velocity (-5, 5): tcpa = (500 + 600) / 50 = 22, where the
    # separation is (100 - 110, -120 + 110) = (-10, -10).
    tcpa, dcpa = geometry.cpa(100.0, -120.0, -5.0, 5.0)
    assert tcpa == pytest.approx(22.0)
    assert dcpa == pytest.approx(10.0 * math.sqrt(2.0))


def test_cpa_crossing_that_meets():
    # Same crossing from (100, -100): both reach (100, 0) at t = 20.
    tcpa, dcpa = geometry.cpa(100.0, -100.0, -5.0, 5.0)
    assert tcpa == pytest.approx(20.0)
    assert dcpa == pytest.approx(0.0, abs=1e-12)


def test_cpa_overtaking():
    # Intruder 100 px behind and 30 px to the side, 2 px/step faster: it draws level at t = 50.
    tcpa, dcpa = geometry.cpa(-100.0, 30.0, 2.0, 0.0)
    assert tcpa == pytest.approx(50.0)
    assert dcpa == pytest.approx(30.0)


def test_cpa_parallel_at_equal_speed_has_no_division_by_zero():
    with warnings.catch_warnings(), np.errstate(all="raise"):
        warnings.simplefilter("error")
        tcpa, dcpa = geometry.cpa(30.0, 40.0, 0.0, 0.0)
        t_in, t_out = geometry.zone_crossing(30.0, 40.0, 0.0, 0.0, 40.0)
        t_in_inside, t_out_inside = geometry.zone_crossing(30.0, 40.0, 0.0, 0.0, 60.0)
    assert tcpa == 0.0
    assert dcpa == pytest.approx(50.0)
    # Outside the zone for ever, or inside it for ever.
    assert (t_in, t_out) == (math.inf, -math.inf)
    assert (t_in_inside, t_out_inside) == (-math.inf, math.inf)


def test_cpa_diverging_has_negative_tcpa():
    # The intruder is 100 px ahead and pulling away at 10 px/step: closest 10 steps ago.
    tcpa, dcpa = geometry.cpa(100.0, 0.0, 10.0, 0.0)
    assert tcpa == pytest.approx(-10.0)
    assert dcpa == pytest.approx(0.0, abs=1e-12)


def test_zone_crossing_head_on():
    t_in, t_out = geometry.zone_crossing(**HEAD_ON, radius=50.0)
    assert t_in == pytest.approx(15.0)
    assert t_out == pytest.approx(25.0)


def test_zone_crossing_of_a_track_that_misses():
    # Passes 60 px abeam of a 50 px zone: never inside.
    t_in, t_out = geometry.zone_crossing(200.0, 60.0, -10.0, 0.0, 50.0)
    assert (t_in, t_out) == (math.inf, -math.inf)


def test_zone_crossing_off_centre():
    # 30 px abeam: inside while |x| < 40 (a 30-40-50 triangle), x = 200 - 10 t.
    t_in, t_out = geometry.zone_crossing(200.0, 30.0, -10.0, 0.0, 50.0)
    assert t_in == pytest.approx(16.0)
    assert t_out == pytest.approx(24.0)


@pytest.mark.parametrize(
    ("lookahead", "expected"),
    [(20.0, True), (15.5, True), (10.0, False), (15.0, False)],
)
def test_in_conflict_respects_the_lookahead(lookahead, expected):
    # The zone is entered at t = 15: seen by a look-ahead that reaches past it, not otherwise.
    assert bool(geometry.in_conflict(**HEAD_ON, separation=50.0, lookahead=lookahead)) is expected


def test_in_conflict_counts_an_ongoing_loss_of_separation():
    # 30 px apart and separating at 10 px/step: inside until t = 2.
    assert bool(geometry.in_conflict(30.0, 0.0, 10.0, 0.0, 50.0, 5.0))
    # At relative rest inside the zone.
    assert bool(geometry.in_conflict(30.0, 0.0, 0.0, 0.0, 50.0, 5.0))


def test_in_conflict_ignores_a_zone_already_behind():
    # 100 px apart and separating: the zone was crossed between t = -15 and t = -5.
    assert not bool(geometry.in_conflict(100.0, 0.0, 10.0, 0.0, 50.0, 1000.0))
    # At relative rest outside the zone.
    assert not bool(geometry.in_conflict(100.0, 0.0, 0.0, 0.0, 50.0, 1000.0))


@pytest.mark.parametrize(
    ("t0", "t1", "t_min", "d_min"),
    [
        (0.0, 10.0, 10.0, 100.0),  # the CPA lies after the window: its end is closest
        (0.0, 30.0, 20.0, 0.0),  # the CPA lies inside
        (25.0, 30.0, 25.0, 50.0),  # the CPA lies before the window: its start is closest
        (20.0, 20.0, 20.0, 0.0),  # a single instant
    ],
)
def test_min_distance_on_interval_head_on(t0, t1, t_min, d_min):
    got_t, got_d = geometry.min_distance_on_interval(**HEAD_ON, t0=t0, t1=t1)
    assert got_t == pytest.approx(t_min)
    assert got_d == pytest.approx(d_min, abs=1e-9)


def test_min_distance_on_an_empty_interval_is_infinite():
    _, d_min = geometry.min_distance_on_interval(**HEAD_ON, t0=10.0, t1=5.0)
    assert d_min == math.inf


@pytest.mark.parametrize(
    ("t0", "t1", "expected"),
    [
        (0.0, 30.0, 15.0),  # enters at t = 15
        (0.0, 16.0, 15.0),
        (0.0, 10.0, math.inf),  # the window ends before the zone is reached
        (0.0, 15.0, math.inf),  # ... or exactly at the entry: the separation is 50, not below
        (15.0, 15.0, math.inf),
        (18.0, 30.0, 18.0),  # already inside at the window's start
        (26.0, 30.0, math.inf),  # the zone was left at t = 25
        (20.0, 10.0, math.inf),  # empty window
    ],
)
def test_first_entry_on_interval_head_on(t0, t1, expected):
    got = geometry.first_entry_on_interval(**HEAD_ON, radius=50.0, t0=t0, t1=t1)
    assert got == pytest.approx(expected)


def test_first_entry_at_relative_rest():
    inside = geometry.first_entry_on_interval(30.0, 0.0, 0.0, 0.0, 50.0, 3.0, 9.0)
    outside = geometry.first_entry_on_interval(80.0, 0.0, 0.0, 0.0, 50.0, 3.0, 9.0)
    assert inside == 3.0
    assert outside == math.inf


def test_time_to_exit_box():
    w, h = 800.0, 600.0
    assert geometry.time_to_exit_box(400.0, 300.0, 10.0, 0.0, w, h) == pytest.approx(40.0)
    assert geometry.time_to_exit_box(100.0, 300.0, -4.0, 0.0, w, h) == pytest.approx(25.0)
    # Diagonal: the top edge (300 px away at 10 px/step) comes before the right one (400 px).
    assert geometry.time_to_exit_box(400.0, 300.0, 10.0, 10.0, w, h) == pytest.approx(30.0)
    assert geometry.time_to_exit_box(400.0, 300.0, 0.0, -5.0, w, h) == pytest.approx(60.0)
    assert geometry.time_to_exit_box(400.0, 300.0, 0.0, 0.0, w, h) == math.inf
    # Outside and moving further out: already gone.
    assert geometry.time_to_exit_box(810.0, 300.0, 2.0, 0.0, w, h) == 0.0


def test_time_to_exit_box_of_a_point_outside_moving_inwards_is_zero():
    assert geometry.time_to_exit_box(-10.0, 300.0, 2.0, 0.0, 800.0, 600.0) == 0.0


def test_time_to_exit_box_broadcasts():
    x = np.array([[100.0], [400.0]])
    vx = np.array([[1.0, -1.0, 2.0]])
    got = geometry.time_to_exit_box(x, 300.0, vx, 0.0, 800.0, 600.0)
    np.testing.assert_allclose(got, [[700.0, 100.0, 350.0], [400.0, 400.0, 200.0]])


def test_loss_of_separation_and_collision_are_strict():
    d = np.array([11.9, 12.0, 12.1, 39.9, 40.0, 40.1])
    np.testing.assert_array_equal(
        geometry.loss_of_separation(d, 40.0), [True, True, True, True, False, False]
    )
    np.testing.assert_array_equal(
        geometry.collision(d, 12.0), [True, False, False, False, False, False]
    )


def test_heading_vector_uses_the_mathematical_convention():
    cos, sin = geometry.heading_vector([0.0, 90.0, 180.0, 270.0, 30.0])
    np.testing.assert_allclose(cos, [1.0, 0.0, -1.0, 0.0, math.sqrt(3) / 2], atol=1e-12)
    np.testing.assert_allclose(sin, [0.0, 1.0, 0.0, -1.0, 0.5], atol=1e-12)


def test_functions_broadcast_over_scenarios_and_intruders():
    # N = 3 scenarios x M = 2 intruders: the ownship offset varies by row, the intruder
    # velocity by column.
    dx = np.array([[200.0], [300.0], [400.0]]) * np.ones((1, 2))
    dy = np.zeros((3, 2))
    dvx = np.array([[-10.0, -20.0]]) * np.ones((3, 1))
    dvy = np.zeros((3, 2))
    tcpa, dcpa = geometry.cpa(dx, dy, dvx, dvy)
    np.testing.assert_allclose(tcpa, [[20.0, 10.0], [30.0, 15.0], [40.0, 20.0]])
    np.testing.assert_allclose(dcpa, 0.0, atol=1e-9)
    t_in, t_out = geometry.zone_crossing(dx, dy, dvx, dvy, 50.0)
    np.testing.assert_allclose(t_in, [[15.0, 7.5], [25.0, 12.5], [35.0, 17.5]])
    np.testing.assert_allclose(t_out, [[25.0, 12.5], [35.0, 17.5], [45.0, 22.5]])
    conflict = geometry.in_conflict(dx, dy, dvx, dvy, 50.0, 20.0)
    np.testing.assert_array_equal(conflict, [[True, True], [False, True], [False, True]])
    t_min, d_min = geometry.min_distance_on_interval(dx, dy, dvx, dvy, 0.0, 10.0)
    assert t_min.shape == d_min.shape == (3, 2)
    np.testing.assert_allclose(d_min, [[100.0, 0.0], [200.0, 100.0], [300.0, 200.0]], atol=1e-9)
    first = geometry.first_entry_on_interval(dx, dy, dvx, dvy, 50.0, 0.0, 10.0)
    np.testing.assert_allclose(first, [[math.inf, 7.5], [math.inf, math.inf], [math.inf] * 2])
    # Broadcasting shapes (N, 1) against (1, M) directly.
    tcpa_b, _ = geometry.cpa(dx[:, :1], 0.0, dvx[:1, :], 0.0)
    np.testing.assert_allclose(tcpa_b, tcpa)


# --------------------------------------------------------------------------------------------
# Properties against a brute-force grid
# --------------------------------------------------------------------------------------------

GRID_POINTS = 20_001
position = st.floats(-500.0, 500.0, allow_nan=False)
#: Relative speeds below 1e-6 px/step count as zero in cdr.sim.geometry; keep clear of that band.
velocity = st.one_of(st.just(0.0), st.floats(-10.0, 10.0).filter(lambda v: abs(v) >= 1e-3))
start_time = st.floats(-50.0, 50.0, allow_nan=False)
duration = st.floats(0.0, 100.0, allow_nan=False)
radius = st.floats(1.0, 100.0, allow_nan=False)


def _distance(dx, dy, dvx, dvy, t):
    return np.hypot(dx + dvx * t, dy + dvy * t)


def _grid_tolerance(dvx, dvy, t0, t1):
    """Return how far the grid minimum can lie above the true one: speed times half a step."""
    return math.hypot(dvx, dvy) * (t1 - t0) / (GRID_POINTS - 1) / 2 + 1e-9


@settings(max_examples=200, deadline=None)
@given(position, position, velocity, velocity)
def test_cpa_matches_a_grid_search(dx, dy, dvx, dvy):
    # |d| <= 708 px and |dv| >= 0.5 px/step put the CPA inside [-1500, 1500].
    assume(math.hypot(dvx, dvy) >= 0.5)
    tcpa, dcpa = geometry.cpa(dx, dy, dvx, dvy)
    t = np.linspace(-1500.0, 1500.0, GRID_POINTS)
    d = _distance(dx, dy, dvx, dvy, t)
    assert -1500.0 <= tcpa <= 1500.0
    assert dcpa == pytest.approx(_distance(dx, dy, dvx, dvy, tcpa), abs=1e-9)
    assert dcpa <= d.min() + 1e-9
    assert d.min() - dcpa <= _grid_tolerance(dvx, dvy, -1500.0, 1500.0)


@settings(max_examples=200, deadline=None)
@given(position, position, velocity, velocity, start_time, duration)
def test_min_distance_on_interval_matches_a_grid_search(dx, dy, dvx, dvy, t0, length):
    t1 = t0 + length
    t_min, d_min = geometry.min_distance_on_interval(dx, dy, dvx, dvy, t0, t1)
    d = _distance(dx, dy, dvx, dvy, np.linspace(t0, t1, GRID_POINTS))
    assert t0 <= t_min <= t1
    assert d_min == pytest.approx(_distance(dx, dy, dvx, dvy, t_min), abs=1e-9)
    assert d_min <= d.min() + 1e-9
    assert d.min() - d_min <= _grid_tolerance(dvx, dvy, t0, t1)


@settings(max_examples=200, deadline=None)
@given(position, position, velocity, velocity, radius, start_time, duration)
def test_first_entry_on_interval_matches_a_grid_search(dx, dy, dvx, dvy, r, t0, length):
    t1 = t0 + length
    t_entry = geometry.first_entry_on_interval(dx, dy, dvx, dvy, r, t0, t1)
    t = np.linspace(t0, t1, GRID_POINTS)
    d = _distance(dx, dy, dvx, dvy, t)
    tol = 1e-6 * max(1.0, r)
    if math.isinf(t_entry):
        assert (d >= r - tol).all(), "a grid point is inside the zone, but no entry was found"
        return
    assert t0 <= t_entry <= t1
    d_entry = _distance(dx, dy, dvx, dvy, t_entry)
    if t_entry == t0:
        assert d_entry <= r + tol
    else:
        assert d_entry == pytest.approx(r, abs=tol)
    assert (d[t < t_entry] >= r - tol).all(), "inside the zone before the reported entry"


# --------------------------------------------------------------------------------------------
# Straight tracks and a flown path
# --------------------------------------------------------------------------------------------


def test_straight_track_refers_a_spawned_intruder_to_t0():
    # At (100, 200) at its spawn step 10, flying north at 2 px/step: at (100, 180) at t = 0 and
    # at (100, 210) at t = 15.
    x0, y0, vx, vy = geometry.straight_track(100.0, 200.0, 90.0, 2.0, 10)
    assert (x0, y0) == pytest.approx((100.0, 180.0))
    assert (vx, vy) == pytest.approx((0.0, 2.0), abs=1e-12)
    x, y = geometry.track_position(x0, y0, vx, vy, 15.0)
    assert (x, y) == pytest.approx((100.0, 210.0))


#: Ownship east at 2 px/step from (100, 300), a vertex every 10 steps; an intruder south at
#: 2 px/step from (320, 500) at t = 0. Separation (220 - 2t, 200 - 2t): closest at t = 105,
#: sqrt(10^2 + 10^2) apart, the ownship at (310, 300) and the intruder at (320, 290).
_T = np.arange(0.0, 151.0, 10.0)
EAST_PATH = np.column_stack([_T, 100 + 2 * _T, np.full_like(_T, 300.0)])
SOUTH = {"x0": [320.0], "y0": [500.0], "vx": [0.0], "vy": [-2.0]}


def test_closest_approach_on_path_by_hand():
    cpa = geometry.closest_approach_on_path(EAST_PATH, **SOUTH, t_on=[0.0], t_off=[1000.0])
    assert cpa.t[0] == pytest.approx(105.0)
    assert cpa.distance[0] == pytest.approx(math.sqrt(200.0))
    np.testing.assert_allclose(cpa.own_xy[0], [310.0, 300.0])
    np.testing.assert_allclose(cpa.other_xy[0], [320.0, 290.0])


def test_closest_approach_on_path_keeps_to_the_tracks_lifetime():
    # The intruder leaves at t = 60, when it is (100, 80) from the ownship: closest then.
    cpa = geometry.closest_approach_on_path(EAST_PATH, **SOUTH, t_on=[0.0], t_off=[60.0])
    assert cpa.t[0] == pytest.approx(60.0)
    assert cpa.distance[0] == pytest.approx(math.hypot(100.0, 80.0))
    # Spawned after the path ends: never together.
    late = geometry.closest_approach_on_path(EAST_PATH, **SOUTH, t_on=[500.0], t_off=[900.0])
    assert np.isnan(late.t[0]) and np.isnan(late.distance[0]) and np.isnan(late.own_xy).all()


@settings(max_examples=100, deadline=None)
@given(
    st.lists(st.tuples(velocity, velocity), min_size=1, max_size=4),
    position,
    position,
    velocity,
    velocity,
    st.floats(0.0, 30.0),
)
def test_closest_approach_on_path_matches_a_grid_search(legs, x0, y0, vx, vy, t_on):
    # Legs of 10 steps at the given velocities from the origin; the track exists from t_on on.
    t = np.arange(len(legs) + 1) * 10.0
    steps = np.array([[10.0 * ux, 10.0 * uy] for ux, uy in legs])
    xy = np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])
    path = np.column_stack([t, xy])
    assume(t_on < t[-1])
    cpa = geometry.closest_approach_on_path(path, [x0], [y0], [vx], [vy], [t_on], [np.inf])
    grid = np.linspace(t_on, t[-1], 20_001)
    own = np.column_stack([np.interp(grid, t, xy[:, 0]), np.interp(grid, t, xy[:, 1])])
    d = np.hypot(x0 + vx * grid - own[:, 0], y0 + vy * grid - own[:, 1])
    assert cpa.distance[0] <= d.min() + 1e-6
    # The grid point nearest the exact minimum is at most half a grid step of closing away.
    closing = 2 * (abs(vx) + abs(vy) + np.abs(steps).max() / 10.0)
    assert cpa.distance[0] >= d.min() - closing * (grid[1] - grid[0])
    np.testing.assert_allclose(
        np.hypot(*(cpa.other_xy[0] - cpa.own_xy[0])), cpa.distance[0], atol=1e-6
    )
