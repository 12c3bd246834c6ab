"""The network extensions: the dueling head (Wang et al. 2016) and DrQ's random shift."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
import torch.nn.functional as F
from gymnasium import spaces
from hypothesis import given, settings
from hypothesis import strategies as st
from stable_baselines3 import DQN
from stable_baselines3.common.torch_layers import FlattenExtractor, NatureCNN
from torch import nn

from cdr.agents.modules import (
    DrQDQNPolicy,
    DuelingDQNPolicy,
    DuelingDrQDQNPolicy,
    DuelingQNetwork,
    RandomShift,
    ShiftedNatureCNN,
)
from cdr.agents.networks import policy_kwargs

#: Reward of each action in the bandit below: the greedy action after learning must be 2.
REWARDS = (0.0, 0.3, 1.0, 0.5)
#: Small enough that a test allocates kilobytes and trains from its 50th step on.
TINY: dict[str, Any] = {
    "buffer_size": 500,
    "learning_starts": 50,
    "batch_size": 16,
    "learning_rate": 1e-3,
    "target_update_interval": 50,
    "exploration_fraction": 0.5,
}
#: The cnn model with DrQ's shift (pad 4) in front of NatureCNN.
SHIFTED_CNN: dict[str, Any] = {
    **policy_kwargs("cnn"),
    "features_extractor_class": ShiftedNatureCNN,
    "features_extractor_kwargs": {"features_dim": 512, "pad": 4},
}
#: Smallest square input NatureCNN's convolutions accept: 36 -> 8 -> 3 -> 1.
SIDE = 36


class BanditEnv(gym.Env):
    """One-step episodes with a random observation; action ``a`` pays ``REWARDS[a]``."""

    def __init__(self, observation_space: spaces.Box) -> None:
        self.observation_space = observation_space
        self.action_space = spaces.Discrete(len(REWARDS))

    def _obs(self) -> np.ndarray:
        low, high = self.observation_space.low, self.observation_space.high
        dtype = self.observation_space.dtype
        if dtype == np.uint8:
            return self.np_random.integers(0, 256, self.observation_space.shape, dtype=np.uint8)
        return self.np_random.uniform(low, high).astype(dtype)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        return self._obs(), {}

    def step(self, action):
        return self._obs(), REWARDS[int(action)], True, False, {}


def vector_env() -> BanditEnv:
    return BanditEnv(spaces.Box(-1.0, 1.0, (6,), dtype=np.float32))


def image_env() -> BanditEnv:
    return BanditEnv(spaces.Box(0, 255, (4, SIDE, SIDE), dtype=np.uint8))


def tiny_policy(env: gym.Env, net_arch: list[int]) -> DuelingDQNPolicy:
    return DuelingDQNPolicy(
        env.observation_space,
        env.action_space,
        lambda _: 1e-3,
        net_arch=net_arch,
        features_extractor_class=FlattenExtractor,
    )


def linears(module: nn.Module) -> list[tuple[int, int]]:
    return [(m.in_features, m.out_features) for m in module.modules() if isinstance(m, nn.Linear)]


def q_values(model: DQN, obs: np.ndarray) -> torch.Tensor:
    model.policy.set_training_mode(False)
    with torch.no_grad():
        return model.q_net(model.policy.obs_to_tensor(obs)[0])


# ------------------------------------------------------------------------------------------------
# Dueling head
# ------------------------------------------------------------------------------------------------


def test_dueling_q_by_hand():
    # Features (1, 2); V = 1 + 2 = 3; A = (1, 2, 3, 0), mean 1.5; Q = 3 + A - 1.5.
    env = BanditEnv(spaces.Box(-5.0, 5.0, (2,), dtype=np.float32))
    q_net = tiny_policy(env, []).q_net
    with torch.no_grad():
        q_net.value_net[0].weight.copy_(torch.tensor([[1.0, 1.0]]))
        q_net.value_net[0].bias.zero_()
        q_net.advantage_net[0].weight.copy_(torch.tensor([[1.0, 0], [0, 1], [1, 1], [0, 0]]))
        q_net.advantage_net[0].bias.zero_()
        q = q_net(torch.tensor([[1.0, 2.0]]))
    torch.testing.assert_close(q, torch.tensor([[2.5, 3.5, 4.5, 1.5]]))
    assert q_net._predict(torch.tensor([[1.0, 2.0]])).tolist() == [2]


def test_dueling_q_is_v_plus_a_minus_mean_a_from_the_streams():
    env = vector_env()
    q_net = tiny_policy(env, [512]).q_net
    obs = torch.tensor(np.stack([env.observation_space.sample() for _ in range(5)]))
    with torch.no_grad():
        value = q_net.value_net(obs).numpy()
        advantage = q_net.advantage_net(obs).numpy()
        q = q_net(obs).numpy()
    assert value.shape == (5, 1) and advantage.shape == (5, 4)
    by_hand = np.array(
        [
            [value[i, 0] + advantage[i, a] - advantage[i].sum() / 4 for a in range(4)]
            for i in range(5)
        ]
    )
    np.testing.assert_allclose(q, by_hand, rtol=1e-5, atol=1e-6)
    np.testing.assert_array_equal(q_net._predict(obs).numpy(), advantage.argmax(axis=1))


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**16),
    obs=st.lists(st.floats(-1.0, 1.0, width=32), min_size=6, max_size=6),
)
def test_q_minus_v_averages_to_zero_over_actions(seed: int, obs: list[float]):
    torch.manual_seed(seed)
    q_net = tiny_policy(vector_env(), [512]).q_net
    x = torch.tensor([obs])
    with torch.no_grad():
        gap = q_net(x) - q_net.value_net(x)
    assert abs(gap.mean().item()) < 1e-5


def test_streams_follow_net_arch():
    cnn = DuelingDQNPolicy(
        image_env().observation_space, spaces.Discrete(4), lambda _: 1e-3, **policy_kwargs("cnn")
    )
    assert linears(cnn.q_net.value_net) == [(512, 1)]
    assert linears(cnn.q_net.advantage_net) == [(512, 4)]
    assert not hasattr(cnn.q_net, "q_net")
    mlp = tiny_policy(vector_env(), [512])
    assert linears(mlp.q_net.value_net) == [(6, 512), (512, 1)]
    assert linears(mlp.q_net.advantage_net) == [(6, 512), (512, 4)]
    assert isinstance(mlp.q_net.value_net[1], nn.ReLU)
    assert isinstance(mlp.q_net_target, DuelingQNetwork)
    online = {p.data_ptr() for p in cnn.q_net.parameters()}
    assert online.isdisjoint(p.data_ptr() for p in cnn.q_net_target.parameters())


@pytest.mark.parametrize(
    ("make_env", "kwargs", "policy"),
    [
        (vector_env, policy_kwargs("mlp"), DuelingDQNPolicy),
        (image_env, policy_kwargs("cnn"), DuelingDQNPolicy),
        (image_env, SHIFTED_CNN, DuelingDQNPolicy),
        (image_env, SHIFTED_CNN, DuelingDrQDQNPolicy),
    ],
    ids=["mlp", "cnn", "shifted-cnn", "shifted-cnn-drq"],
)
def test_dueling_dqn_learns_best_arm_and_round_trips(make_env, kwargs, policy, tmp_path: Path):
    env = make_env()
    model = DQN(policy, env, policy_kwargs=kwargs, seed=0, device="cpu", **TINY)
    model.learn(400)
    obs = np.stack([env.observation_space.sample() for _ in range(8)])
    actions, _ = model.predict(obs, deterministic=True)
    assert actions.tolist() == [2] * 8
    # Q(best arm) approaches its reward, 1, from an initial value near 0.
    assert q_values(model, obs)[:, 2].mean().item() == pytest.approx(1.0, abs=0.3)

    model.save(tmp_path / "dueling.zip")
    loaded = DQN.load(tmp_path / "dueling.zip", device="cpu")
    assert type(loaded.policy) is policy
    assert type(loaded.q_net.features_extractor) is kwargs["features_extractor_class"]
    torch.testing.assert_close(q_values(loaded, obs), q_values(model, obs), rtol=0, atol=0)


# ------------------------------------------------------------------------------------------------
# Random shift
# ------------------------------------------------------------------------------------------------


def crop(padded: torch.Tensor, dy: int, dx: int, height: int, width: int) -> torch.Tensor:
    return padded[..., dy : dy + height, dx : dx + width]


def find_offset(sample: torch.Tensor, image: torch.Tensor, pad: int) -> tuple[int, int] | None:
    """Return the (dy, dx) at which the replicate-padded ``image`` crops to ``sample``."""
    padded = F.pad(image[None], (pad,) * 4, mode="replicate")[0]
    height, width = image.shape[-2:]
    for dy in range(2 * pad + 1):
        for dx in range(2 * pad + 1):
            if torch.equal(crop(padded, dy, dx, height, width), sample):
                return dy, dx
    return None


def test_crop_of_replicate_padding_by_hand():
    image = torch.arange(1.0, 10.0).reshape(1, 1, 3, 3)  # rows 1 2 3 / 4 5 6 / 7 8 9
    padded = F.pad(image, (1,) * 4, mode="replicate")
    assert crop(padded, 0, 0, 3, 3)[0, 0].tolist() == [[1, 1, 2], [1, 1, 2], [4, 4, 5]]
    assert crop(padded, 2, 2, 3, 3)[0, 0].tolist() == [[5, 6, 6], [8, 9, 9], [8, 9, 9]]
    assert crop(padded, 1, 1, 3, 3).equal(image)


def test_negative_pad_is_refused():
    with pytest.raises(ValueError, match="pad"):
        RandomShift(pad=-1)


def test_batch_must_be_four_dimensional():
    with pytest.raises(ValueError, match=r"\(3, 8, 8\)"):
        RandomShift().train()(torch.zeros(3, 8, 8))


def test_eval_mode_and_pad_zero_are_identity():
    images = torch.rand(8, 4, 12, 12)
    assert RandomShift(pad=4).eval()(images).equal(images)
    assert RandomShift(pad=0).train()(images).equal(images)


@settings(max_examples=20, deadline=None)
@given(
    pad=st.integers(1, 4),
    seed=st.integers(0, 2**16),
    height=st.integers(1, 10),
    width=st.integers(1, 10),
)
def test_every_sample_is_a_shifted_crop(pad: int, seed: int, height: int, width: int):
    torch.manual_seed(seed)
    images = torch.rand(6, 3, height, width)
    shifted = RandomShift(pad).train()(images)
    assert shifted.shape == images.shape and shifted.dtype == images.dtype
    for sample, image in zip(shifted, images, strict=True):
        assert find_offset(sample, image, pad) is not None


def test_samples_get_independent_offsets():
    torch.manual_seed(0)
    images = torch.rand(64, 4, 16, 16)
    shifted = RandomShift(pad=4).train()(images)
    offsets = [find_offset(s, x, 4) for s, x in zip(shifted, images, strict=True)]
    assert None not in offsets
    # 64 draws from 9 x 9 = 81 offsets give about 81 * (1 - (80/81)^64) = 44 distinct ones.
    assert len(set(offsets)) >= 30
    assert {dy for dy, _ in offsets} == set(range(9))
    assert {dx for _, dx in offsets} == set(range(9))


def test_same_seed_same_shift():
    images = torch.rand(32, 4, 20, 20)
    shift = RandomShift(pad=4).train()
    torch.manual_seed(7)
    first = shift(images)
    torch.manual_seed(7)
    assert shift(images).equal(first)
    torch.manual_seed(8)
    assert not shift(images).equal(first)


def test_shifted_cnn_in_eval_mode_is_nature_cnn():
    space = image_env().observation_space
    shifted = ShiftedNatureCNN(space, features_dim=512, pad=4)
    nature = NatureCNN(space, features_dim=512)
    nature.load_state_dict(shifted.state_dict())  # the shift adds no parameters
    images = torch.rand(5, 4, SIDE, SIDE)
    with torch.no_grad():
        assert shifted.eval()(images).equal(nature.eval()(images))
        torch.manual_seed(3)
        features = shifted.train()(images)
        torch.manual_seed(3)
        by_hand = nature(RandomShift(4).train()(images))
    assert features.equal(by_hand)
    assert not features.equal(nature(images))


@pytest.mark.parametrize(
    ("policy", "target_shifted"), [("CnnPolicy", False), (DrQDQNPolicy, True)], ids=["sb3", "drq"]
)
def test_which_batches_dqn_shifts(policy, target_shifted: bool):
    """SB3's DQNPolicy leaves the target in eval mode (raw frames); DrQDQNPolicy shifts it too."""
    model = DQN(policy, image_env(), policy_kwargs=SHIFTED_CNN, seed=0, device="cpu", **TINY)
    calls: dict[str, list[tuple[int, bool]]] = {"online": [], "target": []}

    def record(name: str):
        def hook(module: nn.Module, inputs: tuple[torch.Tensor], output: torch.Tensor) -> None:
            calls[name].append((output.shape[0], not output.equal(inputs[0])))

        return hook

    model.q_net.features_extractor.shift.register_forward_hook(record("online"))
    model.q_net_target.features_extractor.shift.register_forward_hook(record("target"))
    model.learn(80)
    batch = TINY["batch_size"]
    # Acting (one env, so batches of 1) sees the frames unshifted ...
    assert {shifted for size, shifted in calls["online"] if size == 1} == {False}
    # ... each gradient step shifts the online batch, and the target's only under DrQDQNPolicy.
    assert {shifted for size, shifted in calls["online"] if size == batch} == {True}
    # DQN's rollouts of train_freq = 4 steps end at steps 4, 8, ..., 80; the eight after
    # learning_starts = 50 (52, ..., 80) each end with one gradient step.
    assert len(calls["target"]) == 8
    assert set(calls["target"]) == {(batch, target_shifted)}
