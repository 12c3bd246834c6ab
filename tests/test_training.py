"""Tests of ``cdr train`` (cdr.learn.training and cdr.agents.callbacks) on the tiny profile.

One MLP run (1 intruder) and one CNN run (2 intruders, 36 x 36 images) of 600 steps are trained
once per module; the tests read what they wrote: the episode and evaluation CSVs, the models, the
JSON files and the MLflow run. Then determinism, kill-and-resume and refused inputs.
"""

from __future__ import annotations

import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import stable_baselines3
import torch
import yaml
from mlflow.tracking import MlflowClient
from stable_baselines3.common.save_util import load_from_pkl
from test_scenarios import assert_sets_equal
from tiny_profile import (
    EPS0,
    EPS_DECAY,
    EPS_MIN,
    EPS_THRESHOLD,
    EVAL_EPISODES,
    EVAL_EVERY,
    IMAGE_PX,
    TIMESTEPS,
    cdr,
    isolated_mlflow,
    ok,
    tmp_files,
    write_params,
)

from cdr.agents import load_model, paper_epsilon
from cdr.agents.callbacks import EPISODE_COLUMNS
from cdr.common.config import ConfigError, Params, load_params, validate
from cdr.learn.training import load_split
from cdr.sim.traffic import TrafficSet

#: The two runs trained once for the module: model -> intruders.
RUNS = {"mlp": 1, "cnn": 2}


@dataclass(frozen=True)
class Tiny:
    """The module's tiny study: its folder, params file and MLflow URI."""

    root: Path
    params: Path
    mlflow_uri: str


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Tiny]:
    """Return the tiny profile with its datasets generated and MLflow isolated."""
    root = tmp_path_factory.mktemp("train")
    with isolated_mlflow(root) as uri:
        params = write_params(root)
        ok(cdr("generate", "--params", params))
        yield Tiny(root, params, uri)


def _train(tiny: Tiny, model: str, intruders: int, out: Path, *extra: str | Path):
    return cdr(
        "train",
        "--model",
        model,
        "--intruders",
        intruders,
        "--out",
        out,
        "--params",
        tiny.params,
        *extra,
    )


@pytest.fixture(scope="module")
def runs(tiny: Tiny) -> dict[str, Path]:
    """Return the run directory of each model's 600-step run (seed 0)."""
    out = {}
    for model, intruders in RUNS.items():
        out[model] = tiny.root / "runs" / model
        ok(_train(tiny, model, intruders, out[model]))
    return out


def _episodes(run: Path) -> pd.DataFrame:
    return pd.read_csv(run / "episodes.csv")


def _history(run_id: str, key: str) -> list[tuple[int, float]]:
    return [(m.step, m.value) for m in MlflowClient().get_metric_history(run_id, key)]


# --------------------------------------------------------------------------------------------
# What a run writes
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("model", RUNS)
def test_episode_rows_count_every_episode_and_its_steps(runs: dict[str, Path], model: str) -> None:
    df = _episodes(runs[model])

    assert tuple(df.columns) == EPISODE_COLUMNS
    for name in ("episodes.csv", "evaluations.csv"):  # rows end in "\n", not csv's "\r\n"
        assert b"\r" not in (runs[model] / name).read_bytes()
    n = len(df)
    # Flights of tens of decisions: several episodes in 600 steps (their lengths add up below).
    assert n >= 5
    assert df["episode"].tolist() == list(range(1, n + 1))
    # One environment: each episode ends `length` steps after the previous one ended.
    assert (
        df["timesteps"].diff().fillna(df["timesteps"]).astype(int).tolist() == df["length"].tolist()
    )
    assert df["timesteps"].is_monotonic_increasing
    assert df["timesteps"].iloc[-1] <= TIMESTEPS
    terms = ["reward_proximity", "reward_collision", "reward_out_of_bounds", "reward_target"]
    terms += ["reward_time", "reward_progress", "reward_los"]
    np.testing.assert_allclose(df["return"], df[terms].sum(axis=1), atol=1e-5)
    assert set(df["success"]) <= {0, 1}
    assert (df["reward_target"] == 10.0 * df["success"]).all()
    # Fewer than rolling_window (100) episodes: no full window, so no rolling rate yet
    # (cdr.common.rates; the values over a full window are pinned in tests/test_results.py).
    assert df["success_rate"].isna().all() and df["crr"].isna().all()


def test_epsilon_follows_the_paper_schedule(runs: dict[str, Path]) -> None:
    eps = _episodes(runs["mlp"])["epsilon"].tolist()

    # Episodes 1-5 are below the threshold; episode 6 (index 5) starts the decay at exponent 0.
    assert eps[:6] == [0.9] * 6
    assert eps[6:9] == pytest.approx([0.855, 0.81225, 0.7716375])
    expected = [paper_epsilon(i, EPS0, EPS_MIN, EPS_DECAY, EPS_THRESHOLD) for i in range(len(eps))]
    assert eps == pytest.approx(expected, abs=1e-6)


@pytest.mark.parametrize("model", RUNS)
def test_evaluations_run_every_eval_every_steps_then_once_at_the_end(
    runs: dict[str, Path], model: str
) -> None:
    ev = pd.read_csv(runs[model] / "evaluations.csv")
    summary = json.loads((runs[model] / "summary.json").read_text())

    # Periodic at 300; the one at the end of training (600) is the final one, not two.
    assert ev["evaluation"].tolist() == [1, 2]
    assert ev["timesteps"].tolist() == [EVAL_EVERY, TIMESTEPS]
    assert (ev["n_episodes"] == EVAL_EPISODES).all()
    for rate in ("success_rate", "crr", "collision_rate"):
        assert ((ev[f"{rate}_ci_low"] <= ev[rate]) & (ev[rate] <= ev[f"{rate}_ci_high"])).all()
    final = summary["final_val"]
    # The CSV rounds to 6 decimals; summary.json keeps full precision.
    assert final["success_rate"] == pytest.approx(ev["success_rate"].iloc[-1], abs=1e-6)
    assert final["crr"] == pytest.approx(ev["crr"].iloc[-1], abs=1e-6)
    best = max(zip(ev["success_rate"], ev["crr"], strict=True))
    assert summary["best_val_score"] == pytest.approx(list(best), abs=1e-6)


@pytest.mark.parametrize("model", RUNS)
def test_best_and_last_models_load_as_their_kind(runs: dict[str, Path], model: str) -> None:
    best = load_model(runs[model] / "model_best.zip", model)
    last = load_model(runs[model] / "model_last.zip", model)

    assert last.num_timesteps == TIMESTEPS
    assert 0 < best.num_timesteps <= TIMESTEPS
    if model == "cnn":
        assert last.observation_space.shape == (4, IMAGE_PX, IMAGE_PX)
    else:
        assert len(last.observation_space.shape) == 1
    # The last model counted every episode of the CSV (the epsilon schedule's clock).
    assert last._episode_num == len(_episodes(runs[model]))
    other = "mlp" if model == "cnn" else "cnn"
    with pytest.raises(ValueError, match=f"is a model for {model}"):
        load_model(runs[model] / "model_last.zip", other)


@pytest.mark.parametrize("model", RUNS)
def test_run_and_summary_json_describe_the_run(runs: dict[str, Path], model: str) -> None:
    run = json.loads((runs[model] / "run.json").read_text())
    summary = json.loads((runs[model] / "summary.json").read_text())

    observation = {"mlp": "positions", "cnn": "image"}[model]
    assert {k: run[k] for k in ("model", "n_intruders", "seed", "preset", "observation")} == {
        "model": model,
        "n_intruders": RUNS[model],
        "seed": 0,
        "preset": "paper",
        "observation": observation,
    }
    assert run["timesteps"] == TIMESTEPS
    assert len(run["mlflow_run_id"]) == 32
    assert summary["episodes_trained"] == len(_episodes(runs[model]))
    assert summary["timesteps_trained"] == TIMESTEPS
    assert summary["final_val"]["n_episodes"] == EVAL_EPISODES
    assert not (runs[model] / "checkpoint").exists()  # removed at the end
    assert tmp_files(runs[model]) == []


@pytest.mark.parametrize("model", RUNS)
def test_mlflow_run_holds_params_tags_metrics_and_artifacts(
    runs: dict[str, Path], model: str
) -> None:
    run_id = json.loads((runs[model] / "run.json").read_text())["mlflow_run_id"]
    run = MlflowClient().get_run(run_id)
    df = _episodes(runs[model])
    ev = pd.read_csv(runs[model] / "evaluations.csv")

    assert MlflowClient().get_experiment(run.info.experiment_id).name == "train"
    assert run.info.status == "FINISHED"
    assert run.info.run_name == f"{model}_{RUNS[model]}_s0"
    assert run.data.params["agent.learning_rate"] == "0.025"  # Table 1
    assert run.data.params["agent.eps_threshold_episodes"] == str(EPS_THRESHOLD)
    assert run.data.params["run.model"] == model
    assert run.data.params["train.timesteps"] == str(TIMESTEPS)
    tags = run.data.tags
    assert (tags["model"], tags["seed"], tags["n_intruders"]) == (model, "0", str(RUNS[model]))
    # The commit the code ran from (40 hex digits), or "unknown" outside a git checkout.
    assert re.fullmatch(r"[0-9a-f]{40}|unknown", tags["git.commit"])
    assert tags["version.stable-baselines3"] == stable_baselines3.__version__
    # One point per episode, at the episode's number.
    assert _history(run_id, "episode/success") == list(
        zip(df["episode"], df["success"].astype(float), strict=True)
    )
    assert [s for s, _ in _history(run_id, "episode/epsilon")] == df["episode"].tolist()
    assert _history(run_id, "val/success_rate") == list(
        zip(ev["timesteps"], ev["success_rate"], strict=True)
    )
    # SB3's logger: gradient updates start after learning_starts (100 steps).
    losses = _history(run_id, "train/loss")
    assert losses and all(100 < step <= TIMESTEPS for step, _ in losses)
    assert _history(run_id, "rollout/exploration_rate")
    artifacts = {a.path for a in MlflowClient().list_artifacts(run_id)}
    assert {"episodes.csv", "evaluations.csv", "model_best.zip", "summary.json"} <= artifacts


# --------------------------------------------------------------------------------------------
# Determinism
# --------------------------------------------------------------------------------------------


def test_same_seed_gives_identical_episodes_and_another_seed_does_not(
    tiny: Tiny, runs: dict[str, Path]
) -> None:
    again, other = tiny.root / "again", tiny.root / "seed1"
    ok(_train(tiny, "mlp", 1, again))
    ok(_train(tiny, "mlp", 1, other, "--seed", 1))

    first = (runs["mlp"] / "episodes.csv").read_bytes()
    assert (again / "episodes.csv").read_bytes() == first
    assert (other / "episodes.csv").read_bytes() != first


# --------------------------------------------------------------------------------------------
# Kill and resume
# --------------------------------------------------------------------------------------------


def _rows(path: Path) -> int:
    return max(sum(1 for _ in path.open()) - 1, 0) if path.exists() else 0


#: The budget of the kill-and-resume runs: checkpoints every 200 steps, evaluations every 300.
RESUME_STEPS = 1000


def _kill_after_a_checkpoint(tiny: Tiny, out: Path, extra_rows: int) -> None:
    """Run ``cdr train`` in a subprocess; kill -9 it ``extra_rows`` episodes after a checkpoint."""
    ckpt = out / "checkpoint"
    cmd = [sys.executable, "-m", "cdr.cli", "train", "--model", "mlp", "--intruders", "1"]
    cmd += ["--timesteps", str(RESUME_STEPS), "--out", str(out), "--params", str(tiny.params)]
    log = tiny.root / f"{out.name}.log"
    with log.open("wb") as stderr:
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=stderr)
        killed = False
        deadline = time.monotonic() + 300
        try:
            while time.monotonic() < deadline and proc.poll() is None:
                if (ckpt / "state.json").exists():
                    state = json.loads((ckpt / "state.json").read_text())
                    if _rows(out / "episodes.csv") >= state["episodes"] + extra_rows:
                        os.kill(proc.pid, signal.SIGKILL)
                        killed = True
                        break
                time.sleep(0.005)
        finally:
            if proc.poll() is None:
                proc.kill()
            proc.wait()
    assert killed, f"the run ended before it could be killed:\n{log.read_text()[-2000:]}"


def _parameters(path: Path) -> dict[str, torch.Tensor]:
    return load_model(path, "mlp").policy.state_dict()


def test_a_killed_and_resumed_run_equals_an_uninterrupted_one(tiny: Tiny) -> None:
    whole, out = tiny.root / "whole", tiny.root / "killed"
    ckpt = out / "checkpoint"
    ok(_train(tiny, "mlp", 1, whole, "--timesteps", RESUME_STEPS))
    # Killed at a random point: 0 to 3 episode rows after a checkpoint was committed.
    # The point is drawn from a printed seed, so that a failure can be replayed.
    seed = int(os.environ.get("CDR_KILL_SEED", random.SystemRandom().randrange(2**32)))
    print(f"kill point seed: {seed}")
    _kill_after_a_checkpoint(tiny, out, extra_rows=random.Random(seed).randint(0, 3))

    state = json.loads((ckpt / "state.json").read_text())
    assert _rows(out / "episodes.csv") >= state["episodes"] > 0
    run_id = json.loads((out / "run.json").read_text())["mlflow_run_id"]
    assert state["mlflow_run_id"] == run_id
    assert MlflowClient().get_run(run_id).info.status == "RUNNING"  # nobody ended it
    # The checkpoint is taken after SB3 finished the episode's last step: the buffer holds
    # every transition (2000 > 1000 slots) and the model counted every episode of the state.
    snapshot = ckpt / state["snapshot"]
    saved = load_model(snapshot / "model.zip", "mlp")
    assert (saved.num_timesteps, saved._episode_num) == (state["num_timesteps"], state["episodes"])
    assert load_from_pkl(snapshot / "replay_buffer.pkl").size() == state["num_timesteps"]
    assert (snapshot / "model_best.zip").is_file() == (state["best_score"] is not None)

    # Without --timesteps the resumed run keeps its own budget (run.json), not params' 600.
    ok(_train(tiny, "mlp", 1, out, "--resume"))

    # The same episodes, evaluations and models, byte for byte and parameter for parameter.
    for name in ("episodes.csv", "evaluations.csv"):
        assert (out / name).read_text() == (whole / name).read_text(), name
    for name in ("model_last.zip", "model_best.zip"):
        mine, theirs = _parameters(out / name), _parameters(whole / name)
        assert mine.keys() == theirs.keys()
        assert all(torch.equal(mine[k], theirs[k]) for k in mine), name
    summary = json.loads((out / "summary.json").read_text())
    expected = json.loads((whole / "summary.json").read_text())
    assert {**summary, "train_seconds": 0} == {**expected, "train_seconds": 0}
    ev = pd.read_csv(out / "evaluations.csv")
    assert ev["timesteps"].tolist() == [300, 600, 900, RESUME_STEPS]
    # MLflow holds each episode and evaluation once, although some were flown twice.
    df = _episodes(out)
    assert sorted(_history(run_id, "episode/success")) == list(
        zip(df["episode"], df["success"].astype(float), strict=True)
    )
    assert sorted(_history(run_id, "val/success_rate")) == list(
        zip(ev["timesteps"], ev["success_rate"], strict=True)
    )
    assert json.loads((out / "run.json").read_text())["mlflow_run_id"] == run_id
    assert MlflowClient().get_run(run_id).info.status == "FINISHED"
    assert not ckpt.exists()
    assert tmp_files(out) == []


def test_resume_without_a_checkpoint_is_refused(tiny: Tiny, runs: dict[str, Path]) -> None:
    before = (runs["mlp"] / "episodes.csv").read_bytes()

    result = _train(tiny, "mlp", 1, runs["mlp"], "--resume")

    assert result.exit_code == 2
    assert f"no checkpoint in {runs['mlp'] / 'checkpoint'}" in result.output
    assert (runs["mlp"] / "episodes.csv").read_bytes() == before  # the finished run is intact


def test_resume_with_another_seed_is_refused(tiny: Tiny, runs: dict[str, Path]) -> None:
    out = tiny.root / "other_seed"
    shutil.copytree(runs["mlp"], out)
    (out / "checkpoint").mkdir()
    state = {"snapshot": "step_200", "num_timesteps": 200, "episodes": 7, "evaluations": 0}
    state |= {"best_score": None, "eval_next": 300, "mlflow_run_id": "0" * 32}
    (out / "checkpoint" / "state.json").write_text(json.dumps(state))
    before = (out / "episodes.csv").read_bytes()

    result = _train(tiny, "mlp", 1, out, "--seed", 1, "--resume")

    assert result.exit_code == 2
    assert f"the run in {out} has seed 0, not 1" in result.output
    assert (out / "episodes.csv").read_bytes() == before


# --------------------------------------------------------------------------------------------
# Refused inputs
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def no_train_set(tiny: Tiny) -> Path:
    """Return a params file whose data folder lacks the 1-intruder training set."""
    root = tiny.root / "partial"
    root.mkdir()
    shutil.copytree(tiny.root / "data", root / "data")
    (root / "data" / "train_1.parquet").unlink()
    return write_params(root)


@pytest.fixture(scope="module")
def unknown_key(tiny: Tiny) -> Path:
    """Return a params file with a misspelt key, ``train.timestep``."""
    data = yaml.safe_load(tiny.params.read_text())
    data["train"]["timestep"] = 100
    path = tiny.root / "typo.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize(
    ("case", "args", "messages"),
    [
        ("model", ["--model", "rnn"], ["--model must be one of", "'cnn'", "'mlp'", "'rnn'"]),
        ("preset", ["--preset", "tuned"], ["tuned/mlp.yaml", "does not exist", "cdr tune"]),
        ("both budgets", ["--episodes", "5", "--timesteps", "50"], ["not both"]),
        ("no train set", [], ["train_1.parquet", "not found"]),
        ("unknown key", [], ["train.timestep", "Extra inputs are not permitted"]),
    ],
)
def test_bad_inputs_are_refused_and_write_nothing(
    tiny: Tiny,
    no_train_set: Path,
    unknown_key: Path,
    case: str,
    args: list[str],
    messages: list[str],
) -> None:
    params = {"no train set": no_train_set, "unknown key": unknown_key}.get(case, tiny.params)
    out = tiny.root / "refused" / case.replace(" ", "_")
    argv = ["train", "--model", "mlp", "--intruders", "1", "--out", out, "--params", params]
    if args[:1] == ["--model"]:
        argv[1:3] = args
        args = []

    result = cdr(*argv, *args)

    assert result.exit_code != 0
    for message in messages:
        assert message in result.output
    assert not out.exists()
    assert tmp_files(tiny.root / "refused") == []


def test_a_run_in_a_traffic_kind_trains_and_validates_on_its_tracks(tiny: Tiny) -> None:
    # train.traffic draws the kind's fields on the stored splits: the 2-D scenarios stay the
    # stored ones, about 30% of the intruders manoeuvre, and a run trains on them.
    data = yaml.safe_load(tiny.params.read_text())
    data["train"]["traffic"] = "manoeuvring"
    params_file = tiny.root / "traffic.yaml"
    params_file.write_text(yaml.safe_dump(data))
    params = load_params(params_file)
    split = load_split(params, "train", 2)
    stored = load_split(load_params(tiny.params), "train", 2)
    assert_sets_equal(split.horizontal, stored)
    moved = (split.intruder_turn_deg != 0) | (split.intruder_speed_factor != 1)
    assert 0.15 < moved.mean() < 0.45
    assert isinstance(load_split(params, "val", 2, 5), TrafficSet)
    out = tiny.root / "runs" / "traffic"
    argv = ["--model", "mlp", "--intruders", 2, "--out", out, "--timesteps", 300]
    ok(cdr("train", *argv, "--params", params_file))
    assert len(_episodes(out)) > 0


def test_traffic_kinds_are_refused_in_a_3d_world() -> None:
    with pytest.raises(ConfigError, match="the traffic kinds are 2-D"):
        validate(
            Params,
            {
                "env": {"vertical": {}},
                "generate": {"out_dir": "data/scenarios_3d"},
                "train": {"traffic": "radar"},
            },
        )


def test_a_refused_run_leaves_the_previous_run_in_its_folder(
    tiny: Tiny, runs: dict[str, Path], no_train_set: Path
) -> None:
    out = tiny.root / "previous"
    shutil.copytree(runs["mlp"], out)
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}

    result = _train(tiny, "mlp", 1, out, "--preset", "tuned")
    assert result.exit_code == 2
    result = cdr(
        "train", "--model", "mlp", "--intruders", "1", "--out", out, "--params", no_train_set
    )
    assert result.exit_code == 2

    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before


def test_a_folder_that_is_not_a_run_is_not_replaced(tiny: Tiny) -> None:
    out = tiny.root / "not_a_run"
    out.mkdir()
    (out / "notes.txt").write_text("keep me\n")

    result = _train(tiny, "mlp", 1, out)

    assert result.exit_code == 2
    assert str(out) in result.output
    assert "not a run directory" in result.output
    assert (out / "notes.txt").read_text() == "keep me\n"


def test_a_folder_that_holds_only_a_runs_work_files_is_a_previous_run(tiny: Tiny) -> None:
    # What `dvc repro` leaves of a train stage it reruns: it deletes the outputs (run.json
    # among them) but not the dvcignored SB3 log folder.
    out = tiny.root / "rerun"
    _train(tiny, "mlp", 1, out)
    outputs = ("run.json", "episodes.csv", "evaluations.csv", "summary.json", "model_best.zip")
    for name in (*outputs, "model_last.zip"):
        (out / name).unlink()
    assert {p.name for p in out.iterdir()} == {"sb3"}

    result = _train(tiny, "mlp", 1, out)

    assert result.exit_code == 0, result.output
    assert (out / "run.json").is_file() and (out / "summary.json").is_file()
