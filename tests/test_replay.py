"""The prioritized replay buffer: P(i), the IS weights, sampling, n-step returns, pickling."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
import torch
from gymnasium import spaces
from hypothesis import given, settings
from hypothesis import strategies as st
from stable_baselines3 import DQN
from stable_baselines3.common.buffers import NStepReplayBuffer

from cdr.agents.replay import PrioritizedReplayBuffer, PrioritizedReplayBufferSamples

OBS_SPACE = spaces.Box(low=-10.0, high=10.0, shape=(3,), dtype=np.float32)
ACTION_SPACE = spaces.Discrete(4)

#: With alpha = 0.5 and epsilon = 0.5 these TD errors give priorities 1, 4, 9, 16, so
#: p^alpha = 1, 2, 3, 4 and P = 0.1, 0.2, 0.3, 0.4.
TD_ERRORS = np.array([0.5, 3.5, 8.5, 15.5])
HAND_P = np.array([0.1, 0.2, 0.3, 0.4])
#: beta = 0.5: w_i / max_j w_j = (P(i) / P_min)^-0.5 = 1, 1/sqrt(2), 1/sqrt(3), 1/2.
HAND_W = np.array([1.0, 1 / math.sqrt(2), 1 / math.sqrt(3), 0.5])


def seed_numpy(seed: int) -> None:
    """Seed numpy's global generator, the one the buffer draws from (as SB3's buffers do)."""
    np.random.seed(seed)  # noqa: NPY002


def make_buffer(buffer_size: int = 10, **kwargs) -> PrioritizedReplayBuffer:
    return PrioritizedReplayBuffer(buffer_size, OBS_SPACE, ACTION_SPACE, device="cpu", **kwargs)


def fill(buffer, rewards, dones=None) -> None:
    """Add one transition per reward: observation ``[t, t, t]``, action ``t % 4``."""
    dones = dones if dones is not None else [False] * len(rewards)
    for t, (reward, done) in enumerate(zip(rewards, dones, strict=True)):
        obs = np.full((1, 3), t, dtype=np.float32)
        buffer.add(obs, obs + 1, np.array([t % 4]), np.array([reward]), np.array([done]), [{}])


@pytest.fixture
def four() -> PrioritizedReplayBuffer:
    """Return a 4-transition buffer (of 10 slots) with priorities 1, 4, 9, 16."""
    buffer = make_buffer(alpha=0.5, beta=0.5, epsilon=0.5)
    fill(buffer, [0.0, 0.0, 0.0, 0.0])
    buffer.update_priorities(np.arange(4), TD_ERRORS)
    return buffer


# ------------------------------------------------------------------------------------------------
# P(i) and the importance-sampling weights
# ------------------------------------------------------------------------------------------------


def test_probabilities_and_weights_match_hand_computation(four):
    np.testing.assert_allclose(four.priorities[:4], [1.0, 4.0, 9.0, 16.0])
    np.testing.assert_allclose(four.probabilities(), HAND_P)
    np.testing.assert_allclose(four.weights(np.arange(4)), HAND_W)


def test_sampled_weights_and_indices_match_hand_computation(four):
    seed_numpy(0)
    batch = four.sample(64)
    assert isinstance(batch, PrioritizedReplayBufferSamples)
    assert batch.indices.dtype == np.int64
    assert batch.indices.shape == (64,)
    assert batch.weights.shape == (64, 1)
    assert batch.weights.dtype == torch.float32
    np.testing.assert_allclose(batch.weights[:, 0].numpy(), HAND_W[batch.indices], rtol=1e-6)
    # The stored observation of transition t is [t, t, t]: the rows are those of the indices.
    np.testing.assert_array_equal(batch.observations[:, 0].numpy(), batch.indices)


def test_beta_one_gives_weights_proportional_to_one_over_p(four):
    four.beta = 1.0
    # (P(i) / 0.1)^-1 = 1, 1/2, 1/3, 1/4.
    np.testing.assert_allclose(four.weights(np.arange(4)), [1.0, 0.5, 1 / 3, 0.25])


def test_beta_zero_gives_unit_weights(four):
    four.beta = 0.0
    np.testing.assert_allclose(four.weights(np.arange(4)), [1.0, 1.0, 1.0, 1.0])


def test_sampling_frequencies_follow_p_to_the_alpha(four):
    seed_numpy(1)
    n = 200_000
    counts = np.bincount(four.sample(n).indices, minlength=10)
    # Standard error of a frequency near 0.4 is sqrt(0.24 / n) = 0.0011: 0.006 is over 5 of them.
    np.testing.assert_allclose(counts[:4] / n, HAND_P, atol=0.006)
    assert counts[4:].sum() == 0, "sampled a slot that holds no transition"


def test_alpha_zero_samples_uniformly_with_unit_weights():
    buffer = make_buffer(alpha=0.0, beta=0.4)
    fill(buffer, [0.0] * 4)
    buffer.update_priorities(np.arange(4), TD_ERRORS)
    np.testing.assert_allclose(buffer.probabilities(), [0.25] * 4)
    seed_numpy(2)
    batch = buffer.sample(100_000)
    np.testing.assert_allclose(np.bincount(batch.indices) / 100_000, [0.25] * 4, atol=0.006)
    np.testing.assert_allclose(batch.weights.numpy(), 1.0)


@settings(max_examples=50, deadline=None)
@given(
    errors=st.lists(
        st.floats(min_value=-100, max_value=100, allow_nan=False), min_size=1, max_size=12
    ),
    alpha=st.floats(min_value=0.0, max_value=2.0),
    beta=st.floats(min_value=0.0, max_value=1.0),
)
def test_probabilities_and_weights_property(errors, alpha, beta):
    epsilon = 1e-3
    buffer = make_buffer(buffer_size=12, alpha=alpha, beta=beta, epsilon=epsilon)
    fill(buffer, [0.0] * len(errors))
    buffer.update_priorities(np.arange(len(errors)), np.array(errors))
    scaled = (np.abs(errors) + epsilon) ** alpha
    expected_p = scaled / scaled.sum()
    np.testing.assert_allclose(buffer.probabilities(), expected_p, rtol=1e-9)
    weights = buffer.weights(np.arange(len(errors)))
    np.testing.assert_allclose(
        weights,
        (len(errors) * expected_p) ** -beta / (len(errors) * expected_p.min()) ** -beta,
        rtol=1e-9,
    )
    # The least likely transition has weight 1; none has more.
    assert weights[np.argmin(expected_p)] == pytest.approx(1.0)
    assert weights.max() <= 1.0 + 1e-12


# ------------------------------------------------------------------------------------------------
# Priorities of new transitions, updates, the stored range
# ------------------------------------------------------------------------------------------------


def test_new_transitions_get_max_priority():
    buffer = make_buffer(epsilon=0.5)
    fill(buffer, [0.0, 0.0])
    np.testing.assert_array_equal(buffer.priorities[:2], [1.0, 1.0])
    buffer.update_priorities(np.array([0, 1]), np.array([-7.5, 0.0]))  # priorities 8, 0.5
    assert buffer.max_priority == 8.0
    fill(buffer, [0.0])
    assert buffer.priorities[2] == 8.0
    # The max is the largest priority ever set, even when that transition is lowered again.
    buffer.update_priorities(np.array([0]), np.array([0.0]))
    fill(buffer, [0.0])
    assert buffer.priorities[3] == 8.0


def test_update_priorities_changes_what_is_sampled():
    buffer = make_buffer(alpha=1.0, epsilon=1e-6)
    fill(buffer, [0.0] * 4)
    seed_numpy(3)
    before = np.bincount(buffer.sample(4000).indices, minlength=4)
    assert before.min() > 900, "equal priorities sample about 1000 of each"
    buffer.update_priorities(np.arange(4), torch.tensor([0.0, 0.0, 1.0, 0.0]))
    # P(2) = (1 + 1e-6) / (1 + 4e-6): index 2 all but always.
    after = np.bincount(buffer.sample(4000).indices, minlength=4)
    assert after[2] == 4000


def test_overwritten_slot_gets_max_priority_and_full_buffer_samples_every_slot():
    buffer = make_buffer(buffer_size=4, alpha=1.0, epsilon=0.5)
    fill(buffer, [0.0] * 4)
    assert buffer.full
    buffer.update_priorities(np.arange(4), np.array([0.5, 0.5, 0.5, 2.5]))  # 1, 1, 1, 3
    fill(buffer, [0.0])  # overwrites slot 0 with the max priority, 3
    np.testing.assert_allclose(buffer.probabilities(), [3 / 8, 1 / 8, 1 / 8, 3 / 8])
    seed_numpy(4)
    assert set(buffer.sample(2000).indices) == {0, 1, 2, 3}


def test_sampling_resumes_from_numpys_global_state(four):
    seed_numpy(5)
    state = np.random.get_state()  # noqa: NPY002
    first = four.sample(32).indices
    np.random.set_state(state)  # noqa: NPY002
    np.testing.assert_array_equal(four.sample(32).indices, first)


def test_reset_forgets_priorities(four):
    four.reset()
    assert four.size() == 0
    assert four.max_priority == 1.0
    np.testing.assert_array_equal(four.priorities, 0.0)


# ------------------------------------------------------------------------------------------------
# n-step returns
# ------------------------------------------------------------------------------------------------


def test_n_step_returns_and_discounts_match_hand_and_parent():
    # gamma = 0.5, episode ends at t = 3; the last stored transition (t = 5) is cut as truncated.
    rewards = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0]
    dones = [False, False, False, True, False, False]
    kwargs = {"n_steps": 3, "gamma": 0.5}
    buffer = make_buffer(**kwargs)
    fill(buffer, rewards, dones)
    parent = NStepReplayBuffer(10, OBS_SPACE, ACTION_SPACE, device="cpu", **kwargs)
    fill(parent, rewards, dones)

    seed_numpy(6)
    batch = buffer.sample(300)
    assert set(batch.indices) == set(range(6))
    # t: (n-step return, discount of the bootstrap, done)
    hand = {
        0: (1 + 0.5 * 2 + 0.25 * 4, 0.125, 0.0),
        1: (2 + 0.5 * 4 + 0.25 * 8, 0.125, 1.0),
        2: (4 + 0.5 * 8, 0.25, 1.0),
        3: (8, 0.5, 1.0),
        4: (16 + 0.5 * 32, 0.25, 0.0),
        5: (32, 0.5, 0.0),
    }
    expected = np.array([hand[int(t)] for t in batch.indices])
    np.testing.assert_allclose(batch.rewards[:, 0].numpy(), expected[:, 0])
    np.testing.assert_allclose(batch.discounts[:, 0].numpy(), expected[:, 1])
    np.testing.assert_allclose(batch.dones[:, 0].numpy(), expected[:, 2])

    reference = parent._get_samples(batch.indices)
    for field in ("observations", "actions", "next_observations", "dones", "rewards", "discounts"):
        torch.testing.assert_close(getattr(batch, field), getattr(reference, field))


# ------------------------------------------------------------------------------------------------
# Pickling and SB3's DQN
# ------------------------------------------------------------------------------------------------


def test_pickle_round_trip_keeps_priorities(four):
    four.update_priorities(np.array([1]), np.array([99.5]))  # priority 100, the new max
    restored = pickle.loads(pickle.dumps(four))
    np.testing.assert_array_equal(restored.priorities, four.priorities)
    assert restored.max_priority == 100.0
    assert (restored.alpha, restored.beta, restored.epsilon) == (0.5, 0.5, 0.5)
    seed_numpy(7)
    expected = four.sample(16).indices
    seed_numpy(7)
    np.testing.assert_array_equal(restored.sample(16).indices, expected)


def test_dqn_trains_and_saves_with_the_buffer(tmp_path):
    kwargs = {"n_steps": 3, "gamma": 0.9, "alpha": 0.6, "beta": 0.4}
    model = DQN(
        "MlpPolicy",
        "CartPole-v1",
        gamma=0.9,
        buffer_size=100,
        learning_starts=10,
        batch_size=8,
        replay_buffer_class=PrioritizedReplayBuffer,
        replay_buffer_kwargs=kwargs,
        device="cpu",
        seed=0,
    )
    model.learn(40)
    assert isinstance(model.replay_buffer, PrioritizedReplayBuffer)
    assert model.replay_buffer.size() == 40
    model.replay_buffer.update_priorities(np.array([3]), np.array([4.0]))
    model.save_replay_buffer(tmp_path / "buffer.pkl")
    model.replay_buffer = None
    model.load_replay_buffer(tmp_path / "buffer.pkl")
    assert model.replay_buffer.priorities[3] == pytest.approx(4.0 + 1e-6)
    assert model.replay_buffer.max_priority == pytest.approx(4.0 + 1e-6)


# ------------------------------------------------------------------------------------------------
# Refusals
# ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n_envs": 2}, r"n_envs must be 1.*got 2"),
        ({"optimize_memory_usage": True, "handle_timeout_termination": False}, "optimize_memory"),
        ({"alpha": -0.1}, r"alpha must be >= 0, got -0.1"),
        ({"beta": 1.5}, r"beta must be in \[0, 1\], got 1.5"),
        ({"beta": -0.1}, r"beta must be in \[0, 1\], got -0.1"),
        ({"epsilon": 0.0}, r"epsilon must be > 0, got 0.0"),
        ({"epsilon": -1e-6}, r"epsilon must be > 0"),
    ],
)
def test_refuses_unsupported_parameters(kwargs, message):
    with pytest.raises(ValueError, match=message):
        make_buffer(**kwargs)


def test_refuses_bad_updates_and_empty_sample(four):
    with pytest.raises(ValueError, match="one value per index"):
        four.update_priorities(np.arange(4), np.zeros(3))
    with pytest.raises(ValueError, match=r"indices must be stored positions in \[0, 4\)"):
        four.update_priorities(np.array([4]), np.zeros(1))
    with pytest.raises(ValueError, match="td_errors must be finite"):
        four.update_priorities(np.array([0]), np.array([np.nan]))
    with pytest.raises(ValueError, match="empty"):
        make_buffer().sample(4)
