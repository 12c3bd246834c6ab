"""Tests for the evaluation protocol, the bootstrap summary and the JSON writers."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pandas as pd
import pytest

from cdr.common.config import EnvConfig, WorldConfig
from cdr.learn.evaluation import (
    EPISODE_COLUMNS,
    STATISTICS,
    EvaluationResult,
    run_episodes,
    summarize,
    write_episodes,
    write_summary,
)
from cdr.sim.baselines import make_baseline
from cdr.sim.env import ConflictEnv
from cdr.sim.scenarios import generate_scenarios

WORLD = WorldConfig()
ENV = EnvConfig()


@pytest.fixture(scope="module")
def one_intruder():
    return generate_scenarios(200, 1, seed=11)


@pytest.fixture(scope="module")
def direct_episodes(one_intruder):
    return run_episodes(make_baseline("direct", WORLD), one_intruder, "positions", ENV)


@pytest.fixture(scope="module")
def mvp_episodes(one_intruder):
    return run_episodes(make_baseline("mvp", WORLD), one_intruder, "positions", ENV)


# --------------------------------------------------------------------------------------------
# Protocol
# --------------------------------------------------------------------------------------------


def test_one_row_per_scenario_each_id_once(one_intruder, mvp_episodes):
    assert list(mvp_episodes.columns) == list(EPISODE_COLUMNS)
    assert len(mvp_episodes) == len(one_intruder)
    assert mvp_episodes["scenario_id"].tolist() == list(range(len(one_intruder)))
    assert (mvp_episodes["n_intruders"] == 1).all()


def test_direct_loses_separation_in_every_nominal_conflict(direct_episodes):
    # Flying direct is flying the nominal route: every nominal conflict is a loss of separation,
    # which checks the environment's accounting against cdr.sim.scenarios.nominal_encounters.
    assert (direct_episodes["nominal_conflicts"] >= 1).all()
    assert (direct_episodes["los_intruders"] == direct_episodes["nominal_conflicts"]).all()
    s = summarize(direct_episodes)
    assert s["crr"] == 0.0
    assert s["success_rate"] < 0.4  # measured: 0.225, the aimed intruders mostly miss by < R/2


def test_mvp_resolves_clearly_more_than_direct(direct_episodes, mvp_episodes):
    direct, mvp = summarize(direct_episodes), summarize(mvp_episodes)
    # Measured on these 200 scenarios: mvp crr 0.635 and success 0.85, direct 0.0 and 0.225.
    assert mvp["crr"] > direct["crr"] + 0.4
    assert mvp["success_rate"] > direct["success_rate"] + 0.4
    assert mvp["crr_ci_low"] > direct["crr_ci_high"]


def test_episodes_are_deterministic_and_independent_of_n_envs():
    subset = generate_scenarios(40, 2, seed=5)
    mvp = make_baseline("mvp", WORLD)
    a = run_episodes(mvp, subset, "positions", ENV, n_envs=8)
    b = run_episodes(mvp, subset, "positions", ENV, n_envs=8)
    c = run_episodes(mvp, subset, "positions", ENV, n_envs=3)
    pd.testing.assert_frame_equal(a, b)
    pd.testing.assert_frame_equal(a, c)


def test_more_envs_than_scenarios():
    few = generate_scenarios(3, 1, seed=2)
    df = run_episodes(make_baseline("direct", WORLD), few, "positions", ENV, n_envs=8)
    assert df["scenario_id"].tolist() == [0, 1, 2]


def test_rows_match_a_plain_replay_of_each_scenario(one_intruder, mvp_episodes):
    env = ConflictEnv(1, "positions", config=ENV)
    mvp = make_baseline("mvp", WORLD)
    for sid in (0, 17, 199):
        env.reset(options={"scenario": one_intruder[sid]})
        done = False
        while not done:
            _, _, terminated, truncated, info = env.step(mvp.act(env.traffic()))
            done = terminated or truncated
        row = mvp_episodes.iloc[sid].to_dict()
        for k, v in info["episode_metrics"].items():
            assert row[k] == v or (math.isnan(row[k]) and math.isnan(v)), k


def test_image_mode_gives_the_same_baseline_episodes():
    subset = generate_scenarios(6, 1, seed=3)
    mvp = make_baseline("mvp", WORLD)
    image = run_episodes(mvp, subset, "image", ENV, n_envs=2)
    positions = run_episodes(mvp, subset, "positions", ENV, n_envs=2)
    pd.testing.assert_frame_equal(image, positions)


def test_trajectories_are_recorded_per_scenario():
    subset = generate_scenarios(10, 1, seed=4)
    result = run_episodes(
        make_baseline("mvp", WORLD), subset, "positions", ENV, n_envs=4, record_trajectories=True
    )
    assert isinstance(result, EvaluationResult)
    assert list(result.trajectories) == list(range(10))
    for sid, traj in result.trajectories.items():
        row = result.episodes.iloc[sid]
        assert traj.shape == (row["decisions"] + 1, 3)
        np.testing.assert_allclose(traj[0], [0.0, subset.own_x[sid], subset.own_y[sid]])
        assert traj[-1, 0] == pytest.approx(row["flight_time"])
        flown = np.hypot(np.diff(traj[:, 1]), np.diff(traj[:, 2])).sum()
        assert flown == pytest.approx(row["path_length"])


def test_a_thousand_scenarios_with_mvp():
    scenarios = generate_scenarios(1000, 1, seed=3000)
    df = run_episodes(make_baseline("mvp", WORLD), scenarios, "positions", ENV)
    assert len(df) == 1000
    assert df["scenario_id"].is_unique


def test_sb3_model_is_evaluated_and_a_mismatched_one_refused():
    from stable_baselines3 import DQN

    subset = generate_scenarios(4, 1, seed=6)
    env = ConflictEnv(1, "positions", config=ENV)
    model = DQN("MlpPolicy", env, buffer_size=100, learning_starts=0, device="cpu", seed=0)
    df = run_episodes(model, subset, "positions", ENV, n_envs=2)
    assert df["scenario_id"].tolist() == [0, 1, 2, 3]

    small = EnvConfig(observation={"n_frames": 1})
    other = DQN(
        "MlpPolicy", ConflictEnv(1, "positions", config=small), buffer_size=100, device="cpu"
    )
    with pytest.raises(ValueError, match=r"\(28,\).*\(112,\)"):
        run_episodes(other, subset, "positions", ENV)


def test_policy_without_act_or_predict_is_refused(one_intruder):
    with pytest.raises(TypeError, match=r"act.*predict"):
        run_episodes(object(), one_intruder, "positions", ENV)


# --------------------------------------------------------------------------------------------
# Summary
# --------------------------------------------------------------------------------------------


def episodes_table(**columns) -> pd.DataFrame:
    """Return an episodes table: the given columns, the rest zero."""
    n = len(next(iter(columns.values())))
    data = {c: np.zeros(n) for c in EPISODE_COLUMNS}
    data.update({k: np.asarray(v) for k, v in columns.items()})
    return pd.DataFrame(data)


HAND = episodes_table(
    success=[True, True, False, False],
    collision=[False, False, True, False],
    out_of_bounds=[False, False, False, True],
    nominal_conflicts=[1, 2, 1, 0],
    resolved_conflicts=[1, 1, 0, 0],
    los_events=[0, 2, 1, 0],
    induced_los_intruders=[0, 1, 0, 0],
    min_separation=[50.0, 30.0, 10.0, np.nan],
    extra_path_pct=[10.0, 20.0, np.nan, np.nan],
    extra_time_pct=[4.0, 8.0, np.nan, np.nan],
    heading_changes=[2, 4, 0, 6],
)


def test_speed_changes_per_episode_is_the_mean_count():
    s = summarize(episodes_table(speed_changes=[0, 3, 1, 0]), n_boot=50)
    assert s["speed_changes_per_episode"] == 1.0
    assert s["speed_changes_per_episode_ci_low"] <= 1.0 <= s["speed_changes_per_episode_ci_high"]
    # The paper's heading actions never change speed.
    assert summarize(HAND)["speed_changes_per_episode"] == 0.0


def test_summarize_a_hand_made_table():
    s = summarize(HAND)
    assert s["success_rate"] == 0.5
    assert s["crr"] == pytest.approx(2 / 4)  # (1 + 1 + 0 + 0) / (1 + 2 + 1 + 0)
    assert s["collision_rate"] == 0.25
    assert s["out_of_bounds_rate"] == 0.25
    assert s["timeout_rate"] == 0.0
    assert s["los_per_episode"] == 0.75
    assert s["induced_los_per_episode"] == 0.25
    assert s["mean_min_separation"] == pytest.approx(30.0)  # the NaN episode is left out
    assert s["extra_path_pct"] == pytest.approx(15.0)
    assert s["extra_time_pct"] == pytest.approx(6.0)
    assert s["heading_changes_per_episode"] == 3.0
    assert s["n_episodes"] == 4
    assert s["n_nominal_conflicts"] == 4
    for name in STATISTICS:
        assert s[f"{name}_ci_low"] <= s[name] <= s[f"{name}_ci_high"], name


def test_summary_is_nan_safe_and_quiet():
    failed = episodes_table(
        success=[False, False], nominal_conflicts=[0, 0], min_separation=[np.nan, np.nan]
    )
    failed["extra_path_pct"] = np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = summarize(failed)
    for name in ("crr", "extra_path_pct", "extra_time_pct", "mean_min_separation"):
        assert math.isnan(s[name]), name
        assert math.isnan(s[f"{name}_ci_low"]) and math.isnan(s[f"{name}_ci_high"]), name
    assert s["success_rate"] == 0.0
    assert s["success_rate_ci_low"] == s["success_rate_ci_high"] == 0.0


def test_summary_of_no_episodes():
    s = summarize(episodes_table(success=[]))
    assert s["n_episodes"] == 0
    assert math.isnan(s["success_rate"]) and math.isnan(s["success_rate_ci_low"])


def test_bootstrap_interval_matches_the_binomial_one():
    # 1000 episodes, 500 successes: the 95 % interval is about 0.5 +- 1.96 sqrt(0.25 / 1000),
    # i.e. +- 0.031.
    table = episodes_table(success=np.arange(1000) % 2 == 0)
    s = summarize(table, n_boot=2000)
    assert s["success_rate"] == 0.5
    assert s["success_rate_ci_low"] == pytest.approx(0.469, abs=0.006)
    assert s["success_rate_ci_high"] == pytest.approx(0.531, abs=0.006)


def test_bootstrap_contains_the_estimate_and_narrows_with_more_episodes(mvp_episodes):
    small, large = summarize(mvp_episodes.iloc[:50]), summarize(mvp_episodes)
    for name in ("success_rate", "crr", "mean_min_separation", "extra_path_pct"):
        for s in (small, large):
            assert s[f"{name}_ci_low"] <= s[name] <= s[f"{name}_ci_high"], name
        width = large[f"{name}_ci_high"] - large[f"{name}_ci_low"]
        assert width < small[f"{name}_ci_high"] - small[f"{name}_ci_low"], name


def test_bootstrap_is_seeded(mvp_episodes):
    assert summarize(mvp_episodes, seed=3) == summarize(mvp_episodes, seed=3)
    assert summarize(mvp_episodes, seed=3) != summarize(mvp_episodes, seed=4)


def test_summarize_refuses_bad_arguments():
    with pytest.raises(ValueError, match="confidence"):
        summarize(HAND, confidence=1.0)
    with pytest.raises(ValueError, match="n_boot"):
        summarize(HAND, n_boot=0)
    with pytest.raises(ValueError, match="resolved_conflicts"):
        summarize(HAND.drop(columns=["resolved_conflicts"]))


# --------------------------------------------------------------------------------------------
# Storage
# --------------------------------------------------------------------------------------------


def test_write_summary_sorted_keys_nan_as_null(tmp_path):
    path = tmp_path / "metrics" / "summary.json"
    write_summary({"b": 1.0, "a": float("nan"), "n_episodes": 4}, path)
    text = path.read_text()
    assert "NaN" not in text
    assert json.loads(text) == {"a": None, "b": 1.0, "n_episodes": 4}
    assert list(json.loads(text)) == ["a", "b", "n_episodes"]
    write_summary(summarize(HAND), path)  # replaces the file
    assert json.loads(path.read_text())["success_rate"] == 0.5
    assert [p.name for p in path.parent.iterdir()] == ["summary.json"]


def test_write_episodes_round_trips(tmp_path, direct_episodes):
    path = write_episodes(direct_episodes, tmp_path / "episodes.json")
    records = json.loads(path.read_text())
    assert len(records) == len(direct_episodes)
    assert list(records[0]) == sorted(EPISODE_COLUMNS)
    back = pd.DataFrame(records)[list(EPISODE_COLUMNS)]
    pd.testing.assert_frame_equal(back, direct_episodes, check_dtype=False)
    failed = direct_episodes.loc[~direct_episodes["success"]].index[0]
    assert records[failed]["extra_path_pct"] is None
    assert [p.name for p in tmp_path.iterdir()] == ["episodes.json"]


# --------------------------------------------------------------------------------------------
# Recorded episodes (what figure 6 and the GIFs draw)
# --------------------------------------------------------------------------------------------


def test_showcase_scenario_takes_the_first_with_two_conflicts():
    from cdr.learn.evaluation import showcase_scenario
    from cdr.sim.scenarios import nominal_encounters

    s = generate_scenarios(20, 3, seed=5)
    counts = nominal_encounters(s, WORLD).conflict.sum(axis=1)
    i = showcase_scenario(s, WORLD)
    assert counts[i] >= 2 and (counts[:i] < 2).all()
    # With one intruder no scenario has two conflicts: the first with the most (one).
    one = generate_scenarios(5, 1, seed=5)
    ones = nominal_encounters(one, WORLD).conflict.sum(axis=1)
    assert showcase_scenario(one, WORLD) == int(np.argmax(ones))


def _fly(policy, scenario) -> np.ndarray:
    """Return the ownship's (t, x, y) at every decision of a plain replay of ``scenario``."""
    env = ConflictEnv(scenario.n_intruders, "positions", config=ENV)
    env.reset(options={"scenario": scenario})
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(policy.act(env.traffic()))
        done = terminated or truncated
    return np.array(env.trajectory)


def test_evaluate_policy_records_the_showcase_episode_as_flown(tmp_path):
    from tiny_profile import isolated_mlflow

    from cdr.common.config import Params
    from cdr.learn.evaluation import evaluate_policy, showcase_scenario
    from cdr.outputs.results import load_recorded_episode
    from cdr.sim.scenarios import write_scenarios

    scenarios = generate_scenarios(12, 2, seed=7)
    set_path = write_scenarios(scenarios, tmp_path / "test_2.parquet")
    params = Params()
    params.evaluate.n_envs, params.evaluate.n_boot = 3, 20
    with isolated_mlflow(tmp_path):
        evaluate_policy(
            "mvp",
            set_path,
            tmp_path / "test_2.json",
            params,
            episodes_csv=tmp_path / "test_2.csv",
            trajectory_out=tmp_path / "trajectories" / "test_2.json",
        )
    recorded = load_recorded_episode(tmp_path / "trajectories" / "test_2.json")
    index = showcase_scenario(scenarios, WORLD)

    assert (recorded.policy, recorded.n_intruders, recorded.scenario_index) == ("mvp", 2, index)
    assert recorded.train_intruders is None
    np.testing.assert_array_equal(recorded.scenario.intruder_x, scenarios[index].intruder_x)
    # Exactly the path a plain replay flies, and the outcome the episode table holds.
    replay = _fly(make_baseline("mvp", WORLD), scenarios[index])
    np.testing.assert_array_equal(recorded.trajectory, replay)
    row = pd.read_csv(tmp_path / "test_2.csv").iloc[index]
    assert recorded.episode["success"] == row["success"]
    assert recorded.episode["resolved_conflicts"] == row["resolved_conflicts"]


def test_recorded_episode_round_trips_exactly(tmp_path):
    from cdr.learn.evaluation import RecordedEpisode, write_recorded_episode
    from cdr.outputs.results import load_recorded_episode

    scenarios = generate_scenarios(3, 2, seed=9)
    flown = run_episodes(
        make_baseline("direct", WORLD), scenarios, "positions", ENV, record_trajectories=True
    )
    recorded = RecordedEpisode(
        policy="direct",
        scenarios="test_2.parquet",
        scenario_index=1,
        scenario=scenarios[1],
        trajectory=flown.trajectories[1],
        episode=flown.episodes.iloc[1].to_dict(),
    )
    path = write_recorded_episode(recorded, tmp_path / "a.json")
    back = load_recorded_episode(path)

    np.testing.assert_array_equal(back.trajectory, recorded.trajectory)
    assert back.scenario.intruder_spawn.dtype == np.int64
    for name in ("own_x", "target_y", "intruder_heading_deg", "intruder_speed"):
        np.testing.assert_array_equal(getattr(back.scenario, name), getattr(scenarios[1], name))
    # The same record gives the same bytes.
    assert write_recorded_episode(back, tmp_path / "b.json").read_bytes() == path.read_bytes()


def test_a_file_that_is_no_recorded_episode_is_named(tmp_path):
    from cdr.outputs.results import load_recorded_episode

    path = tmp_path / "test_2.json"
    path.write_text('{"policy": "mvp"}')
    with pytest.raises(ValueError, match=r"test_2\.json.*KeyError"):
        load_recorded_episode(path)
