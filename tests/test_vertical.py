"""3-D conflict detection (cdr.sim.vertical): cases to check by hand, BlueSky's state-based
formula, and a brute-force sampler for tracks that level off."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from cdr.sim import vertical
from cdr.sim.vertical import VerticalTrack

NAN = math.nan


# --------------------------------------------------------------------------------------------
# By hand
# --------------------------------------------------------------------------------------------


def test_band_crossing_of_a_descent_through_the_ownships_level():
    # 2,000 above, descending 100 per step, band +-1,000: inside from t = 10 to t = 30.
    assert vertical.band_crossing(2000.0, -100.0, 1000.0) == (10.0, 30.0)


def test_level_flight_is_inside_the_band_for_all_time_or_never():
    assert vertical.band_crossing(500.0, 0.0, 1000.0) == (-math.inf, math.inf)
    assert vertical.band_crossing(2000.0, 0.0, 1000.0) == (math.inf, -math.inf)
    # Exactly at the minimum is not a loss: never inside.
    assert vertical.band_crossing(1000.0, 0.0, 1000.0) == (math.inf, -math.inf)


def test_a_conflict_needs_both_windows_to_overlap():
    # Head-on from 400 px at 10 px/step closing: horizontally inside a 150 px zone for
    # 25 < t < 55, vertically inside the band for 10 < t < 30. Both: 25 < t < 30.
    args = (400.0, 0.0, -10.0, 0.0, 2000.0, -100.0)
    assert vertical.conflict_window(*args, 150.0, 1000.0) == (25.0, 30.0)
    # A 50 px zone is crossed for 35 < t < 45, after the intruder has passed the level.
    assert vertical.conflict_window(*args, 50.0, 1000.0) == (math.inf, -math.inf)
    assert vertical.in_conflict(*args, 150.0, 1000.0, lookahead=30.0)
    assert not vertical.in_conflict(*args, 150.0, 1000.0, lookahead=25.0)
    assert not vertical.in_conflict(*args, 50.0, 1000.0, lookahead=100.0)


def test_a_pair_exactly_the_vertical_minimum_apart_is_never_in_conflict():
    # Horizontally the aircraft meet head-on; vertically they stay exactly 1,000 apart.
    assert not vertical.in_conflict(400.0, 0.0, -10.0, 0.0, 1000.0, 0.0, 50.0, 1000.0, 100.0)
    assert not vertical.loss_of_separation(0.0, 1000.0, 50.0, 1000.0)
    assert vertical.loss_of_separation(0.0, 999.0, 50.0, 1000.0)
    assert not vertical.loss_of_separation(50.0, 0.0, 50.0, 1000.0)


def test_a_level_off_above_the_band_removes_the_conflict():
    # The intruder descends from 2,000 at 100 per step. Without a level-off it enters the band
    # at t = 10; levelling off at 1,500 (t = 5) it never does.
    straight = VerticalTrack.of(0.0, 0.0, NAN, 2000.0, -100.0, NAN)
    levels = VerticalTrack.of(0.0, 0.0, NAN, 2000.0, -100.0, 1500.0)
    at_rest_inside = (0.0, 0.0, 0.0, 0.0)  # horizontally in the zone throughout
    assert vertical.first_loss_on_interval(*at_rest_inside, straight, 50.0, 1000.0, 0, 100) == 10
    assert math.isinf(
        vertical.first_loss_on_interval(*at_rest_inside, levels, 50.0, 1000.0, 0.0, 100.0)
    )
    assert levels.dz(np.array([0.0, 5.0, 60.0])).tolist() == [2000.0, 1500.0, 1500.0]


def test_both_aircraft_level_off_and_the_difference_is_linear_on_three_pieces():
    # Own climbs 0 -> 1,000 at 50 per step (levels at t = 20); the intruder descends
    # 3,000 -> 1,000 at 200 per step (levels at t = 10). dz: 3,000 - 250 t up to t = 10,
    # then 1,000 - 50 (t - 10) up to t = 20, then 0.
    track = VerticalTrack.of(0.0, 50.0, 1000.0, 3000.0, -200.0, 1000.0)
    assert track.starts.tolist() == [-math.inf, 10.0, 20.0]
    assert track.rates.tolist() == [-250.0, -50.0, 0.0]
    assert track.dz(np.array([0.0, 10.0, 15.0, 20.0, 99.0])).tolist() == [3000, 500, 250, 0, 0]
    # In the band (|dz| < 1,000) from t = 8.
    assert vertical.first_loss_on_interval(0, 0, 0, 0, track, 50, 1000, 0, 100) == 8.0


def test_touching_a_minimum_is_not_a_loss():
    # Horizontally together throughout; the intruder descends to level off exactly 1,000 above
    # (the next flight level), or the ownship climbs to 1,000 below a level intruder.
    together = (0.0, 0.0, 0.0, 0.0)
    for track in (
        VerticalTrack.of(0.0, 0.0, NAN, 2000.0, -100.0, 1000.0),
        VerticalTrack.of(0.0, 50.0, 1000.0, 2000.0, 0.0, NAN),
    ):
        assert math.isinf(vertical.first_loss_on_interval(*together, track, 50, 1000, 0, 100))
    # A window that ends as the zone is entered (t = 25) holds no loss; one step longer does.
    level = VerticalTrack.of(0.0, 0.0, NAN, 0.0, 0.0, NAN)
    head_on = (400.0, 0.0, -10.0, 0.0)
    assert math.isinf(vertical.first_loss_on_interval(*head_on, level, 150, 1000, 0, 25))
    assert vertical.first_loss_on_interval(*head_on, level, 150, 1000, 0, 26) == 25.0


def test_a_vertical_speed_away_from_the_level_is_refused_by_name():
    with pytest.raises(ValueError, match=r"altitude 0 with vertical speed -50 .* level 1000"):
        vertical.level_off_time([0.0, 0.0], [50.0, -50.0], [1000.0, 1000.0])
    assert vertical.level_off_time(1000.0, 50.0, 1000.0) == 0.0
    assert vertical.level_off_time(0.0, 0.0, 1000.0) == math.inf


def test_functions_broadcast_over_scenarios_and_intruders():
    z = np.array([[0.0, 2000.0, 5000.0], [1500.0, -900.0, 0.0]])  # 2 scenarios x 3 intruders
    track = VerticalTrack.of(0.0, 0.0, NAN, z, -100.0 * np.sign(z), 0.0)
    t = vertical.first_loss_on_interval(0.0, 0.0, 0.0, 0.0, track, 50.0, 1000.0, 0.0, 60.0)
    assert t.shape == (2, 3)
    assert t.tolist() == [[0.0, 10.0, 40.0], [5.0, 0.0, 0.0]]


def test_mvp_follows_a_descending_intruder_to_slow_the_crossing():
    # 2,000 above, descending 100 per step: at the same altitude in |dz / dvz| = 20 steps; the
    # intrusion, 1,000, over 20 steps: the ownship descends at 50 per step.
    change = vertical.mvp_vertical_change(2000.0, -100.0, 1000.0, 10.0, 120.0, margin_factor=1.0)
    assert change == -50.0
    # With a look-ahead shorter than those 20 steps, the intrusion is solved by the loss (t = 8).
    change = vertical.mvp_vertical_change(2000.0, -100.0, 1000.0, 8.0, 10.0, margin_factor=1.0)
    assert change == -125.0


@pytest.mark.parametrize(("dz", "expected"), [(400.0, -20.0), (-400.0, 20.0), (0.0, 1000 / 30)])
def test_mvp_moves_away_from_a_level_intruder(dz, expected):
    # Intrusion 1,000 - |dz| solved by the loss of separation, 30 steps ahead.
    change = vertical.mvp_vertical_change(dz, 0.0, 1000.0, 30.0, 120.0, margin_factor=1.0)
    assert change == pytest.approx(expected)


def test_mvp_does_not_follow_an_intruder_that_already_moves_away():
    # 500 above, climbing away at 10 per step, a loss in progress (t_los = 0): following it
    # would climb toward it. The ownship descends by what is left to the margin, 550, over the
    # floor of one step.
    change = vertical.mvp_vertical_change(500.0, 10.0, 1000.0, 0.0, 120.0)
    assert change == pytest.approx(-550.0)


@settings(max_examples=200, deadline=None)
@given(st.floats(-1049.0, 1049.0), st.floats(1.0, 120.0))
def test_mvp_leaves_a_level_pair_at_the_margin_when_the_loss_was_due(dz, t_los):
    change = vertical.mvp_vertical_change(dz, 0.0, 1000.0, t_los, 120.0)
    # The ownship climbs at `change`, so the difference moves at -change per step.
    assert abs(dz - change * t_los) == pytest.approx(1050.0)


# --------------------------------------------------------------------------------------------
# BlueSky's state-based formula (constant vertical speeds)
# --------------------------------------------------------------------------------------------


def _bluesky_conflict(dx, dy, dvx, dvy, dz, dvz, rpz, hpz, lookahead):
    """BlueSky's ``StateBased.detect`` for one pair, in its own steps and clamps: the
    horizontal entry and exit from the squared CPA distance, the vertical band's crossing
    times, their intersection, ahead and within the look-ahead."""
    dist2 = dx * dx + dy * dy
    dv2 = max(dvx * dvx + dvy * dvy, 1e-6)
    tcpa = -(dvx * dx + dvy * dy) / dv2
    dcpa2 = abs(dist2 - tcpa * tcpa * dv2)
    horizontal = dcpa2 < rpz * rpz
    dtinhor = math.sqrt(max(0.0, rpz * rpz - dcpa2)) / math.sqrt(dv2)
    tinhor = tcpa - dtinhor if horizontal else 1e8
    touthor = tcpa + dtinhor if horizontal else -1e8
    dvs = dvz if abs(dvz) >= 1e-6 else 1e-6
    # BlueSky's dalt and dvs are "ownship minus intruder" of its matrix layout, which puts the
    # pair's second aircraft first; for one pair it is the intruder relative to the ownship.
    tcrosshi, tcrosslo = (-dz - hpz) / dvs, (-dz + hpz) / dvs
    tinver, toutver = min(tcrosshi, tcrosslo), max(tcrosshi, tcrosslo)
    tinconf, toutconf = max(tinver, tinhor), min(toutver, touthor)
    margins = (tinconf - toutconf, toutconf, tinconf - lookahead, dcpa2 - rpz * rpz)
    return horizontal and tinconf <= toutconf and toutconf > 0 and tinconf < lookahead, margins


position = st.floats(-500.0, 500.0, allow_nan=False)
velocity = st.one_of(st.just(0.0), st.floats(-10.0, 10.0).filter(lambda v: abs(v) >= 1e-3))
altitude = st.floats(-4000.0, 4000.0, allow_nan=False)
vertical_speed = st.one_of(st.just(0.0), st.floats(-150.0, 150.0).filter(lambda v: abs(v) >= 1e-2))


@settings(max_examples=500, deadline=None)
@given(position, position, velocity, velocity, altitude, vertical_speed)
def test_in_conflict_agrees_with_bluesky_statebased(dx, dy, dvx, dvy, dz, dvz):
    rpz, hpz, lookahead = 40.0, 1000.0, 60.0
    assume(math.hypot(dvx, dvy) >= 1e-2)  # BlueSky's clamp of the relative speed
    expected, margins = _bluesky_conflict(dx, dy, dvx, dvy, dz, dvz, rpz, hpz, lookahead)
    assume(all(abs(m) > 1e-6 for m in margins))  # off the edges, where rounding decides
    assert bool(vertical.in_conflict(dx, dy, dvx, dvy, dz, dvz, rpz, hpz, lookahead)) == expected


# --------------------------------------------------------------------------------------------
# Level flight at one altitude is the 2-D world
# --------------------------------------------------------------------------------------------


@settings(max_examples=300, deadline=None)
@given(position, position, velocity, velocity, st.floats(0.0, 50.0), st.floats(0.0, 100.0))
def test_a_pair_at_one_level_is_detected_as_in_two_dimensions(dx, dy, dvx, dvy, t0, length):
    from cdr.sim import geometry

    radius, t1 = 40.0, t0 + length
    level = VerticalTrack.of(0.0, 0.0, NAN, 0.0, 0.0, NAN)
    assert vertical.conflict_window(dx, dy, dvx, dvy, 0.0, 0.0, radius, 1000.0) == tuple(
        geometry.zone_crossing(dx, dy, dvx, dvy, radius)
    )
    assert bool(vertical.in_conflict(dx, dy, dvx, dvy, 0, 0, radius, 1000, 60)) == bool(
        geometry.in_conflict(dx, dy, dvx, dvy, radius, 60)
    )
    found = vertical.first_loss_on_interval(dx, dy, dvx, dvy, level, radius, 1000.0, t0, t1)
    flat = geometry.first_entry_on_interval(dx, dy, dvx, dvy, radius, t0, t1)
    # The 2-D function counts a window that ends exactly at the zone's entry as a hit (a
    # touch, not a loss); off that edge the two agree.
    t_in, _ = geometry.zone_crossing(dx, dy, dvx, dvy, radius)
    assume(abs(float(t_in) - t1) > 1e-9)
    assert found == flat


# --------------------------------------------------------------------------------------------
# Level-offs against a brute-force sampler
# --------------------------------------------------------------------------------------------

GRID_POINTS = 20_001
level_after = st.one_of(st.just(NAN), st.floats(0.0, 100.0, allow_nan=False))
#: Nearer than the BlueSky check's, so that about a third of the pairs lose separation in the
#: window (measured: 101 of 300 examples).
near = st.floats(-100.0, 100.0, allow_nan=False)
near_altitude = st.floats(-1200.0, 1200.0, allow_nan=False)


def _level(z: float, vz: float, after: float) -> float:
    """Return the level an aircraft at ``z`` reaches ``after`` steps at ``vz`` (NaN: none)."""
    return NAN if math.isnan(after) else z + vz * after


@settings(max_examples=300, deadline=None)
@given(
    near,
    near,
    velocity,
    velocity,
    near_altitude,
    vertical_speed,
    level_after,
    near_altitude,
    vertical_speed,
    level_after,
    st.floats(0.0, 50.0),
    st.floats(0.0, 100.0),
)
def test_first_loss_with_level_offs_matches_a_grid_search(
    dx, dy, dvx, dvy, z_own, vz_own, own_after, z_int, vz_int, int_after, t0, length
):
    radius, half_height = 40.0, 1000.0
    t1 = t0 + length
    track = VerticalTrack.of(
        z_own,
        vz_own,
        _level(z_own, vz_own, own_after),
        z_int,
        vz_int,
        _level(z_int, vz_int, int_after),
    )
    horizontal_state = (dx, dy, dvx, dvy)
    found = float(
        vertical.first_loss_on_interval(*horizontal_state, track, radius, half_height, t0, t1)
    )
    t = np.linspace(t0, t1, GRID_POINTS)

    def own_z(s):
        stop = math.inf if math.isnan(own_after) else own_after
        return z_own + vz_own * np.minimum(s, stop)

    def int_z(s):
        stop = math.inf if math.isnan(int_after) else int_after
        return z_int + vz_int * np.minimum(s, stop)

    horizontal = np.hypot(dx + dvx * t, dy + dvy * t)
    dz = int_z(t) - own_z(t)
    assert track.dz(t) == pytest.approx(dz, abs=1e-6)
    tol_h, tol_v = 1e-6 * radius, 1e-6 * half_height
    deep = (horizontal < radius - tol_h) & (np.abs(dz) < half_height - tol_v)
    if math.isinf(found):
        assert not deep.any(), "a grid point is in a loss of separation, but none was found"
        return
    assert t0 <= found <= t1
    assert not deep[t < found].any(), "in a loss of separation before the reported one"
    # And the loss is real: both minima are broken just after the reported time.
    after = min(found + 1e-6 * max(length, 1.0), t1)
    assert math.hypot(dx + dvx * after, dy + dvy * after) < radius + tol_h
    assert abs(float(int_z(after) - own_z(after))) < half_height + tol_v
    # The loss begins where one of the minima starts to be broken, or at the window's start.
    h_at = math.hypot(dx + dvx * found, dy + dvy * found)
    v_at = abs(float(int_z(found) - own_z(found)))
    assert h_at <= radius + tol_h and v_at <= half_height + tol_v
    assert (
        found == t0
        or h_at == pytest.approx(radius, abs=tol_h)
        or v_at == pytest.approx(half_height, abs=tol_v)
    )


@settings(max_examples=300, deadline=None)
@given(
    near,
    near,
    velocity,
    velocity,
    near_altitude,
    vertical_speed,
    level_after,
    near_altitude,
    vertical_speed,
    level_after,
    st.floats(0.0, 50.0),
    st.floats(0.0, 100.0),
)
def test_the_distance_inside_the_band_matches_a_grid_search(
    dx, dy, dvx, dvy, z_own, vz_own, own_after, z_int, vz_int, int_after, t0, length
):
    half_height, t1 = 1000.0, t0 + length
    track = VerticalTrack.of(
        z_own,
        vz_own,
        _level(z_own, vz_own, own_after),
        z_int,
        vz_int,
        _level(z_int, vz_int, int_after),
    )
    found = float(vertical.min_distance_in_band(dx, dy, dvx, dvy, track, half_height, t0, t1))
    t = np.linspace(t0, t1, GRID_POINTS)
    horizontal = np.hypot(dx + dvx * t, dy + dvy * t)
    dz = track.dz(t)
    deep = np.abs(dz) < half_height - 1e-6 * half_height
    if math.isinf(found):
        assert not deep.any(), "inside the band at a grid point, but no distance was found"
        return
    # Never more than the grid's in-band minimum, never less than the distance at the grid
    # points next to the band, each up to one grid step of motion.
    dt = length / (GRID_POINTS - 1)
    step = dt * math.hypot(dvx, dvy)
    if deep.any():
        assert found <= horizontal[deep].min() + step + 1e-9
    climb = dt * (abs(vz_own) + abs(vz_int))
    near_band = np.abs(dz) <= half_height * (1 + 1e-6) + climb
    assert near_band.any()
    assert found >= horizontal[near_band].min() - step - 1e-9


def test_the_distance_inside_the_band_by_hand():
    # Head-on from 600 px at 5 px/step; the intruder climbs from 3,000 ft below at 100 ft/step
    # with no level-off: in the band for 20 < t < 40, when the gap is 500-400 px.
    track = VerticalTrack.of(0.0, 0.0, NAN, -3000.0, 100.0, NAN)
    d = vertical.min_distance_in_band(600.0, 0.0, -5.0, 0.0, track, 1000.0, 0.0, 100.0)
    assert float(d) == pytest.approx(400.0)
    # Levelled off 1,000 ft below at t = 20: it touches the band's edge and stays out of it.
    touch = VerticalTrack.of(0.0, 0.0, NAN, -3000.0, 100.0, -1000.0)
    assert math.isinf(vertical.min_distance_in_band(600.0, 0.0, -5.0, 0.0, touch, 1000.0, 0, 100))
    # Co-altitude: the 2-D minimum (the gap closes to 0 at t = 120; the window ends at 100).
    level = VerticalTrack.of(0.0, 0.0, NAN, 0.0, 0.0, NAN)
    d = vertical.min_distance_in_band(600.0, 0.0, -5.0, 0.0, level, 1000.0, 0.0, 100.0)
    assert float(d) == pytest.approx(100.0)


@given(
    st.lists(st.sampled_from([-2000.0, -1000.0, 0.0, 1000.0, 2000.0]), min_size=1, max_size=3),
    st.floats(-900.0, 900.0),
    st.lists(st.tuples(st.floats(-3000.0, 3000.0), st.sampled_from([-30.0, 0.0, 25.0])),
             min_size=1, max_size=4),
)  # fmt: skip
def test_a_batch_of_tracks_is_the_tracks_made_one_at_a_time(offsets, z, intruders):
    """The environment makes the three option tracks of a decision in one batch
    (``VerticalMotion.option_tracks``): each is bit for bit the track made alone."""
    zi = np.array([a for a, _ in intruders])
    vzi = np.array([v for _, v in intruders])
    li = np.where(vzi > 0, 3000.0, np.where(vzi < 0, -3000.0, np.nan))
    levels = np.array(offsets)
    vz = np.where(np.abs(levels - z) <= 1e-6, 0.0, np.copysign(20.0, levels - z))
    own_levels = np.where(vz != 0.0, levels, np.nan)
    batch = VerticalTrack.of(z, vz[:, None], own_levels[:, None], zi, vzi, li)
    for k in range(len(levels)):
        alone = VerticalTrack.of(z, vz[k], own_levels[k], zi, vzi, li)
        for name in ("starts", "ends", "intercepts", "rates"):
            assert np.array_equal(getattr(batch[k], name), getattr(alone, name), equal_nan=True)
