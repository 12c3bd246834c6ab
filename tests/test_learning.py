"""The agent learns: short, seeded MLP-DQN runs with one intruder beat `direct` on validation, and
their values show that the target network carried the target's reward back to the start.

Every other test of training checks bookkeeping (CSV rows, checkpoints, MLflow); this one fails
when the learning itself breaks. It must hold on any x86-64 CPU: float results of training
differ across CPUs (the same seed learns another policy on another machine), so it asserts
margins beyond the spread measured over seeds, on three seeds, never one run's exact number.

Measured on a 2-core AMD EPYC (family 25), 6,000 steps (about 300 episodes) of the study's MLP
settings, 100 validation scenarios, `direct` at 0.20:

| run                                   | validation success              | start value - bound |
|---------------------------------------|---------------------------------|---------------------|
| the study's learner (seeds 0-4)       | 0.42, 0.53, 0.52, 0.40, 0.47    | 2.1 to 2.4          |
| ... with the suite's settings (0-2)   | 0.52, 0.46, 0.47                | 2.2 to 2.4          |
| target network never updated (0-2)    | 0.57, 0.50, 0.57                | 0.0 to 0.2          |
| reward with its sign flipped (0-2)    | 0.00, 0.00, 0.00                | -1.3 to -1.2        |

(The suite's settings: one thread and ``MKL_CBWR=COMPATIBLE``, tests/conftest.py; the other rows
were measured without ``MKL_CBWR``. The last two rows are this test run with the breakage
planted: the frozen network fails the value assertion only, the flipped sign both.)

The success margins (every seed >= `direct` + 0.10, the seed mean >= `direct` + 0.15) sit about
two seed standard deviations (0.056) below the worst seed and the mean measured, and catch a
learner that learns nothing or the wrong thing (a flipped reward). They do not catch a frozen
target network: with the shaped reward and 3-step returns, a learner whose target network never
moves still learns a near-myopic policy that beats `direct` (the second row; also at 15,000
steps: 0.71 and 0.85 against the real learner's 0.84 and 0.70). What a frozen target network
cannot do is propagate value: its Q-value at an episode's start is the best ``n_steps``-step
return plus the untrained net's small output, and the best ``n_steps``-step return from the
start is at most ``n_steps x progress_weight`` (the progress term pays at most
``progress_weight`` per decision, and the target, 250 px or more away at 20 px per decision, is
out of reach in ``n_steps`` decisions). So the second assertion: every seed's mean greedy
Q-value over the validation starts exceeds that bound by `VALUE_MARGIN` (1.0, half of the
smallest excess measured for the real learner, five times the largest for the frozen one).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import torch
from tiny_profile import cdr, isolated_mlflow, ok, write_params

from cdr.agents import load_model
from cdr.common.config import Params, load_params
from cdr.sim.env import ConflictEnv
from cdr.sim.scenarios import load_scenarios

#: Training steps of each run (see the module docstring).
TIMESTEPS = 6_000
#: Seeds trained; each must beat `direct`, and so must their mean.
SEEDS = (0, 1, 2)
#: Validation scenarios flown by every policy.
VAL_SCENARIOS = 100
#: How far above `direct`'s success rate every seed, and the seeds' mean, must be.
SEED_MARGIN, MEAN_MARGIN = 0.10, 0.15
#: How far above the n-step return bound the start states' mean Q-value must be.
VALUE_MARGIN = 1.0


def start_value(root: Path, model_path: Path) -> float:
    """Return the mean over the validation scenarios of max_a Q(s0, a) of a trained MLP."""
    params = load_params(root / "params.yaml")
    model = load_model(model_path, "mlp")
    scenarios = load_scenarios(root / "data" / "val_1.parquet", params.env.world)
    env = ConflictEnv(1, "positions", config=params.env)
    values = []
    for i in range(len(scenarios)):
        obs, _ = env.reset(options={"scenario": scenarios[i]})
        with torch.no_grad():
            values.append(float(model.q_net(model.q_net.obs_to_tensor(obs)[0]).max()))
    return float(np.mean(values))


@pytest.fixture(scope="module")
def learned(tmp_path_factory: pytest.TempPathFactory) -> dict:
    root = tmp_path_factory.mktemp("learning")
    params = write_params(
        root,
        generate={
            "intruders": [1],
            "splits": {
                "train": {"count": 2000, "seed": 1000},
                "val": {"count": VAL_SCENARIOS, "seed": 2000},
                "test": {"count": 10, "seed": 3000},
            },
        },
        # The study's MLP starting point (params.yaml's tune.models.mlp.enqueue), not the tiny
        # profile's values.
        agent={**Params().tune.models["mlp"].enqueue[0], "eps0": 0.9, "eps_min": 0.05},
        train={
            "timesteps": TIMESTEPS,
            "eval_every_steps": TIMESTEPS,
            "eval_episodes": VAL_SCENARIOS,
            "checkpoint_every_steps": TIMESTEPS,
            "eval_envs": 16,
            "torch_threads": 1,  # pytest -n 2: one core per worker
        },
        evaluate={"n_envs": 16, "n_boot": 100},
    )
    val = root / "data" / "val_1.parquet"
    out: dict = {"seeds": {}, "values": {}}

    def evaluate(policy: str, name: str, *extra: str | Path) -> dict:
        path = root / f"{name}.json"
        ok(cdr("evaluate", "--policy", policy, *extra, "--scenarios", val, "--out", path,
               "--params", params))  # fmt: skip
        return json.loads(path.read_text())

    with isolated_mlflow(root):
        ok(cdr("generate", "--params", params))
        out["direct"] = evaluate("direct", "direct")
        for seed in SEEDS:
            ok(cdr("train", "--model", "mlp", "--intruders", 1, "--seed", seed,
                   "--params", params))  # fmt: skip
            best = root / "models" / f"mlp_1_s{seed}" / "model_best.zip"
            out["seeds"][seed] = evaluate("mlp", f"mlp_s{seed}", "--model", best)
            out["values"][seed] = start_value(root, best)
    out["params"] = load_params(params)
    return out


def test_every_seed_and_their_mean_beat_direct_on_validation(learned: dict):
    direct, seeds = learned["direct"], learned["seeds"]
    assert {s["n_episodes"] for s in [direct, *seeds.values()]} == {VAL_SCENARIOS}
    success = {seed: s["success_rate"] for seed, s in seeds.items()}
    assert all(r >= direct["success_rate"] + SEED_MARGIN for r in success.values()), (
        success,
        direct["success_rate"],
    )
    assert np.mean(list(success.values())) >= direct["success_rate"] + MEAN_MARGIN, success
    assert np.mean([s["crr"] for s in seeds.values()]) > direct["crr"]


def test_start_values_exceed_what_n_steps_of_reward_can_give(learned: dict):
    params = learned["params"]
    agent, reward = params.agent, params.env.reward
    # The best n-step return from an episode's start: the progress term's most per decision.
    bound = agent.n_steps * reward.progress_weight
    assert math.isclose(bound, 1.5)  # 3 steps x 0.5: the values the docstring's numbers use
    values = learned["values"]
    assert all(v >= bound + VALUE_MARGIN for v in values.values()), (values, bound)
