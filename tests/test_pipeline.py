"""End to end: the tiny profile through `dvc repro` from scratch in a copy of the repository, a
second `dvc repro` that does nothing, the MLflow runs it logged, and both notebooks executed
against its artifacts."""

from __future__ import annotations

import json
import re
from pathlib import Path

import mlflow
import nbformat
import pandas as pd
import pytest
import yaml
from mlflow.tracking import MlflowClient
from nbclient import NotebookClient
from scratch_repo import ROOT, copy_of, dvc, env, git, stages_run


@pytest.fixture(scope="module")
def reproduced(tiny_reproduced: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A scratch copy of the repository with the tiny profile, reproduced once (a copy of the
    run's shared build: these tests commit in it and edit its params)."""
    return copy_of(tiny_reproduced, tmp_path_factory.mktemp("study") / "repo")


def test_repro_writes_every_output(reproduced: Path):
    repo = reproduced
    for k in (1, 2):
        for split in ("train", "val", "test"):
            assert (repo / "data" / "scenarios" / f"{split}_{k}.parquet").exists()
    for model in ("cnn", "mlp"):
        assert (repo / "reports" / "tuned" / f"{model}.yaml").exists()
        for k in (1, 2):
            run = repo / "runs" / f"{model}_{k}_s0"
            assert (repo / "models" / run.name / "model_best.zip").exists()
            assert not list(run.glob("*.zip"))  # the figures' and report's inputs hold no model
            assert (run / "episodes.csv").read_text().startswith("episode,")
            summary = json.loads((run / "summary.json").read_text())
            assert summary["preset"] == "tuned"
            for k2 in (1, 2):
                metrics = json.loads(
                    (repo / "reports/metrics" / run.name / f"test_{k2}.json").read_text()
                )
                assert metrics["n_episodes"] == 16
                assert metrics["train_intruders"] == k and metrics["n_intruders"] == k2
                # The counts of the episode accounting add up to the episodes flown.
                outcomes = ("success_rate", "collision_rate", "out_of_bounds_rate", "timeout_rate")
                assert sum(metrics[o] for o in outcomes) == pytest.approx(1.0)
    for baseline in ("direct", "mvp", "mvp_turn"):
        assert (repo / "reports/metrics" / baseline / "test_2.json").exists()
    # The tiny profile's one traffic kind, flown by its one baseline on the test traffic.
    kind = json.loads(
        (repo / "reports/traffic/metrics/manoeuvring/mvp_erratum/test_2.json").read_text()
    )
    assert (kind["traffic"], kind["policy"], kind["n_episodes"]) == (
        "manoeuvring",
        "mvp_erratum",
        16,
    )
    figures = {p.name for p in (repo / "reports" / "figures").iterdir()}
    assert {
        "figure3_success_rate.png",
        "figure5_cnn_vs_mlp.png",
        "figure6_trajectories.png",
        "test_success_crr.png",
        "generalization.png",
    } <= figures
    report = (repo / "reports" / "README.md").read_text()
    assert "Profile | `tiny`" in report
    assert "figures/figure3_success_rate.png" in report


def test_second_repro_does_nothing(reproduced: Path):
    again = dvc(reproduced, "repro")
    assert again.returncode == 0, again.stderr[-2000:]
    assert "Running stage" not in again.stdout
    assert "Data and pipelines are up to date" in again.stdout


def _stages_to_run(repo: Path, *args: str) -> set[str]:
    """Return the stages that ``dvc repro --dry ARGS`` would run in ``repo``."""
    dry = dvc(repo, "repro", "--dry", *args)
    assert dry.returncode == 0, dry.stdout[-2000:] + dry.stderr[-2000:]
    return stages_run(dry.stdout)


def test_a_new_seed_runs_only_its_own_stages(reproduced: Path):
    # Stage params name only what a stage reads, so a seed added to the matrix reruns its own
    # train and evaluate stages and the two that draw every run, not the finished runs.
    path = reproduced / "params.yaml"
    original = path.read_text()
    params = yaml.safe_load(original)
    params["train"]["seeds"] = [*params["train"]["seeds"], 7]
    try:
        path.write_text(yaml.safe_dump(params, sort_keys=False))
        # `dvc status`, not `repro --dry`: a dry run stops at the first stage whose input (the
        # new seed's model) would only exist after a real run.
        # The default pipeline's stages only (`dvc.yaml`): plain `dvc status` reports every
        # dvc.yaml of the repository, the ablation's too.
        status = dvc(reproduced, "status", "dvc.yaml", "--json")
    finally:
        path.write_text(original)
    assert status.returncode == 0, status.stderr[-2000:]
    stages = set(json.loads(status.stdout))
    new_runs = {
        f"{stage}@{model}-{k}-7"
        for stage in ("train", "evaluate")
        for model in params["train"]["models"]
        for k in params["train"]["intruders"]
    }
    assert stages == new_runs | {"figures", "report"}


def test_a_fresh_clone_continues_without_the_cache(reproduced: Path, tmp_path: Path):
    # What git holds of a finished study (dvc.lock, metrics, curves, recorded trajectories)
    # is enough: in a clone, without DVC's cache (no scenarios, no models), nothing is stale
    # but the missing data, which --allow-missing accepts, so no stage would run again.
    git(reproduced, "add", "-A")
    git(reproduced, "commit", "-qm", "study")
    clone = tmp_path / "clone"
    git(reproduced, "clone", "-q", str(reproduced), str(clone))
    assert not (clone / "data").exists()
    assert not (clone / "models").exists()
    assert _stages_to_run(clone, "--allow-missing") == set()
    # ... while plain `dvc status` sees the missing data and models: the check has teeth. The
    # figures and the report are not among them: they read no file that the clone lacks.
    status = dvc(clone, "status", "dvc.yaml", "--json")
    assert status.returncode == 0, status.stderr[-2000:]
    stale = set(json.loads(status.stdout))
    assert {"generate", "train@mlp-1-0", "evaluate@cnn-2-0"} <= stale
    assert not stale & {"figures", "report"}


def test_dvc_metrics_and_plots_read_the_outputs(reproduced: Path):
    shown = dvc(reproduced, "metrics", "show", "--json")
    assert shown.returncode == 0, shown.stderr[-2000:]
    assert "success_rate" in shown.stdout
    plots = dvc(reproduced, "plots", "show", "--json")
    assert plots.returncode == 0, plots.stderr[-2000:]
    assert "episodes.csv" in plots.stdout


def test_mlflow_holds_every_run(reproduced: Path):
    mlflow.set_tracking_uri(f"sqlite:///{reproduced / 'mlflow.db'}")
    try:
        client = MlflowClient()
        train = client.search_runs([client.get_experiment_by_name("train").experiment_id])
        assert len(train) == 4
        assert {r.info.status for r in train} == {"FINISHED"}
        assert all("dvc.stage" in r.data.tags for r in train)
        evaluate = client.search_runs([client.get_experiment_by_name("evaluate").experiment_id])
        # One MLflow run per (policy, test set): 4 trained runs and 4 baselines, 2 test sets;
        # and each traffic kind's baselines (traffic.kinds' and the cooperative kind's), one per
        # test set of that kind.
        traffic = yaml.safe_load((reproduced / "params.yaml").read_text())["traffic"]
        kinds = len(traffic["kinds"]) + 1
        flown = kinds * len(traffic["baselines"]) * len(traffic["intruders"])
        assert len(evaluate) == 4 * 2 + 4 * 2 + flown
        tune_runs = client.search_runs([client.get_experiment_by_name("tune").experiment_id])
        parents = [r for r in tune_runs if "mlflow.parentRunId" not in r.data.tags]
        children = [r for r in tune_runs if "mlflow.parentRunId" in r.data.tags]
        assert len(parents) == 2
        assert len(children) == 1 + 2  # tune.models: cnn 1 trial, mlp 2 trials
    finally:
        mlflow.set_tracking_uri(None)


def _expected_notebook_lines(repo: Path, name: str) -> list[str]:
    """Return lines a notebook must print or show, computed here from the study's files."""
    params = yaml.safe_load((repo / "params.yaml").read_text())
    if name == "01-results.ipynb":
        # Notebook 01 prints each run's episodes and its success over the last window, then how
        # many test summaries it read: recomputed from the CSVs and the folder, not by cdr.
        window = params["train"]["rolling_window"]
        lines = []
        for csv in sorted((repo / "runs").glob("*/episodes.csv")):
            df = pd.read_csv(csv)
            final = df["success"].tail(window).mean()
            lines.append(f"run {csv.parent.name}: {df['episode'].max()} episodes, ")
            lines[-1] += f"final success {final:.3f}"
        n_tests = len(list((repo / "reports" / "metrics").glob("*/test_*.json")))
        return [*lines, f"test metrics: {n_tests} rows"]
    # Notebook 02's first table: scenarios per split and intruder count, as params.yaml asks.
    return [
        f"{split} {k} {cfg['count']}"
        for split, cfg in params["generate"]["splits"].items()
        for k in params["generate"]["intruders"]
    ]


def _shown(notebook: nbformat.NotebookNode) -> str:
    """Return what the executed notebook printed and displayed as text, blanks collapsed."""
    texts = []
    for cell in notebook.cells:
        for out in cell.get("outputs", []):
            texts.append(out.get("text", "") or out.get("data", {}).get("text/plain", ""))
    return re.sub(r"[ \t]+", " ", "\n".join(texts))


@pytest.mark.parametrize("name", ["01-results.ipynb", "02-scenarios.ipynb"])
def test_notebooks_run_on_the_tiny_study(reproduced: Path, name: str, monkeypatch):
    for key, value in env(reproduced).items():
        monkeypatch.setenv(key, value)
    monkeypatch.setenv("CDR_ROOT", str(reproduced))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    notebook = nbformat.read(ROOT / "notebooks" / name, as_version=4)
    assert not any(c.get("outputs") for c in notebook.cells if c.cell_type == "code")
    client = NotebookClient(
        notebook,
        timeout=600,
        kernel_name="python3",
        resources={"metadata": {"path": str(reproduced / "notebooks")}},
    )
    client.execute()  # raises CellExecutionError on the first cell that fails
    shown = _shown(notebook)
    expected = _expected_notebook_lines(reproduced, name)
    assert len(expected) >= 4  # 4 runs or 3 splits x 2 counts in the tiny profile
    for line in expected:
        if name == "02-scenarios.ipynb":
            # A DataFrame row: index, split, intruders, scenarios, ...
            assert re.search(rf"\d+ {line} ", shown), line
        else:
            assert line in shown, line
