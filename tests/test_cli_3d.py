"""The 3-D world through the ``cdr`` command line (issue 24): ``cdr generate`` writes 3-D sets
where params set ``env.vertical``, ``cdr train`` and ``cdr evaluate`` read them, and a set of
the other dimensions is refused by name."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pytest
from tiny_profile import cdr, isolated_mlflow, ok, write_params

from cdr.common.config import ConfigError, load_params
from cdr.sim.scenarios import dataset_path
from cdr.sim.scenarios_3d import load_scenarios_3d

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


def test_recording_a_3d_episode_for_the_figures_is_refused_until_built(tiny_3d):
    root, params, _ = tiny_3d
    test = dataset_path(load_params(params).generate.out_dir, "test", 1)
    out, recorded = root / "t.json", root / "t_traj.json"
    refused = cdr("evaluate", "--policy", "direct", "--scenarios", test, "--out", out,
                  "--trajectory", recorded, "--params", params)  # fmt: skip
    assert refused.exit_code != 0 and "not built yet" in refused.output
    assert not (root / "t.json").exists()
