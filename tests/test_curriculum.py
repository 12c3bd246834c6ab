"""A curriculum over intruder counts (``train.curriculum``, :mod:`cdr.learn.curriculum`; the
ceiling ablation's ``curriculum`` option)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError
from stable_baselines3.common.vec_env import DummyVecEnv
from tiny_profile import cdr, isolated_mlflow, ok, write_params

from cdr.common.config import Params, ScenarioConfig, TrainConfig, WorldConfig
from cdr.learn.curriculum import IntruderCurriculum, Part, part_starts
from cdr.sim.env import ConflictEnv
from cdr.sim.scenarios import generate_scenarios

PARAMS = Params()
SETS = {n: generate_scenarios(12, n, 7 + n, ScenarioConfig(), WorldConfig()) for n in (1, 2, 3)}


@settings(deadline=None)
@given(budget=st.integers(1, 100_000), parts=st.integers(1, 12))
def test_the_parts_are_equal_to_a_step_and_each_step_is_in_the_part_of_its_share(budget, parts):
    if budget < parts:
        with pytest.raises(ValueError, match=f"a curriculum of {parts} parts"):
            part_starts(budget, parts)
        return
    starts = part_starts(budget, parts)
    assert starts[0] == 0 and len(starts) == parts
    lengths = np.diff([*starts, budget])
    assert lengths.min() >= 1 and lengths.max() - lengths.min() <= 1
    for step in {0, budget - 1, budget // 2, budget // 3}:
        k = max(i for i, s in enumerate(starts) if s <= step)
        assert k == step * parts // budget


def test_six_parts_of_the_default_budget_start_every_2000_steps():
    assert part_starts(12_000, 6) == [0, 2000, 4000, 6000, 8000, 10000]


def test_the_ssd_env_flies_a_set_of_another_count_from_the_next_reset():
    env = ConflictEnv(3, "ssd", config=PARAMS.env, scenarios=SETS[3])
    space = env.observation_space
    env.use_scenarios(SETS[1])
    obs, _ = env.reset(seed=0)
    assert env.n_intruders == 1 and env.scenario.n_intruders == 1
    assert env.observation_space == space and space.contains(obs)
    env.step(0)


def _positions_env(n: int, max_intruders: int = 2) -> ConflictEnv:
    config = PARAMS.env.model_copy(deep=True)
    config.observation.max_intruders = max_intruders
    return ConflictEnv(n, "positions", config=config, scenarios=SETS[n])


def test_a_count_the_observation_cannot_show_is_refused_and_changes_nothing():
    env = _positions_env(1)
    with pytest.raises(ValueError, match=r"n_intruders \(3\) exceeds observation.max_intruders"):
        env.use_scenarios(SETS[3])
    assert env.n_intruders == 1 and env.scenarios is SETS[1]
    env.reset(seed=0)
    assert env.scenario.n_intruders == 1


def test_a_count_that_would_change_the_observation_space_is_refused(monkeypatch):
    env = ConflictEnv(3, "ssd", config=PARAMS.env, scenarios=SETS[3])
    other = ConflictEnv(3, "image", config=PARAMS.env)._observation(1)  # another shape
    monkeypatch.setattr(env, "_observation", lambda n: other)
    with pytest.raises(ValueError, match=r"1 intruders change the 'ssd' observation's space"):
        env.use_scenarios(SETS[1])
    assert env.n_intruders == 3 and env.scenarios is SETS[3]


def _curriculum(steps_done: int = 0) -> IntruderCurriculum:
    env = ConflictEnv(3, "ssd", config=PARAMS.env, scenarios=SETS[3])
    parts = [Part(1, 0, SETS[1]), Part(2, 40, SETS[2]), Part(3, 80, SETS[3])]
    return IntruderCurriculum(env, parts, steps_done=steps_done)


def _episodes(env: IntruderCurriculum, steps: int) -> list[tuple[int, int, int]]:
    """Fly random actions for ``steps`` steps; return each finished episode's (first step,
    count, length)."""
    rng = np.random.default_rng(0)
    episodes, start = [], env.steps
    env.reset(seed=1)
    n, length = env.unwrapped.scenario.n_intruders, 0
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(int(rng.integers(4)))
        length += 1
        if terminated or truncated:
            episodes.append((start, n, length))
            start, length = env.steps, 0
            env.reset()
            n = env.unwrapped.scenario.n_intruders
    return episodes


def test_each_episode_flies_the_part_of_its_first_step_and_none_is_cut():
    env = _curriculum()
    episodes = _episodes(env, 200)
    assert {n for _, n, _ in episodes} == {1, 2, 3}
    for start, n, _ in episodes:  # the parts start at steps 0, 40 and 80
        assert n == (1 if start < 40 else 2 if start < 80 else 3)
    # An episode that crosses a part's first step finishes on its own count.
    assert any(start < 40 < start + length and n == 1 for start, n, length in episodes)


def test_in_sb3s_vector_env_each_automatic_reset_flies_the_part_of_its_first_step():
    # DummyVecEnv resets inside the terminal step; the next episode's first step is the count
    # of steps flown so far.
    env = _curriculum()
    vec = DummyVecEnv([lambda: env])
    vec.seed(3)
    vec.reset()
    seen = [(0, env.unwrapped.n_intruders)]
    rng = np.random.default_rng(1)
    for step in range(1, 160):
        _, _, dones, _ = vec.step(rng.integers(4, size=1))
        if dones[0]:
            seen.append((step, env.unwrapped.scenario.n_intruders))
    assert len(seen) > 3
    assert all(n == (1 if s < 40 else 2 if s < 80 else 3) for s, n in seen), seen


def test_a_resumed_curriculum_starts_in_the_part_of_its_checkpoint_step():
    assert _curriculum(steps_done=45).current == 1
    resumed = _curriculum(steps_done=85)
    resumed.reset(seed=0)
    assert resumed.unwrapped.scenario.n_intruders == 3


def test_a_curriculum_is_refused_by_name_where_it_cannot_run():
    with pytest.raises(ValidationError, match="curriculum"):
        TrainConfig(curriculum=[4])
    with pytest.raises(ValidationError, match="curriculum"):
        TrainConfig(curriculum=[1, 0])
    env = ConflictEnv(3, "ssd", config=PARAMS.env, scenarios=SETS[3])
    with pytest.raises(ValueError, match="first part must start at step 0"):
        IntruderCurriculum(env, [Part(1, 5, SETS[1])])
    with pytest.raises(ValueError, match="must start in order"):
        IntruderCurriculum(env, [Part(1, 0, SETS[1]), Part(2, 50, SETS[2]), Part(3, 40, SETS[3])])
    # A set that cannot fly is refused before any is put in, and the environment is left with
    # its own set (it was checked, not flown).
    positions = _positions_env(2)
    with pytest.raises(ValueError, match=r"exceeds observation\.max_intruders"):
        IntruderCurriculum(positions, [Part(1, 0, SETS[1]), Part(3, 40, SETS[3])])
    assert positions.n_intruders == 2 and positions.scenarios is SETS[2]
    positions.check_scenarios(SETS[1])  # a check only: nothing changes
    assert positions.n_intruders == 2 and positions.scenarios is SETS[2]


def test_a_curriculum_run_trains_each_part_and_its_summary_says_so(tmp_path: Path):
    # The CNN on the SSD (36 x 36), 600 steps in two parts: 1 intruder, then 2.
    train = {"timesteps": 600, "models": ["cnn"], "observations": {"cnn": "ssd"}}
    with isolated_mlflow(tmp_path):
        plain = write_params(tmp_path, train=train)
        ok(cdr("generate", "--params", plain))
        data = yaml.safe_load(plain.read_text())
        data["train"]["curriculum"] = [1, 2]
        params = tmp_path / "curriculum.yaml"
        params.write_text(yaml.safe_dump(data))
        out = tmp_path / "runs" / "curriculum"
        ok(cdr("train", "--model", "cnn", "--intruders", 2, "--out", out, "--params", params))
        # A count the positions observation cannot show (2 slots): refused before the run
        # folder, which holds the run above, is touched.
        data["train"]["models"] = ["mlp"]
        data["train"]["observations"] = {"mlp": "positions"}
        data["env"]["observation"]["max_intruders"] = 1
        data["train"]["curriculum"] = [2, 1]
        narrow = tmp_path / "narrow.yaml"
        narrow.write_text(yaml.safe_dump(data))
        before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
        cramped = cdr("train", "--model", "mlp", "--intruders", 1, "--out", out, "--params", narrow)
        after = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
        wrong = tmp_path / "runs" / "wrong"
        refused = cdr(
            "train", "--model", "cnn", "--intruders", 1, "--out", wrong, "--params", params
        )
        episodes = cdr(
            "train", "--model", "cnn", "--intruders", 2, "--episodes", 5, "--out", wrong,
            "--params", params,
        )  # fmt: skip
    summary = json.loads((out / "summary.json").read_text())
    assert summary["curriculum"] == [
        {"intruders": 1, "first_step": 0},
        {"intruders": 2, "first_step": 300},
    ]
    assert summary["timesteps_trained"] == 600 and summary["n_intruders"] == 2
    # The first part's episodes (those that start before step 300) have 1 intruder, so at most
    # one nominal conflict each.
    rows = pd.read_csv(out / "episodes.csv")
    starts = rows["timesteps"].shift(fill_value=0)
    assert rows.loc[starts < 300, "nominal_conflicts"].max() <= 1
    # And the second part's have 2: the wrapper moved on inside the training's wrapper chain
    # (58% of the 2-intruder scenarios aim both intruders, so a part of about 20 episodes
    # without one has a chance of about 1e-7).
    assert rows.loc[starts >= 300, "nominal_conflicts"].max() == 2
    assert refused.exit_code != 0 and "ends with 2 intruders" in refused.output
    assert "--intruders 1" in refused.output
    assert episodes.exit_code != 0 and "episode budget" in episodes.output
    assert not wrong.exists()  # refused before the run folder was made
    assert cramped.exit_code != 0 and "exceeds observation.max_intruders" in cramped.output
    assert after == before
