"""Behaviour-cloning pre-training on a geometric teacher (``train.pretrain``,
:mod:`cdr.learn.pretrain`; the ceiling ablation's ``pretrain`` option)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml
from pydantic import ValidationError
from tiny_profile import cdr, isolated_mlflow, ok, write_params

from cdr.agents import build_model
from cdr.common.config import AgentConfig, Params, PretrainConfig, ScenarioConfig, WorldConfig
from cdr.learn.evaluation import run_episodes
from cdr.learn.pretrain import accuracy, behaviour_clone, demonstrations, pretrain
from cdr.sim.baselines import make_baseline
from cdr.sim.env import ConflictEnv
from cdr.sim.scenarios import generate_scenarios

PARAMS = Params()
SET = generate_scenarios(24, 2, 5, ScenarioConfig(), WorldConfig())


def _model(model: str = "mlp", observation: str = "positions", seed: int = 0, **agent):
    env = ConflictEnv(2, observation, config=PARAMS.env, scenarios=SET)
    return build_model(model, env, AgentConfig(learning_starts=10, **agent), seed=seed)


def test_the_demonstrations_are_the_teachers_own_episodes():
    """Every decision the teacher takes in the flown episodes is one demonstration, with the
    agent's observation of that decision, and its successes are the evaluation's."""
    demos = demonstrations(SET, 2, "positions", PARAMS, "planner")
    flown = run_episodes(
        make_baseline("planner", PARAMS.env.world), SET, "positions", PARAMS.env, n_envs=1
    )
    assert len(demos) == int(flown["decisions"].sum())
    assert demos.successes == int(flown["success"].sum()) and demos.episodes == len(SET)
    env = ConflictEnv(2, "positions", config=PARAMS.env, scenarios=SET)
    first, _ = env.reset(options={"scenario": SET[0]})
    np.testing.assert_array_equal(demos.observations[0], first)
    assert demos.observations.shape[1:] == env.observation_space.shape
    assert set(np.unique(demos.actions)) <= set(range(env.action_space.n))


def test_cloning_learns_the_teachers_actions_and_sets_the_target_network():
    demos = demonstrations(SET, 2, "positions", PARAMS, "planner")
    model = _model()
    cfg = PretrainConfig(epochs=40, batch_size=32, learning_rate=3e-3)
    done = behaviour_clone(model, demos, cfg, seed=0)
    majority = np.bincount(demos.actions).max() / len(demos)
    # It learns: it agrees with the teacher more than it did, and more than always answering
    # the teacher's commonest action would.
    assert done["accuracy_after"] == accuracy(model, demos)
    assert done["accuracy_after"] > done["accuracy_before"] + 0.1
    assert done["accuracy_after"] > majority
    assert done["loss_per_epoch"][-1] < done["loss_per_epoch"][0]
    for mine, target in zip(model.q_net.parameters(), model.q_net_target.parameters(), strict=True):
        assert torch.equal(mine, target)


def test_cloning_is_reproducible_with_a_seed():
    demos = demonstrations(SET.head(6), 2, "positions", PARAMS, "planner")
    cfg = PretrainConfig(epochs=3)
    a, b = _model(), _model()
    assert behaviour_clone(a, demos, cfg, seed=4) == behaviour_clone(b, demos, cfg, seed=4)
    for x, y in zip(a.q_net.parameters(), b.q_net.parameters(), strict=True):
        assert torch.equal(x, y)


def test_a_cnn_on_the_ssd_clones_too():
    demos = demonstrations(SET.head(4), 2, "ssd", PARAMS, "mvp_turn")
    model = _model("cnn", "ssd")
    done = behaviour_clone(model, demos, PretrainConfig(epochs=2), seed=0)
    assert 0.0 <= done["accuracy_after"] <= 1.0 and len(done["loss_per_epoch"]) == 2


def test_bad_pretrain_settings_are_refused_by_name():
    for bad in ({"scenarios": 0}, {"epochs": 0}, {"learning_rate": 0.0}, {"teacher": "oracle"}):
        with pytest.raises(ValidationError, match=next(iter(bad))):
            PretrainConfig(**bad)
    with pytest.raises(ValueError, match=r"train\.pretrain is not set"):
        pretrain(_model(), SET, 2, "positions", PARAMS, 0)
    qr = _model(algorithm="qrdqn")
    on = PARAMS.model_copy(deep=True)
    on.train.pretrain = PretrainConfig()
    with pytest.raises(ValueError, match=r"agent\.algorithm must be dqn"):
        pretrain(qr, SET, 2, "positions", on, 0)


def test_a_pretrained_run_trains_and_its_summary_says_what_was_cloned(tmp_path: Path):
    with isolated_mlflow(tmp_path):
        params = write_params(tmp_path, train={"timesteps": 300})
        ok(cdr("generate", "--params", params))
        data = yaml.safe_load(params.read_text())
        data["train"]["pretrain"] = {"scenarios": 8, "epochs": 2}
        pretrained = tmp_path / "pretrained.yaml"
        pretrained.write_text(yaml.safe_dump(data))
        runs = {}
        for name, path in (("plain", params), ("pretrained", pretrained)):
            runs[name] = tmp_path / "runs" / name
            argv = ["--model", "mlp", "--intruders", 1, "--out", runs[name], "--params", path]
            ok(cdr("train", *argv))
    plain = json.loads((runs["plain"] / "summary.json").read_text())
    summary = json.loads((runs["pretrained"] / "summary.json").read_text())
    assert "pretrain" not in plain
    done = summary["pretrain"]
    assert done["teacher"] == "planner" and done["scenarios"] == 8
    assert done["demonstrations"] >= 8 and 0.0 <= done["teacher_success_rate"] <= 1.0
    assert len(done["loss_per_epoch"]) == 2
    assert summary["timesteps_trained"] == plain["timesteps_trained"] == 300
    assert not (runs["pretrained"] / "checkpoint").exists()
