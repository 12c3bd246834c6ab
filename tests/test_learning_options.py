"""Tests for the learning options of issue 12: each one's effect, checked by hand.

The targets and the loss are checked on a small batch against numbers worked out here; the
options that change the model (QR-DQN, dueling, prioritized replay, random shift) are checked
to build what they say and to learn, save and load; the reward options on a scripted episode;
and every combination that cannot work is refused by name.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.monitor import Monitor
from test_env import FAR_AWAY, scenario

from cdr.agents import build_model, load_model
from cdr.agents.dqn import (
    EpisodicEpsilonDQN,
    EpisodicEpsilonQRDQN,
    algorithm_of,
    td_targets,
    weighted_huber,
)
from cdr.agents.modules import DrQDQNPolicy, DuelingQNetwork, ShiftedNatureCNN
from cdr.agents.replay import PrioritizedReplayBuffer
from cdr.agents.wrappers import LearnedReward, learned_reward_wrapper
from cdr.common.config import (
    AgentConfig,
    ConfigError,
    EnvConfig,
    ObservationConfig,
    Params,
    validate,
)
from cdr.sim.env import Action, ConflictEnv
from cdr.sim.scenarios import generate_scenarios

# A batch of three transitions, four actions. Rows: next-state Q-values.
REWARDS = th.tensor([[1.0], [-2.0], [0.5]])
DONES = th.tensor([[0.0], [0.0], [1.0]])
Q_TARGET = th.tensor([[1.0, 5.0, 2.0, 0.0], [3.0, -1.0, 4.0, 2.0], [9.0, 9.0, 9.0, 9.0]])
Q_ONLINE = th.tensor([[4.0, 0.0, 3.0, 1.0], [0.0, 2.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
GAMMA = 0.9


def test_dqn_targets_take_the_target_network_s_max():
    # r + gamma * max_a Q_target: 1 + 0.9 * 5; -2 + 0.9 * 4; terminal: 0.5.
    got = td_targets(REWARDS, DONES, GAMMA, Q_TARGET)
    assert got.flatten().tolist() == pytest.approx([5.5, 1.6, 0.5])


def test_double_dqn_targets_value_the_online_network_s_choice_with_the_target_network():
    # The online network picks actions 0 and 1; the target network values them at 1 and -1.
    got = td_targets(REWARDS, DONES, GAMMA, Q_TARGET, next_q_online=Q_ONLINE)
    assert got.flatten().tolist() == pytest.approx([1 + 0.9 * 1.0, -2 + 0.9 * -1.0, 0.5])


def test_n_step_discounts_are_per_sample():
    discounts = th.tensor([[0.9**3], [0.9], [0.81]])
    got = td_targets(REWARDS, DONES, discounts, Q_TARGET)
    assert got.flatten().tolist() == pytest.approx([1 + 0.729 * 5, -2 + 0.9 * 4, 0.5])


def test_the_loss_is_sb3_s_huber_and_prioritized_replay_weights_each_sample():
    current = th.tensor([[0.0], [0.0], [0.0]])
    target = th.tensor([[0.5], [2.0], [-3.0]])
    # Huber (delta 1): 0.5 * 0.25 = 0.125; 2 - 0.5 = 1.5; 3 - 0.5 = 2.5.
    assert weighted_huber(current, target).item() == pytest.approx((0.125 + 1.5 + 2.5) / 3)
    weights = th.tensor([[1.0], [0.5], [0.2]])
    expected = (0.125 * 1.0 + 1.5 * 0.5 + 2.5 * 0.2) / 3
    assert weighted_huber(current, target, weights).item() == pytest.approx(expected)


def test_the_reward_scale_brings_terminal_rewards_into_the_huber_quadratic_zone():
    # A TD error of 10 (a collision's -10 learned as 0) sits in the linear zone: gradient 1.
    # Scaled by 0.1 it is 1.0, the zone's edge: gradient 1 = error; half of it, 0.5.
    current = th.zeros(1, 1, requires_grad=True)
    weighted_huber(current, th.tensor([[0.1 * -5.0]])).backward()
    assert current.grad.item() == pytest.approx(0.5)


def _env(observation: str = "positions", **cfg) -> ConflictEnv:
    config = EnvConfig(observation=ObservationConfig(image_height=36, image_width=36), **cfg)
    scenarios = generate_scenarios(8, 1, seed=3)
    return ConflictEnv(1, observation, config=config, scenarios=scenarios)


def _agent(**options) -> AgentConfig:
    return AgentConfig(buffer_size=500, learning_starts=50, batch_size=16, train_freq=4, **options)


@pytest.mark.parametrize(
    ("options", "observation", "cls", "check"),
    [
        ({}, "positions", EpisodicEpsilonDQN, lambda m: not m.double_q),
        ({"double_q": True}, "positions", EpisodicEpsilonDQN, lambda m: m.double_q),
        (
            {"dueling": True},
            "positions",
            EpisodicEpsilonDQN,
            lambda m: isinstance(m.q_net, DuelingQNetwork),
        ),
        (
            {"prioritized_replay": True, "n_steps": 3},
            "positions",
            EpisodicEpsilonDQN,
            lambda m: (
                isinstance(m.replay_buffer, PrioritizedReplayBuffer)
                and m.replay_buffer.n_steps == 3
            ),
        ),
        (
            {"algorithm": "qrdqn", "n_quantiles": 8},
            "positions",
            EpisodicEpsilonQRDQN,
            lambda m: m.policy.n_quantiles == 8,
        ),
        (
            {"augmentation": "random_shift", "shift_pad": 2},
            "image",
            EpisodicEpsilonDQN,
            lambda m: (
                isinstance(m.policy, DrQDQNPolicy)
                and isinstance(m.q_net.features_extractor, ShiftedNatureCNN)
                and isinstance(m.q_net_target.features_extractor, ShiftedNatureCNN)
            ),
        ),
    ],
    ids=["dqn", "double_q", "dueling", "prioritized", "qrdqn", "random_shift"],
)
def test_each_option_builds_its_model_learns_and_round_trips(
    tmp_path, options, observation, cls, check
):
    th.set_num_threads(1)
    model_kind = "cnn" if observation == "image" else "mlp"
    model = build_model(model_kind, Monitor(_env(observation)), _agent(**options), seed=0)
    assert type(model) is cls
    assert check(model)
    model.learn(120)
    path = tmp_path / "model.zip"
    model.save(path)
    assert algorithm_of(path) is cls
    loaded = load_model(path, model_kind)
    assert type(loaded) is cls
    obs = _env(observation).reset(seed=1)[0][None]
    with th.no_grad():
        a = model.policy.obs_to_tensor(obs)[0]
        assert th.equal(
            model.q_net(a) if cls is EpisodicEpsilonDQN else model.quantile_net(a),
            loaded.q_net(a) if cls is EpisodicEpsilonDQN else loaded.quantile_net(a),
        )


def test_prioritized_replay_updates_priorities_and_anneals_beta():
    th.set_num_threads(1)
    model = build_model(
        "mlp", Monitor(_env()), _agent(prioritized_replay=True, per_beta0=0.4), seed=0
    )
    model.learn(400)
    buffer = model.replay_buffer
    stored = buffer.priorities[: buffer.pos]
    # The sampled transitions now carry |TD error| + epsilon, not the initial 1.0.
    assert np.count_nonzero(stored != 1.0) > 50
    # Beta moved from 0.4 towards 1 with the training progress (the last update's).
    assert 0.4 < buffer.beta <= 1.0


def _fly(env: LearnedReward, actions: list[int]) -> tuple[list[float], list[float]]:
    env.reset(options={"scenario": scenario(intruders=(FAR_AWAY,))})
    learned, native = [], []
    for a in actions:
        _, r, terminated, truncated, info = env.step(a)
        learned.append(float(r))
        native.append(info["env_reward"])
        if terminated or truncated:
            break
    return learned, native


def test_the_action_change_penalty_and_the_reward_scale_by_hand():
    actions = [Action.KEEP, Action.LEFT, Action.RIGHT, Action.RIGHT, Action.KEEP]
    env = LearnedReward(ConflictEnv(1), scale=0.1, action_change_penalty=-0.5)
    learned, native = _fly(env, actions)
    # Changes at decisions 2, 3 and 5 (KEEP->LEFT, LEFT->RIGHT, RIGHT->KEEP), none at 1 or 4.
    changed = [0, 1, 1, 0, 1]
    expected = [0.1 * (r - 0.5 * c) for r, c in zip(native, changed, strict=True)]
    assert learned == pytest.approx(expected)
    # The episode restarts without a previous action.
    learned_again, native_again = _fly(env, [Action.LEFT])
    assert learned_again == pytest.approx([0.1 * native_again[0]])


def test_the_reward_options_off_leave_the_environment_unwrapped():
    env = ConflictEnv(1)
    assert learned_reward_wrapper(env, 1.0, 0.0) is env
    assert isinstance(learned_reward_wrapper(env, 0.5, 0.0), LearnedReward)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"algorithm": "qrdqn", "double_q": True}, "'qrdqn' does not support double_q"),
        ({"algorithm": "qrdqn", "dueling": True}, "does not support dueling"),
        ({"algorithm": "qrdqn", "prioritized_replay": True}, "prioritized_replay"),
        ({"algorithm": "qrdqn", "augmentation": "random_shift"}, "augmentation 'random_shift'"),
        ({"algorithm": "c51"}, "algorithm"),
        ({"augmentation": "crop"}, "augmentation"),
        ({"reward_scale": 0.0}, "reward_scale"),
        ({"reward_scale": 2.0}, "reward_scale"),
        ({"action_change_penalty": 0.1}, "action_change_penalty"),
        ({"per_alpha": 1.5}, "per_alpha"),
        ({"shift_pad": 0}, "shift_pad"),
        (
            {"prioritized_replay": True, "optimize_memory_usage": True},
            "prioritized_replay needs optimize_memory_usage: false",
        ),
    ],
)
def test_impossible_agent_options_are_refused_by_name(data, message):
    with pytest.raises(ConfigError, match=message):
        validate(AgentConfig, data, source="agent")


def test_augmentation_on_a_vector_observation_is_refused_when_params_are_validated():
    with pytest.raises(ConfigError, match=r"augmentation 'random_shift' shifts image"):
        validate(Params, {"agent": {"augmentation": "random_shift"}})
    ok = validate(Params, {"agent": {"augmentation": "random_shift"}, "train": {"models": ["cnn"]}})
    assert ok.agent.augmentation == "random_shift"


@pytest.mark.parametrize(
    ("observations", "message"),
    [
        ({"cnn": "positions"}, "observations.cnn is 'positions'"),
        ({"mlp": "ssd"}, "observations.mlp is 'ssd'"),
        ({"mlp": "polar"}, "observations.mlp"),
    ],
)
def test_each_model_reads_an_observation_it_can(observations, message):
    with pytest.raises(ConfigError, match=message):
        validate(Params, {"train": {"observations": observations}})


def test_the_new_observations_are_a_params_choice():
    p = validate(Params, {"train": {"observations": {"cnn": "ssd", "mlp": "ego_positions"}}})
    assert (p.train.observation_of("cnn"), p.train.observation_of("mlp")) == (
        "ssd",
        "ego_positions",
    )
    assert Params().train.observation_of("cnn") == "image"
