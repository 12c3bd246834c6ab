"""Tests of cdr.sim.env.ConflictEnv: the Gymnasium contract, determinism, and hand-made encounters
whose outcome can be worked out on paper.

The hand-made encounters are worked out for a pinned world, ``HAND``: decisions of 6 steps,
truncation after 3 times the nominal decisions, and the paper's reward with unit weight (no
progress shaping, no loss-of-separation step). The defaults differ (8 steps, a factor of 2.0, the
study's shaped reward; ``test_the_default_world_is_the_documented_one`` and
``test_the_default_reward_is_params_yaml_s`` check those). Passing ``config=HAND`` keeps the
hand computations valid whatever the defaults become.

Most encounters use the same ownship: it starts at (100, 300) flying east (heading 0) at
2.5 px/step towards a target 400 px away at (500, 300). With the 15 px target radius its nominal
flight is 385 px, 154 steps, ceil(154 / 6) = 26 decisions of 6 steps in the ``HAND`` world.
"""

from __future__ import annotations

import ast
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import cdr
from cdr.common.config import (
    ConfigError,
    EnvConfig,
    RewardConfig,
    ScenarioConfig,
    WorldConfig,
    load_params,
)
from cdr.sim import geometry
from cdr.sim.env import REWARD_TERMS, Action, ConflictEnv, rendering
from cdr.sim.env.conflict_env import _entry_time, _min_distance
from cdr.sim.scenarios import (
    Scenario,
    generate_scenarios,
    load_scenarios,
    nominal_flight,
    write_scenarios,
)

ROOT = Path(__file__).resolve().parents[1]
#: The paper's reward terms with unit weight: no progress shaping, no loss-of-separation step.
PAPER_REWARD = RewardConfig(proximity_weight=1.0, progress_weight=0.0, loss_of_separation=0.0)
#: The world the hand-made encounters are computed for: 6-step decisions, truncation after 3 times
#: the nominal decisions, the paper's reward. Every other setting is the default.
HAND = EnvConfig(world=WorldConfig(steps_per_action=6, max_episode_factor=3.0), reward=PAPER_REWARD)
OWN = (100.0, 300.0, 0.0, 2.5)
TARGET = (500.0, 300.0)
#: Nominal decisions of the standard ownship in the ``HAND`` world: ceil(154 / 6).
NOMINAL_DECISIONS = 26
#: An intruder in the top-right corner flying out of the canvas: gone after 5.7 steps, never
#: within 740 px of the ownship.
FAR_AWAY = (790.0, 590.0, 45.0, 2.5, 0)
#: Head-on from (700, 300) at 2.5 px/step: the gap of 600 px closes at 5 px/step.
HEAD_ON = (700.0, 300.0, 180.0, 2.5, 0)


def scenario(own=OWN, target=TARGET, intruders=(FAR_AWAY,)) -> Scenario:
    """Return a hand-made scenario; ``own`` is (x, y, heading, speed), each intruder
    (x, y, heading, speed, spawn step)."""
    i = np.array(intruders, dtype=np.float64)
    return Scenario(
        own_x=own[0],
        own_y=own[1],
        own_heading_deg=own[2],
        own_speed=own[3],
        target_x=target[0],
        target_y=target[1],
        intruder_x=i[:, 0],
        intruder_y=i[:, 1],
        intruder_heading_deg=i[:, 2],
        intruder_speed=i[:, 3],
        intruder_spawn=i[:, 4].astype(np.int64),
    )


def run_episode(env: ConflictEnv, actions, options=None, seed=None):
    """Reset and play ``actions`` (an iterable, cycled by the caller if needed) to the end."""
    obs, info = env.reset(seed=seed, options=options)
    observations, rewards, infos = [obs], [], [info]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
        if terminated or truncated:
            return observations, rewards, infos, terminated, truncated
    raise AssertionError("the episode did not end")


def forever(action: Action):
    while True:
        yield action


def assert_infos_equal(a: dict, b: dict) -> None:
    """Compare infos, NaN equal to NaN (the accounting reports NaN for undefined metrics)."""
    assert a.keys() == b.keys()
    np.testing.assert_equal(a, b)


# --------------------------------------------------------------------------------------------
# The Gymnasium and stable-baselines3 contracts
# --------------------------------------------------------------------------------------------


@pytest.mark.filterwarnings("ignore:.*alternative render modes")
@pytest.mark.parametrize("mode", ["image", "positions"])
def test_gymnasium_env_checker_with_stored_scenarios(mode):
    scenarios = generate_scenarios(20, 2, seed=0)
    gym_check_env(ConflictEnv(2, mode, scenarios=scenarios, render_mode="rgb_array"))


@pytest.mark.parametrize("mode", ["image", "positions"])
def test_gymnasium_env_checker_with_generated_traffic(mode):
    gym_check_env(ConflictEnv(2, mode))


def test_reset_with_the_same_seed_on_one_instance_replays_the_same_scenario():
    env = ConflictEnv(1)
    first, _ = env.reset(seed=5)
    again, _ = env.reset(seed=5)
    np.testing.assert_array_equal(first, again)


@pytest.mark.parametrize("mode", ["image", "positions"])
def test_stable_baselines3_env_checker(mode):
    sb3_check_env(ConflictEnv(2, mode), warn=True)


@pytest.mark.parametrize("mode", ["image", "positions"])
def test_registered_environment(mode):
    assert cdr.ENV_ID == "cdr/ConflictResolution-v0"
    env = gym.make(
        "cdr/ConflictResolution-v0",
        n_intruders=3,
        observation=mode,
        scenarios=generate_scenarios(10, 3, seed=1),
        render_mode="rgb_array",
    )
    assert isinstance(env.unwrapped, ConflictEnv)
    assert env.unwrapped.n_intruders == 3
    gym_check_env(env.unwrapped)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    env.close()


def test_the_actions_are_the_paper_s_four_then_the_speed_then_the_altitude_ones():
    assert [(a.name, a.value) for a in Action] == [
        ("KEEP", 0),
        ("LEFT", 1),
        ("RIGHT", 2),
        ("DIRECT", 3),
        ("SLOWER", 4),
        ("FASTER", 5),
        ("CLIMB", 6),
        ("DESCEND", 7),
    ]
    assert ConflictEnv(1).action_space == gym.spaces.Discrete(4)
    speed = EnvConfig(actions="heading_speed")
    assert ConflictEnv(1, config=speed).action_space == gym.spaces.Discrete(6)


def test_observation_spaces():
    image = ConflictEnv(1, "image")
    assert image.observation_space.shape == (4, 84, 84)
    assert image.observation_space.dtype == np.uint8
    positions = ConflictEnv(3, "positions")
    # 4 frames of [own x, y, target x, y] + 8 slots of (x, y, present).
    assert positions.observation_space.shape == (4 * (4 + 3 * 8),)
    assert positions.observation_space.dtype == np.float32
    assert image.action_space == gym.spaces.Discrete(4)


@pytest.mark.parametrize("mode", ["image", "positions"])
def test_observations_stay_in_their_space(mode):
    env = ConflictEnv(3, mode)
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    for _ in range(150):
        assert env.observation_space.contains(obs)
        obs, _, terminated, truncated, _ = env.step(int(rng.integers(4)))
        if terminated or truncated:
            obs, _ = env.reset()
    if mode == "positions":
        assert obs.dtype == np.float32
        assert obs.min() >= -1.0
        assert obs.max() <= 1.0
    else:
        assert obs.dtype == np.uint8


# --------------------------------------------------------------------------------------------
# Determinism and replay
# --------------------------------------------------------------------------------------------


#: Plays 200 seeded random actions in each observation mode, resetting when an episode ends,
#: and prints one SHA-256 of every observation's bytes, reward, end flag and info, then the
#: number of episodes that ended.
EPISODE_DIGEST = """
import hashlib
import numpy as np
from cdr.sim.env import ConflictEnv

digest, ended = hashlib.sha256(), 0
for mode in ("image", "positions"):
    env = ConflictEnv(2, mode)
    obs, info = env.reset(seed=123)
    digest.update(obs.tobytes() + repr(info).encode())
    for a in np.random.default_rng(3).integers(4, size=200).tolist():
        obs, reward, terminated, truncated, info = env.step(a)
        digest.update(obs.tobytes() + repr((reward, terminated, truncated, info)).encode())
        if terminated or truncated:
            ended += 1
            obs, info = env.reset()
            digest.update(obs.tobytes() + repr(info).encode())
print(digest.hexdigest(), ended)
"""


def test_same_seed_and_actions_give_identical_episodes_in_separate_processes():
    # Two interpreters with different hash seeds: state left in one process (a cache, a global
    # generator) or an order that depends on hashing cannot make the two agree by accident.
    outputs = []
    for hash_seed in ("1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": hash_seed}
        done = subprocess.run(
            [sys.executable, "-c", EPISODE_DIGEST],
            capture_output=True,
            text=True,
            env=env,
            cwd=ROOT,
            check=False,
        )
        assert done.returncode == 0, done.stderr
        outputs.append(done.stdout.split())
    assert outputs[0] == outputs[1]
    digest, ended = outputs[0]
    assert len(digest) == 64
    # 400 decisions of 12-44-decision episodes: several episodes ended and were replayed.
    assert int(ended) >= 5


def test_replaying_a_stored_scenario_gives_the_same_episode(tmp_path):
    generated = generate_scenarios(5, 2, seed=9)
    stored = load_scenarios(write_scenarios(generated, tmp_path / "s.parquet"))
    actions = np.random.default_rng(1).integers(4, size=300).tolist()
    for i in range(len(generated)):
        a = run_episode(ConflictEnv(2), actions, options={"scenario": generated[i]})
        b = run_episode(ConflictEnv(2), actions, options={"scenario": stored[i]})
        assert [o.tobytes() for o in a[0]] == [o.tobytes() for o in b[0]]
        assert a[1] == b[1]
        assert a[3:] == b[3:]
        for ia, ib in zip(a[2], b[2], strict=True):
            assert_infos_equal(ia, ib)


def test_stored_scenarios_are_drawn_with_the_environment_seed():
    scenarios = generate_scenarios(30, 1, seed=2)
    a, b = ConflictEnv(1, scenarios=scenarios), ConflictEnv(1, scenarios=scenarios)
    a.reset(seed=4)
    b.reset(seed=4)
    assert a.scenario.own_x == b.scenario.own_x
    assert a.scenario.own_x in scenarios.own_x


# --------------------------------------------------------------------------------------------
# The default world
# --------------------------------------------------------------------------------------------


def test_the_default_world_is_the_documented_one():
    world, generator = WorldConfig(), ScenarioConfig()
    assert EnvConfig().world == world
    assert ConflictEnv(1).cfg.world == world
    assert (world.steps_per_action, world.max_episode_factor) == (8, 2.0)
    assert world.target_radius_px == 15.0
    assert (generator.own_speed_min, generator.own_speed_max) == (2.5, 2.5)
    assert (generator.target_distance_min_px, generator.target_distance_max_px) == (250.0, 450.0)

    # Nominal decisions of the shortest and the longest default route: (250 - 15) / 2.5 = 94
    # steps, ceil(94 / 8) = ceil(11.75) = 12; (450 - 15) / 2.5 = 174 steps, ceil(21.75) = 22.
    def decisions(distance: float) -> int:
        steps = (distance - world.target_radius_px) / generator.own_speed_min
        return math.ceil(steps / world.steps_per_action)

    assert (decisions(250.0), decisions(450.0)) == (12, 22)
    # 500 generated scenarios (seed 0) cover exactly that range, every count from 12 to 22.
    s = generate_scenarios(500, 1, seed=0)
    _, time = nominal_flight(s.own_x, s.own_y, s.target_x, s.target_y, s.own_speed, 15.0)
    n = np.ceil(time / world.steps_per_action).astype(int)
    assert np.unique(n).tolist() == list(range(12, 23))

    # The standard ownship (154 steps) needs ceil(154 / 8) = 20 decisions in the default world,
    # and circling is truncated after 2.0 x 20 = 40.
    _, rewards, infos, terminated, _ = run_episode(
        ConflictEnv(1), forever(Action.DIRECT), options={"scenario": scenario()}
    )
    assert terminated
    assert infos[-1]["episode_metrics"]["success"] is True
    assert len(rewards) == math.ceil(154.0 / 8) == 20
    _, rewards, _, _, truncated = run_episode(
        ConflictEnv(1), forever(Action.LEFT), options={"scenario": scenario()}
    )
    assert truncated
    assert len(rewards) == math.ceil(2.0 * 20) == 40


def test_the_default_reward_is_params_yaml_s():
    # The README's example, gym.make without a config, trains on the study's reward.
    params = load_params(ROOT / "params.yaml")
    env = gym.make(cdr.ENV_ID)
    assert env.unwrapped.cfg.reward == params.env.reward
    assert env.unwrapped.cfg == params.env
    env.close()
    # By hand: the standard ownship flies 385 px direct, 20 px per default decision, far from
    # its only intruder. Progress pays 0.5 per 20 px, 0.5 x 385 / 20 = 9.625, and the target 10.
    _, rewards, infos, _, _ = run_episode(
        ConflictEnv(1), forever(Action.DIRECT), options={"scenario": scenario()}
    )
    m = infos[-1]["episode_metrics"]
    assert m["success"] is True
    assert rewards[0] == pytest.approx(0.5)
    assert m["reward_progress"] == pytest.approx(9.625)
    assert m["episode_return"] == pytest.approx(19.625)


#: Where the environment's page (docs/environment.md) and the ConflictEnv docstring state each
#: reward default:
#: the term's value is sign x the RewardConfig field.
REWARD_TABLE = {
    "proximity": ("proximity_weight", 1.0),
    "collision": ("collision", 1.0),
    "out of bounds": ("out_of_bounds", 1.0),
    "target reached": ("target", 1.0),
    "time": ("time_penalty", -1.0),
    "progress": ("progress_weight", 1.0),
    "loss of separation": ("loss_of_separation", 1.0),
}


def readme_environment_section() -> str:
    """Return the environment's page up to its scenarios section (the reward table's part)."""
    text = (ROOT / "docs" / "environment.md").read_text()
    start = text.index("# The environment")
    return text[start : text.index("\n## Scenarios", start)]


def test_the_readme_reward_table_states_the_default_reward():
    reward = RewardConfig()
    rows = re.findall(
        r"^\s*\| ([a-z ]+?)(?: \(.*?\))? \| ([+-]?[0-9.]+)", readme_environment_section(), re.M
    )
    stated = {name: float(value) for name, value in rows}
    assert stated.keys() == REWARD_TABLE.keys()
    for name, (field, sign) in REWARD_TABLE.items():
        assert stated[name] == sign * getattr(reward, field), f"docs reward row {name!r}"
    # The progress row's "decisions' worth of flight": 2.5 px/step x 8 steps.
    decision_px = ScenarioConfig().own_speed_min * WorldConfig().steps_per_action
    assert f"decisions' worth of flight ({decision_px:g} px)" in readme_environment_section()


def test_the_docstring_states_the_default_reward_and_decision():
    doc = ConflictEnv.__doc__
    stated = dict(re.findall(r"`reward\.(\w+)`\s+\(([+-]?[0-9.]+)\)", doc))
    reward = RewardConfig()
    assert stated.keys() == {field for field, _ in REWARD_TABLE.values()}
    for field, value in stated.items():
        assert float(value) == getattr(reward, field), f"docstring: reward.{field}"
    # Each term off by default would be a different reward: the docstring says which are on.
    assert "off by default" not in doc
    assert doc.count("on by default") == 2
    assert "``world.steps_per_action`` simulation steps (default 8)" in doc
    assert WorldConfig().steps_per_action == 8


# --------------------------------------------------------------------------------------------
# Hand-made encounters
# --------------------------------------------------------------------------------------------


def test_head_on_intruder_collides_when_nobody_turns_in_the_hand_world():
    # The gap reaches the 12 px collision radius at t = (600 - 12) / 5 = 117.6 steps, in
    # decision ceil(117.6 / 6) = 20 of the HAND world. Separation (40 px) is lost at t = 112.
    env = ConflictEnv(1, config=HAND)
    _, rewards, infos, terminated, truncated = run_episode(
        env, forever(Action.KEEP), options={"scenario": scenario(intruders=(HEAD_ON,))}
    )
    assert infos[0]["nominal_conflicts"] == 1
    assert (terminated, truncated) == (True, False)
    assert len(rewards) == 20
    last = infos[-1]
    assert last["reward_terms"]["collision"] == -10.0
    # Proximity at the collision instant: -(80 - 12) / 80.
    assert last["reward_terms"]["proximity"] == pytest.approx(-0.85)
    m = last["episode_metrics"]
    assert m["collision"] is True
    assert m["success"] is False
    assert m["nominal_conflicts"] == 1
    assert m["resolved_conflicts"] == 0
    assert m["los_events"] == 1
    assert m["los_intruders"] == 1
    assert m["induced_los_intruders"] == 0
    assert m["decisions"] == 20
    assert m["flight_time"] == pytest.approx(117.6)
    assert m["min_separation"] == pytest.approx(12.0)
    # Proximity in decisions 18, 19 (smallest gaps 60, 30 px, at their ends since the gap
    # only shrinks) and at the collision (12 px): -0.25 - 0.625 - 0.85.
    assert m["reward_proximity"] == pytest.approx(-1.725)
    assert m["episode_return"] == pytest.approx(-11.725)
    assert math.isnan(m["extra_path_pct"])


def test_direct_flight_reaches_the_target_on_time_in_the_hand_world():
    env = ConflictEnv(1, config=HAND)
    _, rewards, infos, terminated, truncated = run_episode(
        env, forever(Action.DIRECT), options={"scenario": scenario()}
    )
    m = infos[-1]["episode_metrics"]
    assert (terminated, truncated) == (True, False)
    assert m["nominal_flight_time"] == pytest.approx(154.0)
    assert HAND.world.steps_per_action == 6
    assert len(rewards) == math.ceil(m["nominal_flight_time"] / 6) == NOMINAL_DECISIONS
    assert m["success"] is True
    assert m["decisions"] == NOMINAL_DECISIONS
    assert m["flight_time"] == pytest.approx(154.0)
    assert m["path_length"] == pytest.approx(385.0)
    assert m["extra_path_pct"] == pytest.approx(0.0, abs=1e-9)
    assert m["extra_time_pct"] == pytest.approx(0.0, abs=1e-9)
    assert m["reward_target"] == 10.0
    assert infos[-1]["reward_terms"]["target"] == 10.0
    assert m["episode_return"] == pytest.approx(10.0)
    assert m["heading_changes"] == 0
    assert m["nominal_conflicts"] == 0
    assert m["los_events"] == 0


def test_direct_flight_on_a_diagonal_in_the_hand_world():
    # From (100, 100) to (400, 500): 500 px, minus 15, at 2.5 px/step = 194 steps, 33 decisions
    # of 6 steps.
    heading = math.degrees(math.atan2(400.0, 300.0))
    s = scenario(own=(100.0, 100.0, heading, 2.5), target=(400.0, 500.0))
    _, rewards, infos, _, _ = run_episode(
        ConflictEnv(1, config=HAND), forever(Action.DIRECT), options={"scenario": s}
    )
    m = infos[-1]["episode_metrics"]
    assert m["success"] is True
    assert len(rewards) == math.ceil(194.0 / 6) == 33
    assert m["path_length"] == pytest.approx(485.0)
    assert m["extra_path_pct"] == pytest.approx(0.0, abs=1e-9)


def test_a_collision_between_two_decisions_is_caught_in_the_hand_world():
    # A fast intruder (10 px/step) crossing the route: 33.5 px apart at t = 0 and 30 px at
    # t = 6 (the end of the first HAND decision), but |(15 - 2.5 t, 10 t - 30)| = 12 at
    # t = (675 - sqrt(38700)) / 212.5 = 2.2507.
    fast = (115.0, 270.0, 90.0, 10.0, 0)
    _, rewards, infos, terminated, _ = run_episode(
        ConflictEnv(1, config=HAND),
        forever(Action.KEEP),
        options={"scenario": scenario(intruders=(fast,))},
    )
    m = infos[-1]["episode_metrics"]
    assert terminated
    assert len(rewards) == 1
    assert m["collision"] is True
    assert m["flight_time"] == pytest.approx((675 - math.sqrt(38700)) / 212.5)
    assert m["path_length"] == pytest.approx(2.5 * m["flight_time"])
    assert infos[-1]["min_separation_per_intruder"] == [pytest.approx(12.0)]


def test_an_intruder_is_ignored_before_it_spawns_in_the_hand_world():
    # Spawned at step 60 at (300, 300) flying east at 5 px/step. Its track extended backwards
    # would meet the ownship at t = 40 (x = 200), but it only exists from t = 60, when it is
    # 50 px ahead and pulling away: no collision, no loss of separation, closest 50 px.
    late = (300.0, 300.0, 0.0, 5.0, 60)
    _, rewards, infos, _, _ = run_episode(
        ConflictEnv(1, config=HAND),
        forever(Action.KEEP),
        options={"scenario": scenario(intruders=(late,))},
    )
    m = infos[-1]["episode_metrics"]
    assert m["success"] is True
    assert m["nominal_conflicts"] == 0
    assert m["los_events"] == 0
    assert m["min_separation"] == pytest.approx(50.0)
    # Proximity with d the smallest separation during each decision (the default): 50 px in
    # HAND decision 10 (the instant t = 60 it exists) and 11 ([60, 66]), 65 px in 12 ([66, 72]),
    # 80 px in 13: -30/80 - 30/80 - 15/80.
    assert rewards[9:13] == pytest.approx([-0.375, -0.375, -0.1875, 0.0])
    assert m["reward_proximity"] == pytest.approx(-0.9375)
    # With d at the ends of decisions: t = 60 (50 px) and t = 66 (65 px) only.
    end = HAND.model_copy(
        update={"reward": PAPER_REWARD.model_copy(update={"proximity_distance": "end"})}
    )
    _, rewards, infos, _, _ = run_episode(
        ConflictEnv(1, config=end),
        forever(Action.KEEP),
        options={"scenario": scenario(intruders=(late,))},
    )
    assert rewards[9:13] == pytest.approx([-0.375, -0.1875, 0.0, 0.0])
    assert infos[-1]["episode_metrics"]["reward_proximity"] == pytest.approx(-0.5625)


def test_a_turn_resolves_the_head_on_conflict_in_the_hand_world():
    # Turning 30 degrees left once, holding it for 24 decisions of 6 steps, then heading for the
    # target: the intruder passes far abeam (the separation never drops below 155 px).
    actions = [Action.LEFT] + [Action.KEEP] * 24
    _, rewards, infos, _, _ = run_episode(
        ConflictEnv(1, config=HAND),
        (*actions, *[Action.DIRECT] * 100),
        options={"scenario": scenario(intruders=(HEAD_ON,))},
    )
    m = infos[-1]["episode_metrics"]
    assert m["success"] is True
    assert m["nominal_conflicts"] == 1
    assert m["resolved_conflicts"] == 1
    assert m["los_events"] == 0
    assert m["heading_changes"] == 2
    assert m["extra_path_pct"] > 0
    assert m["extra_path_pct"] == pytest.approx(m["extra_time_pct"])
    # 38 decisions, the last 12 past the nominal 26: -0.1 each.
    assert len(rewards) == 38
    assert m["reward_time"] == pytest.approx(-1.2)


def test_turning_into_a_harmless_intruder_is_an_induced_loss_of_separation():
    # The intruder alongside (60 px north, no nominal conflict); the ownship turns 60 degrees
    # left across its track and leaves the canvas at the top.
    alongside = (100.0, 360.0, 0.0, 2.5, 0)
    _, _, infos, _, _ = run_episode(
        ConflictEnv(1),
        (Action.LEFT, Action.LEFT, *[Action.KEEP] * 100),
        options={"scenario": scenario(intruders=(alongside,))},
    )
    m = infos[-1]["episode_metrics"]
    assert m["out_of_bounds"] is True
    assert m["nominal_conflicts"] == 0
    assert m["los_events"] == 1
    assert m["los_intruders"] == 1
    assert m["induced_los_intruders"] == 1
    assert 12.0 < m["min_separation"] < 40.0


def test_an_intruder_that_never_appears():
    never = (300.0, 300.0, 0.0, 5.0, 10**6)
    _, _, infos, _, _ = run_episode(
        ConflictEnv(1), forever(Action.DIRECT), options={"scenario": scenario(intruders=(never,))}
    )
    m = infos[-1]["episode_metrics"]
    assert m["success"] is True
    assert math.isnan(m["min_separation"])
    assert m["reward_proximity"] == 0.0


def test_episode_metrics_are_plain_python_scalars():
    _, _, infos, _, _ = run_episode(ConflictEnv(2), forever(Action.DIRECT), seed=1)
    for key, value in infos[-1]["episode_metrics"].items():
        assert type(value) in (bool, int, float), key


def test_flying_away_from_the_target_leaves_the_canvas_in_the_hand_world():
    # Heading west from x = 100: the edge is reached at t = 40, in decision ceil(40 / 6) = 7.
    s = scenario(own=(100.0, 300.0, 180.0, 2.5))
    _, rewards, infos, terminated, truncated = run_episode(
        ConflictEnv(1, config=HAND), forever(Action.KEEP), options={"scenario": s}
    )
    m = infos[-1]["episode_metrics"]
    assert (terminated, truncated) == (True, False)
    assert len(rewards) == 7
    assert m["out_of_bounds"] is True
    assert m["success"] is False
    assert m["flight_time"] == pytest.approx(40.0)
    assert infos[-1]["reward_terms"]["out_of_bounds"] == -5.0
    assert rewards[-1] == pytest.approx(-5.0)


def test_circling_is_truncated_after_max_episode_factor_times_the_nominal_decisions():
    # HAND world: turning 30 degrees every 6-step decision flies a 12-sided polygon of 15 px
    # sides near the start, until truncation after 3.0 x 26 = 78 decisions.
    _, rewards, infos, terminated, truncated = run_episode(
        ConflictEnv(1, config=HAND), forever(Action.LEFT), options={"scenario": scenario()}
    )
    m = infos[-1]["episode_metrics"]
    assert (terminated, truncated) == (False, True)
    assert HAND.world.max_episode_factor == 3.0
    assert len(rewards) == math.ceil(HAND.world.max_episode_factor * NOMINAL_DECISIONS) == 78
    assert m["timeout"] is True
    assert m["success"] is False
    assert m["heading_changes"] == 78
    # -0.1 for every decision past the 26th.
    assert m["reward_time"] == pytest.approx(-0.1 * (78 - 26))
    assert all(i["reward_terms"]["time"] == 0.0 for i in infos[1 : NOMINAL_DECISIONS + 1])
    assert all(i["reward_terms"]["time"] == -0.1 for i in infos[NOMINAL_DECISIONS + 1 :])


def test_proximity_penalty_of_an_intruder_alongside_in_the_hand_world():
    # An intruder flying the same course 60 px to the north: -(80 - 60) / 80 = -0.25 per
    # decision, 26 decisions of 6 steps, never a loss of separation.
    alongside = (100.0, 360.0, 0.0, 2.5, 0)
    _, rewards, infos, _, _ = run_episode(
        ConflictEnv(1, config=HAND),
        forever(Action.DIRECT),
        options={"scenario": scenario(intruders=(alongside,))},
    )
    assert len(rewards) == NOMINAL_DECISIONS
    for info in infos[1:]:
        assert info["reward_terms"]["proximity"] == pytest.approx(-0.25)
    m = infos[-1]["episode_metrics"]
    assert m["reward_proximity"] == pytest.approx(-0.25 * NOMINAL_DECISIONS)
    assert m["episode_return"] == pytest.approx(10.0 - 0.25 * 26)
    assert m["min_separation"] == pytest.approx(60.0)
    assert m["los_events"] == 0
    assert m["nominal_conflicts"] == 0


def test_proximity_penalty_scales_with_the_weight_and_sums_over_intruders():
    # Two intruders alongside, 60 px north and 50 px south: -(20 + 30) / 80 = -0.625, times 2.
    alongside = ((100.0, 360.0, 0.0, 2.5, 0), (100.0, 250.0, 0.0, 2.5, 0))
    reward = PAPER_REWARD.model_dump() | {"proximity_weight": 2.0}
    env = ConflictEnv(2, config={"reward": reward})
    env.reset(options={"scenario": scenario(intruders=alongside)})
    _, reward, _, _, info = env.step(Action.DIRECT)
    assert info["reward_terms"]["proximity"] == pytest.approx(-1.25)
    assert reward == pytest.approx(-1.25)


def test_progress_shaping_sums_to_the_net_progress_in_the_hand_world():
    # 400 px to the target, reached at 15 px: 385 px, 15 px per HAND decision of 6 steps.
    shaped = HAND.model_copy(
        update={"reward": PAPER_REWARD.model_copy(update={"progress_weight": 0.5})}
    )
    _, _, infos, _, _ = run_episode(
        ConflictEnv(1, config=shaped), forever(Action.DIRECT), options={"scenario": scenario()}
    )
    progress = [i["reward_terms"]["progress"] for i in infos[1:]]
    assert progress[:-1] == pytest.approx([0.5] * (NOMINAL_DECISIONS - 1))
    assert infos[-1]["episode_metrics"]["reward_progress"] == pytest.approx(0.5 * 385 / 15)
    # Turning away loses what flying on gains: a half-turn costs progress; the paper has none.
    _, _, infos, _, _ = run_episode(
        ConflictEnv(1, config=shaped),
        [Action.LEFT] * 6 + [Action.DIRECT] * 60,
        options={"scenario": scenario()},
    )
    assert min(i["reward_terms"]["progress"] for i in infos[1:]) < 0
    assert infos[-1]["episode_metrics"]["reward_progress"] == pytest.approx(0.5 * 385 / 15)
    _, _, infos, _, _ = run_episode(
        ConflictEnv(1, config=HAND), forever(Action.DIRECT), options={"scenario": scenario()}
    )
    assert all(i["reward_terms"]["progress"] == 0.0 for i in infos[1:])


def test_loss_of_separation_penalty_is_paid_once_when_separation_is_lost_in_the_hand_world():
    # Head-on, nobody turns: separation (40 px) is lost at t = (600 - 40) / 5 = 112 steps, in
    # decision ceil(112 / 6) = 19, and never regained before the collision in decision 20.
    config = HAND.model_copy(
        update={"reward": PAPER_REWARD.model_copy(update={"loss_of_separation": -4.0})}
    )
    _, _, infos, _, _ = run_episode(
        ConflictEnv(1, config=config),
        forever(Action.KEEP),
        options={"scenario": scenario(intruders=(HEAD_ON,))},
    )
    los = [i["reward_terms"]["los"] for i in infos[1:]]
    assert los == [0.0] * 18 + [-4.0, 0.0]
    m = infos[-1]["episode_metrics"]
    assert m["reward_los"] == -4.0
    assert m["episode_return"] == pytest.approx(-11.725 - 4.0)
    # The paper's reward has no such term.
    _, _, infos, _, _ = run_episode(
        ConflictEnv(1, config=HAND),
        forever(Action.KEEP),
        options={"scenario": scenario(intruders=(HEAD_ON,))},
    )
    assert all(i["reward_terms"]["los"] == 0.0 for i in infos[1:])
    assert infos[-1]["episode_metrics"]["reward_los"] == 0.0


def test_reward_terms_add_up_to_the_episode_return():
    env = ConflictEnv(3)
    rng = np.random.default_rng(5)
    env.reset(seed=8)
    for _ in range(6):
        sums = dict.fromkeys(REWARD_TERMS, 0.0)
        total = 0.0
        while True:
            _, reward, terminated, truncated, info = env.step(int(rng.choice([0, 1, 2, 3, 3, 3])))
            assert set(info["reward_terms"]) == set(REWARD_TERMS)
            assert reward == pytest.approx(sum(info["reward_terms"].values()))
            for k, v in info["reward_terms"].items():
                sums[k] += v
            total += reward
            if terminated or truncated:
                break
        m = info["episode_metrics"]
        assert m["episode_return"] == pytest.approx(total)
        for k in REWARD_TERMS:
            assert m[f"reward_{k}"] == pytest.approx(sums[k])
        assert sum(m[f"reward_{k}"] for k in REWARD_TERMS) == pytest.approx(total)
        env.reset()


def test_turn_actions_change_the_heading_by_thirty_degrees():
    env = ConflictEnv(1)
    env.reset(options={"scenario": scenario()})
    headings = []
    L, R = Action.LEFT, Action.RIGHT
    for a in (L, L, R, R, R, Action.KEEP, Action.DIRECT):
        env.step(a)
        headings.append(env.traffic().own_heading_deg)
    # 0 -> 30 -> 60 -> 30 -> 0 -> -30 (330) -> keep -> back towards the target (north-east).
    np.testing.assert_allclose(headings[:6], [30.0, 60.0, 30.0, 0.0, 330.0, 330.0], atol=1e-9)
    t = env.traffic()
    expected = math.degrees(math.atan2(t.target_y - t.own_y, t.target_x - t.own_x))
    assert math.isclose(headings[6], expected % 360.0, abs_tol=1e-9)
    _, _, _, _, info = run_rest(env)
    assert info["episode_metrics"]["heading_changes"] == 6


def run_rest(env: ConflictEnv):
    """Fly straight to the target until the episode ends; return the last step's result."""
    while True:
        result = env.step(Action.DIRECT)
        if result[2] or result[3]:
            return result


def test_traffic_reports_the_true_state_in_the_hand_world():
    env = ConflictEnv(1, config=HAND)
    with pytest.raises(gym.error.ResetNeeded, match=r"traffic\(\) called before reset\(\)"):
        env.traffic()
    env.reset(options={"scenario": scenario(intruders=(HEAD_ON,))})
    env.step(Action.KEEP)
    t = env.traffic()
    # One HAND decision of 6 steps: each has flown 15 px towards the other.
    assert (t.own_x, t.own_y) == pytest.approx((115.0, 300.0))
    assert (t.intruder_x[0], t.intruder_y[0]) == pytest.approx((685.0, 300.0))
    assert (t.intruder_vx[0], t.intruder_vy[0]) == pytest.approx((-2.5, 0.0), abs=1e-12)
    assert t.intruder_active.tolist() == [True]
    assert (t.target_x, t.target_y, t.own_speed) == (500.0, 300.0, 2.5)


def test_image_observation_draws_each_element_at_its_pixel_in_the_hand_world():
    # An 84 x 84 image of the 800 x 600 canvas: column = floor(x * 84 / 800), row =
    # floor((600 - y) * 84 / 600), north at the top. Ownship (100, 425) -> row 24, column 10;
    # target (500, 425) -> row 24, column 52; intruder (300, 125) -> row 66, column 31.
    s = scenario(
        own=(100.0, 425.0, 0.0, 2.5),
        target=(500.0, 425.0),
        intruders=((300.0, 125.0, 270.0, 2.5, 0),),
    )
    env = ConflictEnv(1, "image", config=HAND)
    obs, _ = env.reset(options={"scenario": s})
    assert obs.shape == (4, 84, 84)
    for frame in obs:  # the first frame repeated to fill the stack
        np.testing.assert_array_equal(frame, obs[0])
    frame = obs[-1]
    np.testing.assert_array_equal(frame[23:26, 9:12], 255)  # 3 x 3 squares
    np.testing.assert_array_equal(frame[23:26, 51:54], 85)
    np.testing.assert_array_equal(frame[65:68, 30:33], 170)
    assert np.count_nonzero(frame) == 3 * 9
    # One HAND decision (6 steps) later the ownship is at x = 115 (column 12) and the intruder
    # at y = 110 (row 68); the three older frames shift down the stack.
    after, _, _, _, _ = env.step(Action.KEEP)
    np.testing.assert_array_equal(after[:3], obs[1:])
    assert after[-1][24, 12] == 255
    assert after[-1][24, 10] == 0
    assert after[-1][68, 31] == 170
    assert after[-1][24, 52] == 85


def test_image_observation_draws_the_ownship_over_an_intruder():
    s = scenario(intruders=((100.0, 300.0, 90.0, 2.5, 0),))
    obs, _ = ConflictEnv(1, "image").reset(options={"scenario": s})
    row, col = int(300 * 84 / 600), int(100 * 84 / 800)
    assert obs[-1][row, col] == 255


def test_image_observation_uses_the_configured_intensities():
    levels = {"ownship_intensity": 200, "intruder_intensity": 100, "target_intensity": 50}
    env = ConflictEnv(1, "image", config={"observation": levels})
    obs, _ = env.reset(options={"scenario": scenario(intruders=((300.0, 125.0, 270.0, 2.5, 0),))})
    assert sorted(np.unique(obs[-1]).tolist()) == [0, 50, 100, 200]


def test_positions_observation_masks_intruders_until_they_spawn_in_the_hand_world():
    # Intruder spawned at step 12 (the end of HAND decision 2) at (700, 500).
    s = scenario(intruders=((700.0, 500.0, 180.0, 2.5, 12),))
    env = ConflictEnv(1, "positions", config=HAND)
    per_frame = 4 + 3 * 8
    obs, _ = env.reset(options={"scenario": s})
    frames = [obs.reshape(4, per_frame)]
    for _ in range(2):
        obs, _, _, _, _ = env.step(Action.KEEP)
        frames.append(obs.reshape(4, per_frame))
    reset, step1, step2 = (f[-1] for f in frames)
    assert reset[6] == 0.0
    assert step1[6] == 0.0
    assert (reset[4], reset[5]) == (0.0, 0.0)
    assert step2[6] == 1.0
    # Scaled to [-1, 1]: 2 * 700 / 800 - 1 = 0.75, 2 * 500 / 600 - 1 = 2/3.
    assert step2[4:6] == pytest.approx([0.75, 2.0 / 3.0])
    # Ownship at x = 100 + 12 * 2.5 = 130: 2 * 130 / 800 - 1 = -0.675; target at (500, 300).
    assert step2[:4] == pytest.approx([-0.675, 0.0, 0.25, 0.0])
    # The seven unused slots stay zero.
    np.testing.assert_array_equal(step2[7:], 0.0)
    # The stack holds [reset, reset, decision 1, decision 2].
    np.testing.assert_array_equal(frames[2][:2], np.stack([reset, reset]))
    np.testing.assert_array_equal(frames[2][2], step1)


def test_relative_positions_observation_gives_offsets_from_the_ownship_in_the_hand_world():
    # The same flight as above: at decision 2 the ownship is at (130, 300), the intruder at
    # (700, 500), the target at (500, 300).
    s = scenario(intruders=((700.0, 500.0, 180.0, 2.5, 12),))
    relative = HAND.model_copy(
        update={"observation": HAND.observation.model_copy(update={"positions_frame": "relative"})}
    )
    env = ConflictEnv(1, "positions", config=relative)
    env.reset(options={"scenario": s})
    env.step(Action.KEEP)
    obs, _, _, _, _ = env.step(Action.KEEP)
    last = obs.reshape(4, 4 + 3 * 8)[-1]
    # Own position as before; offsets (x - 130) / 800 and (y - 300) / 600.
    assert last[:4] == pytest.approx([-0.675, 0.0, 370 / 800, 0.0])
    assert last[4:7] == pytest.approx([570 / 800, 200 / 600, 1.0])
    np.testing.assert_array_equal(last[7:], 0.0)
    assert env.observation_space.contains(obs)


def test_positions_observation_masks_intruders_that_left_in_the_hand_world():
    env = ConflictEnv(1, "positions", config=HAND)
    obs, _ = env.reset(options={"scenario": scenario()})
    assert obs[-28 + 6] == 1.0  # FAR_AWAY is on the canvas at t = 0 ...
    obs, _, _, _, _ = env.step(Action.KEEP)
    assert obs[-28 + 4 : -28 + 7].tolist() == [0.0, 0.0, 0.0]  # ... and gone at t = 6 (HAND)


def test_render_frame_draws_a_hand_made_state():
    # Image row = 600 - y, column = x. Two decisions: the ownship flew from (100, 100) to
    # (200, 100) (row 500); intruder 0 from (600, 500) to (600, 450) (row 150), on the canvas
    # throughout; intruder 1 was at (700, 100) and has left the canvas since.
    frame = rendering.render_frame(
        WorldConfig(),
        target=(400.0, 300.0),
        own_xy=[(100.0, 100.0), (200.0, 100.0)],
        intruder_xy=[[(600.0, 500.0), (700.0, 100.0)], [(600.0, 450.0), (700.0, 80.0)]],
        intruder_active=[[True, True], [True, False]],
    )
    assert frame.shape == (600, 800, 3)
    assert frame.dtype == np.uint8

    def colour(row: int, col: int) -> tuple[int, ...]:
        return tuple(int(c) for c in frame[row, col])

    assert colour(300, 400) == rendering.TARGET  # the centre of the target's cross
    assert colour(500, 200) == rendering.OWNSHIP  # the ownship now
    assert colour(500, 150) == rendering.OWNSHIP  # its trail
    assert colour(150, 600) == rendering.INTRUDER  # intruder 0 now
    assert colour(125, 600) == rendering.INTRUDER  # its trail
    # Its protected zone: R = 40 px either side of the centre, hollow inside.
    assert colour(150, 640) == colour(150, 560) == rendering.ZONE
    assert colour(150, 620) == rendering.BACKGROUND
    # Intruder 1 is gone: no dot, no zone, and one position is no trail.
    assert colour(500, 700) == colour(520, 700) == colour(500, 740) == rendering.BACKGROUND
    drawn = {tuple(c) for c in frame.reshape(-1, 3).tolist()}
    assert drawn == {
        rendering.BACKGROUND,
        rendering.TARGET,
        rendering.OWNSHIP,
        rendering.INTRUDER,
        rendering.ZONE,
    }


def test_render_frame_refuses_mismatched_state():
    with pytest.raises(ValueError, match=r"intruder_xy \(k, m, 2\).*got \(2, 2\), \(1, 1, 2\)"):
        rendering.render_frame(
            WorldConfig(), (0.0, 0.0), [(1.0, 1.0), (2.0, 2.0)], [[(5.0, 5.0)]], [[True]]
        )


def test_render_rgb_array_draws_the_environment_s_state_in_the_hand_world():
    env = ConflictEnv(1, config=HAND, render_mode="rgb_array")
    env.reset(options={"scenario": scenario(intruders=(HEAD_ON,))})
    env.step(Action.KEEP)
    frame = env.render()
    # After one HAND decision the ownship is at (115, 300) and the intruder at (685, 300): image
    # row 300; the target at (500, 300).
    assert tuple(frame[300, 115].tolist()) == rendering.OWNSHIP
    assert tuple(frame[300, 685].tolist()) == rendering.INTRUDER
    assert tuple(frame[300, 645].tolist()) == rendering.ZONE
    assert tuple(frame[300, 500].tolist()) == rendering.TARGET
    # The same picture as the renderer given the state that traffic() reports.
    t = env.traffic()
    expected = rendering.render_frame(
        HAND.world,
        (t.target_x, t.target_y),
        [(100.0, 300.0), (t.own_x, t.own_y)],
        [[(700.0, 300.0)], [(t.intruder_x[0], t.intruder_y[0])]],
        [[True], [True]],
    )
    np.testing.assert_array_equal(frame, expected)


def test_rendering_needs_no_environment():
    # The renderer draws the state it is given: it imports nothing of cdr.sim.env.
    tree = ast.parse((ROOT / "src" / "cdr" / "sim" / "env" / "rendering.py").read_text())
    imported = {
        node.module if isinstance(node, ast.ImportFrom) else alias.name
        for node in ast.walk(tree)
        if isinstance(node, ast.Import | ast.ImportFrom)
        for alias in node.names
    }
    assert imported == {"__future__", "numpy", "numpy.typing", "PIL", "cdr.common.config"}


@pytest.mark.parametrize("method", ["step", "traffic", "render"])
def test_using_the_environment_before_reset_is_refused(method):
    env = ConflictEnv(1, render_mode="rgb_array")
    args = (Action.KEEP,) if method == "step" else ()
    with pytest.raises(
        gym.error.ResetNeeded, match=re.escape(f"ConflictEnv.{method}() called before reset()")
    ):
        getattr(env, method)(*args)


def test_render_without_a_render_mode_returns_none():
    env = ConflictEnv(1)
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


@pytest.mark.parametrize("n_intruders", range(1, 9))
def test_one_to_eight_intruders_in_image_mode(n_intruders):
    env = ConflictEnv(n_intruders, "image")
    obs, info = env.reset(seed=n_intruders)
    assert obs.shape == (4, 84, 84)
    # min_conflicts = 1: every generated scenario holds a conflict.
    assert 1 <= info["nominal_conflicts"] <= n_intruders
    for _ in range(5):
        obs, _, terminated, truncated, info = env.step(Action.KEEP)
        assert obs.shape == (4, 84, 84)
        if terminated or truncated:
            assert info["episode_metrics"]["n_intruders"] == n_intruders
            break
        # Every intruder on the canvas is drawn at its pixel (the ownship may cover one).
        t = env.traffic()
        on = t.intruder_active
        rows = np.minimum(((600.0 - t.intruder_y[on]) * 84 / 600).astype(int), 83)
        cols = np.minimum((t.intruder_x[on] * 84 / 800).astype(int), 83)
        assert set(obs[-1][rows, cols].tolist()) <= {170, 255}


def test_positions_mode_with_eight_intruders():
    env = ConflictEnv(8, "positions")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (112,)


def test_config_changes_the_decision_length_and_image_size():
    env = ConflictEnv(
        1, config={"world": {"steps_per_action": 3}, "observation": {"image_height": 36}}
    )
    assert env.observation_space.shape == (4, 36, 84)
    env.reset(options={"scenario": scenario()})
    env.step(Action.KEEP)
    assert env.traffic().own_x == pytest.approx(107.5)
    env = ConflictEnv(1, config=EnvConfig(), generator={"p_conflict": 1.0})
    assert env.generator_cfg.p_conflict == 1.0


# --------------------------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"n_intruders": 0}, ValueError, "n_intruders must be >= 1, got 0"),
        ({"n_intruders": 1.5}, TypeError, "n_intruders must be an integer"),
        ({"observation": "foo"}, ValueError, "observation must be one of"),
        ({"render_mode": "human"}, ValueError, "render_mode must be None or one of"),
        (
            {"n_intruders": 9, "observation": "positions"},
            ValueError,
            "n_intruders (9) exceeds observation.max_intruders (8)",
        ),
        (
            {"config": {"observation": {"image_height": 20}}},
            ConfigError,
            "observation.image_height: Input should be greater than or equal to 36",
        ),
        (
            {"config": {"observation": {"image_width": 20}}},
            ConfigError,
            "observation.image_width",
        ),
        ({"config": {"world": {"widht": 900}}}, ConfigError, "world.widht: Extra inputs"),
        (
            {"generator": {"intruder_speed_min": -1.0}},
            ConfigError,
            "intruder_speed_min: Input should be greater than 0",
        ),
        ({"generator": {"p_conflict": 1.5}}, ConfigError, "p_conflict"),
        ({"generator": {"p_conflict": -0.1}}, ConfigError, "p_conflict"),
        (
            {"n_intruders": 2, "scenarios": generate_scenarios(3, 1, seed=0)},
            ValueError,
            "scenarios hold 1 intruders, the environment has n_intruders=2",
        ),
    ],
)
def test_bad_constructor_arguments(kwargs, error, message):
    with pytest.raises(error, match=re.escape(message)):
        ConflictEnv(**kwargs)


def test_bad_generator_settings_are_named_in_the_error():
    with pytest.raises(ConfigError, match=r"invalid parameters in generator:"):
        ConflictEnv(generator={"intruder_speed_min": -1.0})


def test_a_scenario_with_the_wrong_intruder_count_is_refused():
    env = ConflictEnv(2)
    with pytest.raises(
        ValueError,
        match=re.escape("options['scenario'] has 1 intruders, the environment has n_intruders=2"),
    ):
        env.reset(options={"scenario": scenario()})
    with pytest.raises(
        TypeError, match=re.escape("options['scenario'] must be a cdr.sim.scenarios.Scenario")
    ):
        env.reset(options={"scenario": {"own_x": 1.0}})


@pytest.mark.parametrize("action", [7, -1, 4])
def test_an_action_outside_the_space_is_refused(action):
    env = ConflictEnv(1)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=re.escape(f"action must be 0, 1, 2 or 3, got {action}")):
        env.step(action)


def test_numpy_actions_are_accepted():
    env = ConflictEnv(1)
    env.reset(options={"scenario": scenario()})
    env.step(np.int64(Action.LEFT))
    assert env.traffic().own_heading_deg == pytest.approx(30.0)


# --------------------------------------------------------------------------------------------
# The environment's scalar event detection agrees with cdr.sim.geometry
# --------------------------------------------------------------------------------------------

position = st.floats(-300.0, 300.0)
velocity = st.one_of(st.just(0.0), st.floats(-6.0, 6.0).filter(lambda v: abs(v) >= 1e-3))
window = st.tuples(st.floats(0.0, 6.0), st.floats(0.0, 6.0)).map(sorted)


@settings(max_examples=200, deadline=None)
@given(position, position, velocity, velocity, st.floats(1.0, 80.0), window)
@example(0.0, 3.0, 1.0, 1.0, 3.0, (0.0, 0.0))  # touches the circle at t = 0 and leaves
def test_scalar_event_detection_matches_geometry(dx, dy, dvx, dvy, radius, lo_hi):
    lo, hi = lo_hi
    # A track that is inside the circle for no more than rounding error within the window (it
    # touches the circle at a window's end) is inside or not by the last bit: either answer.
    t_in, t_out = geometry.zone_crossing(dx, dy, dvx, dvy, radius)
    assume(not abs(min(float(t_out), hi) - max(float(t_in), lo)) < 1e-9)
    expected_entry = geometry.first_entry_on_interval(dx, dy, dvx, dvy, radius, lo, hi)
    _, expected_min = geometry.min_distance_on_interval(dx, dy, dvx, dvy, lo, hi)
    assert _entry_time(dx, dy, dvx, dvy, radius, lo, hi) == pytest.approx(
        float(expected_entry), abs=1e-9
    )
    assert _min_distance(dx, dy, dvx, dvy, lo, hi) == pytest.approx(float(expected_min), abs=1e-9)
