"""Tests of cdr.learn.tracking: URI resolution, run context and statuses, resume, SB3 logger output.

All tests share one SQLite store in a temporary folder, so MLflow's schema migrations run once.
"""

from __future__ import annotations

import math
import subprocess
from collections.abc import Iterator
from pathlib import Path

import mlflow
import mlflow.tracking.fluent
import numpy as np
import pytest
from mlflow.tracking import MlflowClient

from cdr.learn import tracking

#: Environment variables that MLflow sets itself or that would change what a test sees.
_ENV_VARS = (
    "MLFLOW_TRACKING_URI",
    "MLFLOW_EXPERIMENT_ID",
    "MLFLOW_RUN_ID",
    tracking.DVC_STAGE_ENV,
    tracking.DVC_EXP_NAME_ENV,
)


@pytest.fixture(scope="module")
def store_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder standing in for the repository root: it gets mlflow.db and mlartifacts/."""
    return tmp_path_factory.mktemp("store")


@pytest.fixture(autouse=True)
def isolated_mlflow(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """Run in tmp_path with a clean MLflow environment; undo MLflow's global state afterwards."""
    monkeypatch.chdir(tmp_path)
    for name in _ENV_VARS:
        # setenv first so that teardown also removes a value MLflow exports during the test.
        monkeypatch.setenv(name, "")
        monkeypatch.delenv(name)
    monkeypatch.setattr(mlflow.tracking.fluent, "_active_experiment_id", None)
    yield
    while mlflow.active_run() is not None:
        mlflow.end_run()
    mlflow.set_tracking_uri(None)


def _run(run_id: str) -> mlflow.entities.Run:
    return MlflowClient().get_run(run_id)


def _history(run_id: str, key: str) -> list[tuple[int, float]]:
    return [(m.step, m.value) for m in MlflowClient().get_metric_history(run_id, key)]


def test_tracking_uri_defaults_to_mlflow_db_at_root(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert tracking.tracking_uri(tmp_path) == f"sqlite:///{tmp_path.resolve()}/mlflow.db"
    # tmp_path is the cwd here (see isolated_mlflow), so it is also the default root.
    assert tracking.tracking_uri() == f"sqlite:///{tmp_path.resolve()}/mlflow.db"
    assert tracking.tracking_uri(tmp_path).startswith("sqlite:////")  # four slashes: absolute

    monkeypatch.setenv("MLFLOW_TRACKING_URI", "http://tracking.example:5000")
    assert tracking.tracking_uri(tmp_path) == "http://tracking.example:5000"


def test_setup_experiment_creates_once_with_artifacts_under_root(store_root: Path) -> None:
    experiment_id = tracking.setup_experiment("setup test", root=store_root)

    experiment = mlflow.get_experiment(experiment_id)
    assert experiment.name == "setup test"
    assert experiment.artifact_location == (store_root / "mlartifacts" / "setup_test").as_uri()
    assert (store_root / "mlflow.db").is_file()
    assert tracking.setup_experiment("setup test", root=store_root) == experiment_id


def test_flatten_params_uses_dotted_keys() -> None:
    params = {"env": {"world": {"width": 800, "height": 600}, "n_intruders": 2}, "seed": 3}

    assert tracking.flatten_params(params) == {
        "env.world.width": 800,
        "env.world.height": 600,
        "env.n_intruders": 2,
        "seed": 3,
    }


def test_tracked_run_logs_flat_params_and_provenance_tags(store_root: Path) -> None:
    many = {f"p{i:03d}": i for i in range(150)}  # more than one batch of 100
    params = {"env": {"world": {"width": 800.0}}, "many": many, "note": "x" * 7000}

    with tracking.tracked_run("params", "r", params, {"seed": 7}, root=store_root) as run:
        assert mlflow.active_run().info.run_id == run.info.run_id

    logged = _run(run.info.run_id)
    assert logged.info.status == "FINISHED"
    assert logged.info.run_name == "r"
    assert logged.data.params["env.world.width"] == "800.0"
    assert logged.data.params["many.p149"] == "149"
    assert len(logged.data.params) == 2 + 150
    assert len(logged.data.params["note"]) == 6000  # MLflow's param length limit
    tags = logged.data.tags
    assert tags["git.commit"] == "unknown"  # store_root is not a git checkout
    # MLflow's own tag agrees, rather than naming the checkout the test runner lives in.
    assert tags["mlflow.source.git.commit"] == "unknown"
    assert "mlflow.source.git.branch" not in tags
    assert tags["mlflow.source.type"] == "LOCAL"
    assert tags["version.mlflow"] == mlflow.__version__
    assert tags["seed"] == "7"
    assert "dvc.stage" not in tags
    assert mlflow.active_run() is None


def _git(repo: Path, *args: str) -> str:
    identity = ["-c", "user.name=t", "-c", "user.email=t@example.com", "-c", "commit.gpgsign=false"]
    result = subprocess.run(
        ["git", *identity, *args], cwd=repo, capture_output=True, text=True, check=True
    )
    return result.stdout.strip()


def test_run_tags_reads_git_state_and_dvc_stage(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    repo = tmp_path / "repo"
    repo.mkdir()
    _git(repo, "init", "-q")
    (repo / "a.txt").write_text("a\n")
    _git(repo, "add", "a.txt")
    _git(repo, "commit", "-q", "-m", "first")
    head = _git(repo, "rev-parse", "HEAD")

    clean = tracking.run_tags(root=repo)
    assert clean["git.commit"] == head
    assert len(head) == 40
    assert clean["git.dirty"] == "false"
    assert clean["mlflow.source.git.commit"] == head  # the tag MLflow's UI shows
    assert clean["mlflow.source.git.dirty"] == "false"
    assert clean["mlflow.source.git.branch"] == _git(repo, "rev-parse", "--abbrev-ref", "HEAD")

    (repo / "b.txt").write_text("b\n")
    monkeypatch.setenv(tracking.DVC_STAGE_ENV, "train@seed3")
    dirty = tracking.run_tags({"git.dirty": "overridden?"}, root=repo)
    assert dirty["dvc.stage"] == "train@seed3"
    assert dirty["git.dirty"] == "overridden?"  # extra wins
    assert tracking.run_tags(root=repo)["git.dirty"] == "true"

    outside = tracking.run_tags(root=tmp_path)
    assert (outside["git.commit"], outside["git.dirty"]) == ("unknown", "unknown")


def test_exception_inside_run_ends_it_failed_and_propagates(store_root: Path) -> None:
    with (
        pytest.raises(ValueError, match="diverged"),
        tracking.tracked_run("status", "boom", {}, {}, root=store_root) as run,
    ):
        raise ValueError("diverged")

    assert _run(run.info.run_id).info.status == "FAILED"
    assert mlflow.active_run() is None


def test_keyboard_interrupt_ends_run_killed(store_root: Path) -> None:
    with (
        pytest.raises(KeyboardInterrupt),
        tracking.tracked_run("status", "ctrl-c", {}, {}, root=store_root) as run,
    ):
        raise KeyboardInterrupt

    assert _run(run.info.run_id).info.status == "KILLED"


def test_resume_continues_the_same_run(store_root: Path) -> None:
    params = {"agent": {"lr": 0.0001, "gamma": 0.95}}
    with (
        pytest.raises(KeyboardInterrupt),
        tracking.tracked_run("resume", "train", params, {}, root=store_root) as first,
    ):
        tracking.log_metrics_row({"loss": 4.0}, step=0, prefix="train")
        tracking.log_metrics_row({"loss": 3.0}, step=1, prefix="train")
        raise KeyboardInterrupt
    run_id = first.info.run_id
    assert _run(run_id).info.status == "KILLED"

    changed = {"agent": {"lr": 0.001, "gamma": 0.95}, "resumed_from_step": 2}
    with (
        pytest.warns(UserWarning, match=r"agent\.lr"),
        tracking.tracked_run("resume", None, changed, {}, run_id=run_id, root=store_root) as again,
    ):
        assert again.info.run_id == run_id
        assert _run(run_id).info.status == "RUNNING"
        tracking.log_metrics_row({"loss": 2.0}, step=2, prefix="train")

    resumed = _run(run_id)
    assert resumed.info.status == "FINISHED"
    assert resumed.info.run_name == "train"
    assert resumed.data.params["agent.lr"] == "0.0001"  # the first value stays
    assert resumed.data.params["resumed_from_step"] == "2"
    assert _history(run_id, "train/loss") == [(0, 4.0), (1, 3.0), (2, 2.0)]


def test_nested_run_is_a_child_of_the_active_run(store_root: Path) -> None:
    with tracking.tracked_run("nested", "study", {}, {}, root=store_root) as parent:
        with tracking.tracked_run(
            "nested", "trial-0", {"lr": 0.001}, {}, nested=True, root=store_root
        ) as child:
            pass
        assert mlflow.active_run().info.run_id == parent.info.run_id

    assert _run(child.info.run_id).data.tags["mlflow.parentRunId"] == parent.info.run_id
    assert _run(child.info.run_id).info.status == "FINISHED"
    assert _run(parent.info.run_id).info.status == "FINISHED"


def test_sb3_logger_sends_numeric_values_to_mlflow_at_the_dump_step(
    store_root: Path, tmp_path: Path
) -> None:
    logger = tracking.sb3_logger_with_mlflow(str(tmp_path / "sb3"))
    with tracking.tracked_run("sb3", "dqn", {}, {}, root=store_root) as run:
        for step, loss in ((1000, 0.5), (2000, 0.25)):
            logger.record("train/loss", np.float32(loss))
            logger.record("rollout/exploration_rate", 0.1)
            logger.record("time/fps", 120)
            logger.record("rollout/ep_rew_mean", math.nan)  # no finished episode yet
            logger.record("train/only_csv", 1.0, exclude="mlflow")
            logger.record("info/algo", "DQN")
            logger.record("train/q(s,a)", 3.0)
            logger.dump(step=step)
    logger.close()

    run_id = run.info.run_id
    assert _history(run_id, "train/loss") == [(1000, 0.5), (2000, 0.25)]
    assert _history(run_id, "time/fps") == [(1000, 120.0), (2000, 120.0)]
    assert _history(run_id, "rollout/exploration_rate")[0] == (1000, pytest.approx(0.1))
    assert _history(run_id, "train/q_s_a_") == [(1000, 3.0), (2000, 3.0)]
    assert set(_run(run_id).data.metrics) == {
        "train/loss",
        "time/fps",
        "rollout/exploration_rate",
        "train/q_s_a_",
    }
    csv_header = (tmp_path / "sb3" / "progress.csv").read_text().splitlines()[0]
    assert "train/only_csv" in csv_header.split(",")


def test_log_metrics_row_skips_nan_inf_and_strings(store_root: Path) -> None:
    row = {
        "success_rate": 0.5,
        "collided": True,
        "n_episodes": np.int64(3),
        "mean_tcpa": math.nan,
        "max_dcpa": math.inf,
        "policy": "mvp",
        "extra": None,
    }
    with tracking.tracked_run("rows", "eval", {}, {}, root=store_root) as run:
        logged = tracking.log_metrics_row(row, step=5, prefix="eval/")

    assert logged == {"eval/success_rate": 0.5, "eval/collided": 1.0, "eval/n_episodes": 3.0}
    assert _run(run.info.run_id).data.metrics == logged
    assert _history(run.info.run_id, "eval/collided") == [(5, 1.0)]


def test_logging_without_an_active_run_refuses_to_start_one() -> None:
    with pytest.raises(RuntimeError, match="no active MLflow run"):
        tracking.log_metrics_row({"loss": 1.0}, step=0)
    assert mlflow.active_run() is None


def test_log_artifact_if_exists(store_root: Path, tmp_path: Path) -> None:
    report = tmp_path / "metrics.json"
    report.write_text('{"crr": 0.9}\n')
    with tracking.tracked_run("artifacts", "eval", {}, {}, root=store_root) as run:
        assert tracking.log_artifact_if_exists(report, "eval")
        assert not tracking.log_artifact_if_exists(tmp_path / "missing.json")

    run_id = run.info.run_id
    assert [a.path for a in MlflowClient().list_artifacts(run_id, "eval")] == ["eval/metrics.json"]
    stored = store_root / "mlartifacts" / "artifacts" / run_id / "artifacts" / "eval"
    assert (stored / "metrics.json").read_text() == '{"crr": 0.9}\n'
