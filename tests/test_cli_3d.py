"""The 3-D world through the ``cdr`` command line (issue 24): ``cdr generate`` writes 3-D sets
where params set ``env.vertical``, ``cdr train`` and ``cdr evaluate`` read them, and a set of
the other dimensions is refused by name."""

from __future__ import annotations

import json
import shutil
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from PIL import Image
from tiny_profile import cdr, isolated_mlflow, ok, write_params

from cdr.common.config import ConfigError, load_params
from cdr.learn.evaluation import showcase_scenario
from cdr.outputs.records import RecordedEpisode
from cdr.outputs.results import load_recorded_episode
from cdr.sim.scenarios import dataset_path
from cdr.sim.scenarios_3d import load_scenarios_3d, nominal_conflicts_3d
from cdr.study import plots

VERTICAL = {"vertical": {}, "actions": "heading_altitude"}


@pytest.fixture(scope="module")
def tiny_3d(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Path, Path, str]]:
    """The tiny profile in a 3-D world, its sets generated: (root, params, output)."""
    root = tmp_path_factory.mktemp("cli3d")
    with isolated_mlflow(root):
        params = write_params(root)
        data = load_params(params).model_dump(mode="json")
        params = write_params(
            root,
            "params_3d.yaml",
            env={**data["env"], **VERTICAL},
            generate={**data["generate"], "out_dir": str(root / "data_3d")},
            train={**data["train"], "preset": "paper", "observations": {"cnn": "ssd",
                                                                        "mlp": "ego_positions"}},
        )  # fmt: skip
        yield root, params, ok(cdr("generate", "--params", params)).output


def test_generate_writes_3d_sets_in_their_own_folder(tiny_3d):
    _, params, output = tiny_3d
    p = load_params(params)
    path = dataset_path(p.generate.out_dir, "test", 1)
    assert f"{path}: " in output and "nominal conflicts per scenario (3-D)" in output
    s = load_scenarios_3d(path)
    assert (s.own_altitude_ft % 1000 == 0).all() and s.horizontal.intruder_aimed.any()


def test_a_3d_world_with_the_2d_sets_folder_is_refused(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text("env:\n  vertical: {}\n")  # generate.out_dir: data/scenarios, the 2-D one
    with pytest.raises(ConfigError, match="the 2-D sets' folder"):
        load_params(path)


@pytest.mark.parametrize("policy", ["planner", "mvp_vertical", "mvp_both", "direct"])
def test_evaluate_flies_the_3d_baselines_with_the_vertical_metrics(tiny_3d, policy):
    root, params, _ = tiny_3d
    test = dataset_path(load_params(params).generate.out_dir, "test", 2)
    out, csv = root / "eval" / f"{policy}.json", root / "eval" / f"{policy}.csv"
    ok(cdr("evaluate", "--policy", policy, "--scenarios", test, "--out", out,
           "--episodes-csv", csv, "--params", params))  # fmt: skip
    summary = json.loads(out.read_text())
    episodes = pd.read_csv(csv)
    assert len(episodes) == summary["n_scenarios"]
    assert {"vertical_changes", "altitude_deviation_ft", "reached_off_level"} <= set(episodes)
    # The summary's 3-D statistics are the episodes' means.
    assert summary["vertical_changes_per_episode"] == pytest.approx(
        episodes["vertical_changes"].mean()
    )
    assert summary["off_level_rate"] == pytest.approx(episodes["reached_off_level"].mean())
    if policy == "direct":
        assert (episodes["vertical_changes"] == 0).all()


def test_train_reads_the_3d_sets_and_evaluates_its_model(tiny_3d):
    root, params, _ = tiny_3d
    run, models = root / "runs" / "cnn_1_s0", root / "models" / "cnn_1_s0"
    ok(cdr("train", "--model", "cnn", "--intruders", "1", "--seed", "0", "--out", run,
           "--models-out", models, "--params", params))  # fmt: skip
    test = dataset_path(load_params(params).generate.out_dir, "test", 1)
    out = root / "eval" / "cnn.json"
    result = ok(cdr("evaluate", "--policy", "cnn", "--model", models / "model_best.zip",
                    "--scenarios", test, "--out", out, "--params", params))  # fmt: skip
    assert "cnn on" in result.output and json.loads(out.read_text())["n_scenarios"] > 0


def test_a_2d_set_in_a_3d_world_and_a_3d_set_in_a_2d_world_are_refused(tiny_3d):
    root, params, _ = tiny_3d
    flat = write_params(root, "params_2d.yaml")
    ok(cdr("generate", "--params", flat))
    two_d = dataset_path(load_params(flat).generate.out_dir, "test", 1)
    three_d = dataset_path(load_params(params).generate.out_dir, "test", 1)
    refused = cdr("evaluate", "--policy", "direct", "--scenarios", two_d, "--out",
                  root / "x.json", "--params", params)  # fmt: skip
    assert refused.exit_code != 0 and "a 2-D scenario file" in refused.output
    refused = cdr("evaluate", "--policy", "direct", "--scenarios", three_d, "--out",
                  root / "y.json", "--params", flat)  # fmt: skip
    assert refused.exit_code != 0 and "a 3-D scenario file, but the world is 2-D" in refused.output
    assert not (root / "x.json").exists() and not (root / "y.json").exists()


def test_a_3d_baseline_in_the_2d_world_is_refused(tiny_3d):
    root, _, _ = tiny_3d
    flat = write_params(root, "params_2d_b.yaml")
    two_d = dataset_path(load_params(flat).generate.out_dir, "test", 1)
    ok(cdr("generate", "--params", flat))
    refused = cdr("evaluate", "--policy", "mvp_vertical", "--scenarios", two_d, "--out",
                  root / "z.json", "--params", flat)  # fmt: skip
    assert refused.exit_code != 0 and "needs a 3-D world" in refused.output


@pytest.fixture(scope="module")
def recorded_3d(tiny_3d) -> Path:
    """The showcase episode of the 2-intruder 3-D test set as `mvp_both` flew it, recorded."""
    root, params, _ = tiny_3d
    test = dataset_path(load_params(params).generate.out_dir, "test", 2)
    recorded = root / "trajectories" / "mvp_both.json"
    ok(cdr("evaluate", "--policy", "mvp_both", "--scenarios", test, "--out", root / "t.json",
           "--trajectory", recorded, "--params", params))  # fmt: skip
    return recorded


def test_a_3d_record_keeps_the_altitudes_and_the_vertical_fields(tiny_3d, recorded_3d):
    _, params, _ = tiny_3d
    p = load_params(params)
    s = load_scenarios_3d(dataset_path(p.generate.out_dir, "test", 2))
    r = load_recorded_episode(recorded_3d)
    assert r.trajectory.shape[1] == 4  # t, x, y and the altitude
    assert r.trajectory[0, 3] == s.own_altitude_ft[r.scenario_index]  # it starts at cruise
    assert r.vertical is not None and r.vertical.horizontal is r.scenario
    assert r.vertical.intruder_vz_fpm.tolist() == s.intruder_vz_fpm[r.scenario_index].tolist()
    # The showcase is chosen by its 3-D conflicts: the first with two or more, else the most.
    counts = np.isfinite(nominal_conflicts_3d(s, p.env.world, p.env.vertical)).sum(axis=1)
    assert r.scenario_index == showcase_scenario(s, p.env.world, vertical_world=p.env.vertical)
    assert counts[r.scenario_index] == counts.max() or counts[r.scenario_index] >= 2
    # Written and read back, the record is the same record.
    again = RecordedEpisode.from_json(json.loads(json.dumps(r.to_json())))
    assert np.array_equal(again.trajectory, r.trajectory)
    assert again.vertical.own_altitude_ft == r.vertical.own_altitude_ft


def test_the_side_view_figure_and_gif_draw_a_3d_record(tiny_3d, recorded_3d, tmp_path: Path):
    _, params, _ = tiny_3d
    env = load_params(params).env
    r = load_recorded_episode(recorded_3d)
    png = plots.figure_vertical_trajectories([r], env.world, env.vertical,
                                             out_path=tmp_path / "t.png")  # fmt: skip
    assert png.stat().st_size > 10_000
    gif = plots.vertical_episode_gif(r, env.world, env.vertical, out_path=tmp_path / "e.gif")
    with Image.open(gif) as image:
        assert image.n_frames == len(r.trajectory)
        assert image.size == (plots.GIF_SIZE[0], plots.GIF_SIZE[1] + plots.GIF_STRIP_PX)
    # The strip is drawn from the record alone: the same bytes twice.
    first = gif.read_bytes()
    plots.vertical_episode_gif(r, env.world, env.vertical, out_path=gif)
    assert gif.read_bytes() == first
    # An intruder's drawn altitude is the environment's at each step.
    times = r.trajectory[:, 0]
    altitudes, _ = plots.intruder_altitudes(r, env.world, env.vertical, times)
    s = r.vertical
    vz = env.vertical.per_step(s.intruder_vz_fpm)
    climbing = vz != 0.0
    start = s.intruder_altitude_ft - vz * r.scenario.intruder_spawn
    expected = np.where(
        climbing,
        np.clip(start + vz * times[:, None], np.minimum(s.intruder_level_ft, start),
                np.maximum(s.intruder_level_ft, start)),
        s.intruder_altitude_ft,
    )  # fmt: skip
    assert np.allclose(altitudes, expected)


def test_a_2d_record_has_no_side_view(tmp_path: Path, tiny_3d, recorded_3d):
    r = load_recorded_episode(recorded_3d)
    flat = RecordedEpisode(r.policy, r.scenarios, r.scenario_index, r.scenario,
                           r.trajectory[:, :3], r.episode)  # fmt: skip
    assert set(flat.to_json()["trajectory"]) == {"t", "x", "y"} and "vertical" not in flat.to_json()
    env = load_params(tiny_3d[1]).env
    with pytest.raises(ValueError, match="recorded in a 2-D world"):
        plots.figure_vertical_trajectories([flat], env.world, env.vertical,
                                           out_path=tmp_path / "x.png")  # fmt: skip
    assert not (tmp_path / "x.png").exists()


def test_the_vertical_studys_figures_draw_what_is_recorded(recorded_3d, tmp_path: Path):
    """cdr vertical figures: a trajectories figure per count with a recorded episode, and a GIF
    of each agent flown with altitude; a count with nothing recorded draws nothing."""
    from scratch_repo import ROOT

    from cdr.study.vertical import BaselineRun, baseline_trajectory_path, load_plan
    from cdr.study.vertical import trajectory_path as run_trajectory

    study = tmp_path / "studies" / "vertical"
    study.mkdir(parents=True)
    for name in ("plan.yaml", "params.yaml"):
        shutil.copy(ROOT / "studies" / "vertical" / name, study / name)
    shutil.copy(ROOT / "params.yaml", tmp_path / "params.yaml")
    plan = load_plan(study / "plan.yaml")
    trajectories = tmp_path / "trajectories"
    run = plan.runs["best-heading_altitude-2-s0"]
    for path in (
        run_trajectory(trajectories, run),
        baseline_trajectory_path(trajectories, BaselineRun(policy="mvp_both",
                                                           actions="heading_altitude"), 2),
    ):  # fmt: skip
        path.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(recorded_3d, path)
    out = tmp_path / "figures"
    result = ok(cdr("vertical", "figures", "--plan", study / "plan.yaml",
                    "--trajectories", trajectories, "--out", out))  # fmt: skip
    assert sorted(p.name for p in out.iterdir()) == [
        "episode_best_heading_altitude_2.gif",
        "trajectories_2.png",
    ], result.output
