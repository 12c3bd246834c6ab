"""End to end: the tiny profile through `dvc repro` from scratch in a copy of the repository, a
second `dvc repro` that does nothing, the MLflow runs it logged, and both notebooks executed
against its artifacts."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import mlflow
import nbformat
import pytest
from mlflow.tracking import MlflowClient
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
#: Results of the committed study run; the copy starts without them.
GENERATED = (
    "dvc.lock",
    "runs",
    "reports/metrics",
    "reports/figures",
    "reports/tuned",
    "reports/README.md",
    "data",
    "mlflow.db",
    "mlartifacts",
    "optuna.db",
)


def _tracked_files() -> list[str]:
    out = subprocess.run(
        ["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True, text=True
    ).stdout
    return [f for f in out.split("\0") if f]


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A scratch copy of the repository with the tiny profile, reproduced once."""
    repo = tmp_path_factory.mktemp("study") / "repo"
    for name in _tracked_files():
        src = ROOT / name
        if src.is_file():
            dest = repo / name
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest)
    for name in GENERATED:
        target = repo / name
        if target.is_dir():
            shutil.rmtree(target)
        else:
            target.unlink(missing_ok=True)
    shutil.copy2(repo / "profiles" / "tiny.yaml", repo / "params.yaml")
    subprocess.run(["git", "init", "-q"], cwd=repo, check=True)
    return repo


def _env(repo: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env["MLFLOW_TRACKING_URI"] = f"sqlite:///{repo / 'mlflow.db'}"
    env.pop("MLFLOW_EXPERIMENT_ID", None)
    return env


def _dvc(repo: Path, *args: str) -> subprocess.CompletedProcess[str]:
    dvc = Path(sys.executable).parent / "dvc"
    return subprocess.run(
        [str(dvc), *args], cwd=repo, env=_env(repo), capture_output=True, text=True, timeout=1500
    )


@pytest.fixture(scope="module")
def reproduced(study: Path) -> Path:
    first = _dvc(study, "repro")
    assert first.returncode == 0, first.stdout[-4000:] + first.stderr[-4000:]
    return study


def test_repro_writes_every_output(reproduced: Path):
    repo = reproduced
    for k in (1, 2):
        for split in ("train", "val", "test"):
            assert (repo / "data" / "scenarios" / f"{split}_{k}.parquet").exists()
    for model in ("cnn", "mlp"):
        assert (repo / "reports" / "tuned" / f"{model}.yaml").exists()
        for k in (1, 2):
            run = repo / "runs" / f"{model}_{k}_s0"
            assert (run / "model_best.zip").exists()
            assert (run / "episodes.csv").read_text().startswith("episode,")
            summary = json.loads((run / "summary.json").read_text())
            assert summary["preset"] == "tuned"
            for k2 in (1, 2):
                metrics = json.loads(
                    (repo / "reports/metrics" / run.name / f"test_{k2}.json").read_text()
                )
                assert metrics["n_episodes"] == 16
                assert metrics["train_intruders"] == k and metrics["n_intruders"] == k2
                assert 0.0 <= metrics["success_rate"] <= 1.0
    for baseline in ("direct", "mvp", "mvp_turn"):
        assert (repo / "reports/metrics" / baseline / "test_2.json").exists()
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
    again = _dvc(reproduced, "repro")
    assert again.returncode == 0, again.stderr[-2000:]
    assert "Running stage" not in again.stdout
    assert "Data and pipelines are up to date" in again.stdout


def test_dvc_metrics_and_plots_read_the_outputs(reproduced: Path):
    shown = _dvc(reproduced, "metrics", "show", "--json")
    assert shown.returncode == 0, shown.stderr[-2000:]
    assert "success_rate" in shown.stdout
    plots = _dvc(reproduced, "plots", "show", "--json")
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
        assert len(evaluate) == 4 * 2 + 3 * 2
        tune_runs = client.search_runs([client.get_experiment_by_name("tune").experiment_id])
        parents = [r for r in tune_runs if "mlflow.parentRunId" not in r.data.tags]
        children = [r for r in tune_runs if "mlflow.parentRunId" in r.data.tags]
        assert len(parents) == 2
        assert len(children) == 1 + 2  # tune.models: cnn 1 trial, mlp 2 trials
    finally:
        mlflow.set_tracking_uri(None)


@pytest.mark.parametrize("name", ["01-results.ipynb", "02-scenarios.ipynb"])
def test_notebooks_run_on_the_tiny_study(reproduced: Path, name: str, monkeypatch):
    for key, value in _env(reproduced).items():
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
    client.execute()
    errors = [o for c in notebook.cells for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors
