"""``cdr train``: one DQN run, read top to bottom as the algorithm goes: seed, build, loop, log.

A run directory holds everything the run produced::

    <out>/run.json          what was trained (model, intruders, seed, preset, MLflow run id)
    <out>/episodes.csv      one row per training episode (the DVC plots)
    <out>/evaluations.csv   one row per periodic greedy evaluation on the validation set
    <out>/model_best.zip    the best model by validation success rate, then CRR
    <out>/model_last.zip    the model at the end of training
    <out>/summary.json      the final validation evaluation and the run's totals
    <out>/checkpoint/       model, replay buffer and state for ``--resume`` (removed at the end)
"""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

import mlflow
import numpy as np
import torch
from stable_baselines3.common.callbacks import CallbackList
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.utils import set_random_seed

from cdr import tracking
from cdr.agents import EpisodicEpsilonDQN, build_model, load_preset
from cdr.agents.callbacks import (
    BEST_MODEL,
    Checkpointer,
    EpisodeBudget,
    EpisodeRecorder,
    PeriodicEvaluation,
    ProgressBar,
    count_csv_rows,
    truncate_csv,
)
from cdr.atomic import atomic_path, write_text
from cdr.config import Params
from cdr.env import ConflictEnv
from cdr.evaluation import run_episodes, summarize
from cdr.scenarios import ScenarioSet, dataset_path, load_scenarios

Model = Literal["cnn", "mlp"]
OBSERVATION_OF: dict[str, str] = {"cnn": "image", "mlp": "positions"}
EXPERIMENT = "train"
#: Episode columns also logged to MLflow, one point per episode: the learning curves (rolling
#: success rate and CRR, figures 3 and 4), the return, length, outcome and epsilon. The raw
#: per-episode counts (collision, conflicts, losses of separation, reward terms) stay in the
#: episodes.csv artifact: MLflow's SQLite store costs about 0.1 ms of CPU per metric point,
#: which for the MLP was 4% of a training run at ten keys per episode.
MLFLOW_EPISODE_KEYS = ("return", "length", "success", "epsilon", "success_rate", "crr")


@dataclass(frozen=True)
class RunSpec:
    """What one ``cdr train`` call trains."""

    model: Model
    n_intruders: int
    seed: int
    preset: str = "paper"
    episodes: int | None = None
    timesteps: int | None = None
    out: Path = Path("runs/run")

    @property
    def observation(self) -> str:
        """Return the observation mode the model reads."""
        return OBSERVATION_OF[self.model]

    @property
    def name(self) -> str:
        """Return the run's display name, e.g. ``cnn-2i-s0``."""
        return f"{self.model}-{self.n_intruders}i-s{self.seed}"


@dataclass
class TrainResult:
    """What a finished run reports."""

    out: Path
    run_id: str
    episodes: int
    timesteps: int
    seconds: float
    #: Of which in SB3's ``learn`` (the training loop: environment, callbacks, validations).
    learn_seconds: float
    final: dict[str, float]
    best_score: tuple[float, float] | None


def tuned_params_path(params: Params, model: str) -> Path:
    """Return the file the tune stage writes for ``model`` and the ``tuned`` preset reads."""
    return Path(params.tune.best_params_dir) / f"{model}.yaml"


def run_dir(params: Params, model: str, n_intruders: int, seed: int) -> Path:
    """Return the default run directory ``<train.out_dir>/<model>_<n>_s<seed>``."""
    return Path(params.train.out_dir) / f"{model}_{n_intruders}_s{seed}"


def seed_everything(seed: int, torch_threads: int) -> None:
    """Seed Python, numpy and torch from one seed, in one place; fix torch's thread count."""
    set_random_seed(seed)  # Python's random, numpy's global state, torch
    torch.set_num_threads(torch_threads)


def load_split(
    params: Params, split: str, n_intruders: int, limit: int | None = None
) -> ScenarioSet:
    """Return the stored ``split`` scenarios for ``n_intruders`` (first ``limit`` of them)."""
    path = dataset_path(params.generate.out_dir, split, n_intruders)
    s = load_scenarios(path, params.env.world)
    return s.head(limit) if limit is not None and limit < len(s) else s


def validation_evaluator(
    params: Params, spec: RunSpec, scenarios: ScenarioSet
) -> Callable[[Any], dict[str, float]]:
    """Return a function that evaluates a model greedily on ``scenarios``; returns the summary."""
    cfg = params.train

    def evaluate(model: Any) -> dict[str, float]:
        episodes = run_episodes(
            model, scenarios, spec.observation, params.env, n_envs=cfg.eval_envs
        )
        return summarize(episodes, n_boot=cfg.eval_bootstrap)

    return evaluate


def train(
    spec: RunSpec,
    params: Params,
    resume: bool = False,
    on_evaluation: Callable[[int, dict[str, Any]], None] | None = None,
    parent_run_id: str | None = None,
    experiment: str = EXPERIMENT,
    progress: bool = True,
) -> TrainResult:
    """Train one DQN run as described by ``spec`` and ``params``; return its result.

    :param resume: continue the run in ``spec.out`` from its last checkpoint (after a crash or
        ``kill -9``): the same MLflow run, episode rows cut back to the checkpoint and continued.
    :param on_evaluation: called after each periodic evaluation (Optuna pruning raises there).
    :param parent_run_id: log as a child of this MLflow run (a tuning trial under its study),
        also from another process: MLflow nests runs by the ``mlflow.parentRunId`` tag.
    :param experiment: the MLflow experiment of the run.

    Everything the run reads (data, preset) is loaded before ``spec.out`` is touched, so a
    refused run leaves the previous run there as it was.
    """
    cfg = params.train
    out = spec.out
    ckpt = out / "checkpoint"
    state = _read_state(ckpt) if resume else None
    if resume and state is None:
        raise FileNotFoundError(f"--resume: no checkpoint in {ckpt} (nothing to resume)")
    if state is not None:
        spec = _resumed_spec(spec, out)

    # Seed.
    seed_everything(spec.seed, cfg.torch_threads)

    # Build: data, environment, agent.
    train_set = load_split(params, "train", spec.n_intruders)
    val_set = load_split(params, "val", spec.n_intruders, cfg.eval_episodes)
    agent = load_preset(
        spec.preset, spec.model, tuned_params_path(params, spec.model), params.agent.model_dump()
    )
    if state is None:
        _clear_run_dir(out)
    out.mkdir(parents=True, exist_ok=True)
    env = Monitor(
        ConflictEnv(spec.n_intruders, spec.observation, config=params.env, scenarios=train_set)
    )
    if state is None:
        model = build_model(spec.model, env, agent, seed=spec.seed)
    else:
        # Checkpoints before snapshot folders kept their files in the checkpoint folder itself.
        snapshot = ckpt / state["snapshot"] if "snapshot" in state else ckpt
        model = EpisodicEpsilonDQN.load(snapshot / "model.zip", env=env, device="cpu")
        if (snapshot / "replay_buffer.pkl").exists():
            model.load_replay_buffer(snapshot / "replay_buffer.pkl")
        # A fresh, deterministic stream of training scenarios after the checkpoint.
        model.set_random_seed(spec.seed + state["episodes"])
        # What a kill -9 left half-written: temporaries of atomic writes (cdr.atomic).
        for stale in [*out.glob(".*.tmp"), *ckpt.glob(".*.tmp")]:
            stale.unlink()
        truncate_csv(out / "episodes.csv", state["episodes"])
        truncate_csv(out / "evaluations.csv", state["evaluations"])
        # The best model of the checkpoint's past, not one of the killed run's later evaluations.
        if (snapshot / BEST_MODEL).exists():
            with atomic_path(out / "model_best.zip") as tmp:
                shutil.copyfile(snapshot / BEST_MODEL, tmp)
        else:
            (out / "model_best.zip").unlink(missing_ok=True)

    budget_steps = spec.timesteps or cfg.budget(spec.model)
    if spec.episodes is not None:
        # An upper bound; EpisodeBudget stops at the episode count.
        budget_steps = spec.episodes * _max_decisions_bound(params)
    run_info = {
        "model": spec.model,
        "observation": spec.observation,
        "n_intruders": spec.n_intruders,
        "seed": spec.seed,
        "preset": spec.preset,
        "episodes": spec.episodes,
        "timesteps": budget_steps if spec.episodes is None else None,
    }
    mlflow_params = {
        "run": run_info,
        "agent": agent.model_dump(),
        "env": params.env.model_dump(),
        "train": cfg.model_dump(),
    }
    tags = {
        k: str(v) for k, v in run_info.items() if k in ("model", "n_intruders", "seed", "preset")
    }
    if parent_run_id is not None:
        tags["mlflow.parentRunId"] = parent_run_id
    started = time.perf_counter()
    with tracking.tracked_run(
        experiment,
        run_name=spec.name,
        params=mlflow_params,
        tags=tags,
        run_id=state["mlflow_run_id"] if state else None,
        # In the study's own process MLflow needs nesting; a worker process only has the tag.
        nested=parent_run_id is not None and mlflow.active_run() is not None,
    ) as run:
        run_id = run.info.run_id
        _write_json(out / "run.json", {**run_info, "mlflow_run_id": run_id})
        model.set_logger(
            tracking.sb3_logger_with_mlflow(out / "sb3", formats=("csv",), run_id=run_id)
        )
        episode_metrics = tracking.MetricsBuffer(run_id, flush_every=cfg.mlflow_flush_every)

        # Loop: SB3's DQN, observed by the callbacks.
        recorder = EpisodeRecorder(
            out / "episodes.csv",
            window=cfg.rolling_window,
            start_episode=state["episodes"] if state else 0,
            on_episode=_episode_logger(episode_metrics, cfg.mlflow_episode_every),
        )
        evaluation = PeriodicEvaluation(
            validation_evaluator(params, spec, val_set),
            every_steps=cfg.eval_every(spec.model),
            csv_path=out / "evaluations.csv",
            best_path=out / "model_best.zip",
            start_index=state["evaluations"] if state else 0,
            best_score=tuple(state["best_score"]) if state and state["best_score"] else None,
            on_evaluation=_evaluation_logger(run_id, on_evaluation),
            # The final evaluation below covers the last step of a step budget.
            stop_at=budget_steps if spec.episodes is None else None,
        )
        checkpointer = Checkpointer(
            ckpt,
            cfg.checkpoint_every_steps,
            recorder,
            evaluation,
            extra_state=lambda: {"mlflow_run_id": run_id},
            save_buffer=cfg.checkpoint_replay_buffer,
        )
        callbacks = [recorder, evaluation, checkpointer]
        done_before = state["num_timesteps"] if state else 0
        if spec.episodes is not None:
            callbacks.append(EpisodeBudget(recorder, spec.episodes))
            total, unit, initial = spec.episodes, "episode", recorder.episodes
        else:
            total, unit, initial = budget_steps, "step", done_before
        if progress:
            callbacks.append(ProgressBar(recorder, total, unit, initial))
        remaining = max(budget_steps - done_before, 0)
        learn_started = time.perf_counter()
        model.learn(
            remaining,
            callback=CallbackList(callbacks),
            log_interval=cfg.sb3_log_interval,
            reset_num_timesteps=state is None,
        )
        learn_seconds = time.perf_counter() - learn_started

        # Log: the last model, a final evaluation, the artifacts.
        episode_metrics.flush()
        _save(model, out / "model_last.zip")
        final = evaluation.run_evaluation() if recorder.episodes else {}
        if not (out / "model_best.zip").exists():
            _save(model, out / "model_best.zip")
        seconds = time.perf_counter() - started
        summary = {
            **run_info,
            "episodes_trained": recorder.episodes,
            "timesteps_trained": int(model.num_timesteps),
            "train_seconds": round(seconds, 1),
            "final_val": {k: v for k, v in final.items() if k not in ("evaluation",)},
            "best_val_score": list(evaluation.best_score) if evaluation.best_score else None,
        }
        _write_json(out / "summary.json", summary)
        for name in (
            "episodes.csv",
            "evaluations.csv",
            "summary.json",
            "run.json",
            "model_best.zip",
            "model_last.zip",
        ):
            tracking.log_artifact_if_exists(out / name, run_id=run_id)
    shutil.rmtree(ckpt, ignore_errors=True)
    return TrainResult(
        out=out,
        run_id=run_id,
        episodes=recorder.episodes,
        timesteps=int(model.num_timesteps),
        seconds=seconds,
        learn_seconds=learn_seconds,
        final=final,
        best_score=evaluation.best_score,
    )


def _max_decisions_bound(params: Params) -> int:
    """Return an upper bound on decisions per episode (for an episode budget)."""
    w, g = params.env.world, params.scenarios
    longest = g.target_distance_max_px / g.own_speed_min
    return int(np.ceil(w.max_episode_factor * np.ceil(longest / w.steps_per_action))) + 1


def _episode_logger(buffer: tracking.MetricsBuffer, every: int) -> Callable[[dict[str, Any]], None]:
    def log(row: dict[str, Any]) -> None:
        if row["episode"] % every == 0:
            buffer.add(
                {k: row[k] for k in MLFLOW_EPISODE_KEYS}, step=row["episode"], prefix="episode"
            )

    return log


def _evaluation_logger(
    run_id: str, then: Callable[[int, dict[str, Any]], None] | None
) -> Callable[[int, dict[str, Any]], None]:
    def log(index: int, row: dict[str, Any]) -> None:
        tracking.log_metrics_row(row, step=int(row["timesteps"]), prefix="val", run_id=run_id)
        if then is not None:
            then(index, row)

    return log


def _save(model: Any, path: Path) -> None:
    with atomic_path(path) as tmp:
        model.save(tmp)


def _write_json(path: Path, data: dict[str, Any]) -> None:
    write_text(path, json.dumps(data, indent=2, sort_keys=True, default=_json_default) + "\n")


def _json_default(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, Path):
        return str(v)
    raise TypeError(f"not JSON serializable: {type(v).__name__}")


def _clear_run_dir(out: Path) -> None:
    """Delete the previous run in ``out``; refuse a folder that holds something else."""
    if not out.exists():
        return
    if not out.is_dir():
        raise ValueError(f"--out {out} is a file, not a run directory")
    if any(out.iterdir()) and not (out / "run.json").is_file():
        raise ValueError(
            f"--out {out} is not a run directory (it holds no run.json) and is not empty; "
            "refusing to delete it: choose another --out"
        )
    shutil.rmtree(out)


def _resumed_spec(spec: RunSpec, out: Path) -> RunSpec:
    """Return ``spec`` checked against the run in ``out``, with its budget if none was given."""
    path = out / "run.json"
    try:
        recorded = json.loads(path.read_text()) if path.exists() else {}
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: corrupt run description ({err})") from None
    for key in ("model", "n_intruders", "seed", "preset"):
        if key in recorded and recorded[key] != getattr(spec, key):
            raise ValueError(
                f"--resume: the run in {out} has {key} {recorded[key]!r}, "
                f"not {getattr(spec, key)!r}"
            )
    if spec.episodes is None and spec.timesteps is None:
        spec = replace(spec, episodes=recorded.get("episodes"), timesteps=recorded.get("timesteps"))
    return spec


def _read_state(ckpt: Path) -> dict[str, Any] | None:
    path = ckpt / "state.json"
    if not path.exists():
        return None
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: corrupt checkpoint state ({err})") from None


__all__ = ["OBSERVATION_OF", "RunSpec", "TrainResult", "count_csv_rows", "seed_everything", "train"]
