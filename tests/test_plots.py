"""Tests for the figures: what each one plots, figure 6 and the GIF from recorded episodes, and
the same bytes from the same inputs."""

from __future__ import annotations

import json
import logging
import math
import subprocess
import sys
from pathlib import Path

import matplotlib as mpl
import numpy as np
import pandas as pd
import pytest
from matplotlib import font_manager
from matplotlib.container import BarContainer
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from PIL import Image

from cdr.agents.callbacks import EPISODE_COLUMNS
from cdr.common.config import EnvConfig, Params, WorldConfig
from cdr.learn.evaluation import (
    RecordedEpisode,
    run_episodes,
    showcase_scenario,
    write_recorded_episode,
)
from cdr.outputs import aggregates, results
from cdr.sim import geometry
from cdr.sim.baselines import make_baseline
from cdr.sim.env import ConflictEnv
from cdr.sim.scenarios import generate_scenarios, intruder_exit_step
from cdr.study import plots

WORLD = WorldConfig()
ENV = EnvConfig()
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


@pytest.fixture
def drawn(monkeypatch) -> list[Figure]:
    """Return the figures drawn during the test, captured as they are saved."""
    figures: list[Figure] = []
    save = plots._save

    def capture(fig: Figure, out_path: Path) -> Path:
        figures.append(fig)
        return save(fig, out_path)

    monkeypatch.setattr(plots, "_save", capture)
    return figures


# --------------------------------------------------------------------------------------------
# Rolling rates and seed bands
# --------------------------------------------------------------------------------------------


def test_training_curves_are_the_results_layers_full_window_rates(runs_dir):
    # The figures draw cdr.outputs.results' curves (cdr.common.rates): no rate before a full window.
    curves = results.load_training_curves(runs_dir, 10, ("cnn",), (1,))
    assert sorted(curves["seed"].unique()) == [0, 1]
    s0 = curves[curves["seed"] == 0].set_index("episode")
    assert s0.loc[1:9, ["success_rate", "crr"]].isna().all().all()
    # Episodes 46-55 of a run that succeeds from episode 51 on: 5 successes in 10.
    assert s0.loc[55, "success_rate"] == 0.5
    assert s0.loc[60, "success_rate"] == 1.0
    assert s0.loc[50, "crr"] == 0.0
    assert s0.loc[58, "crr"] == 0.8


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
    band = aggregates.seed_mean_curve(curves, "success_rate").set_index("episode")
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
    band = aggregates.seed_mean_curve(curves, "crr")
    assert band["mean"].tolist() == [0.0, 1.0] and band["low"].isna().all()


# --------------------------------------------------------------------------------------------
# Training figures
# --------------------------------------------------------------------------------------------


def test_training_figures_plot_the_rolling_rates(runs_dir, drawn, tmp_path):
    # cnn succeeds from episode 51 on, in both seeds; seed 1 stops at episode 110. Over a window
    # of 10 episodes: 50% at episode 55, 100% from 60 on, the mean curve ending at 110.
    plots.figure3_success_rate(runs_dir, ("cnn",), (1, 2), 10, out_path=tmp_path / "3.png")
    plots.figure4_crr(runs_dir, "cnn", 1, 10, out_path=tmp_path / "4.png")
    f3, f4 = drawn
    for fig, label in ((f3, "1 intruder"), (f4, "CNN-DQN")):
        (line,) = [ln for ln in fig.axes[0].get_lines() if ln.get_label() == label]
        curve = dict(zip(line.get_xdata(), line.get_ydata(), strict=True))
        assert curve[55] == pytest.approx(50) and curve[60] == pytest.approx(100)
        assert math.isnan(curve[9]) and curve[10] == 0  # a rate only from a full window on
        assert max(curve) == 110
    assert not list(tmp_path.glob(".*.tmp")), "a temporary file was left behind"


def test_missing_runs_skip_the_figure(tmp_path, caplog):
    out = tmp_path / "figure3.png"
    with caplog.at_level(logging.WARNING, logger="cdr.study.plots"):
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


def test_count_view_averages_seeds_with_a_seed_bootstrap_interval(metrics_dir):
    own = aggregates.own_test_results(plots.load_test_metrics(metrics_dir))
    summary = plots.count_view(own, "success_rate")
    cnn1 = summary[(summary["policy"] == "cnn") & (summary["n_intruders"] == 1)].iloc[0]
    # Seeds 0 and 1 of cnn trained and tested on 1 intruder: 0.9 and 1.0. Resampled means are
    # 0.9, 0.95, 1.0 with 1/4, 1/2, 1/4: the 95% interval over seeds is [0.9, 1.0].
    assert cnn1["mean"] == pytest.approx(0.95) and cnn1["n"] == 2
    assert cnn1["low"] == pytest.approx(0.9) and cnn1["high"] == pytest.approx(1.0)
    assert list(dict.fromkeys(summary["policy"])) == ["cnn", "mlp", "direct", "mvp"]


def test_generalization_matrix_by_hand(metrics_dir):
    matrix = plots.generalization_matrix(plots.load_test_metrics(metrics_dir), "mlp")
    assert list(matrix.index) == [1, 2] and list(matrix.columns) == [1, 2]
    # Trained on 1, tested on 2: 0.7 - 0.2 (+0.1 for seed 1), mean 0.55.
    assert matrix.loc[1, 2] == pytest.approx(0.55)
    assert matrix.loc[2, 2] == pytest.approx(0.65)


def test_test_bars_plot_each_policy_on_its_own_count(metrics_dir, drawn, tmp_path):
    plots.figure_test_bars(metrics_dir, out_path=tmp_path / "bars.png")
    (fig,) = drawn
    bars = {
        c.get_label(): [round(b.get_height(), 6) for b in c]
        for c in fig.axes[0].containers
        if isinstance(c, BarContainer)
    }
    # Trained and tested on 1 intruder: cnn 0.9 and 1.0 over the seeds; on 2: 0.8 and 0.9.
    assert bars == {
        "CNN-DQN": [95, 85],
        "MLP-DQN": [75, 65],
        "Direct": [20, 20],
        "MVP": [60, 60],
    }


def test_generalization_annotates_the_seed_means(metrics_dir, drawn, tmp_path):
    plots.figure_generalization(metrics_dir, out_path=tmp_path / "gen.png")
    (fig,) = drawn
    # mlp trained on 1: 75 on 1, 55 on 2; trained on 2: 45 on 1, 65 on 2 (see metrics_dir).
    assert [t.get_text() for t in fig.axes[1].texts] == ["75", "55", "45", "65"]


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
# Recorded episodes: figure 6 and the GIF
# --------------------------------------------------------------------------------------------


def _record(label: str, policy: str, scenarios, index: int | None = None) -> RecordedEpisode:
    """Return a baseline's recorded episode of one scenario, as the evaluate stage writes it."""
    index = showcase_scenario(scenarios, WORLD) if index is None else index
    flown = run_episodes(
        make_baseline(policy, WORLD), scenarios, "positions", ENV, record_trajectories=True
    )
    return RecordedEpisode(
        policy=label.split("_")[0],
        scenarios=f"test_{scenarios.n_intruders}.parquet",
        scenario_index=index,
        scenario=scenarios[index],
        trajectory=flown.trajectories[index],
        episode=flown.episodes.iloc[index].to_dict(),
    )


#: The test sets of the recorded episodes, by intruder count.
TEST_SETS = {2: generate_scenarios(6, 2, seed=1), 3: generate_scenarios(6, 3, seed=2)}


@pytest.fixture(scope="module")
def recorded() -> dict[tuple[str, int], RecordedEpisode]:
    """Return recorded episodes keyed (label, k): baselines stand in for the learned runs."""
    episodes = {}
    for k, s in TEST_SETS.items():
        episodes["mvp", k] = _record("mvp", "mvp", s)
        episodes["cnn_2_s0", k] = _record("cnn_2_s0", "direct", s)
    episodes["mlp_3_s0", 3] = _record("mlp_3_s0", "mvp_turn", TEST_SETS[3])
    return episodes


@pytest.fixture(scope="module")
def trajectories_dir(tmp_path_factory, recorded) -> Path:
    """Return the recorded episodes written as the evaluate stage lays them out."""
    root = tmp_path_factory.mktemp("trajectories")
    for (label, k), episode in recorded.items():
        write_recorded_episode(episode, root / label / f"test_{k}.json")
    return root


def _ownship_line(ax) -> np.ndarray:
    (line,) = [
        ln
        for ln in ax.get_lines()
        if ln.get_color() == plots.OWNSHIP_COLOR and ln.get_linestyle() == "-"
    ]
    return np.asarray(line.get_xydata())


def test_showcase_episodes_fall_back_to_the_nearest_count(recorded, caplog):
    with caplog.at_level(logging.WARNING, logger="cdr.study.plots"):
        shown = plots.showcase_episodes(recorded, trained_counts=(1, 2, 3), seed=0)
    assert list(shown) == ["cnn", "mlp", "mvp"]
    # cnn has a run trained on 2 only: it stands in for 3; mlp has a 3-intruder run only.
    assert shown["cnn"][3] is recorded["cnn_2_s0", 3]
    assert shown["mlp"] == {3: recorded["mlp_3_s0", 3]}
    assert "using cnn_2_s0" in caplog.text
    assert plots.showcase_episodes(recorded, (1, 2, 3), seed=1).keys() == {"mvp"}


def test_figure6_draws_the_recorded_paths(recorded, drawn, tmp_path):
    shown = plots.showcase_episodes(recorded, (2, 3), seed=0)

    out = plots.figure6_trajectories(shown, WORLD, out_path=tmp_path / "f6.png")

    assert out.is_file()
    (fig,) = drawn
    grid = np.array(fig.axes[:6]).reshape(2, 3)  # rows 2 and 3 intruders; cnn, mlp, mvp
    for r, k in enumerate((2, 3)):
        for c, label in enumerate(("cnn", "mlp", "mvp")):
            ax, episode = grid[r, c], shown[label].get(k)
            if episode is None:
                assert "not recorded" in ax.get_title() and not ax.axison
                continue
            np.testing.assert_array_equal(_ownship_line(ax), episode.trajectory[:, 1:])
            e = episode.episode
            resolved = f"{int(e['resolved_conflicts'])}/{int(e['nominal_conflicts'])} conflicts"
            assert resolved in ax.get_title()
            # One protected zone per intruder, centred where geometry puts the closest approach.
            s = episode.scenario
            spawn = s.intruder_spawn.astype(float)
            track = geometry.straight_track(
                s.intruder_x, s.intruder_y, s.intruder_heading_deg, s.intruder_speed, spawn
            )
            cpa = geometry.closest_approach_on_path(
                episode.trajectory, *track, spawn, intruder_exit_step(s, WORLD)
            )
            met = np.isfinite(cpa.t)
            zones = [p for p in ax.patches if isinstance(p, Circle)]
            assert met.any() and [z.radius for z in zones] == [WORLD.separation_px] * met.sum()
            np.testing.assert_allclose([z.center for z in zones], cpa.other_xy[met])
    index = showcase_scenario(TEST_SETS[2], WORLD)
    assert f"scenario {index} of the 2-intruder test set" in fig.get_suptitle()


def test_figure6_refuses_a_row_of_different_scenarios(recorded, tmp_path):
    other = _record("mvp", "mvp", TEST_SETS[2], index=showcase_scenario(TEST_SETS[2], WORLD) + 1)
    shown = {"cnn": {2: recorded["cnn_2_s0", 2]}, "mvp": {2: other}}
    with pytest.raises(ValueError, match="different scenarios"):
        plots.figure6_trajectories(shown, WORLD, out_path=tmp_path / "f6.png")
    assert plots.figure6_trajectories({}, WORLD, out_path=tmp_path / "f6.png") is None
    assert not (tmp_path / "f6.png").exists()


def test_episode_frames_are_what_the_environment_rendered(recorded):
    episode = recorded["mvp", 3]
    env = ConflictEnv(3, "positions", config=ENV, render_mode="rgb_array")
    env.reset(options={"scenario": episode.scenario})
    mvp = make_baseline("mvp", WORLD)
    live, done = [env.render()], False
    while not done:
        _, _, terminated, truncated, _ = env.step(mvp.act(env.traffic()))
        live.append(env.render())
        done = terminated or truncated

    frames = plots.episode_frames(episode, WORLD)

    assert len(frames) == len(live) == len(episode.trajectory)
    for frame, shown in zip(frames, live, strict=True):
        np.testing.assert_array_equal(frame, shown)


def test_episode_gif_has_a_frame_per_decision_and_holds_the_last(recorded, tmp_path):
    episode = recorded["mvp", 2]
    out = plots.episode_gif(episode, WORLD, out_path=tmp_path / "e.gif", fps=10, hold_last_s=2)
    assert 0 < out.stat().st_size < 2_000_000
    with Image.open(out) as im:
        assert im.format == "GIF" and im.size == plots.GIF_SIZE
        assert im.n_frames == len(episode.trajectory)
        durations = []
        for i in range(im.n_frames):
            im.seek(i)
            durations.append(im.info["duration"])
    assert durations == [100] * (len(episode.trajectory) - 1) + [2000]


# --------------------------------------------------------------------------------------------
# The figures stage
# --------------------------------------------------------------------------------------------


def _figures_params(tmp_path: Path) -> Params:
    params = Params()
    params.generate.out_dir = str(tmp_path / "no_scenarios")  # the figures read no test set
    params.train.intruders = [1, 2]
    params.train.rolling_window = 10
    return params


def test_make_figures_draws_what_its_inputs_allow(
    runs_dir, metrics_dir, trajectories_dir, tmp_path
):
    out = tmp_path / "figures"
    out.mkdir()
    (out / plots.GIF_MLP).write_bytes(b"an old GIF of episodes no longer recorded")
    params = _figures_params(tmp_path)

    everything = plots.make_figures(
        params, runs_dir, metrics_dir, out, [0, 1], trajectories_dir=trajectories_dir
    )
    without = plots.make_figures(
        params, runs_dir, metrics_dir, out, [0, 1], trajectories_dir=tmp_path / "none"
    )

    # mlp's only recording is of 3 intruders, the GIF's row is 2: no mlp GIF.
    assert {p.name for p in everything} == set(plots.OUTPUTS) - {plots.GIF_MLP}
    assert {p.name for p in without} == set(plots.OUTPUTS) - {
        plots.FIGURE6,
        plots.GIF_CNN,
        plots.GIF_MLP,
    }
    assert not (out / plots.GIF_MLP).exists(), "the stale GIF was kept"
    assert not (out / plots.FIGURE6).exists()


_DRAW_TWICE = """
import sys
from pathlib import Path
from cdr.study import plots
from cdr.common.config import Params

runs, metrics, trajectories, out = map(Path, sys.argv[1:5])
params = Params()
params.train.intruders = [1, 2]
params.train.rolling_window = 10
plots.make_figures(params, runs, metrics, out, [0, 1], trajectories_dir=trajectories)
"""


def test_figures_are_byte_identical_across_processes(
    runs_dir, metrics_dir, trajectories_dir, tmp_path
):
    outs = [tmp_path / "a", tmp_path / "b"]
    for out in outs:
        drawn = subprocess.run(
            [sys.executable, "-c", _DRAW_TWICE, runs_dir, metrics_dir, trajectories_dir, out],
            capture_output=True,
            text=True,
        )
        assert drawn.returncode == 0, drawn.stderr[-3000:]
    a, b = ({p.name: p.read_bytes() for p in out.iterdir()} for out in outs)
    assert set(a) == set(plots.OUTPUTS) - {plots.GIF_MLP}
    assert a == b
    with Image.open(outs[0] / plots.FIGURE6) as im:
        assert "Software" not in im.info


def test_figures_are_set_in_the_dejavu_sans_that_matplotlib_ships():
    with plots._styled():
        font = font_manager.findfont(font_manager.FontProperties(family=["sans-serif"]))
    assert Path(font).name == "DejaVuSans.ttf"
    assert Path(font).is_relative_to(Path(mpl.get_data_path()))


class _SpeedChanger:
    """A policy that speeds up, slows down twice, then heads for the target: speed actions."""

    def __init__(self, space):
        self.observation_space = space
        self.calls = 0

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        script = [5, 4, 4]
        actions = np.array(
            [script[self.calls] if self.calls < len(script) else 3] * len(observation)
        )
        self.calls += 1
        return actions, state


def test_figure6_and_the_gif_draw_an_episode_with_speed_actions(drawn, tmp_path):
    # env.actions = heading_speed: the recorded path of a flight whose speed changed is drawn
    # point for point, and the GIF has a frame per decision, as with the heading actions.
    env = EnvConfig(actions="heading_speed")
    scenarios = generate_scenarios(1, 2, seed=4)
    space = ConflictEnv(2, "positions", config=env).observation_space
    flown = run_episodes(
        _SpeedChanger(space), scenarios, "positions", env, n_envs=1, record_trajectories=True
    )
    episode = flown.episodes.iloc[0].to_dict()
    assert episode["speed_changes"] == 3
    recorded = RecordedEpisode(
        policy="mlp",
        scenarios="test_2.parquet",
        scenario_index=0,
        scenario=scenarios[0],
        trajectory=flown.trajectories[0],
        episode=episode,
    )
    # The decision points are unevenly spaced: 3.0, then 2.5 and 2.0 px/step.
    steps = np.hypot(*np.diff(recorded.trajectory[:4, 1:], axis=0).T)
    np.testing.assert_allclose(steps, [8 * 3.0, 8 * 2.5, 8 * 2.0])
    out = plots.figure6_trajectories({"mlp": {2: recorded}}, WORLD, out_path=tmp_path / "f6.png")
    assert out.is_file()
    (fig,) = drawn
    np.testing.assert_array_equal(_ownship_line(fig.axes[0]), recorded.trajectory[:, 1:])
    gif = plots.episode_gif(recorded, WORLD, out_path=tmp_path / "e.gif")
    with Image.open(gif) as im:
        assert im.n_frames == len(plots.episode_frames(recorded, WORLD))


def test_an_episode_that_reaches_the_target_off_level_is_titled_so():
    """A 3-D episode that ends at the target away from its cruise level is not a timeout."""
    from cdr.study.plots import _outcome

    episode = {
        "success": False,
        "collision": False,
        "out_of_bounds": False,
        "nominal_conflicts": 1,
        "resolved_conflicts": 1,
    }
    assert _outcome(episode) == "timed out, 1/1 conflicts resolved"  # 2-D: no such field
    off = {**episode, "reached_off_level": True, "altitude_deviation_ft": 2000.0}
    assert _outcome(off) == "target reached off level (2,000 ft), 1/1 conflicts resolved"
    assert _outcome({**off, "reached_off_level": False}).startswith("timed out")
