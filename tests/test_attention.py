"""The ``ssd_set`` observation and its network (the ceiling ablation's ``attention`` option):
the solution space diagram beside the set of intruders, one flat Box, read by the diagram's
CNN beside a masked transformer encoder over the intruders' slots."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from pydantic import ValidationError

from cdr.agents import build_model
from cdr.agents.dqn import load_model
from cdr.agents.networks import SET_HEADS, SET_LAYERS, SsdSetExtractor
from cdr.common.config import (
    AgentConfig,
    EnvConfig,
    Params,
    ScenarioConfig,
    TrainConfig,
    VerticalConfig,
    WorldConfig,
)
from cdr.sim.env import ConflictEnv
from cdr.sim.env.observations import EGO_INTRUDER_FEATURES, SsdSetSpace
from cdr.sim.scenarios import generate_scenarios

PARAMS = Params()
SET = generate_scenarios(6, 3, 11, ScenarioConfig(), WorldConfig())


def _fly(mode: str, steps: int = 25) -> list[np.ndarray]:
    """Fly the first scenario of SET with a fixed sequence of actions; return each obs."""
    env = ConflictEnv(3, mode, config=PARAMS.env, scenarios=SET)
    obs, _ = env.reset(options={"scenario": SET[0]})
    seen = [obs]
    for i in range(steps):
        obs, _, terminated, truncated, _ = env.step(i % 4)
        seen.append(obs)
        if terminated or truncated:
            break
    return seen


def test_the_observation_is_the_diagram_scaled_then_the_ego_positions_vector():
    joined, ssd, ego = _fly("ssd_set"), _fly("ssd"), _fly("ego_positions")
    assert len(joined) == len(ssd) == len(ego) > 5
    space = ConflictEnv(3, "ssd_set", config=PARAMS.env).observation_space
    assert isinstance(space, SsdSetSpace)
    cut = space.image_length
    assert cut == space.frames * space.size * space.size
    assert space.slot_features == len(EGO_INTRUDER_FEATURES)
    for a, s, e in zip(joined, ssd, ego, strict=True):
        assert a.dtype == np.float32 and space.contains(a)
        np.testing.assert_allclose(a[:cut], s.reshape(-1) / 255.0, rtol=0, atol=1e-7)
        np.testing.assert_array_equal(a[cut:], e)
    # Some intruder is in a slot at some decision: the set is not always empty.
    assert any(a[cut + space.own :: space.slot_features].max() == 1.0 for a in joined)


def test_the_space_names_its_layout_and_is_refused_where_it_cannot_be_read():
    a = SsdSetSpace(4, 36, 3, 8, 8)
    assert a == SsdSetSpace(4, 36, 3, 8, 8) and a != SsdSetSpace(4, 36, 3, 6, 8)
    assert a.shape == (4 * 36 * 36 + 3 + 64,)
    # The CNN reads it, the MLP does not; a 3-D world has no ssd_set.
    TrainConfig(models=["cnn"], observations={"cnn": "ssd_set"})
    with pytest.raises(ValidationError, match=r"observations\.mlp is 'ssd_set'"):
        TrainConfig(models=["mlp"], observations={"mlp": "ssd_set"})
    with pytest.raises(ValueError, match="'ssd_set' observation is 2-D only"):
        ConflictEnv(1, "ssd_set", config=EnvConfig(vertical=VerticalConfig()))


def _features(extractor: SsdSetExtractor, obs: np.ndarray) -> torch.Tensor:
    with torch.no_grad():
        return extractor(torch.as_tensor(obs).unsqueeze(0))[0]


def _with_slots(space: SsdSetSpace, rows: list[list[float]], seed: int = 0) -> np.ndarray:
    """An observation with a random diagram and target and ``rows`` in the first slots."""
    rng = np.random.default_rng(seed)
    obs = np.zeros(space.shape, dtype=np.float32)
    obs[: space.image_length + space.own] = rng.random(space.image_length + space.own)
    slots = obs[space.image_length + space.own :].reshape(space.slots, space.slot_features)
    for i, row in enumerate(rows):
        slots[i] = row
    return obs


def test_the_set_encoder_reads_the_present_intruders_as_a_set():
    torch.manual_seed(0)
    space = SsdSetSpace(4, 36, 3, 8, 8)
    net = SsdSetExtractor(space).eval()
    assert len(net.encoder.layers) == SET_LAYERS
    assert net.encoder.layers[0].self_attn.num_heads == SET_HEADS
    rng = np.random.default_rng(1)
    rows = [[1.0, *rng.uniform(-1, 1, 7)] for _ in range(3)]
    base = _features(net, _with_slots(space, rows))
    # Their order does not matter ...
    swapped = _features(net, _with_slots(space, [rows[2], rows[0], rows[1]]))
    torch.testing.assert_close(swapped, base, rtol=1e-5, atol=1e-5)
    # ... nor what an absent slot holds beside present = 0 ...
    junk = _with_slots(space, [*rows, [0.0, *rng.uniform(-1, 1, 7)]])
    torch.testing.assert_close(_features(net, junk), base, rtol=1e-5, atol=1e-5)
    # ... but each present intruder does, and so does how many there are.
    moved = [rows[0], rows[1], [1.0, *(-np.asarray(rows[2][1:]))]]
    assert not torch.allclose(_features(net, _with_slots(space, moved)), base, atol=1e-4)
    assert not torch.allclose(_features(net, _with_slots(space, rows[:2])), base, atol=1e-4)
    # No intruder at all: finite features.
    assert torch.isfinite(_features(net, _with_slots(space, []))).all()


def test_a_dqn_on_the_set_observation_trains_saves_and_loads_as_a_cnn(tmp_path: Path):
    env = ConflictEnv(3, "ssd_set", config=PARAMS.env, scenarios=SET)
    agent = AgentConfig(buffer_size=500, learning_starts=50, batch_size=16)
    model = build_model("cnn", env, agent, seed=0)
    assert isinstance(model.policy.q_net.features_extractor, SsdSetExtractor)
    model.learn(120)
    obs, _ = env.reset(options={"scenario": SET[1]})
    path = tmp_path / "model.zip"
    model.save(path)
    loaded = load_model(path, "cnn")
    assert isinstance(loaded.observation_space, SsdSetSpace)
    with torch.no_grad():
        a = model.q_net(model.policy.obs_to_tensor(obs)[0])
        b = loaded.q_net(loaded.policy.obs_to_tensor(obs)[0])
    torch.testing.assert_close(a, b)
    with pytest.raises(ValueError, match="model for cnn"):
        load_model(path, "mlp")


ROOT = Path(__file__).resolve().parents[1]


def test_the_attention_options_observation_survives_the_best_preset():
    from cdr.agents.presets import best_params
    from cdr.common.config import load_params

    option = load_params(ROOT / "studies" / "ceiling" / "params" / "attention.yaml")
    assert option.train.observations["cnn"] == "ssd_set"
    trained = best_params(option, ROOT / option.train.best_preset, "cnn")
    assert trained.train.observations["cnn"] == "ssd_set"
