"""Tests for the figures: rolling rates, seed bands, closest approach, every figure and the GIF."""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from cdr import plots
from cdr.agents import AgentConfig, build_model
from cdr.agents.callbacks import EPISODE_COLUMNS
from cdr.baselines import make_baseline
from cdr.config import Params, WorldConfig
from cdr.env import ConflictEnv
from cdr.scenarios import (
    Scenario,
    dataset_path,
    generate_scenarios,
    nominal_encounters,
    write_scenarios,
)

WORLD = WorldConfig()
N_EPISODES = 120
#: Runs of the synthetic training matrix: success starts after this episode.
SUCCESS_AFTER = {"cnn": 50, "mlp": 80}


def _episodes(model: str, seed: int) -> pd.DataFrame:
    """Return an episodes.csv table: success = episode > threshold; one conflict, resolved then."""
    episode = np.arange(1, N_EPISODES + 1 - 10 * seed)
    success = (episode > SUCCESS_AFTER[model]).astype(int)
    df = pd.DataFrame({c: 0 for c in EPISODE_COLUMNS}, index=range(len(episode)))
    df["episode"] = episode
    df["success"] = success
    df["nominal_conflicts"] = 1
    df["resolved_conflicts"] = success
    return df


@pytest.fixture(scope="module")
def runs_dir(tmp_path_factory) -> Path:
    """Return a runs folder of 2 models x 2 intruder counts x 2 seeds (seed 1 is 10 shorter)."""
    root = tmp_path_factory.mktemp("runs")
    for model in ("cnn", "mlp"):
        for k in (1, 2):
            for seed in (0, 1):
                run = root / f"{model}_{k}_s{seed}"
                run.mkdir()
                _episodes(model, seed).to_csv(run / "episodes.csv", index=False)
    return root


def _summary(policy: str, k: int, sr: float, crr: float | None, **extra) -> dict:
    half = 0.05
    return {
        "policy": policy,
        "n_intruders": k,
        "success_rate": sr,
        "success_rate_ci_low": sr - half,
        "success_rate_ci_high": sr + half,
        "crr": crr,
        "crr_ci_low": None if crr is None else crr - half,
        "crr_ci_high": None if crr is None else crr + half,
        **extra,
    }


@pytest.fixture(scope="module")
def metrics_dir(tmp_path_factory) -> Path:
    """Return test summaries: learned runs on every test set, baselines (direct's CRR null)."""
    root = tmp_path_factory.mktemp("metrics")

    def write(label: str, k: int, data: dict) -> None:
        (root / label).mkdir(exist_ok=True)
        (root / label / f"test_{k}.json").write_text(json.dumps(data))

    for model, base in (("cnn", 0.9), ("mlp", 0.7)):
        for trained in (1, 2):
            for seed in (0, 1):
                for k in (1, 2):
                    # Seed 1 is 0.1 better; testing on another count costs 0.2.
                    sr = base + 0.1 * seed - 0.2 * abs(k - trained) - 0.1 * (trained - 1)
                    extra = {"train_intruders": trained, "train_seed": seed}
                    write(f"{model}_{trained}_s{seed}", k, _summary(model, k, sr, sr, **extra))
    for k in (1, 2):
        write("direct", k, _summary("direct", k, 0.2, None))
        write("mvp", k, _summary("mvp", k, 0.6, 0.8))
    return root


def _png_size(path: Path) -> tuple[int, int]:
    assert path.is_file() and path.stat().st_size > 0
    with Image.open(path) as im:
        assert im.format == "PNG"
        return im.size


# --------------------------------------------------------------------------------------------
# Rolling rates and seed bands
# --------------------------------------------------------------------------------------------


def test_rolling_success_by_hand():
    df = pd.DataFrame({"success": [0, 1, 1, 0]})
    assert plots.rolling_success(df, 2).tolist() == [0.0, 0.5, 1.0, 0.5]


def test_rolling_crr_is_a_ratio_of_sums():
    df = pd.DataFrame({"resolved_conflicts": [0, 1, 1], "nominal_conflicts": [1, 1, 2]})
    np.testing.assert_allclose(plots.rolling_crr(df, 2), [0.0, 0.5, 2 / 3])


def test_rolling_crr_is_nan_without_conflicts():
    df = pd.DataFrame({"resolved_conflicts": [0, 0, 1], "nominal_conflicts": [0, 0, 1]})
    crr = plots.rolling_crr(df, 2).tolist()
    assert math.isnan(crr[0]) and math.isnan(crr[1]) and crr[2] == 1.0


@pytest.mark.parametrize("window", [0, -3, 1.5, True])
def test_rolling_rejects_a_bad_window(window):
    with pytest.raises(ValueError, match="window"):
        plots.rolling_success(pd.DataFrame({"success": [1]}), window)


def test_training_curves_recompute_the_rolling_rate(runs_dir):
    curves = plots.load_training_curves(runs_dir, ("cnn",), (1,), window=10)
    assert sorted(curves["seed"].unique()) == [0, 1]
    s0 = curves[curves["seed"] == 0].set_index("episode")
    # Episodes 46-55 of a run that succeeds from episode 51 on: 5 successes in 10.
    assert s0.loc[55, "success_rate"] == 0.5
    assert s0.loc[60, "success_rate"] == 1.0
    assert s0.loc[50, "crr"] == 0.0
    assert s0.loc[58, "crr"] == 0.8


def test_training_curves_filter_seeds_and_tolerate_missing_runs(runs_dir, tmp_path):
    assert plots.load_training_curves(runs_dir, ("cnn",), (1,), 10, seeds=[1])["seed"].eq(1).all()
    assert plots.load_training_curves(tmp_path / "nothing", ("cnn",), (1,), 10).empty
    (tmp_path / "cnn_1_s0").mkdir()  # a run that has not written its CSV yet
    assert plots.load_training_curves(tmp_path, ("cnn",), (1,), 10).empty


def test_seed_band_by_hand():
    curves = pd.DataFrame(
        {
            "model": "cnn",
            "n_intruders": 1,
            "seed": [0, 1, 0, 1, 0],
            "episode": [1, 1, 2, 2, 3],
            "success_rate": [0.2, 0.4, 0.5, 0.5, 1.0],
        }
    )
    band = plots.seed_band(curves, "success_rate").set_index("episode")
    # Episode 3 is reached by seed 0 only: cut, so the mean does not jump where a run ends.
    assert list(band.index) == [1, 2]
    assert band.loc[1, "mean"] == pytest.approx(0.3)
    # t(0.975, 1 dof) = 12.706; sd of (0.2, 0.4) = 0.1414; sem = 0.1.
    assert band.loc[1, "high"] - band.loc[1, "mean"] == pytest.approx(1.2706, abs=1e-3)
    assert band.loc[2, "low"] == pytest.approx(0.5) and band.loc[2, "n_seeds"] == 2


def test_seed_band_of_one_seed_has_no_band():
    curves = pd.DataFrame(
        {"model": "cnn", "n_intruders": 1, "seed": 0, "episode": [1, 2], "crr": [0.0, 1.0]}
    )
    band = plots.seed_band(curves, "crr")
    assert band["mean"].tolist() == [0.0, 1.0] and band["low"].isna().all()


# --------------------------------------------------------------------------------------------
# Training figures
# --------------------------------------------------------------------------------------------


def test_training_figures_are_written(runs_dir, tmp_path):
    figures = {
        "f3": plots.figure3_success_rate(
            runs_dir, ("cnn",), (1, 2), 10, out_path=tmp_path / "3.png"
        ),
        "f4": plots.figure4_crr(runs_dir, "cnn", 1, 10, out_path=tmp_path / "4.png"),
        "f4p": plots.figure4_crr_panels(runs_dir, "cnn", (1, 2), 10, out_path=tmp_path / "4p.png"),
        "f5": plots.figure5_cnn_vs_mlp(
            runs_dir, ("cnn", "mlp"), (1, 2), 10, seeds=[0], out_path=tmp_path / "5.png"
        ),
    }
    for name, path in figures.items():
        assert path is not None, name
        width, height = _png_size(path)
        assert 500 < width < 3000 and 300 < height < 3000, (name, width, height)
    assert not list(tmp_path.glob(".*.tmp")), "a temporary file was left behind"


def test_training_figures_are_deterministic(runs_dir, tmp_path):
    a = plots.figure3_success_rate(runs_dir, window=10, out_path=tmp_path / "a.png")
    b = plots.figure3_success_rate(runs_dir, window=10, out_path=tmp_path / "b.png")
    assert a.read_bytes() == b.read_bytes()


def test_missing_runs_skip_the_figure(tmp_path, caplog):
    out = tmp_path / "figure3.png"
    with caplog.at_level(logging.WARNING, logger="cdr.plots"):
        assert plots.figure3_success_rate(tmp_path / "no_runs", out_path=out) is None
        assert plots.figure4_crr(tmp_path / "no_runs", out_path=out) is None
        assert plots.figure5_cnn_vs_mlp(tmp_path / "no_runs", out_path=out) is None
    assert not out.exists()
    assert "figure 3 skipped" in caplog.text


# --------------------------------------------------------------------------------------------
# Test-set figures
# --------------------------------------------------------------------------------------------


def test_test_metrics_are_read_with_nulls_as_nan(metrics_dir):
    metrics = plots.load_test_metrics(metrics_dir)
    assert len(metrics) == 2 * 2 * 2 * 2 + 2 * 2
    direct = metrics[metrics["label"] == "direct"]
    assert direct["crr"].isna().all() and direct["train_intruders"].isna().all()
    cnn = metrics[metrics["label"] == "cnn_2_s1"].set_index("n_intruders")
    assert cnn.loc[1, "train_intruders"] == 2 and cnn.loc[1, "success_rate"] == pytest.approx(0.7)


def test_own_count_summary_averages_seeds_and_spans_their_intervals(metrics_dir):
    summary = plots.own_count_summary(plots.load_test_metrics(metrics_dir), "success_rate")
    cnn1 = summary[(summary["policy"] == "cnn") & (summary["n_intruders"] == 1)].iloc[0]
    # Seeds 0 and 1 of cnn trained and tested on 1 intruder: 0.9 and 1.0.
    assert cnn1["mean"] == pytest.approx(0.95) and cnn1["n"] == 2
    assert cnn1["low"] == pytest.approx(0.85) and cnn1["high"] == pytest.approx(1.05)
    assert list(dict.fromkeys(summary["policy"])) == ["cnn", "mlp", "direct", "mvp"]


def test_generalization_matrix_by_hand(metrics_dir):
    matrix = plots.generalization_matrix(plots.load_test_metrics(metrics_dir), "mlp")
    assert list(matrix.index) == [1, 2] and list(matrix.columns) == [1, 2]
    # Trained on 1, tested on 2: 0.7 - 0.2 (+0.1 for seed 1), mean 0.55.
    assert matrix.loc[1, 2] == pytest.approx(0.55)
    assert matrix.loc[2, 2] == pytest.approx(0.65)


def test_test_figures_are_written(metrics_dir, tmp_path):
    bars = plots.figure_test_bars(metrics_dir, out_path=tmp_path / "bars.png")
    heat = plots.figure_generalization(metrics_dir, out_path=tmp_path / "gen.png")
    for path in (bars, heat):
        width, height = _png_size(path)
        assert width > 600 and height > 300


def test_missing_metrics_skip_the_figures(tmp_path):
    assert plots.figure_test_bars(tmp_path / "none", out_path=tmp_path / "b.png") is None
    assert plots.figure_generalization(tmp_path / "none", out_path=tmp_path / "g.png") is None
    assert not list(tmp_path.glob("*.png"))


def test_unreadable_metrics_name_the_file(tmp_path):
    (tmp_path / "mvp").mkdir()
    (tmp_path / "mvp" / "test_1.json").write_text("{not json")
    with pytest.raises(ValueError, match=r"test_1\.json"):
        plots.load_test_metrics(tmp_path)


# --------------------------------------------------------------------------------------------
# Trajectories and the GIF
# --------------------------------------------------------------------------------------------


def test_closest_approach_by_hand():
    # Ownship east at 2 px/step from (100, 300); intruder south at 2 px/step from (320, 500).
    # d(t) = (220 - 2t, 200 - 2t): closest at t = 105, d = sqrt(10^2 + 10^2).
    s = Scenario(
        own_x=100.0,
        own_y=300.0,
        own_heading_deg=0.0,
        own_speed=2.0,
        target_x=500.0,
        target_y=300.0,
        intruder_x=np.array([320.0]),
        intruder_y=np.array([500.0]),
        intruder_heading_deg=np.array([270.0]),
        intruder_speed=np.array([2.0]),
        intruder_spawn=np.array([0]),
    )
    t = np.arange(0.0, 151.0, 10.0)
    trajectory = np.column_stack([t, 100 + 2 * t, np.full_like(t, 300.0)])
    cpa = plots.closest_approach(trajectory, s, WORLD)
    assert cpa.t[0] == pytest.approx(105.0)
    assert cpa.distance[0] == pytest.approx(math.sqrt(200.0))
    np.testing.assert_allclose(cpa.own_xy[0], [310.0, 300.0])
    np.testing.assert_allclose(cpa.intruder_xy[0], [320.0, 290.0])


def test_closest_approach_skips_an_intruder_not_yet_spawned():
    s = generate_scenarios(1, 1, seed=3)[0]
    late = Scenario(**{**s.__dict__, "intruder_spawn": np.array([500])})
    trajectory = np.array([[0.0, s.own_x, s.own_y], [6.0, s.own_x + 1, s.own_y]])
    assert np.isnan(plots.closest_approach(trajectory, late, WORLD).t[0])


def test_pick_showcase_scenario_takes_the_first_with_two_conflicts():
    s = generate_scenarios(20, 3, seed=5)
    counts = nominal_encounters(s, WORLD).conflict.sum(axis=1)
    i = plots.pick_showcase_scenario(s, WORLD)
    assert counts[i] >= 2 and (counts[:i] < 2).all()
    one = generate_scenarios(5, 1, seed=5)
    ones = nominal_encounters(one, WORLD).conflict.sum(axis=1)
    assert plots.pick_showcase_scenario(one, WORLD) == int(np.argmax(ones))


def test_figure6_with_baselines_only(tmp_path):
    mvp, direct = make_baseline("mvp", WORLD), make_baseline("direct", WORLD)
    scenarios = {2: generate_scenarios(5, 2, seed=1), 3: generate_scenarios(5, 3, seed=2)}
    out = plots.figure6_trajectories(
        {"cnn": direct, "mlp": {2: direct}, "mvp": mvp},  # mlp has no 3-intruder model
        scenarios,
        Params(),
        out_path=tmp_path / "f6.png",
    )
    width, height = _png_size(out)
    assert width > 1000 and height > 600
    assert plots.figure6_trajectories({}, scenarios, Params(), out_path=tmp_path / "x.png") is None


def test_episode_gif_of_a_baseline(tmp_path):
    s = generate_scenarios(5, 2, seed=4)
    scenario = s[plots.pick_showcase_scenario(s, WORLD)]
    out = plots.episode_gif(
        make_baseline("mvp", WORLD), scenario, None, Params(), out_path=tmp_path / "e.gif"
    )
    assert 0 < out.stat().st_size < 2_000_000
    with Image.open(out) as im:
        assert im.format == "GIF" and im.size == plots.GIF_SIZE
        assert im.n_frames > 1


def test_episode_gif_rejects_a_model_of_another_observation(tmp_path):
    env = ConflictEnv(2, "positions")
    model = build_model("mlp", env, AgentConfig(buffer_size=100), seed=0)
    scenario = generate_scenarios(1, 2, seed=4)[0]
    with pytest.raises(ValueError, match="observation space"):
        plots.episode_gif(model, scenario, "image", Params(), out_path=tmp_path / "e.gif")
    assert not (tmp_path / "e.gif").exists()


# --------------------------------------------------------------------------------------------
# The figures stage
# --------------------------------------------------------------------------------------------


def test_make_figures_draws_what_its_inputs_allow(runs_dir, metrics_dir, tmp_path):
    params = Params()
    params.generate.out_dir = str(tmp_path / "scenarios")
    params.train.intruders = [1, 2]
    params.train.rolling_window = 10
    write_scenarios(
        generate_scenarios(5, 2, seed=8), dataset_path(params.generate.out_dir, "test", 2)
    )
    out = tmp_path / "figures"
    out.mkdir()
    (out / plots.GIF_CNN).write_bytes(b"an old GIF of a model that no longer exists")

    written = plots.make_figures(params, runs_dir, metrics_dir, out, seeds=[0, 1])

    names = {p.name for p in written}
    expected = set(plots.OUTPUTS) - {plots.GIF_CNN, plots.GIF_MLP}  # no model_best.zip
    assert names == expected
    assert all(p.stat().st_size > 0 for p in written)
    assert not (out / plots.GIF_CNN).exists(), "the stale GIF was kept"


def test_make_figures_flies_the_best_models(tmp_path):
    runs = tmp_path / "runs"
    for model, observation in (("cnn", "image"), ("mlp", "positions")):
        env = ConflictEnv(2, observation)
        agent = build_model(model, env, AgentConfig(buffer_size=100), seed=0)
        (runs / f"{model}_2_s0").mkdir(parents=True)
        agent.save(runs / f"{model}_2_s0" / "model_best.zip")
    params = Params()
    params.generate.out_dir = str(tmp_path / "scenarios")
    params.train.intruders = [2, 3]
    for k in (2, 3):
        path = dataset_path(params.generate.out_dir, "test", k)
        write_scenarios(generate_scenarios(3, k, seed=k), path)

    written = plots.make_figures(params, runs, tmp_path / "no_metrics", tmp_path / "f", [0])

    assert {p.name for p in written} == {plots.FIGURE6, plots.GIF_CNN, plots.GIF_MLP}
    for name in (plots.GIF_CNN, plots.GIF_MLP):
        with Image.open(tmp_path / "f" / name) as im:
            assert im.n_frames > 1
