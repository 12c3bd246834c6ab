"""Tests for the ablation (cdr.study.ablation, cdr.study.report.ablation): its configs, selection,
the ``best`` preset, and a tiny ablation run end to end, in-process."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from tiny_profile import cdr, isolated_mlflow, ok, write_params

from cdr.common import rates
from cdr.common.config import (
    ConfigError,
    Params,
    flatten,
    load_params,
    shift_conflict,
    validate,
)
from cdr.study import ablation as ab
from cdr.study.report.ablation import targets

ROOT = Path(__file__).resolve().parents[1]


def test_the_committed_ablation_params_validate_with_the_study_s():
    a = ab.load_ablation(ROOT / "ablation" / "params.yaml")
    ab.check_configs(load_params(ROOT / "params.yaml"), a)
    # Every departure is one change of its model's base; the bases have none.
    assert all(a.configs[b].params == {} for b in a.bases.values())
    assert all(d.params for n, d in a.configs.items() if n not in a.bases.values())


def _ablation(**configs) -> ab.AblationConfig:
    return ab.AblationConfig(configs={"cnn": {"model": "cnn"}, "mlp": {"model": "mlp"}, **configs})


def test_a_config_s_params_are_the_study_s_with_its_overrides():
    a = _ablation(mlp_x={"model": "mlp", "params": {"agent": {"double_q": True}}})
    p = ab.config_params(Params(), a, "mlp_x")
    assert p.agent.double_q is True
    assert p.agent.learning_rate == Params().agent.learning_rate  # untouched keys stay
    assert p.train.models == ["mlp"]
    assert p.train.out_dir == "ablation/runs/configs/mlp_x"
    assert p.evaluate.test_scenarios is None  # all of each test set


@pytest.mark.parametrize(
    ("configs", "message"),
    [
        (
            {"mlp_shift": {"model": "mlp", "params": {"agent": {"augmentation": "random_shift"}}}},
            r"(?s)ablation config 'mlp_shift'.*augmentation 'random_shift' shifts image",
        ),
        (
            {
                "cnn_pos": {
                    "model": "cnn",
                    "params": {"train": {"observations": {"cnn": "positions"}}},
                }
            },
            r"(?s)ablation config 'cnn_pos'.*observations.cnn is 'positions'",
        ),
        (
            {"q": {"model": "mlp", "params": {"agent": {"algorithm": "qrdqn", "double_q": True}}}},
            r"(?s)ablation config 'q'.*'qrdqn' does not support double_q",
        ),
    ],
)
def test_an_impossible_config_is_refused_by_name_before_anything_runs(configs, message):
    with pytest.raises(ConfigError, match=message):
        ab.check_configs(Params(), _ablation(**configs))


def test_the_ablation_file_s_own_mistakes_are_refused():
    with pytest.raises(ValueError, match="'best' is the combination's name"):
        _ablation(best={"model": "mlp"})
    with pytest.raises(ValueError, match=r"may override \['agent', 'env', 'train'\] only"):
        _ablation(x={"model": "mlp", "params": {"generate": {"intruders": [1]}}})
    with pytest.raises(ValueError, match=r"bases\.mlp: 'mlp' must be a mlp without overrides"):
        ab.AblationConfig(
            configs={"cnn": {"model": "cnn"}, "mlp": {"model": "mlp", "params": {"agent": {}}}}
        )
    with pytest.raises(ConfigError, match="unknown ablation config 'nope'"):
        ab.departure(_ablation(), "nope")


def test_merge_replaces_leaves_and_merges_mappings():
    base = {"a": {"b": 1, "c": {"d": 2}}, "e": [1, 2]}
    got = ab.merge(base, {"a": {"c": {"d": 3}, "f": 4}, "e": [9]})
    assert got == {"a": {"b": 1, "c": {"d": 3}, "f": 4}, "e": [9]}
    assert base["a"]["c"]["d"] == 2  # a new dict


def test_flatten_gives_the_leaves_that_merge_would_set():
    overrides = {"agent": {"double_q": True, "n_steps": 3}, "env": {}, "seed": 0}
    assert flatten(overrides) == {"agent.double_q": True, "agent.n_steps": 3, "seed": 0}
    # An empty mapping sets nothing: merging it leaves the base as it was.
    assert ab.merge({"env": {"a": 1}}, {"env": {}}) == {"env": {"a": 1}}


def test_episodes_to_threshold_is_where_the_rate_stays_above_to_the_end():
    nan = float("nan")
    assert rates.episodes_to_threshold([nan, 0.96, 0.94, 0.95, 0.97], 0.95) == 4
    assert rates.episodes_to_threshold([0.96, 0.97], 0.95) == 1
    assert rates.episodes_to_threshold([0.96, 0.90], 0.95) is None
    assert rates.episodes_to_threshold([nan, nan], 0.95) is None
    assert rates.episodes_to_threshold([0.9, 0.99], 0.95, episodes=[10, 20]) == 20


def _rows(success: float, crr: float) -> list[dict]:
    return [{"success_rate": success, "crr": crr, "test_intruders": 1}]


def test_select_combines_the_improving_departures_of_the_best_model():
    a = _ablation(
        mlp_a={"model": "mlp", "params": {"agent": {"double_q": True}}},
        mlp_b={"model": "mlp", "params": {"agent": {"dueling": True, "reward_scale": 0.5}}},
        mlp_c={"model": "mlp", "params": {"agent": {"reward_scale": 0.1}}},
        mlp_worse={"model": "mlp", "params": {"agent": {"n_steps": 5}}},
        cnn_a={"model": "cnn", "params": {"agent": {"double_q": True}}},
    )
    results = {
        "cnn": _rows(0.80, 0.7),
        "cnn_a": _rows(0.85, 0.7),
        "mlp": _rows(0.90, 0.8),
        "mlp_a": _rows(0.91, 0.8),  # +0.01
        "mlp_b": _rows(0.93, 0.8),  # +0.03
        "mlp_c": _rows(0.92, 0.8),  # +0.02: its reward_scale is mlp_b's key, so it is left out
        "mlp_worse": _rows(0.89, 0.9),
    }
    best = ab.select_best(Params(), a, results)
    assert best["model"] == "mlp"
    assert best["departures"] == ["mlp_b", "mlp_a"]
    assert best["params"] == {"agent": {"double_q": True, "dueling": True, "reward_scale": 0.5}}
    assert best["skipped"] == {"mlp_c": "sets agent.reward_scale, as mlp_b did"}
    assert best["about"] == "mlp with mlp_b, mlp_a (not combined: mlp_c)"


def test_select_leaves_out_random_shift_on_the_diagram_whose_gain_it_was_not_measured_on():
    # The committed ablation's case: the diagram gained most, random shift (measured on the
    # paper's image) next. Shifting the diagram moves the ownship's velocity off its origin.
    a = _ablation(
        cnn_ssd={"model": "cnn", "params": {"train": {"observations": {"cnn": "ssd"}}}},
        cnn_shift={"model": "cnn", "params": {"agent": {"augmentation": "random_shift"}}},
        cnn_ego={"model": "cnn", "params": {"train": {"observations": {"cnn": "ego_image"}}}},
    )
    results = {
        "cnn": _rows(0.85, 0.7),
        "cnn_ssd": _rows(0.99, 0.99),
        "cnn_shift": _rows(0.90, 0.7),
        "cnn_ego": _rows(0.87, 0.5),
        "mlp": _rows(0.82, 0.8),
    }
    best = ab.select_best(Params(), a, results)
    assert (best["model"], best["departures"]) == ("cnn", ["cnn_ssd"])
    assert best["params"] == {"train": {"observations": {"cnn": "ssd"}}}
    assert set(best["skipped"]) == {"cnn_shift", "cnn_ego"}
    assert "random_shift' assumes a translation-invariant image" in best["skipped"]["cnn_shift"]
    assert "train.observations.cnn is 'ssd'" in best["skipped"]["cnn_shift"]
    assert best["skipped"]["cnn_ego"] == "sets train.observations.cnn, as cnn_ssd did"
    # Without the diagram, random shift (on the paper's image) wins, and the ego image, being
    # anchored at the ownship as well, cannot join it.
    results["cnn_ssd"] = _rows(0.80, 0.7)
    best = ab.select_best(Params(), a, results)
    assert (best["departures"], list(best["skipped"])) == (["cnn_shift"], ["cnn_ego"])
    assert best["params"] == {"agent": {"augmentation": "random_shift"}}
    assert "observations.cnn is 'ego_image'" in best["skipped"]["cnn_ego"]


@pytest.mark.parametrize("mode", ["ssd", "ego_image"])
def test_a_config_with_random_shift_on_an_image_anchored_at_the_ownship_is_refused(mode):
    a = _ablation(
        cnn_x={
            "model": "cnn",
            "params": {
                "agent": {"augmentation": "random_shift"},
                "train": {"observations": {"cnn": mode}},
            },
        }
    )
    message = rf"ablation config 'cnn_x':(.|\n)*observations.cnn is '{mode}'"
    with pytest.raises(ConfigError, match=message):
        ab.check_configs(Params(), a)
    base = ab.config_params(Params(), _ablation(), "cnn")
    assert shift_conflict(base.agent.augmentation, base.train.observation_of("cnn"), "cnn") is None


@pytest.mark.parametrize("mode", ["ssd", "ego_image"])
def test_cdr_train_refuses_the_pair_that_the_ablation_refuses(mode):
    # One rule in Params: random shift on an image anchored at the ownship is refused anywhere.
    data = {"agent": {"augmentation": "random_shift"}, "train": {"models": ["cnn"],
            "observations": {"cnn": mode}}}  # fmt: skip
    with pytest.raises(
        ConfigError, match=rf"observations.cnn is '{mode}', anchored at the ownship"
    ):
        validate(Params, data)


def test_with_no_improvement_best_is_the_better_base():
    a = _ablation(mlp_x={"model": "mlp", "params": {"agent": {"double_q": True}}})
    results = {"cnn": _rows(0.9, 0.8), "mlp": _rows(0.8, 0.8), "mlp_x": _rows(0.7, 0.8)}
    best = ab.select_best(Params(), a, results)
    assert (best["model"], best["params"], best["departures"]) == ("cnn", {}, [])
    assert best["skipped"] == {}


def test_seed_mean_is_the_seed_bootstrap_of_cdr_aggregates():
    s = [
        {"x": 0.9, "x_ci_low": 0.86, "x_ci_high": 0.94},
        {"x": 0.8, "x_ci_low": 0.72, "x_ci_high": 0.88},
    ]
    # Resampled means of the seeds 0.9 and 0.8: 0.8, 0.85, 0.9 with 1/4, 1/2, 1/4.
    assert ab.seed_mean(s, "x") == pytest.approx((0.85, 0.8, 0.9))
    # One seed: its own interval over test episodes.
    assert ab.seed_mean(s[:1], "x") == (0.9, 0.86, 0.94)


def test_targets_are_judged_against_mvp_turn():
    def row(k, success, crr, to95=None):
        return {"test_intruders": k, "success_rate": success, "crr": crr, "episodes_to_95": to95}

    results = {
        ab.BEST: [
            row(1, 0.96, 0.97, 400),
            row(2, 0.88, 0.95),
            row(3, 0.85, 0.93),
            row(4, 0.80, 0.9),
        ],
        "mvp_turn": [row(1, 0.94, 0.94), row(2, 0.89, 0.94), row(3, 0.86, 0.92), row(4, 0.82, 0.9)],
    }
    t = targets(results, ab.Targets(), [1, 2, 3, 4])
    assert [x["met"] for x in t] == [True, True, True]
    results[ab.BEST][0]["episodes_to_95"] = 600  # too late
    results[ab.BEST][3]["crr"] = 0.89  # below mvp_turn at 4
    t = targets(results, ab.Targets(), [1, 2, 3, 4])
    assert [x["met"] for x in t] == [False, False, True]
    assert "at 1 (0.960 vs 0.940)" in t[2]["why"]


def test_the_best_preset_before_the_ablation_is_refused_like_tuned(tmp_path):
    with pytest.raises(ConfigError, match=r"the 'best' preset reads .*best.yaml, which does not"):
        ab.best_params(Params(), tmp_path / "best.yaml", "mlp")
    (tmp_path / "best.yaml").write_text(yaml.safe_dump({"model": "cnn", "about": "x"}))
    with pytest.raises(ConfigError, match="train it with --model cnn, not mlp"):
        ab.best_params(Params(), tmp_path / "best.yaml", "mlp")


def test_the_best_preset_sets_its_keys_but_a_params_departure_at_one_of_them_wins(tmp_path):
    best = {
        "model": "cnn",
        "about": "x",
        "params": {"train": {"observations": {"cnn": "ssd"}}, "agent": {"double_q": True}},
    }
    (tmp_path / "best.yaml").write_text(yaml.safe_dump(best))
    # The project's params (Params() equals params.yaml): the preset's values are merged in.
    plain = ab.best_params(Params(), tmp_path / "best.yaml", "cnn")
    assert plain.train.observations["cnn"] == "ssd"
    assert plain.agent.double_q is True
    assert plain.train.observations["mlp"] == Params().train.observations["mlp"]
    # Params that depart at one of the preset's keys keep their value there, and only there.
    mine = Params.model_validate(
        {"train": {"observations": {"cnn": "ssd_set", "mlp": "positions"}, "seeds": [7]}}
    )
    kept = ab.best_params(mine, tmp_path / "best.yaml", "cnn")
    assert kept.train.observations["cnn"] == "ssd_set"
    assert kept.agent.double_q is True
    assert kept.train.seeds == [7]
    # An empty mapping of the preset still sets what a merge sets with it: the 3-D world.
    best["params"]["env"] = {"vertical": {}}
    (tmp_path / "best.yaml").write_text(yaml.safe_dump(best))
    flat = Params.model_validate({"generate": {"out_dir": "data/scenarios_3d"}})
    assert flat.env.vertical is None
    assert ab.best_params(flat, tmp_path / "best.yaml", "cnn").env.vertical is not None


# --- a tiny ablation, end to end -------------------------------------------------------------


@pytest.fixture(scope="module")
def tiny_ablation(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Path, Path]]:
    root = tmp_path_factory.mktemp("ablation")
    with isolated_mlflow(root):
        params = write_params(root, train={"timesteps": 400, "eval_every_steps": 200})
        ok(cdr("generate", "--params", params))
        ablation = root / "ablation.yaml"
        ablation.write_text(
            yaml.safe_dump(
                {
                    "params": str(params),
                    "seeds": [0],
                    "preset": "paper",
                    "runs_dir": str(root / "runs/ablation"),
                    "models_dir": str(root / "models/ablation"),
                    "reports_dir": str(root / "reports/ablation"),
                    "baselines": ["mvp_turn"],
                    "bases": {"mlp": "mlp"},
                    "configs": {
                        "mlp": {"model": "mlp", "about": "base"},
                        "mlp_double_q": {
                            "model": "mlp",
                            "about": "double",
                            "params": {"agent": {"double_q": True}},
                        },
                        "mlp_speed": {
                            "model": "mlp",
                            "about": "speed",
                            "params": {"env": {"actions": "heading_speed"}},
                        },
                    },
                    "best": {"intruders": [1, 2], "test_intruders": [1, 2]},
                }
            )
        )
        for name in ("mlp", "mlp_double_q", "mlp_speed"):
            ok(cdr("ablation", "train", "--config", name, "--ablation", ablation))
            ok(cdr("ablation", "evaluate", "--config", name, "--ablation", ablation))
        ok(cdr("ablation", "baselines", "--ablation", ablation))
        ok(cdr("ablation", "select", "--ablation", ablation))
        ok(cdr("ablation", "train", "--config", "best", "--ablation", ablation))
        ok(cdr("ablation", "evaluate", "--config", "best", "--ablation", ablation))
        ok(cdr("ablation", "report", "--ablation", ablation))
        yield root, ablation


def test_a_tiny_ablation_writes_its_report_summary_and_best_preset(tiny_ablation):
    root, _ = tiny_ablation
    reports = root / "reports/ablation"
    summary = json.loads((reports / "summary.json").read_text())
    best = yaml.safe_load((reports / "best.yaml").read_text())
    assert best["model"] == "mlp"
    # summary.json: every config at its count, best at both, mvp_turn at every test count.
    assert set(summary["configs"]) == {"mlp", "mlp_double_q", "mlp_speed", "best", "mvp_turn"}
    assert set(summary["configs"]["best"]) == {"1", "2"}
    assert set(summary["configs"]["mvp_turn"]) == {"1", "2"}
    for name in ("mlp", "mlp_double_q", "mlp_speed"):
        got = summary["configs"][name]["1"]
        run = json.loads(
            (reports / "metrics/configs" / name / "mlp_1_s0" / "test_1.json").read_text()
        )
        # One seed: the seed mean is that run's test rate, on every test scenario (20).
        assert got["success_rate"] == run["success_rate"]
        assert got["crr"] == run["crr"]
        assert got["n_episodes"] == 20
        assert "episodes_to_95" in got
    # The speed config trained and was tested with six actions.
    run = json.loads((root / "runs/ablation/configs/mlp_speed/mlp_1_s0/run.json").read_text())
    assert run["actions"] == "heading_speed"
    readme = (reports / "README.md").read_text()
    assert "## One departure at a time" in readme and "`mlp_double_q`" in readme
    assert "## The targets" in readme
    assert (reports / "learning_curves.png").stat().st_size > 0
    # The best runs' test episodes are kept for the failure table.
    assert (reports / "episodes/best/mlp_2_s0/test_2.csv").is_file()


def test_train_preset_best_uses_the_ablation_s_combination(tiny_ablation):
    root, _ = tiny_ablation
    params = load_params(root / "params.yaml")
    data = params.model_dump(mode="json")
    data["train"]["best_preset"] = str(root / "reports/ablation/best.yaml")
    data["train"]["timesteps"] = 200
    p = root / "best_params.yaml"
    p.write_text(yaml.safe_dump(data))
    out = root / "runs/best_cli"
    (root / "tuned").mkdir(exist_ok=True)
    (root / "tuned" / "mlp.yaml").write_text("{}\n")
    ok(
        cdr(
            "train",
            "--model",
            "mlp",
            "--intruders",
            1,
            "--preset",
            "best",
            "--out",
            out,
            "--params",
            p,
        )
    )
    assert json.loads((out / "run.json").read_text())["preset"] == "best"
    refused = cdr(
        "train",
        "--model",
        "cnn",
        "--intruders",
        1,
        "--preset",
        "best",
        "--out",
        root / "runs/x",
        "--params",
        p,
    )
    assert refused.exit_code == 2
    assert "train it with --model mlp, not cnn" in refused.output
