"""A teacher's episodes in DQN's replay buffer with DQfD's large-margin loss
(``train.demonstrations``, :mod:`cdr.learn.demonstrations`,
:class:`cdr.agents.replay.DemonstrationReplayBuffer`; the ceiling's ``demonstrations`` option)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml
from gymnasium import spaces
from pydantic import ValidationError
from tiny_profile import cdr, isolated_mlflow, ok, write_params

from cdr.agents import build_model
from cdr.agents.dqn import large_margin_loss
from cdr.agents.replay import DemonstrationReplayBuffer
from cdr.common.config import (
    AgentConfig,
    DemonstrationsConfig,
    Params,
    PretrainConfig,
    ScenarioConfig,
    WorldConfig,
)
from cdr.learn.demonstrations import (
    add_demonstrations,
    demonstrate,
    pretrain_on_demonstrations,
)
from cdr.learn.evaluation import run_episodes
from cdr.learn.pretrain import accuracy, demonstrations, teacher_transitions
from cdr.sim.baselines import make_baseline
from cdr.sim.env import ConflictEnv
from cdr.sim.scenarios import generate_scenarios

PARAMS = Params()
SET = generate_scenarios(24, 2, 5, ScenarioConfig(), WorldConfig())
AGENT = AgentConfig(learning_starts=10)


def _on(**cfg) -> Params:
    params = PARAMS.model_copy(deep=True)
    params.train.demonstrations = DemonstrationsConfig(**cfg)
    return params


def _model(observation: str = "positions", seed: int = 0, model: str = "mlp", **cfg):
    env = ConflictEnv(2, observation, config=PARAMS.env, scenarios=SET)
    return build_model(model, env, AGENT, seed=seed, demonstrations=DemonstrationsConfig(**cfg))


# The large-margin loss ------------------------------------------------------------------------


def test_the_large_margin_loss_is_dqfds_on_the_demonstrations_only():
    q = torch.tensor([[1.0, 2.0, 0.0], [1.0, 2.0, 0.0], [5.0, 0.0, 0.0]])
    actions = torch.tensor([[0], [1], [1]])
    # Row 0: max(1 + 0, 2 + 0.8, 0 + 0.8) - 1 = 1.8; row 1 (the teacher's action is the
    # greedy one by more than the margin): max(1.8, 2, 0.8) - 2 = 0; row 2 is the agent's own.
    loss = large_margin_loss(q, actions, torch.tensor([[1.0], [1.0], [0.0]]), 0.8)
    assert loss.item() == pytest.approx((1.8 + 0.0) / 2)
    assert large_margin_loss(q, actions, torch.zeros(3, 1), 0.8).item() == 0.0
    # Never negative: the teacher's own action's term is its value itself.
    random_q = torch.randn(64, 4)
    per = large_margin_loss(random_q, torch.randint(0, 4, (64, 1)), torch.ones(64, 1), 0.5)
    assert per.item() >= 0.0


# The buffer ---------------------------------------------------------------------------------


def _buffer(n_steps: int = 3, gamma: float = 0.5) -> DemonstrationReplayBuffer:
    box = spaces.Box(-1e3, 1e3, (1,), np.float32)
    return DemonstrationReplayBuffer(
        100, box, spaces.Discrete(3), device="cpu", n_steps=n_steps, gamma=gamma
    )


def _episodes(lengths: list[int]) -> dict[str, np.ndarray]:
    """Transitions of episodes of ``lengths``, the observation its row number, reward 1."""
    n = sum(lengths)
    ends = np.cumsum(lengths) - 1
    terminated = np.zeros(n, dtype=bool)
    terminated[ends] = True
    obs = np.arange(n, dtype=np.float32).reshape(-1, 1)
    return {
        "observations": obs,
        "next_observations": obs + 1,
        "actions": np.arange(n) % 3,
        "rewards": np.ones(n, dtype=np.float32),
        "terminated": terminated,
        "truncated": np.zeros(n, dtype=bool),
    }


def test_demonstrations_are_kept_apart_and_their_returns_stop_at_their_episodes_end():
    buffer = _buffer()
    buffer.add_demonstrations(**_episodes([4, 2]))
    assert buffer.demonstration_count() == 6 and buffer.size() == 0
    buffer.demonstrations_only = True
    np.random.seed(0)  # noqa: NPY002
    batch = buffer.sample(200)
    assert torch.all(batch.is_demo == 1.0)
    rows = batch.observations.flatten().long()
    # Row 2 is two steps from its episode's end: 1 + 0.5 (then terminal), discount 0.5 ** 2;
    # row 4 starts a two-step episode; row 0 has a full 3-step return, 1 + 0.5 + 0.25.
    expected = {0: (1.75, 0.125, 0.0), 2: (1.5, 0.25, 1.0), 4: (1.5, 0.25, 1.0)}
    for row, (ret, discount, done) in expected.items():
        at = torch.nonzero(rows == row).flatten()
        assert len(at) > 0
        assert torch.allclose(batch.rewards[at], torch.tensor(ret))
        assert torch.allclose(batch.discounts[at], torch.tensor(discount))
        assert torch.all(batch.dones[at] == done)


def test_a_batch_draws_over_the_agents_transitions_and_the_demonstrations_together():
    buffer = _buffer(n_steps=1)
    buffer.add_demonstrations(**_episodes([10] * 3))  # 30 demonstrations
    for i in range(10):  # 10 of the agent's own, observations 1000 + i
        obs = np.array([[1000.0 + i]], dtype=np.float32)
        buffer.add(obs, obs + 1, np.array([[0]]), np.array([0.0]), np.array([i == 9]), [{}])
    np.random.seed(1)  # noqa: NPY002
    batch = buffer.sample(4000)
    demo = batch.is_demo.flatten() == 1.0
    assert torch.all((batch.observations.flatten() >= 1000) == ~demo)  # the mark is right
    assert demo.float().mean().item() == pytest.approx(0.75, abs=0.03)  # 30 of 40, uniformly
    with pytest.raises(ValueError, match="empty DemonstrationReplayBuffer"):
        _buffer().sample(8)


def test_bad_demonstrations_are_refused_by_name():
    episodes = _episodes([3])
    with pytest.raises(ValueError, match="the last demonstration must end its episode"):
        _buffer().add_demonstrations(**{**episodes, "terminated": np.zeros(3, dtype=bool)})
    with pytest.raises(ValueError, match="one row per transition"):
        _buffer().add_demonstrations(**{**episodes, "rewards": np.ones(2, dtype=np.float32)})
    for bad in ({"margin": 0.0}, {"weight": -1.0}, {"n_envs": 2}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            DemonstrationReplayBuffer(
                10, spaces.Box(0, 1, (1,)), spaces.Discrete(2), device="cpu", **bad
            )


# The teacher's transitions, the pre-training, the run ------------------------------------


def _transitions():
    """The planner's transitions on SET with the agent's learned reward."""
    return teacher_transitions(
        SET, 2, "positions", PARAMS, "planner", AGENT.reward_scale, AGENT.action_change_penalty
    )


def test_the_transitions_are_the_teachers_own_episodes_as_the_agent_would_store_them():
    demos = _transitions()
    flown = run_episodes(
        make_baseline("planner", PARAMS.env.world), SET, "positions", PARAMS.env, n_envs=1
    )
    assert len(demos) == int(flown["decisions"].sum())
    assert demos.successes == int(flown["success"].sum()) and demos.episodes == len(SET)
    ends = demos.terminated | demos.truncated
    assert int(ends.sum()) == len(SET) and ends[-1]
    # Within an episode each transition's next observation is the next one's observation.
    inside = ~ends[:-1]
    np.testing.assert_array_equal(
        demos.next_observations[:-1][inside], demos.observations[1:][inside]
    )
    # The decisions are behaviour cloning's, the same teacher on the same scenarios.
    cloned = demonstrations(SET, 2, "positions", PARAMS, "planner")
    np.testing.assert_array_equal(demos.actions, cloned.actions)
    np.testing.assert_array_equal(demos.observations, cloned.observations)


def test_pretraining_on_the_demonstrations_learns_the_teachers_actions():
    model = _model()
    demos = _transitions()
    add_demonstrations(model, demos)
    before = accuracy(model, demos.decisions)
    losses = pretrain_on_demonstrations(model, 400)
    after = accuracy(model, demos.decisions)
    majority = np.bincount(demos.actions).max() / len(demos)
    assert after > before + 0.1 and after > majority
    assert np.mean(losses[-50:]) < np.mean(losses[:50])
    for mine, target in zip(model.q_net.parameters(), model.q_net_target.parameters(), strict=True):
        assert torch.equal(mine, target)  # synced at the end
    assert model.replay_buffer.demonstrations_only is False


def test_demonstrating_is_reproducible_with_a_seed():
    results = []
    for _ in range(2):
        np.random.seed(3)  # noqa: NPY002
        torch.manual_seed(3)
        model = _model(seed=3, pretrain_updates=20)
        done = demonstrate(model, SET.head(4), 2, "positions", _on(pretrain_updates=20), AGENT)
        results.append((done, [p.detach().clone() for p in model.q_net.parameters()]))
    (a, pa), (b, pb) = results
    drop = {"teacher_seconds", "pretrain_seconds"}
    assert {k: v for k, v in a.items() if k not in drop} == {
        k: v for k, v in b.items() if k not in drop
    }
    assert all(torch.equal(x, y) for x, y in zip(pa, pb, strict=True))


def test_a_cnn_on_the_ssd_learns_from_demonstrations_too():
    model = _model("ssd", model="cnn", pretrain_updates=3)
    done = demonstrate(model, SET.head(3), 2, "ssd", _on(pretrain_updates=3), AGENT)
    assert done["demonstrations"] == model.replay_buffer.demonstration_count() > 0
    assert 0.0 <= done["accuracy_after"] <= 1.0


def test_bad_demonstrations_settings_are_refused_by_name():
    for bad in ({"scenarios": 0}, {"margin": 0.0}, {"weight": -0.1}, {"pretrain_updates": -1},
                {"teacher": "oracle"}):  # fmt: skip
        with pytest.raises(ValidationError, match=next(iter(bad))):
            DemonstrationsConfig(**bad)
    env = ConflictEnv(2, "positions", config=PARAMS.env, scenarios=SET)
    for agent in (AgentConfig(algorithm="qrdqn"), AgentConfig(prioritized_replay=True)):
        with pytest.raises(ValueError, match=r"train\.demonstrations .* needs agent\.algorithm"):
            build_model("mlp", env, agent, seed=0, demonstrations=DemonstrationsConfig())
    plain = build_model("mlp", env, AGENT, seed=0)
    with pytest.raises(ValueError, match="needs a DQN built with its DemonstrationReplayBuffer"):
        demonstrate(plain, SET, 2, "positions", _on(), AGENT)
    with pytest.raises(ValueError, match=r"train\.demonstrations is not set"):
        demonstrate(_model(), SET, 2, "positions", PARAMS, AGENT)


def _run(tmp_path: Path, name: str, **train) -> Path:
    """Train a tiny MLP run of 300 steps with ``train`` over the tiny profile's; return it."""
    params = write_params(tmp_path, train={"timesteps": 300})
    if not (tmp_path / "data").exists():
        ok(cdr("generate", "--params", params))
    data = yaml.safe_load(params.read_text())
    data["train"].update(train)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "runs" / name
    ok(cdr("train", "--model", "mlp", "--intruders", 1, "--out", out, "--params", path))
    return out


def test_a_run_with_demonstrations_trains_and_its_summary_says_what_was_kept(tmp_path: Path):
    with isolated_mlflow(tmp_path):
        run = _run(tmp_path, "dqfd", demonstrations={"scenarios": 6, "pretrain_updates": 30})
    summary = json.loads((run / "summary.json").read_text())
    done = summary["demonstrations"]
    assert done["teacher"] == "planner" and done["scenarios"] == 6
    assert done["demonstrations"] >= 6 and 0.0 <= done["teacher_success_rate"] <= 1.0
    assert done["pretrain_updates"] == 30 and done["pretrain_loss_first"] is not None
    assert summary["timesteps_trained"] == 300
    assert not (run / "checkpoint").exists()


def test_a_run_refuses_demonstrations_beside_pretraining_or_without_the_buffers_checkpoint(
    tmp_path: Path,
):
    params = write_params(tmp_path, train={"timesteps": 300})
    ok(cdr("generate", "--params", params))
    data = yaml.safe_load(params.read_text())
    cases = {
        "both": ({"demonstrations": {}, "pretrain": PretrainConfig().model_dump()},
                 "train.demonstrations and train.pretrain are both set"),
        "unkept": ({"demonstrations": {}, "checkpoint_replay_buffer": False},
                   "set train.checkpoint_replay_buffer"),
    }  # fmt: skip
    for name, (train, message) in cases.items():
        path = tmp_path / f"{name}.yaml"
        path.write_text(yaml.safe_dump({**data, "train": {**data["train"], **train}}))
        out = tmp_path / "runs" / name
        result = cdr("train", "--model", "mlp", "--intruders", 1, "--out", out, "--params", path)
        assert result.exit_code != 0 and message in result.output
        assert not out.exists()
