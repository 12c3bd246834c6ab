"""Tests of the ego-centric observation modes (``ego_image``, ``ssd``, ``ego_positions``).

The paper's ``image`` and ``positions`` are pinned in ``test_env.py``. Here: the two
environment checkers on every new mode; the ego frame's invariance (a scenario turned about the
ownship gives the same observation); the solution space diagram's geometry checked against
:mod:`cdr.sim.geometry` (inside a drawn obstacle means a loss of separation, outside means none);
hand-worked features, pixels and velocity obstacles; and bad input.

Hand-made scenarios put the ownship at the canvas' centre, (400, 300), so that the canvas'
diagonal (1000 px, the ego_positions length scale) and the view are easy to reason about.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from hypothesis import given, settings
from hypothesis import strategies as st
from stable_baselines3.common.env_checker import check_env as sb3_check_env
from test_env import scenario

from cdr.common.config import ConfigError, EnvConfig, ObservationConfig, WorldConfig
from cdr.sim import geometry
from cdr.sim.env import Action, ConflictEnv
from cdr.sim.env.observations import EGO_INTRUDER_FEATURES, is_image_observation
from cdr.sim.env.ssd import (
    quadratic_basis,
    velocity_grid,
    velocity_obstacles,
    velocity_obstacles_between,
)
from cdr.sim.scenarios import Scenario, generate_scenarios

NEW_MODES = ("ego_image", "ssd", "ego_positions")
CENTRE = (400.0, 300.0)
K = len(EGO_INTRUDER_FEATURES)


def rotated(s: Scenario, deg: float) -> Scenario:
    """Return ``s`` turned by ``deg`` (counter-clockwise) about the ownship's start."""
    c, sn = math.cos(math.radians(deg)), math.sin(math.radians(deg))

    def turn(x, y):
        dx, dy = np.asarray(x) - s.own_x, np.asarray(y) - s.own_y
        return s.own_x + c * dx - sn * dy, s.own_y + sn * dx + c * dy

    tx, ty = turn(s.target_x, s.target_y)
    ix, iy = turn(s.intruder_x, s.intruder_y)
    return Scenario(
        own_x=s.own_x,
        own_y=s.own_y,
        own_heading_deg=(s.own_heading_deg + deg) % 360.0,
        own_speed=s.own_speed,
        target_x=float(tx),
        target_y=float(ty),
        intruder_x=ix,
        intruder_y=iy,
        intruder_heading_deg=(s.intruder_heading_deg + deg) % 360.0,
        intruder_speed=s.intruder_speed,
        intruder_spawn=s.intruder_spawn,
    )


def fly(env: ConflictEnv, s: Scenario, actions) -> list[np.ndarray]:
    """Return the observations of ``s`` under ``actions`` (the reset's first)."""
    obs, _ = env.reset(options={"scenario": s})
    out = [obs]
    for a in actions:
        obs, *_ = env.step(a)
        out.append(obs)
    return out


# --------------------------------------------------------------------------------------------
# The Gymnasium and stable-baselines3 contracts
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("n_intruders", [1, 4, 8])
@pytest.mark.parametrize("mode", NEW_MODES)
def test_both_env_checkers_pass(mode, n_intruders):
    gym_check_env(ConflictEnv(n_intruders, mode, scenarios=generate_scenarios(5, n_intruders, 0)))
    sb3_check_env(ConflictEnv(n_intruders, mode), warn=True)


def test_observation_spaces_and_their_networks():
    assert ConflictEnv(1, "ego_image").observation_space.shape == (4, 84, 84)
    # 36 x 36 by default: ssd_size_px, the CNN's smallest input.
    assert ConflictEnv(1, "ssd").observation_space.shape == (4, 36, 36)
    # Target (distance, cos, sin) + 8 slots of 8 features.
    assert ConflictEnv(3, "ego_positions").observation_space.shape == (3 + 8 * 8,)
    assert ConflictEnv(3, "ego_positions").observation_space.dtype == np.float32
    assert [m for m in ("image", "positions", *NEW_MODES) if is_image_observation(m)] == [
        "image",
        "ego_image",
        "ssd",
    ]


@pytest.mark.parametrize("mode", NEW_MODES)
def test_observations_stay_in_their_space_with_eight_intruders(mode):
    env = ConflictEnv(8, mode)
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    for _ in range(100):
        assert env.observation_space.contains(obs)
        obs, _, terminated, truncated, _ = env.step(int(rng.integers(4)))
        if terminated or truncated:
            obs, _ = env.reset()


# --------------------------------------------------------------------------------------------
# ego_positions
# --------------------------------------------------------------------------------------------


def test_ego_positions_sorts_by_distance_and_masks_absent_intruders():
    own = (*CENTRE, 90.0, 2.5)  # heading north: forward = +y, left = -x
    s = scenario(
        own,
        target=(400.0, 550.0),  # 250 px ahead
        intruders=[
            (250.0, 300.0, 0.0, 3.0, 0),  # 150 px to the left, flying east
            (400.0, 400.0, 270.0, 2.0, 0),  # 100 px ahead, flying south (head-on)
            (700.0, 300.0, 180.0, 2.0, 50),  # not spawned yet
        ],
    )
    obs, _ = ConflictEnv(3, "ego_positions").reset(options={"scenario": s})
    np.testing.assert_allclose(obs[:3], [0.25, 1.0, 0.0], atol=1e-6)
    slots = obs[3:].reshape(8, K)
    # present, forward, left, distance (/1000), cos, sin, dv forward, dv left (/10):
    # head-on: (0, -2) - (0, 2.5) = 4.5 px/step closing; the other: (3, 0) - (0, 2.5), which is
    # 2.5 back and 3 to the right.
    np.testing.assert_allclose(slots[0], [1, 0.1, 0, 0.1, 1, 0, -0.45, 0], atol=1e-6)
    np.testing.assert_allclose(slots[1], [1, 0, 0.15, 0.15, 0, 1, -0.25, -0.3], atol=1e-6)
    np.testing.assert_array_equal(slots[2:], 0.0)


def test_ego_positions_shows_an_intruder_once_it_spawns():
    own = (*CENTRE, 0.0, 2.5)
    s = scenario(own, (700.0, 300.0), [(400.0, 100.0, 90.0, 2.0, 8), (400.0, 500.0, 270.0, 2.0, 0)])
    first, after = fly(ConflictEnv(2, "ego_positions"), s, [Action.KEEP])
    assert first[3::K][:2].tolist() == [1.0, 0.0]
    # After one 8-step decision (the ownship at (420, 300)) both are present: the one from the
    # north, now at (400, 484), is nearer than the one just spawned at (400, 100).
    assert after[3::K][:2].tolist() == [1.0, 1.0]
    np.testing.assert_allclose(
        after[3 + 3 :: K][:2], [math.hypot(20, 184) / 1000, math.hypot(20, 200) / 1000], atol=1e-6
    )
    # Heading east, north is on the left (sin(bearing) > 0) and south on the right.
    assert after[3 + 5] > 0 > after[3 + K + 5]


ROTATION_SCENARIO = scenario(
    (*CENTRE, 20.0, 2.5),
    target=(620.0, 380.0),
    intruders=[
        (560.0, 420.0, 200.0, 3.0, 0),
        (300.0, 180.0, 60.0, 2.2, 0),
        (420.0, 520.0, 290.0, 3.4, 0),
        (250.0, 330.0, 10.0, 2.0, 0),
    ],
)


@pytest.mark.parametrize("deg", [37.0, 123.0, 250.0])
def test_ego_positions_are_the_same_for_a_scenario_rotated_about_the_ownship(deg):
    env = ConflictEnv(4, "ego_positions")
    actions = [Action.KEEP, Action.LEFT, Action.DIRECT, Action.RIGHT]
    base = fly(env, ROTATION_SCENARIO, actions)
    turned = fly(env, rotated(ROTATION_SCENARIO, deg), actions)
    for a, b in zip(base, turned, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-5)
    # Not the trivial observation: four intruders present, features that change.
    assert base[0][3::K][:4].tolist() == [1.0] * 4
    assert not np.allclose(base[0], base[-1])


# --------------------------------------------------------------------------------------------
# ego_image
# --------------------------------------------------------------------------------------------


def test_ego_image_draws_the_traffic_in_the_ownship_s_frame():
    # View radius 200 px on 84 px: k = 0.21 px per canvas px; the ownship at the centre of pixel
    # (42, 42), i.e. at (42.5, 42.5), its square on rows and columns 41-43.
    cfg = {"observation": {"ego_view_radius_px": 200.0}}
    own = (*CENTRE, 0.0, 2.5)  # heading east: forward = +x, left = +y
    # Target 100 px ahead -> row 42.5 - 21 = 21.5 -> 21; intruder 100 px north (left) -> column
    # 21; intruder 50 px south (right) -> column 42.5 + 10.5 = 53.
    s = scenario(own, (500.0, 300.0), [(400.0, 400.0, 90.0, 2.0, 0), (400.0, 250.0, 0.0, 2.0, 0)])
    frame = ConflictEnv(2, "ego_image", config=cfg).reset(options={"scenario": s})[0][-1]
    assert frame[41:44, 41:44].tolist() == [[255] * 3] * 3
    assert frame[20:23, 41:44].tolist() == [[85] * 3] * 3
    assert frame[41:44, 20:23].tolist() == [[170] * 3] * 3
    assert frame[41:44, 52:55].tolist() == [[170] * 3] * 3
    # Nothing else, and no edge: the view's corners are 283 px from the ownship, inside.
    assert np.count_nonzero(frame) == 4 * 9


def test_ego_image_fills_the_area_outside_the_canvas():
    # Default view (400 px on 84 px: k = 0.105; pixel centre c is (42 - c) / k px to the left).
    # Heading north 101 px from the west edge: columns whose centre is more than 101 px to the
    # left, 42 - c > 10.6, are off the canvas: 0-31.
    own = (101.0, 300.0, 90.0, 2.5)
    s = scenario(own, (101.0, 500.0), [(700.0, 500.0, 0.0, 2.0, 0)])
    frame = ConflictEnv(1, "ego_image").reset(options={"scenario": s})[0][-1]
    assert (frame[42, :32] == 40).all()
    assert frame[42, 32] == 0
    # 300 px to the north and south edges, 31.5 rows: rows 0-10 and 74-83 lie outside.
    assert (frame[:11, 60] == 40).all() and frame[11, 60] == 0
    assert (frame[74:, 60] == 40).all() and frame[73, 60] == 0


def test_ego_image_puts_a_target_out_of_view_on_the_border():
    cfg = {"observation": {"ego_view_radius_px": 100.0}}
    s = scenario((*CENTRE, 0.0, 2.5), (700.0, 300.0), [(400.0, 100.0, 0.0, 2.0, 0)])
    frame = ConflictEnv(1, "ego_image", config=cfg).reset(options={"scenario": s})[0][-1]
    # 300 px ahead, out of the 100 px view: drawn on the top border (its centre on row 1, as far
    # as 41.5 px from the ownship's row fits on every side), at the centre column.
    assert frame[0:3, 41:44].tolist() == [[85] * 3] * 3


@pytest.mark.parametrize("deg", [37.0, 123.0, 250.0])
def test_ego_image_is_the_same_for_a_scenario_rotated_about_the_ownship(deg):
    # A 150 px view from the canvas' centre: its corners (212 px) stay on the canvas.
    env = ConflictEnv(4, "ego_image", config={"observation": {"ego_view_radius_px": 150.0}})
    actions = [Action.KEEP, Action.LEFT, Action.DIRECT]
    base = fly(env, ROTATION_SCENARIO, actions)
    turned = fly(env, rotated(ROTATION_SCENARIO, deg), actions)
    for a, b in zip(base, turned, strict=True):
        np.testing.assert_array_equal(a, b)
    # Not an empty picture: the ownship, the target and three intruders in view.
    assert set(np.unique(base[0][-1])) == {0, 85, 170, 255}
    # And the paper's north-up image does change with the rotation.
    image = ConflictEnv(4, "image")
    assert not np.array_equal(
        fly(image, ROTATION_SCENARIO, [])[0], fly(image, rotated(ROTATION_SCENARIO, deg), [])[0]
    )


# --------------------------------------------------------------------------------------------
# ssd
# --------------------------------------------------------------------------------------------


def test_velocity_obstacle_of_a_head_on_intruder_by_hand():
    # Intruder 200 px ahead flying at us at 2.5 px/step; R = 40, look-ahead 120 steps.
    px, py, wx, wy = [200.0], [0.0], [-2.5], [0.0]
    # Keep flying at 2.5: closing at 5 px/step, at 40 px after 32 steps. Standing still: after
    # (200 - 40) / 2.5 = 64 steps. Flying left at 2.5: the relative track (200 - 2.5 t, -2.5 t)
    # passes 200 / sqrt(2) = 141 px away. Flying back at 2.5: the gap stays 200.
    v = np.array([[2.5, 0.0], [0.0, 0.0], [0.0, 2.5], [-2.5, 0.0]])
    basis = quadratic_basis(v[:, 0], v[:, 1])
    assert velocity_obstacles(basis, px, py, wx, wy, 40.0, 120.0).tolist() == [
        True,
        True,
        False,
        False,
    ]
    # With a 60-step look-ahead standing still is clear (64 > 60), flying on is not (32).
    assert velocity_obstacles(basis, px, py, wx, wy, 40.0, 60.0).tolist() == [
        True,
        False,
        False,
        False,
    ]
    # Already within R: every velocity is inside.
    assert velocity_obstacles(basis, [30.0], [0.0], wx, wy, 40.0, 120.0).all()
    assert not velocity_obstacles(basis, [], [], [], [], 40.0, 120.0).any()


def test_velocity_obstacle_in_a_window_by_hand():
    # The head-on intruder above, counted only for 40 <= t <= 60 (inside the vertical band).
    # Flying on at 2.5 px/step: the gap is 200 - 5t, already below 40 px from t = 32, so
    # inside. Standing still: 200 - 2.5 t is 100-50 px over the window: outside. Flying back:
    # the gap stays 200.
    px, py, wx, wy = [200.0], [0.0], [-2.5], [0.0]
    v = np.array([[2.5, 0.0], [0.0, 0.0], [-2.5, 0.0]])
    basis = quadratic_basis(v[:, 0], v[:, 1])
    inside = velocity_obstacles_between(basis, px, py, wx, wy, 40.0, [40.0], [60.0])
    assert inside.tolist() == [True, False, False]
    # Over [60, 70]: standing still, the gap 200 - 2.5 t reaches 40 px at t = 64, inside;
    # flying on, the intruder passed at t = 40 and is 100-150 px behind, outside.
    later = velocity_obstacles_between(basis, px, py, wx, wy, 40.0, [60.0], [70.0])
    assert later.tolist() == [False, True, False]
    assert not velocity_obstacles_between(basis, [], [], [], [], 40.0, [], []).any()


@settings(max_examples=60, deadline=None)
@given(
    st.floats(-300.0, 300.0),
    st.floats(-300.0, 300.0),
    st.floats(-4.0, 4.0),
    st.floats(-4.0, 4.0),
    st.floats(0.0, 120.0),
    st.floats(0.0, 120.0),
)
def test_velocity_obstacle_in_a_window_matches_the_exact_geometry(x, y, u, w, ta, length):
    v_fwd, v_left = velocity_grid(36, 5.0)
    basis = quadratic_basis(v_fwd, v_left)
    tb = ta + length
    inside = velocity_obstacles_between(basis, [x], [y], [u], [w], 40.0, [ta], [tb])
    _, d = geometry.min_distance_on_interval(x, y, u - v_fwd.ravel(), w - v_left.ravel(), ta, tb)
    clear = np.abs(d - 40.0) > 0.05  # away from the boundary (float32 basis)
    assert (inside[clear] == (d[clear] < 40.0)).all()
    if ta == 0.0:
        whole = velocity_obstacles(basis, [x], [y], [u], [w], 40.0, tb)
        assert (whole[clear] == inside[clear]).all()


def test_velocity_grid_puts_forward_up_and_left_on_the_left():
    v_fwd, v_left = velocity_grid(4, 2.0)
    assert v_fwd[:, 0].tolist() == [1.5, 0.5, -0.5, -1.5]
    assert v_left[0].tolist() == [1.5, 0.5, -0.5, -1.5]


def test_ssd_marks_the_current_velocity_and_the_one_towards_the_target():
    # Heading east at 2.5 px/step, target due north: the target velocity is 2.5 to the left.
    # 36 px over +-5 px/step: 3.6 px per px/step; (2.5, 0) -> row 9, column 18;
    # (0, 2.5) -> row 18, column 9.
    s = scenario((*CENTRE, 0.0, 2.5), (400.0, 600.0), [(790.0, 590.0, 45.0, 2.5, 0)])
    frame = ConflictEnv(1, "ssd").reset(options={"scenario": s})[0][-1]
    assert frame[8:11, 17:20].tolist() == [[255] * 3] * 3
    assert frame[17:20, 8:11].tolist() == [[85] * 3] * 3


@pytest.mark.parametrize("n_intruders", [1, 4, 8])
def test_ssd_obstacles_are_the_velocities_that_lose_separation(n_intruders):
    """Fly every pixel's velocity in cdr.sim.geometry: inside an obstacle <=> a loss within T."""
    world = WorldConfig()
    env = ConflictEnv(n_intruders, "ssd", scenarios=generate_scenarios(8, n_intruders, seed=3))
    obs_cfg = ObservationConfig()
    v_fwd, v_left = velocity_grid(obs_cfg.ssd_size_px, obs_cfg.max_speed_px_per_step)
    inside_seen = outside_seen = 0
    for i in range(8):
        env.reset(options={"scenario": env.scenarios[i]})
        for _ in range(i % 3):
            env.step(Action.DIRECT)
        t = env.traffic()
        frame = env.step(Action.KEEP)[0][-1]
        t = env.traffic()
        h = math.radians(t.own_heading_deg)
        # The pixel's ego velocity in the world frame: forward along h, left 90 degrees CCW.
        vx = v_fwd * math.cos(h) - v_left * math.sin(h)
        vy = v_fwd * math.sin(h) + v_left * math.cos(h)
        on = t.intruder_active
        dx = (t.intruder_x - t.own_x)[on]
        dy = (t.intruder_y - t.own_y)[on]
        _, d = geometry.min_distance_on_interval(
            dx[:, None, None],
            dy[:, None, None],
            t.intruder_vx[on][:, None, None] - vx,
            t.intruder_vy[on][:, None, None] - vy,
            0.0,
            world.lookahead_steps,
        )
        d_min = d.min(axis=0) if on.any() else np.full(frame.shape, np.inf)
        # Pixel centres well away from an obstacle's boundary, and not under a marker.
        clear = (np.abs(d_min - world.separation_px) > 0.01) & np.isin(frame, (0, 170))
        drawn = frame == 170
        assert (drawn[clear] == (d_min[clear] < world.separation_px)).all()
        inside_seen += int((clear & drawn).sum())
        outside_seen += int((clear & ~drawn).sum())
    # Both kinds of pixel occur in quantity: the test compares something.
    assert inside_seen > 200
    assert outside_seen > 200


# --------------------------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------------------------


def test_an_unknown_mode_is_refused_with_the_allowed_ones():
    with pytest.raises(ValueError) as err:
        ConflictEnv(1, "bogus")
    assert str(err.value) == (
        "observation must be one of ('image', 'positions', 'ego_image', 'ssd', 'ego_positions', "
        "'ssd_set'), got 'bogus'"
    )


@pytest.mark.parametrize(
    ("observation", "message"),
    [
        ({"ego_view_radius_px": 0.0}, "observation.ego_view_radius_px: Input should be greater"),
        ({"max_speed_px_per_step": -1.0}, "observation.max_speed_px_per_step: Input should be"),
        (
            {"ssd_size_px": 20},
            "observation.ssd_size_px: Input should be greater than or equal to 36",
        ),
        ({"edge_intensity": 0}, "observation.edge_intensity: Input should be greater"),
        ({"edge_intensity": 85}, "edge_intensity (85) must differ from the ownship, intruder"),
    ],
)
def test_out_of_range_values_are_refused_naming_the_key(observation, message):
    with pytest.raises(ConfigError) as err:
        ConflictEnv(1, "ssd", config={"observation": observation})
    assert message in str(err.value)


def test_ego_positions_refuses_more_intruders_than_slots():
    with pytest.raises(ValueError, match=r"n_intruders \(9\) exceeds observation.max_intruders"):
        ConflictEnv(9, "ego_positions")
    # The images take any count.
    assert ConflictEnv(9, "ssd", config=EnvConfig()).observation_space.shape == (4, 36, 36)
