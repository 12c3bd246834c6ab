"""Tests for the action sets: the paper's four heading actions and ``heading_speed``."""

from __future__ import annotations

import math

import pandas as pd
import pytest
from test_env import FAR_AWAY, scenario

from cdr.common.config import ConfigError, EnvConfig, Params, SpeedConfig, validate
from cdr.learn.evaluation import run_episodes
from cdr.sim.baselines import BASELINES, make_baseline
from cdr.sim.env import Action, ConflictEnv
from cdr.sim.scenarios import generate_scenarios

SPEED = EnvConfig(actions="heading_speed")  # steps of 0.5 px/step within [1.5, 3.5]


def test_speed_actions_change_the_speed_within_its_bounds():
    # The standard ownship flies east at 2.5 px/step, 8 steps a decision.
    env = ConflictEnv(1, config=SPEED)
    env.reset(options={"scenario": scenario(intruders=(FAR_AWAY,))})
    speeds, xs = [], []
    for a in [Action.FASTER] * 3 + [Action.SLOWER] * 5:
        env.step(a)
        t = env.traffic()
        speeds.append(t.own_speed)
        xs.append(t.own_x)
    # Up to 3.5 and clipped there, down to 1.5 and clipped there.
    assert speeds == [3.0, 3.5, 3.5, 3.0, 2.5, 2.0, 1.5, 1.5]
    # Each decision flies its speed for 8 steps along the unchanged heading (east).
    flown = [b - a for a, b in zip([100.0, *xs[:-1]], xs, strict=True)]
    assert flown == pytest.approx([8 * s for s in speeds])
    assert env.traffic().own_heading_deg == pytest.approx(0.0)
    assert env.traffic().own_y == pytest.approx(300.0)


def test_speed_changes_are_counted_and_clipped_actions_are_not():
    env = ConflictEnv(1, config=SPEED)
    env.reset(options={"scenario": scenario(intruders=(FAR_AWAY,))})
    # 2.5 -> 3.0 -> 3.5 -> 3.5 (clipped, no change) -> 3.0: three changes, no heading change.
    for a in (Action.FASTER, Action.FASTER, Action.FASTER, Action.SLOWER):
        env.step(a)
    while True:
        _, _, terminated, truncated, info = env.step(Action.KEEP)
        if terminated or truncated:
            break
    m = info["episode_metrics"]
    assert m["speed_changes"] == 3
    assert m["heading_changes"] == 0
    assert m["success"]
    # 385 px to the target's radius: 8 x (3 + 3.5 + 3.5 + 3) = 104 px in the first four
    # decisions, the remaining 281 px at 3.0 px/step.
    assert m["flight_time"] == pytest.approx(32 + 281 / 3.0)


def test_a_speed_outside_the_bounds_only_moves_towards_them():
    # A hand-built EnvConfig whose bounds exclude the ownship's 2.5 px/step (Params refuses
    # this with scenarios; ConflictEnv flies it): SLOWER must not speed it up, nor FASTER
    # slow it down; each moves it to the bound it heads for, or leaves it.
    for lo, hi, action, expected in (
        (3.0, 3.5, Action.SLOWER, 2.5),  # below the range: SLOWER keeps 2.5
        (3.0, 3.5, Action.FASTER, 3.0),  # FASTER climbs by 0.5, into the range
        (1.0, 2.0, Action.FASTER, 2.5),  # above the range: FASTER keeps 2.5
        (1.0, 2.0, Action.SLOWER, 2.0),  # SLOWER comes down by 0.5, into the range
    ):
        cfg = EnvConfig(
            actions="heading_speed",
            speed=SpeedConfig(step_px_per_step=0.5, min_px_per_step=lo, max_px_per_step=hi),
        )
        env = ConflictEnv(1, config=cfg)
        env.reset(options={"scenario": scenario(intruders=(FAR_AWAY,))})
        env.step(action)
        assert env.traffic().own_speed == pytest.approx(expected), (lo, hi, action)


def test_the_paper_s_action_set_refuses_the_speed_actions():
    env = ConflictEnv(1)
    env.reset(options={"scenario": scenario()})
    with pytest.raises(ValueError, match=r"action must be 0, 1, 2 or 3, got 4"):
        env.step(int(Action.SLOWER))
    env = ConflictEnv(1, config=SPEED)
    env.reset(options={"scenario": scenario()})
    with pytest.raises(ValueError, match=r"0 to 5 \(heading_speed actions\), got 6"):
        env.step(6)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (
            {"actions": "speed"},
            r"actions: Input should be 'heading', 'heading_speed', 'heading_altitude' or",
        ),
        ({"speed": {"step_px_per_step": 0}}, r"speed.step_px_per_step: Input should be greater"),
        ({"speed": {"min_px_per_step": 0}}, r"speed.min_px_per_step: Input should be greater"),
        (
            {"speed": {"min_px_per_step": 3.0, "max_px_per_step": 2.0}},
            r"min_px_per_step \(3.0\) must be <= max_px_per_step \(2.0\)",
        ),
    ],
)
def test_bad_action_settings_are_refused_naming_the_key(data, message):
    with pytest.raises(ConfigError, match=message):
        validate(EnvConfig, data, "env")


def test_speed_bounds_must_hold_the_scenarios_own_speeds():
    env = {"actions": "heading_speed", "speed": {"min_px_per_step": 2.6}}
    with pytest.raises(ConfigError, match=r"env.speed: min_px_per_step \(2.6\) <= scenarios"):
        validate(Params, {"env": env})
    # The paper's heading actions never use the bounds.
    assert validate(Params, {"env": {"speed": {"min_px_per_step": 2.6}}}).env.actions == "heading"
    assert SpeedConfig().min_px_per_step <= Params().scenarios.own_speed_min


@pytest.mark.parametrize("name", BASELINES)
def test_baselines_fly_both_action_sets_alike_and_never_change_speed(name):
    cfg = EnvConfig()
    scenarios = generate_scenarios(12, 3, 5, Params().scenarios, cfg.world)
    policy = make_baseline(name, cfg.world)
    heading = run_episodes(policy, scenarios, "positions", cfg, n_envs=4)
    speed = run_episodes(policy, scenarios, "positions", SPEED, n_envs=4)
    pd.testing.assert_frame_equal(heading, speed)
    assert (speed["speed_changes"] == 0).all()
    if name != "direct":
        assert speed["heading_changes"].sum() > 0


def test_the_progress_reward_is_measured_in_the_starting_speed_s_decisions():
    # Potential-based shaping keeps one potential through the episode: after speeding up, a
    # decision's progress of 8 x 3.0 = 24 px is 24 / 20 of a starting-speed decision.
    env = ConflictEnv(1, config=SPEED)
    env.reset(options={"scenario": scenario(intruders=(FAR_AWAY,))})
    _, _, _, _, info = env.step(Action.FASTER)
    weight = SPEED.reward.progress_weight
    assert info["reward_terms"]["progress"] == pytest.approx(weight * 24.0 / 20.0)
    assert math.isclose(env.traffic().own_speed, 3.0)
