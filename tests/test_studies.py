"""The paper-budget study (studies/paper): its parameter files, its run matrices, and a run in
parts: part reproduced and committed on one machine, the rest continued in a clone that has no
DVC cache, with the same report as the run that went on where it started."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
import yaml
from scratch_repo import ROOT, dvc, git, scratch_copy, stages_run

from cdr.common.config import ConfigError, load_params
from cdr.study.report.claims import load_claims

STUDY = ROOT / "studies" / "paper"
#: The study's groups of runs: their parameter file and their train / evaluate stages.
GROUPS = {
    "tuned": ("params.yaml", "train", "evaluate"),
    "table1": ("table1.yaml", "train_table1", "evaluate_table1"),
    "best": ("best.yaml", "train_best", "evaluate_best"),
}


def _pipeline() -> dict:
    return yaml.safe_load((STUDY / "dvc.yaml").read_text())


# Parameter files that extend another -------------------------------------------------------


def _write(path: Path, data: dict) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(data))
    return path


def test_extends_merges_mapping_by_mapping(tmp_path: Path):
    _write(tmp_path / "base.yaml", {"train": {"seeds": [0, 1, 2], "torch_threads": 2}})
    study = _write(
        tmp_path / "study" / "p.yaml",
        {"extends": "../base.yaml", "train": {"seeds": [0, 1, 2, 3, 4]}, "profile": "x"},
    )
    p = load_params(study)
    assert p.train.seeds == [0, 1, 2, 3, 4]  # overridden
    assert p.train.torch_threads == 2  # kept from the file it extends
    assert p.profile == "x"


def test_extends_chains_resolve_relative_to_each_file(tmp_path: Path):
    _write(tmp_path / "a.yaml", {"train": {"seeds": [0], "torch_threads": 1}})
    _write(tmp_path / "s" / "b.yaml", {"extends": "../a.yaml", "train": {"seeds": [5]}})
    c = _write(tmp_path / "s" / "c.yaml", {"extends": "b.yaml", "train": {"intruders": [4]}})
    p = load_params(c)
    assert (p.train.seeds, p.train.torch_threads, p.train.intruders) == ([5], 1, [4])


def test_extends_refuses_a_cycle_a_missing_file_and_a_non_path(tmp_path: Path):
    _write(tmp_path / "a.yaml", {"extends": "b.yaml"})
    _write(tmp_path / "b.yaml", {"extends": "a.yaml"})
    with pytest.raises(ConfigError, match="circle"):
        load_params(tmp_path / "a.yaml")
    _write(tmp_path / "c.yaml", {"extends": "nowhere.yaml"})
    with pytest.raises(ConfigError, match=r"nowhere\.yaml"):
        load_params(tmp_path / "c.yaml")
    _write(tmp_path / "d.yaml", {"extends": 3})
    with pytest.raises(ConfigError, match="extends"):
        load_params(tmp_path / "d.yaml")


def test_an_unknown_key_of_a_study_file_is_named(tmp_path: Path):
    _write(tmp_path / "base.yaml", {})
    study = _write(tmp_path / "p.yaml", {"extends": "base.yaml", "train": {"episode": 5}})
    with pytest.raises(ConfigError, match=r"train\.episode"):
        load_params(study)


# The study's files ------------------------------------------------------------------------


@pytest.mark.parametrize("group", GROUPS)
def test_a_group_differs_from_the_default_only_in_train_evaluate_and_profile(group: str):
    default = load_params(ROOT / "params.yaml").model_dump()
    study = load_params(STUDY / GROUPS[group][0]).model_dump()
    differing = {k for k in default if default[k] != study[k]}
    assert differing <= {"profile", "train", "evaluate"}
    assert study["evaluate"]["test_scenarios"] is None  # the whole 1,000-scenario test sets
    assert study["train"]["out_dir"] == f"studies/paper/runs/{group}"
    assert study["train"]["models_dir"] == f"studies/paper/models/{group}"


def test_the_budget_is_in_episodes_past_claim_2s_horizon():
    claims = load_claims()
    horizon = claims.spec("crr_converges")["episodes"] * claims.episode_tolerance  # 2,250
    for params_file, *_ in GROUPS.values():
        p = load_params(STUDY / params_file)
        assert p.train.timesteps is not None  # kept, but the episode budget wins
        for model in p.train.models:
            assert p.train.episode_budget(model) >= horizon


@pytest.mark.parametrize("group", ["table1", "best"])
def test_written_out_matrices_are_their_groups_train_matrix(group: str):
    params_file, train, evaluate = GROUPS[group]
    p = load_params(STUDY / params_file)
    stages = _pipeline()["stages"]
    for stage in (train, evaluate):
        matrix = stages[stage]["matrix"]
        assert matrix == {
            "model": p.train.models,
            "intruders": p.train.intruders,
            "seed": p.train.seeds,
        }
        assert f"--params studies/paper/{params_file}" in stages[stage]["cmd"]


def test_every_param_a_stage_declares_is_in_its_file():
    # DVC reads a stage's params from the named file itself (no `extends`): a key missing
    # there makes the stage fail with "missing from params".
    for name, stage in _pipeline()["stages"].items():
        for entry in stage.get("do", stage).get("params", []):
            for file, keys in entry.items():
                data = yaml.safe_load((STUDY / file).read_text())
                for key in keys:
                    node = data
                    for part in key.split("."):
                        assert isinstance(node, dict) and part in node, f"{name}: {file} {key}"
                        node = node[part]


def test_the_tuned_matrix_is_read_from_the_study_params():
    pipeline = _pipeline()
    assert "params.yaml" in pipeline["vars"]
    assert pipeline["stages"]["train"]["matrix"] == {
        "model": "${train.models}",
        "intruders": "${train.intruders}",
        "seed": "${train.seeds}",
    }


def test_the_best_group_trains_the_best_presets_model():
    best = ROOT / "reports" / "ablation" / "best.yaml"
    if not best.is_file():
        pytest.skip("the ablation has not selected its best preset")
    model = yaml.safe_load(best.read_text())["model"]
    assert load_params(STUDY / "best.yaml").train.models == [model]


# A run in parts ---------------------------------------------------------------------------

#: The tiny study: one intruder count, one seed, a few episodes per run.
TINY = {"intruders": [1], "seeds": [0], "episodes": 6}


def _ok(result) -> str:
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-4000:]
    return result.stdout


def _without_durations(text: str) -> str:
    """Return ``text`` with wall times (which differ between two machines) blanked."""
    return re.sub(r"\d+ h \d+ min \([\d,]+ s\)", "<duration>", text)


def _metrics(repo: Path) -> dict[str, dict]:
    """Return every test summary of the study's tuned group, by path."""
    folder = repo / "reports" / "paper" / "metrics"
    return {
        str(p.relative_to(folder)): json.loads(p.read_text())
        for p in sorted(folder.rglob("*.json"))
    }


@pytest.fixture(scope="module")
def parts(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, str]:
    """The first machine after both parts, a clone that did the second, and the clone's log."""
    base = tmp_path_factory.mktemp("paper")
    first = scratch_copy(base / "first")
    path = first / "studies" / "paper" / "params.yaml"
    study = yaml.safe_load(path.read_text())
    study["train"].update(TINY)
    path.write_text(yaml.safe_dump(study, sort_keys=False))
    # Part 1: the data, the tuning, and one run trained and tested; committed.
    _ok(dvc(first, "repro", "dvc.yaml:tune"))
    _ok(dvc(first, "repro", "studies/paper/dvc.yaml:evaluate@mlp-1-0"))
    git(first, "add", "-A")
    git(first, "commit", "-qm", "part 1")
    # Part 2 on another machine: a clone, without DVC's cache.
    clone = base / "clone"
    git(base, "clone", "-q", str(first), str(clone))
    assert not (clone / "data").exists()
    assert not (clone / "studies" / "paper" / "models").exists()
    # The scenario data is regenerated (the same bytes: nothing downstream goes stale) ...
    assert stages_run(_ok(dvc(clone, "repro", "dvc.yaml:generate"))) == {"generate"}
    # ... and the study continues, skipping what part 1 finished.
    log = _ok(dvc(clone, "repro", "--allow-missing", "studies/paper/dvc.yaml:report@tuned"))
    # The first machine goes on too: the uninterrupted run to compare with.
    _ok(dvc(first, "repro", "studies/paper/dvc.yaml:report@tuned"))
    return first, clone, log


@pytest.mark.slow
def test_a_clone_continues_with_the_unfinished_stages_only(parts):
    _, _, log = parts
    # Stage names without their dvc.yaml (`studies/paper/dvc.yaml:train@cnn-1-0`).
    ran = {name.rsplit(":", 1)[-1] for name in stages_run(log)}
    finished = {"generate", "tune@cnn", "tune@mlp", "train@mlp-1-0", "evaluate@mlp-1-0"}
    assert not ran & finished, ran
    assert {"train@cnn-1-0", "evaluate@cnn-1-0", "figures@tuned", "report@tuned"} <= ran
    assert "baselines@paper-mvp_turn" in ran


@pytest.mark.slow
def test_the_continued_report_equals_the_uninterrupted_one(parts):
    first, clone, _ = parts
    report = (clone / "reports" / "paper" / "README.md").read_text()
    assert _without_durations(report) == _without_durations(
        (first / "reports" / "paper" / "README.md").read_text()
    )
    assert _metrics(clone) == _metrics(first)
    assert {"mlp_1_s0/test_1.json", "cnn_1_s0/test_1.json", "mvp_turn/test_1.json"} <= set(
        _metrics(clone)
    )
    # Its runs trained for the study's episode budget.
    for model in ("cnn", "mlp"):
        summary = json.loads(
            (clone / "studies/paper/runs/tuned" / f"{model}_1_s0" / "summary.json").read_text()
        )
        assert summary["episodes_trained"] == TINY["episodes"]
