"""The vertical study (studies/vertical, issue 24 part 4): its plan, its pipeline's matrices and
paths, and its report's rules on synthetic test metrics."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import yaml
from scratch_repo import ROOT
from tiny_profile import cdr, ok

from cdr.common.config import ConfigError, load_params
from cdr.common.names import STATISTICS, STATISTICS_3D
from cdr.study.report import vertical as report
from cdr.study.vertical import baseline_metrics_dir, load_plan, metrics_dir, run_dir

STUDY = ROOT / "studies" / "vertical"
PLAN = STUDY / "plan.yaml"


def _pipeline() -> dict:
    return yaml.safe_load((STUDY / "dvc.yaml").read_text())


# The plan and the pipeline ------------------------------------------------------------------


def test_the_plan_runs_every_agent_with_both_action_sets_at_every_count_and_seed():
    plan = load_plan(PLAN)
    assert len(plan.runs) == len(plan.agents) * 2 * 4 * 3
    assert {r.actions for r in plan.runs.values()} == {"heading", "heading_altitude"}
    assert plan.reference == "heading" and plan.others() == ["heading_altitude"]
    # Every baseline is flown with each of its sets, the planner with both.
    assert plan.baseline_runs["planner-heading"].policy == "planner"
    assert "planner-heading_altitude" in plan.baseline_runs


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d["runs"].pop("best-heading-1-s0"), "runs: not the product"),
        (lambda d: d["runs"]["cnn-heading-2-s1"].update(seed=7), "runs: not the product"),
        (lambda d: d["baseline_runs"].pop("planner-heading"), "baseline_runs"),
        (lambda d: d["rivals"]["heading"].append("mvp_both"), "not flown so"),
        (lambda d: d["action_sets"].update(sideways="no"), "unknown"),
        (lambda d: d["rules"].pop("answer"), "rules: missing"),
        (lambda d: d["agents"].update(baselines=d["agents"]["best"]), "metrics folder"),
    ],
)
def test_an_inconsistent_plan_is_refused_by_name(tmp_path: Path, change, message):
    data = yaml.safe_load(PLAN.read_text())
    change(data)
    path = tmp_path / "plan.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=message):
        load_plan(path)


def test_the_pipeline_iterates_over_the_plans_matrices():
    pipeline = _pipeline()
    assert pipeline["vars"] == ["plan.yaml:runs,baseline_runs"]
    for stage in ("train", "evaluate"):
        assert pipeline["stages"][stage]["foreach"] == "${runs}"
    assert pipeline["stages"]["baselines"]["foreach"] == "${baseline_runs}"


def _resolve(template: str, item: dict) -> str:
    for key, value in item.items():
        template = template.replace(f"${{item.{key}}}", str(value))
    return template


def test_the_pipelines_paths_are_where_the_report_reads(tmp_path: Path):
    """dvc.yaml writes each run's summary and test metrics, and each baseline's, where
    :mod:`cdr.study.vertical` says they are (relative to the study's and the report's
    folders)."""
    plan, stages = load_plan(PLAN), _pipeline()["stages"]
    runs, metrics = Path("runs"), Path("../../reports/vertical/metrics")
    for run in plan.runs.values():
        item = run.model_dump()
        (summary,) = [next(iter(m)) for m in stages["train"]["do"]["metrics"]]
        assert Path(_resolve(summary, item)) == run_dir(runs, run) / "summary.json"
        (tests,) = [next(iter(m)) for m in stages["evaluate"]["do"]["metrics"]]
        label = f"cnn_{run.intruders}_s{run.seed}"
        assert Path(_resolve(tests, item)) == metrics_dir(metrics, run.agent, run.actions) / label
        assert f"--preset {run.preset}" in _resolve(stages["train"]["do"]["cmd"], item)
    for baseline in plan.baseline_runs.values():
        (out,) = [next(iter(m)) for m in stages["baselines"]["do"]["metrics"]]
        expected = baseline_metrics_dir(metrics, baseline.actions) / baseline.policy
        assert Path(_resolve(out, baseline.model_dump())) == expected


@pytest.mark.parametrize("actions", ["heading", "heading_altitude"])
def test_each_action_set_is_the_study_world_with_only_its_actions(actions: str):
    p = load_params(STUDY / "params" / f"{actions}.yaml")
    world = load_params(STUDY / "params.yaml")
    assert p.env.vertical is not None and p.env.actions == actions
    assert p.model_dump(exclude={"env"}) == world.model_dump(exclude={"env"})
    assert p.env.model_dump(exclude={"actions"}) == world.env.model_dump(exclude={"actions"})
    # Its own 3-D sets, the default profile's budget, one core per run.
    assert p.generate.out_dir != load_params(ROOT / "params.yaml").generate.out_dir
    assert p.train.timesteps == load_params(ROOT / "params.yaml").train.timesteps
    assert p.train.torch_threads == 1


# The report, on synthetic test metrics ---------------------------------------------------------


def _summary(success: float, spread: float = 0.005, **extra: float) -> dict:
    data: dict = {}
    for stat in (*STATISTICS, *STATISTICS_3D):
        data.update({stat: 0.0, f"{stat}_ci_low": 0.0, f"{stat}_ci_high": 0.0})
    for stat in ("success_rate", "crr"):
        data.update({stat: success, f"{stat}_ci_low": success - spread,
                     f"{stat}_ci_high": success + spread})  # fmt: skip
    for stat, value in extra.items():
        data.update({stat: value, f"{stat}_ci_low": value, f"{stat}_ci_high": value})
    return data


def _write(path: Path, data: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data))


@pytest.fixture
def synthetic(tmp_path: Path) -> Path:
    """The plan, and test metrics in which altitude lifts `best`'s success from 0.80 to 0.95 at
    every count, changes nothing for `cnn` (0.70 either way), and the planner's is 1.00 with
    both; `best`'s 4-intruder runs with altitude lack seed 2."""
    study = tmp_path / "studies" / "vertical"
    study.mkdir(parents=True)
    shutil.copy(PLAN, study / "plan.yaml")
    plan = load_plan(PLAN)
    metrics = tmp_path / "reports" / "vertical" / "metrics"
    lift = {"heading": 0.80, "heading_altitude": 0.95}
    for run in plan.runs.values():
        if (run.agent, run.actions, run.intruders, run.seed) == ("best", "heading_altitude", 4, 2):
            continue
        success = lift[run.actions] if run.agent == "best" else 0.70
        success += 0.002 * run.seed  # a seed spread far inside the gap
        vertical = 1.5 if run.actions == "heading_altitude" else 0.0
        data = _summary(success, vertical_changes_per_episode=vertical)
        data.update(policy="cnn", n_intruders=run.intruders, train_intruders=run.intruders,
                    train_seed=run.seed, n_episodes=1000)  # fmt: skip
        label = f"cnn_{run.intruders}_s{run.seed}"
        _write(metrics_dir(metrics, run.agent, run.actions) / label / f"test_{run.intruders}.json",
               data)  # fmt: skip
        _write(run_dir(study / "runs", run) / "summary.json", {"train_seconds": 60.0})
    for baseline in plan.baseline_runs.values():
        for k in plan.intruders:
            data = _summary(1.0 if baseline.policy == "planner" else 0.9, spread=0.01)
            data.update(policy=baseline.policy, n_intruders=k, n_episodes=1000)
            folder = baseline_metrics_dir(metrics, baseline.actions) / baseline.policy
            _write(folder / f"test_{k}.json", data)
    return tmp_path


def test_the_rules_find_what_the_synthetic_metrics_hold(synthetic: Path):
    plan = load_plan(PLAN)
    table = report.results(plan, synthetic / "reports" / "vertical" / "metrics")
    verdicts = report.adds(plan, table)
    for k in (1, 2, 3):
        assert verdicts[("best", "heading_altitude", k, "success_rate")] == "better"
        assert verdicts[("cnn", "heading_altitude", k, "crr")] == "not distinguishable"
    # A count without all its seeds has no verdict, so the answer waits for it ...
    assert ("best", "heading_altitude", 4, "success_rate") not in verdicts
    assert report.answer(plan, verdicts, "best", "heading_altitude") is None
    # ... and the agents that have every count get theirs.
    assert report.answer(plan, verdicts, "cnn", "heading_altitude") == report.MIXED
    assert verdicts[("planner", "heading_altitude", 4, "success_rate")] == "not distinguishable"


def test_the_answer_is_add_once_every_count_is_better(synthetic: Path):
    plan = load_plan(PLAN)
    table = report.results(plan, synthetic / "reports" / "vertical" / "metrics")
    verdicts = dict(report.adds(plan, table))
    for stat in ("success_rate", "crr"):
        verdicts[("best", "heading_altitude", 4, stat)] = "better"
    assert report.answer(plan, verdicts, "best", "heading_altitude") == report.ADD
    verdicts[("best", "heading_altitude", 4, "crr")] = "worse"
    assert report.answer(plan, verdicts, "best", "heading_altitude") == report.MIXED


def test_the_report_is_written_deterministically_with_its_rules_and_numbers(synthetic: Path):
    plan_path = synthetic / "studies" / "vertical" / "plan.yaml"
    out = synthetic / "reports" / "vertical" / "README.md"
    ok(cdr("vertical", "report", "--plan", plan_path, "--out", out))
    text = out.read_text()
    assert "Runs finished: 47 of 48" in text
    assert "tested on the 1,000 3-D scenarios" in text  # the synthetic tests' size
    assert "- `cnn` with `heading_altitude`: altitude-corrective actions **not consistent**." in (
        text
    )
    assert "| `best` | `heading_altitude` | 1 | **better** |" in text
    assert "**worse than** `planner` on success rate" in text
    for rule in load_plan(plan_path).rules.values():
        assert rule.text in text
    first = out.read_bytes()
    ok(cdr("vertical", "report", "--plan", plan_path, "--out", out))
    assert out.read_bytes() == first


def test_a_plan_that_is_not_there_is_named(tmp_path: Path):
    result = cdr("vertical", "report", "--plan", tmp_path / "nope.yaml", "--out", tmp_path / "r.md")
    assert result.exit_code != 0 and "nope.yaml" in result.output
    assert not (tmp_path / "r.md").exists()
