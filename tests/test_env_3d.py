"""Tests of the 3-D world in ConflictEnv (issue 24): climbs and level-offs, 3-D losses of
separation and collisions, success at the cruise level only, and refusals by name."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env
from test_scenarios_3d import CRUISE, one_3d

from cdr.common.config import (
    EnvConfig,
    ObservationConfig,
    VerticalConfig,
    VerticalScenarioConfig,
    WorldConfig,
)
from cdr.sim import vertical
from cdr.sim.env import Action, ConflictEnv
from cdr.sim.env.conflict_env import OBSERVATIONS_3D
from cdr.sim.env.ssd import velocity_grid
from cdr.sim.scenarios import generate_scenarios
from cdr.sim.scenarios_3d import generate_scenarios_3d

VERTICAL = EnvConfig(vertical=VerticalConfig(), actions="heading_altitude")
#: heading_altitude's indices: the four heading actions, then CLIMB and DESCEND.
KEEP, DIRECT, CLIMB, DESCEND = 0, 3, 4, 5


def fly(env: ConflictEnv, scenario, actions) -> dict:
    """Fly ``actions`` (then KEEP) from ``scenario``; return the episode's metrics."""
    env.reset(seed=0, options={"scenario": scenario})
    for k in range(10_000):
        a = actions[k] if k < len(actions) else KEEP
        _, _, terminated, truncated, info = env.step(a)
        if terminated or truncated:
            return info["episode_metrics"]
    raise AssertionError("the episode did not end")


@pytest.fixture
def env() -> ConflictEnv:
    return ConflictEnv(1, "ego_positions", config=VERTICAL)


def test_head_on_at_the_same_level_collides_as_in_2d(env):
    # The gap closes from 600 px at 5 px/step: below the 12 px collision radius at t = 117.6.
    m = fly(env, one_3d(CRUISE)[0], [])
    assert m["collision"] and not m["success"]
    assert m["flight_time"] == pytest.approx(117.6)
    assert m["los_events"] == 1 and m["nominal_conflicts"] == 1


def test_an_intruder_one_level_up_is_separated_and_unseen(env):
    # 1,000 ft above: exactly the vertical minimum, never inside the band. No loss, no
    # proximity penalty, no separation on record; the target at t = 154, at the cruise level.
    m = fly(env, one_3d(CRUISE + 1000.0)[0], [])
    assert m["success"] and not m["collision"] and m["los_events"] == 0
    assert m["nominal_conflicts"] == 0
    assert m["reward_proximity"] == 0.0
    assert np.isnan(m["min_separation"])
    assert m["flight_time"] == pytest.approx(154.0)
    assert m["vertical_changes"] == 0 and m["altitude_deviation_ft"] == 0.0


def test_a_climb_and_a_descent_resolve_a_head_on_conflict(env):
    # CLIMB at t = 0: 1,000 ft in 12 steps (83.3 ft/step), out of the band long before the
    # horizontal loss (112 < t < 128). DESCEND at decision 16 (t = 128), when the gap is 40 px
    # and growing: back at the cruise level at t = 140, before the target at t = 154.
    actions = [CLIMB] + [KEEP] * 15 + [DESCEND]
    m = fly(env, one_3d(CRUISE)[0], actions)
    assert m["success"] and m["los_events"] == 0 and m["resolved_conflicts"] == 1
    assert m["vertical_changes"] == 2 and m["altitude_deviation_ft"] == 0.0
    assert env.altitudes[0] == CRUISE
    assert env.altitudes[2] == pytest.approx(CRUISE + 1000.0)  # levelled off at t = 16
    assert m["heading_changes"] == 0 and m["extra_path_pct"] == pytest.approx(0.0)


def test_descending_too_early_loses_separation(env):
    # DESCEND at decision 15 (t = 120): inside the band at once, while the gap (40 px at
    # t = 112 and 128) is below 40 px: a 3-D loss of separation. The 300 ft collision band is
    # entered 700 ft down, at t = 128.4, after the gap is back above the 12 px collision radius
    # (t = 122.4): no collision, and the target at the cruise level.
    m = fly(env, one_3d(CRUISE)[0], [CLIMB] + [KEEP] * 14 + [DESCEND])
    assert m["los_events"] == 1 and not m["collision"] and m["success"]
    assert m["resolved_conflicts"] == 0


def test_descending_into_the_intruder_collides(env):
    # DESCEND at decision 14 (t = 112): the collision band is entered at t = 112 + 700 / 83.3
    # = 120.4, inside the horizontal collision window (117.6 < t < 122.4).
    m = fly(env, one_3d(CRUISE)[0], [CLIMB] + [KEEP] * 13 + [DESCEND])
    assert m["collision"] and m["flight_time"] == pytest.approx(120.4)


def test_reaching_the_target_off_level_is_not_a_success(env):
    m = fly(env, one_3d(CRUISE)[0], [CLIMB])
    assert not m["success"] and m["reached_off_level"] and not m["collision"]
    assert m["altitude_deviation_ft"] == pytest.approx(1000.0)
    assert m["reward_target"] == 0.0


def test_the_altitude_bounds_mask_a_third_climb(env):
    env.reset(seed=0, options={"scenario": one_3d(CRUISE + 1000.0)[0]})
    assert env.action_masks().tolist() == [True] * 6
    for _ in range(2):
        env.step(CLIMB)
    assert env.traffic().own_level_ft == CRUISE + 2000.0
    assert env.action_masks().tolist() == [True, True, True, True, False, True]
    env.step(CLIMB)  # beyond the bounds: the KEEP it becomes
    t = env.traffic()
    assert t.own_level_ft == CRUISE + 2000.0
    m = fly_on(env)
    assert m["vertical_changes"] == 2


def fly_on(env: ConflictEnv) -> dict:
    while True:
        _, _, terminated, truncated, info = env.step(KEEP)
        if terminated or truncated:
            return info["episode_metrics"]


def test_traffic_states_altitudes_in_3d_and_none_in_2d(env):
    s = one_3d(CRUISE - 10000.0, 2000.0, CRUISE + 1000.0)
    env.reset(seed=0, options={"scenario": s[0]})
    env.step(KEEP)  # 8 steps at 83.3 ft/step
    t = env.traffic()
    assert t.own_altitude_ft == CRUISE and t.own_vertical_speed == 0.0
    assert t.intruder_altitude_ft[0] == pytest.approx(CRUISE - 10000.0 + 8 * 2000.0 * 2.5 / 60)
    assert t.intruder_vertical_speed[0] == pytest.approx(2000.0 * 2.5 / 60)
    flat = ConflictEnv(1, "ego_positions")
    flat.reset(seed=0)
    assert flat.traffic().own_altitude_ft is None


@pytest.mark.parametrize("mode", OBSERVATIONS_3D)
@pytest.mark.parametrize("n_intruders", [1, 4, 8])
def test_the_3d_world_passes_the_gymnasium_and_sb3_checkers(mode, n_intruders):
    check_env(ConflictEnv(n_intruders, mode, config=VERTICAL), skip_render_check=True)
    sb3_check_env(ConflictEnv(n_intruders, mode, config=VERTICAL))


def test_a_3d_world_on_one_level_flies_as_the_2d_world():
    # Every intruder level at the cruise level: the 3-D world is the 2-D one, metric for
    # metric and reward for reward, whatever the heading actions.
    flat_cfg = VerticalScenarioConfig(p_vertical=0.0, level_offsets=[0])
    s3 = generate_scenarios_3d(40, 3, seed=5, vertical_config=flat_cfg)
    s2 = generate_scenarios(40, 3, seed=5)
    cfg3 = EnvConfig(vertical=VerticalConfig())
    env3, env2 = ConflictEnv(3, "ego_positions", config=cfg3), ConflictEnv(3, "ego_positions")
    rng = np.random.default_rng(3)
    for i in range(len(s2)):
        actions = rng.integers(0, 4, 60).tolist()
        m3, m2 = fly(env3, s3[i], actions), fly(env2, s2[i], actions)
        for key in ("vertical_changes", "altitude_deviation_ft", "reached_off_level"):
            m3.pop(key)
        assert m3 == pytest.approx(m2, nan_ok=True), i


def test_the_observation_shows_the_vertical_state(env):
    s = one_3d(CRUISE + 500.0)
    obs, _ = env.reset(seed=0, options={"scenario": s[0]})
    # Target (3), ownship deviation and vertical speed, then per slot 8 + 2 features.
    assert obs.shape == (3 + 2 + 10 * 8,)
    assert obs[3] == 0.0 and obs[4] == 0.0
    assert obs[5 + 8] == pytest.approx(500.0 / 2000.0)  # relative altitude / 2,000 ft
    obs, *_ = env.step(CLIMB)
    # 8 steps up at 83.3 ft/step: 666.7 ft above the cruise level, still climbing.
    assert obs[3] == pytest.approx(666.667 / 2000.0, abs=1e-4)
    assert obs[4] == pytest.approx(0.5)  # its climb rate over twice the climb rate
    assert obs[5 + 8] == pytest.approx(-166.667 / 2000.0, abs=1e-4)


def test_the_world_and_the_scenarios_must_agree_in_dimensions():
    s3 = generate_scenarios_3d(5, 1, seed=0)
    with pytest.raises(ValueError, match="scenarios are a 3-D set"):
        ConflictEnv(1, "ego_positions", scenarios=s3)
    with pytest.raises(ValueError, match="scenarios are a 2-D set"):
        ConflictEnv(1, "ego_positions", config=VERTICAL, scenarios=s3.horizontal)
    env = ConflictEnv(1, "ego_positions", config=VERTICAL)
    with pytest.raises(TypeError, match=r"must be a cdr\.sim\.scenarios_3d\.Scenario3D"):
        env.reset(options={"scenario": s3.horizontal[0]})


def test_the_positions_end_each_frame_with_the_altitudes():
    env = ConflictEnv(1, "positions", config=VERTICAL)
    # 4 positions + (x, y, present) x 8 slots, then the ownship's deviation and 8 slots' dz.
    per_frame = 4 + 3 * 8 + 1 + 8
    s = one_3d(CRUISE + 500.0)
    obs, _ = env.reset(seed=0, options={"scenario": s[0]})
    assert obs.shape == (4 * per_frame,)
    frame = obs[-per_frame:]
    two_d, own_dz, dz = frame[:28], frame[28], frame[29:]
    assert two_d[6] == 1.0  # the intruder is present ...
    assert own_dz == 0.0
    assert dz[0] == pytest.approx(500.0 / 2000.0)  # ... 500 ft above, over 2,000 ft
    assert (dz[1:] == 0.0).all()  # absent slots
    flat, _ = ConflictEnv(1, "positions").reset(seed=0, options={"scenario": s[0].horizontal})
    np.testing.assert_array_equal(two_d, flat[-28:])  # the 2-D frame, unchanged
    obs, *_ = env.step(CLIMB)
    # 8 steps up at 83.3 ft/step: 666.7 ft above the cruise level; the intruder 166.7 below.
    assert obs[-9] == pytest.approx(666.667 / 2000.0, abs=1e-4)
    assert obs[-8] == pytest.approx(-166.667 / 2000.0, abs=1e-4)


def test_the_ego_image_has_an_altitude_channel_per_frame():
    env = ConflictEnv(1, "ego_image", config=VERTICAL)
    # The head-on intruder 500 ft above, moved to 200 px ahead: inside the 400 px view.
    s = one_3d(CRUISE + 500.0)
    s = dataclasses.replace(
        s, horizontal=dataclasses.replace(s.horizontal, intruder_x=np.array([[300.0]]))
    )
    obs, _ = env.reset(seed=0, options={"scenario": s[0]})
    assert obs.shape == (8, 84, 84)
    identity, altitude = obs[-2], obs[-1]
    flat, _ = ConflictEnv(1, "ego_image").reset(seed=0, options={"scenario": s[0].horizontal})
    np.testing.assert_array_equal(identity, flat[-1])  # channel 0: the 2-D ego frame
    assert set(altitude[identity == 170].tolist()) == {160}  # 128 + round(127 * 500 / 2000)
    assert set(altitude[identity == 255].tolist()) == {128}  # the ownship, at the centre
    assert set(altitude[identity == 85].tolist()) == {128}  # the target: the cruise level
    assert set(altitude[identity == 0].tolist()) == {0}
    assert altitude[42, 42] == 128
    obs, *_ = env.step(CLIMB)
    identity, altitude = obs[-2], obs[-1]
    assert set(altitude[identity == 85].tolist()) == {86}  # 666.7 ft above: 128 - 42
    assert set(altitude[identity == 170].tolist()) == {117}  # 166.7 ft below: 128 - 11


def test_altitude_actions_need_a_vertical_dimension():
    with pytest.raises(ValueError, match="climb and descend, but the world has no vertical"):
        EnvConfig(actions="heading_altitude")


def test_the_2d_action_sets_fly_in_3d_and_keep_their_indices():
    env = ConflictEnv(1, "ego_positions", config=EnvConfig(vertical=VerticalConfig()))
    assert env.action_space.n == 4
    both = ConflictEnv(
        1,
        "ego_positions",
        config=EnvConfig(vertical=VerticalConfig(), actions="heading_speed_altitude"),
    )
    assert both.action_space.n == 8 and Action(7) == Action.DESCEND


def test_generated_3d_traffic_replays_with_its_seed():
    a, b = (ConflictEnv(2, "ego_positions", config=VERTICAL) for _ in range(2))
    first, _ = a.reset(seed=9)
    again, _ = b.reset(seed=9)
    np.testing.assert_array_equal(first, again)
    np.testing.assert_array_equal(a.scenario.intruder_altitude_ft, b.scenario.intruder_altitude_ft)


# --------------------------------------------------------------------------------------------
# The image and SSD modes in 3-D
# --------------------------------------------------------------------------------------------


def test_the_image_has_an_altitude_channel_per_frame():
    env = ConflictEnv(1, "image", config=VERTICAL)
    # An intruder 500 ft above, spawned at (300, 300): 128 + round(127 * 500 / 2000) = 160.
    s = one_3d(CRUISE + 500.0)
    s = dataclasses.replace(
        s, horizontal=dataclasses.replace(s.horizontal, intruder_x=np.array([[300.0]]))
    )
    obs, _ = env.reset(seed=0, options={"scenario": s[0]})
    assert obs.shape == (8, 84, 84)
    identity, altitude = obs[-2], obs[-1]
    intruder = identity == 170
    assert intruder.any()
    assert set(altitude[intruder].tolist()) == {160}
    assert set(altitude[identity == 255].tolist()) == {128}  # the ownship: its own altitude
    assert set(altitude[identity == 85].tolist()) == {128}  # the target: the cruise level
    assert set(altitude[identity == 0].tolist()) == {0}
    obs, *_ = env.step(CLIMB)
    # 666.7 ft above the cruise level: the target (the cruise level) reads 128 - 42 = 86, the
    # intruder, now 166.7 ft below, 128 - 11 = 117.
    identity, altitude = obs[-2], obs[-1]
    assert set(altitude[identity == 85].tolist()) == {86}
    assert set(altitude[identity == 170].tolist()) == {117}


PIECE_FIELDS = ("starts", "ends", "intercepts", "rates")


def _ssd_after_reset(scenario) -> np.ndarray:
    env = ConflictEnv(1, "ssd", config=VERTICAL)
    obs, _ = env.reset(seed=0, options={"scenario": scenario})
    return obs[-3:]  # the last frame's DESCEND, KEEP and CLIMB diagrams


def test_the_ssd_has_a_diagram_per_vertical_command():
    # Head-on 200 px ahead, 1,000 ft above, level. KEEP: never inside the band, no obstacle.
    # CLIMB: the ownship climbs to the intruder's level, so the head-on obstacle appears.
    # DESCEND: away from it, no obstacle.
    s = one_3d(CRUISE + 1000.0)
    s = dataclasses.replace(
        s, horizontal=dataclasses.replace(s.horizontal, intruder_x=np.array([[300.0]]))
    )
    descend, keep, climb = _ssd_after_reset(s[0])
    assert (keep == 170).sum() == 0 and (descend == 170).sum() == 0
    assert (climb == 170).sum() > 50
    # At the same level, KEEP's diagram is the 2-D SSD's.
    flat = dataclasses.replace(s, intruder_altitude_ft=np.array([[CRUISE]]),
                               intruder_level_ft=np.array([[CRUISE]]))  # fmt: skip
    _, keep_flat, _ = _ssd_after_reset(flat[0])
    two_d = ConflictEnv(1, "ssd").reset(seed=0, options={"scenario": s.horizontal[0]})[0][-1]
    assert (keep_flat == two_d).mean() > 0.995  # float32 boundaries may differ by a pixel


def test_ssd_obstacles_in_3d_are_the_velocities_that_lose_3d_separation():
    """Fly every pixel's velocity with each vertical command in cdr.sim.vertical."""
    world, obs_cfg = WorldConfig(), ObservationConfig()
    v_fwd, v_left = velocity_grid(obs_cfg.ssd_size_px, obs_cfg.max_speed_px_per_step)
    s3 = generate_scenarios_3d(12, 4, seed=8)
    env = ConflictEnv(4, "ssd", config=VERTICAL, scenarios=s3)
    seen = {True: 0, False: 0}
    for i in range(len(s3)):
        env.reset(options={"scenario": s3[i]})
        for _ in range(3 + i % 4):
            frames = env.step(DIRECT)[0]
        t = env.traffic()
        h = math.radians(t.own_heading_deg)
        vx = v_fwd * math.cos(h) - v_left * math.sin(h)
        vy = v_fwd * math.sin(h) + v_left * math.cos(h)
        on = t.intruder_active
        tracks = env._vertical.option_tracks(env._t)
        dx = (t.intruder_x - t.own_x)[on][:, None, None]
        dy = (t.intruder_y - t.own_y)[on][:, None, None]
        dvx = t.intruder_vx[on][:, None, None] - vx
        dvy = t.intruder_vy[on][:, None, None] - vy
        for k in range(3):
            # The on-canvas intruders' tracks, broadcast over the diagram's pixels.
            pieces = (getattr(tracks[k], f)[on][:, None, None, :] for f in PIECE_FIELDS)
            grid_track = vertical.VerticalTrack(*pieces)
            d = vertical.min_distance_in_band(
                dx, dy, dvx, dvy, grid_track, 1000.0, 0.0, world.lookahead_steps
            )
            d_min = d.min(axis=0) if on.any() else np.full(v_fwd.shape, np.inf)
            frame = frames[-3 + k]
            clear = (np.abs(d_min - world.separation_px) > 0.01) & np.isin(frame, (0, 170))
            drawn = frame == 170
            assert (drawn[clear] == (d_min[clear] < world.separation_px)).all(), (i, k)
            seen[True] += int((clear & drawn).sum())
            seen[False] += int((clear & ~drawn).sum())
    assert seen[True] > 200 and seen[False] > 200
