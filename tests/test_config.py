"""Tests of cdr.common.config: defaults, load_params and its error messages, cross-field checks."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pydantic
import pytest
import yaml

from cdr.common.config import (
    MIN_IMAGE_SIZE,
    ConfigError,
    EnvConfig,
    GenerateConfig,
    ObservationConfig,
    Params,
    ScenarioConfig,
    StrictModel,
    TrainConfig,
    TuneConfig,
    WorldConfig,
    load_params,
    validate,
)

ROOT = Path(__file__).resolve().parents[1]


def write_params(tmp_path: Path, data) -> Path:
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return path


def test_defaults_validate_and_match_the_paper():
    p = Params()
    assert validate(Params, {}) == p
    assert validate(Params, None) == p
    assert (p.env.world.width, p.env.world.height) == (800.0, 600.0)
    assert p.env.observation.n_frames == 4
    assert (p.env.observation.image_height, p.env.observation.image_width) == (84, 84)
    assert p.env.world.collision_radius_px < p.env.world.separation_px
    assert set(p.generate.splits) == {"train", "val", "test"}
    assert p.generate.splits["test"].count == 1000


def differing_keys(code: Any, file: Any, key: str = "") -> list[str]:
    """Return ``key: code value != file value`` for every leaf where the two dumps differ."""
    if isinstance(code, dict) and isinstance(file, dict):
        return [
            line
            for k in sorted(code.keys() | file.keys(), key=str)
            for line in differing_keys(code.get(k), file.get(k), f"{key}.{k}" if key else str(k))
        ]
    return [] if code == file and type(code) is type(file) else [f"{key}: {code!r} != {file!r}"]


def test_the_code_defaults_are_params_yaml_s():
    # One source of defaults: cdr.common.config's defaults are the study's settings, and params.yaml
    # spells each of them out (so that DVC tracks it). A change of the study's settings is a
    # change of both, which this test keeps together.
    differing = differing_keys(
        Params().model_dump(), load_params(ROOT / "params.yaml").model_dump()
    )
    assert not differing, "cdr.common.config default != params.yaml:\n" + "\n".join(differing)


def test_differing_keys_names_each_leaf():
    assert differing_keys({"a": {"b": 1, "c": [1]}}, {"a": {"b": 2, "c": [1], "d": 3}}) == [
        "a.b: 1 != 2",
        "a.d: None != 3",
    ]
    assert differing_keys({"x": 1}, {"x": 1.0}) == ["x: 1 != 1.0"]


def _missing_keys(model: type[StrictModel], data: Any, key: str) -> list[str]:
    """Return the fields of ``model``, through its nested sections, that ``data`` lacks."""
    missing = []
    for name, field in model.model_fields.items():
        where = f"{key}.{name}" if key else name
        if not isinstance(data, dict) or name not in data:
            missing.append(where)
        elif isinstance(field.annotation, type) and issubclass(field.annotation, StrictModel):
            missing += _missing_keys(field.annotation, data[name], where)
    return missing


@pytest.mark.parametrize("name", ["params.yaml", "profiles/tiny.yaml"])
def test_params_files_state_every_key(name: str):
    # DVC sees only what a params file spells out: a knob left to its code default is untracked,
    # and a stage that names a key the file lacks refuses to run.
    data = yaml.safe_load((ROOT / name).read_text())
    assert _missing_keys(Params, data, "") == []
    assert _missing_keys(Params, {"env": {}}, "")[:3] == ["profile", "baselines", "env.world"]


def test_load_params_of_an_empty_file_gives_the_defaults(tmp_path):
    assert load_params(write_params(tmp_path, "")) == Params()


def test_load_params_reads_nested_values(tmp_path):
    path = write_params(
        tmp_path,
        {
            "env": {"world": {"steps_per_action": 4}, "reward": {"target": 20.0}},
            "scenarios": {"p_conflict": 0.5},
            "generate": {"intruders": [1, 2], "splits": {"train": {"count": 10, "seed": 1}}},
        },
    )
    p = load_params(path)
    assert p.env.world.steps_per_action == 4
    assert p.env.reward.target == 20.0
    assert p.scenarios.p_conflict == 0.5
    assert p.generate.intruders == [1, 2]
    assert p.generate.splits["train"].count == 10
    # Untouched knobs keep their defaults.
    assert p.env.world.separation_px == 40.0


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"env": {"world": {"widht": 900}}}, "env.world.widht: Extra inputs are not permitted"),
        ({"envv": {}}, "envv: Extra inputs are not permitted"),
        ({"env": {"world": {"width": "wide"}}}, "env.world.width: Input should be a valid number"),
        (
            {"env": {"world": {"steps_per_action": 2.5}}},
            "env.world.steps_per_action: Input should be a valid integer",
        ),
        (
            {"env": {"world": {"steps_per_action": 0}}},
            "env.world.steps_per_action: Input should be greater than or equal to 1 (got 0)",
        ),
        (
            {"env": {"observation": {"image_height": MIN_IMAGE_SIZE - 1}}},
            "env.observation.image_height: Input should be greater than or equal to 36 (got 35)",
        ),
        (
            {"env": {"reward": {"collision": 5.0}}},
            "env.reward.collision: Input should be less than or equal to 0 (got 5.0)",
        ),
        (
            {"scenarios": {"p_conflict": 1.5}},
            "scenarios.p_conflict: Input should be less than or equal to 1 (got 1.5)",
        ),
        (
            {"generate": {"splits": {"train": {"count": 0, "seed": 1}}}},
            "generate.splits.train.count: Input should be greater than 0 (got 0)",
        ),
        (
            {"generate": {"splits": {"holdout": {"count": 5, "seed": 1}}}},
            "generate.splits.holdout",
        ),
    ],
)
def test_load_params_names_the_offending_key(tmp_path, data, message):
    path = write_params(tmp_path, data)
    with pytest.raises(ConfigError) as err:
        load_params(path)
    text = str(err.value)
    assert text.startswith(f"invalid parameters in {path}:")
    assert message in text


def test_load_params_lists_every_problem(tmp_path):
    path = write_params(tmp_path, {"env": {"world": {"width": -1, "height": -1}}})
    with pytest.raises(ConfigError, match=r"(?s)env\.world\.width: .*env\.world\.height: "):
        load_params(path)


def test_load_params_refuses_a_missing_file(tmp_path):
    with pytest.raises(
        ConfigError, match=re.escape(f"params file not found: {tmp_path / 'x.yaml'}")
    ):
        load_params(tmp_path / "x.yaml")


def test_load_params_refuses_invalid_yaml(tmp_path):
    path = write_params(tmp_path, "env: [unclosed\n")
    with pytest.raises(ConfigError, match="is not valid YAML"):
        load_params(path)


def test_load_params_refuses_a_non_mapping(tmp_path):
    path = write_params(tmp_path, "- 1\n- 2\n")
    with pytest.raises(ConfigError, match="must hold a mapping of sections, got list"):
        load_params(path)


def test_collision_radius_must_be_smaller_than_the_separation():
    with pytest.raises(
        pydantic.ValidationError, match=r"collision_radius_px \(40.0\) must be smaller"
    ):
        WorldConfig(collision_radius_px=40.0, separation_px=40.0)
    with pytest.raises(ConfigError, match=r"env\.world: Value error, collision_radius_px \(50.0\)"):
        validate(Params, {"env": {"world": {"collision_radius_px": 50.0}}})
    assert WorldConfig(collision_radius_px=39.0).collision_radius_px == 39.0


@pytest.mark.parametrize(
    ("lo", "hi"),
    [
        ("own_speed_min", "own_speed_max"),
        ("intruder_speed_min", "intruder_speed_max"),
        ("target_distance_min_px", "target_distance_max_px"),
        ("conflict_fraction_min", "conflict_fraction_max"),
    ],
)
def test_ranges_must_be_ordered(lo, hi):
    with pytest.raises(
        ConfigError, match=rf"scenarios: Value error, {lo} \(0.9\) must not exceed {hi} \(0.8\)"
    ):
        validate(Params, {"scenarios": {lo: 0.9, hi: 0.8}})
    # Equal ends are a fixed value, allowed (the default ownship speed is 2.5 to 2.5).
    assert getattr(ScenarioConfig(**{lo: 0.8, hi: 0.8}), lo) == 0.8


def test_intensities_must_differ():
    with pytest.raises(
        pydantic.ValidationError, match=r"intensities must differ, got \(170, 170, 85\)"
    ):
        ObservationConfig(ownship_intensity=170)
    with pytest.raises(ConfigError, match=r"env\.observation: Value error"):
        validate(Params, {"env": {"observation": {"target_intensity": 255}}})


def test_intruder_counts_must_be_positive():
    with pytest.raises(ConfigError, match=r"intruders must all be >= 1, got \[0\]"):
        validate(GenerateConfig, {"intruders": [1, 0]})
    with pytest.raises(ConfigError, match="intruders: List should have at least 1 item"):
        validate(GenerateConfig, {"intruders": []})


def test_assignment_is_validated():
    world = WorldConfig()
    with pytest.raises(pydantic.ValidationError, match="greater than 0"):
        world.width = -5.0
    with pytest.raises(pydantic.ValidationError, match="must be smaller than separation_px"):
        world.collision_radius_px = 45.0


def test_env_config_accepts_partial_sections():
    cfg = validate(EnvConfig, {"observation": {"image_width": 64}}, "config")
    assert cfg.observation.image_width == 64
    assert cfg.observation.image_height == 84
    assert cfg.world == WorldConfig()


@pytest.mark.parametrize(
    ("name", "profile"),
    [
        ("params.yaml", "default"),
        ("profiles/tiny.yaml", "tiny"),
        ("studies/paper/params.yaml", "paper"),
        ("studies/paper/table1.yaml", "paper"),
        ("studies/paper/best.yaml", "paper"),
    ],
)
def test_every_shipped_parameter_file_validates(name, profile):
    root = Path(__file__).resolve().parents[1]
    assert load_params(root / name).profile == profile


@pytest.mark.parametrize("name", ["params.yaml", "profiles/tiny.yaml"])
def test_every_param_a_stage_declares_is_spelled_out_in_each_profile(name):
    # DVC reads a stage's params from the file itself, not from the defaults of cdr.common.config: a
    # profile that leaves out a declared key makes that stage fail with "missing from params".
    root = Path(__file__).resolve().parents[1]
    stages = yaml.safe_load((root / "dvc.yaml").read_text())["stages"]
    profile = yaml.safe_load((root / name).read_text())
    declared = {k for stage in stages.values() for k in stage.get("params", [])}
    assert declared
    for key in sorted(declared):
        node = profile
        for part in key.split("."):
            assert isinstance(node, dict) and part in node, f"{name} does not give {key}"
            node = node[part]


def test_training_budget_and_validation_interval_are_one_number_or_one_per_model():
    assert TrainConfig(timesteps=500).budget("cnn") == 500
    per_model = TrainConfig(
        timesteps={"cnn": 100, "mlp": 400}, eval_every_steps={"cnn": 50, "mlp": 200}
    )
    assert (per_model.budget("cnn"), per_model.budget("mlp")) == (100, 400)
    assert (per_model.eval_every("cnn"), per_model.eval_every("mlp")) == (50, 200)
    assert TrainConfig(eval_every_steps=70).eval_every("mlp") == 70
    with pytest.raises(ValueError, match="timesteps has no value for model"):
        TrainConfig(models=["cnn", "mlp"], timesteps={"cnn": 100})
    with pytest.raises(ValueError, match="eval_every_steps has no value for model"):
        TrainConfig(models=["cnn", "mlp"], eval_every_steps={"mlp": 100})
    with pytest.raises(ValueError, match="greater than 0"):
        TrainConfig(timesteps={"cnn": 0, "mlp": 1})
    with pytest.raises(ValueError, match="greater than 0"):
        TrainConfig(eval_every_steps={"cnn": 0, "mlp": 1})


def _tune(**mlp) -> dict:
    return {"models": {"mlp": {"n_trials": 1, "timesteps": 10, "eval_every_steps": 5, **mlp}}}


def test_a_model_may_replace_a_search_range_but_not_add_one():
    cfg = TuneConfig.model_validate(_tune(search_space={"train_freq": {"choices": [1, 2]}}))
    assert cfg.space_of("mlp")["train_freq"].choices == [1, 2]
    assert cfg.space_of("cnn")["train_freq"].choices == cfg.search_space["train_freq"].choices
    with pytest.raises(ValueError, match=r"models.mlp.search_space names \['eps0'\]"):
        TuneConfig.model_validate(_tune(search_space={"eps0": {"low": 0.1, "high": 0.9}}))


@pytest.mark.parametrize(
    ("point", "message"),
    [
        ({"eps0": 0.5}, r"models.mlp.enqueue\[0\].eps0 is not a searched parameter"),
        ({"batch_size": 48}, r"enqueue\[0\].batch_size = 48 is outside its search range"),
        ({"gamma": 1.5}, r"enqueue\[0\].gamma = 1.5 is outside its search range"),
    ],
)
def test_enqueued_points_must_lie_in_the_search_space(point, message):
    with pytest.raises(ValueError, match=message):
        TuneConfig.model_validate(_tune(enqueue=[point]))
    assert TuneConfig.model_validate(_tune(enqueue=[{"gamma": 0.97, "batch_size": 64}]))


def test_test_only_intruder_counts_get_a_test_set_and_nothing_else():
    g = GenerateConfig(intruders=[1, 2], test_only_intruders=[6, 8])
    assert g.test_intruders == [1, 2, 6, 8]
    assert g.datasets() == [
        ("train", 1),
        ("train", 2),
        ("val", 1),
        ("val", 2),
        ("test", 1),
        ("test", 2),
        ("test", 6),
        ("test", 8),
    ]
    with pytest.raises(ConfigError, match=r"test_only_intruders \[2\] are in intruders too"):
        validate(GenerateConfig, {"intruders": [1, 2], "test_only_intruders": [2, 6]})
    with pytest.raises(ConfigError, match=r"test_only_intruders must all be >= 1, got \[0\]"):
        validate(GenerateConfig, {"test_only_intruders": [0]})
