"""The agent learns: a short, seeded MLP-DQN run with one intruder beats `direct` on validation.

Every other test of training checks bookkeeping (CSV rows, checkpoints, MLflow); this one fails
when the learning itself breaks: a wrong sign in the reward, observations that do not move, a
target network never updated, a discount that hides the target. The budget is the smallest that
learned clearly in probes: 6,000 steps (about 300 episodes) of the study's MLP settings take
15-25 s on a 2-core machine. `direct` flies straight at the target and, with one aimed intruder
per scenario, loses separation in nearly every episode.
"""

from __future__ import annotations

import json

import pytest
from tiny_profile import cdr, isolated_mlflow, ok, write_params

from cdr.config import Params

#: Training steps of the run (see the module docstring).
TIMESTEPS = 6_000
#: Validation scenarios flown by both policies.
VAL_SCENARIOS = 100
#: How far above `direct` the agent's success rate must be.
MARGIN = 0.25


@pytest.fixture(scope="module")
def learned(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, dict]:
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
    with isolated_mlflow(root):
        ok(cdr("generate", "--params", params))
        ok(cdr("train", "--model", "mlp", "--intruders", 1, "--seed", 0, "--params", params))
        summaries = {}
        for policy, extra in (
            ("mlp", ["--model", root / "models" / "mlp_1_s0" / "model_best.zip"]),
            ("direct", []),
        ):
            out = root / f"{policy}.json"
            ok(cdr("evaluate", "--policy", policy, *extra, "--scenarios", val, "--out", out,
                   "--params", params))  # fmt: skip
            summaries[policy] = json.loads(out.read_text())
    return summaries["mlp"], summaries["direct"]


def test_agent_beats_direct_on_validation(learned: tuple[dict, dict]):
    agent, direct = learned
    assert agent["n_episodes"] == direct["n_episodes"] == VAL_SCENARIOS
    assert agent["success_rate"] >= direct["success_rate"] + MARGIN, (agent, direct)
    # Its success is not a lucky interval: the lower bound clears direct's upper one.
    assert agent["success_rate_ci_low"] > direct["success_rate_ci_high"]
    assert agent["crr"] > direct["crr"]
