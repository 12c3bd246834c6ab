"""``cdr train``: one DQN run, read top to bottom: seed, build, callbacks, learn, finish.

A run directory holds what the run produced, and a models directory its models (by default the
same folder; the DVC stage keeps models in ``models/`` so that ``runs/`` holds only the small,
git-tracked files that the figures and the report read)::

    <out>/run.json          what was trained (model, intruders, seed, preset, MLflow run id)
    <out>/episodes.csv      one row per training episode (the DVC plots)
    <out>/evaluations.csv   one row per periodic greedy evaluation on the validation set
    <out>/summary.json      the final validation evaluation and the run's totals
    <out>/checkpoint/       a Checkpoint for an exact ``--resume`` (removed at the end)
    <models>/model_best.zip the best model by validation success rate, then CRR
    <models>/model_last.zip the model at the end of training
    <models>/run.json       a copy of <out>/run.json: what ``cdr evaluate`` says was trained
"""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import mlflow
import numpy as np
import torch
from stable_baselines3.common.callbacks import (
    BaseCallback,
    CallbackList,
    StopTrainingOnMaxEpisodes,
)
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.utils import set_random_seed

from cdr.agents import build_model, load_preset
from cdr.agents.callbacks import (
    Checkpointer,
    EpisodeRecorder,
    PeriodicEvaluation,
    ProgressBar,
    count_csv_rows,
    truncate_csv,
)
from cdr.agents.checkpoint import Checkpoint, ReplayableReset
from cdr.agents.dqn import Agent
from cdr.agents.presets import best_params, resolve_device
from cdr.agents.wrappers import learned_reward_wrapper
from cdr.common.atomic import atomic_path, write_text
from cdr.common.config import AgentConfig, ObservationMode, Params
from cdr.common.names import (
    EPISODES,
    EVALUATIONS,
    MODEL_BEST,
    MODEL_FILES,
    MODEL_LAST,
    RUN_ARTIFACTS,
    RUN_INFO,
    SUMMARY,
    Model,
    run_label,
)
from cdr.learn import tracking
from cdr.learn.curriculum import IntruderCurriculum, Part, part_starts
from cdr.learn.demonstrations import demonstrate
from cdr.learn.evaluation import run_episodes, summarize
from cdr.learn.pretrain import pretrain
from cdr.outputs.records import RunInfo
from cdr.sim.env import ConflictEnv
from cdr.sim.scenarios import ScenarioFileError, ScenarioSet, dataset_path, split_seed
from cdr.sim.scenarios_3d import ScenarioSet3D, load_scenario_set
from cdr.sim.traffic import TrafficSet, draw_traffic

EXPERIMENT = "train"
#: Episode columns also logged to MLflow, one point per episode: the learning curves (rolling
#: success rate and CRR, figures 3 and 4), the return, length, outcome and epsilon. The raw
#: per-episode counts (collision, conflicts, losses of separation, reward terms) stay in the
#: episodes.csv artifact: MLflow's SQLite store costs about 0.1 ms of CPU per metric point,
#: which for the MLP was 4% of a training run at ten keys per episode.
MLFLOW_EPISODE_KEYS = ("return", "length", "success", "epsilon", "success_rate", "crr")
#: The run directory's checkpoint folder (removed when the run finishes).
CHECKPOINT_DIR = "checkpoint"
#: What ``train.pretrain`` did, kept in the checkpoint folder for a resumed run's summary.
PRETRAIN_FILE = "pretrain.json"
#: What ``train.demonstrations`` did, kept there for the same reason.
DEMONSTRATIONS_FILE = "demonstrations.json"
#: Folders of a run directory that only the run itself writes: SB3's logger CSV and the
#: checkpoints. Neither is a DVC output (.dvcignore).
WORK_DIRS = ("sb3", CHECKPOINT_DIR)


@dataclass(frozen=True)
class RunSpec:
    """What one ``cdr train`` call trains."""

    model: Model
    n_intruders: int
    seed: int
    preset: str = "paper"
    observation: ObservationMode | None = None
    """The observation the model reads; None: ``train.observations`` of the params."""
    episodes: int | None = None
    timesteps: int | None = None
    out: Path = Path("runs/run")
    models_out: Path | None = None
    """Where the model files go; None: ``out`` itself."""

    @property
    def models(self) -> Path:
        """Return the folder of the run's model files."""
        return self.models_out if self.models_out is not None else self.out

    @property
    def name(self) -> str:
        """Return the run's name (its MLflow run's), e.g. ``cnn_2_s0``."""
        return run_label(self.model, self.n_intruders, self.seed)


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
    return Path(params.train.out_dir) / run_label(model, n_intruders, seed)


def models_dir(params: Params, model: str, n_intruders: int, seed: int) -> Path:
    """Return the default models directory ``<train.models_dir>/<model>_<n>_s<seed>``."""
    return Path(params.train.models_dir) / run_label(model, n_intruders, seed)


def seed_everything(seed: int, torch_threads: int) -> None:
    """Seed Python, numpy and torch from one seed, in one place; fix torch's thread count."""
    set_random_seed(seed)  # Python's random, numpy's global state, torch
    torch.set_num_threads(torch_threads)


def load_split(
    params: Params, split: str, n_intruders: int, limit: int | None = None
) -> ScenarioSet | ScenarioSet3D | TrafficSet:
    """Return the stored ``split`` scenarios for ``n_intruders`` (first ``limit`` of them), 2-D
    or, in a 3-D world (``env.vertical``), 3-D; with a traffic kind (``train.traffic``) the
    kind's fields drawn on them from the split's seed."""
    path = dataset_path(params.generate.out_dir, split, n_intruders)
    s = load_scenario_set(path, params.env)
    kind = params.train.traffic
    if kind != "straight":
        seed = split_seed(params.generate.splits[split].seed, n_intruders)
        s = draw_traffic(s, seed, params.traffic.of_kind(kind), params.env.world)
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
        ``kill -9``): the same MLflow run, and the same episodes, evaluations and model as if
        the run had not stopped (see :mod:`cdr.agents.checkpoint`).
    :param on_evaluation: called after each periodic evaluation (Optuna pruning raises there).
    :param parent_run_id: log as a child of this MLflow run (a tuning trial under its study),
        also from another process: MLflow nests runs by the ``mlflow.parentRunId`` tag.
    :param experiment: the MLflow experiment of the run.
    :param progress: show a progress bar.

    Everything the run reads (data, preset) is loaded before ``spec.out`` is touched, so a
    refused run leaves the previous run there as it was.
    """
    if spec.preset == "best":
        params = best_params(params, params.train.best_preset, spec.model)
    if spec.observation is None:
        spec = replace(spec, observation=params.train.observation_of(spec.model))
    checkpoints = spec.out / CHECKPOINT_DIR
    ckpt = Checkpoint.read(checkpoints) if resume else None
    if resume and ckpt is None:
        raise FileNotFoundError(f"--resume: no checkpoint in {checkpoints} (nothing to resume)")
    if ckpt is not None:
        spec = _resumed_spec(spec, spec.out)
    if spec.episodes is None and spec.timesteps is None:  # the params' budget
        spec = replace(spec, episodes=params.train.episode_budget(spec.model))

    seed_everything(spec.seed, params.train.torch_threads)
    build = _build(spec, params, ckpt)
    started = time.perf_counter()
    with tracking.tracked_run(
        experiment,
        run_name=spec.name,
        params=build.mlflow_params,
        tags=_run_tags(build.run_info, parent_run_id),
        run_id=ckpt.mlflow_run_id if ckpt else None,
        # In the study's own process MLflow needs nesting; a worker process only has the tag.
        nested=parent_run_id is not None and mlflow.active_run() is not None,
    ) as run:
        run_id = run.info.run_id
        for where in {spec.out, spec.models}:  # beside the models too: what cdr evaluate reads
            RunInfo(**build.run_info, mlflow_run_id=run_id).write(where)
        build.model.set_logger(
            tracking.sb3_logger_with_mlflow(spec.out / "sb3", formats=("csv",), run_id=run_id)
        )
        episode_metrics = tracking.MetricsBuffer(run_id, params.train.mlflow_flush_every)
        callbacks = _callbacks(
            spec, params, build, ckpt, run_id, episode_metrics, on_evaluation, progress
        )
        learn_seconds = _learn(build, callbacks, ckpt, params.train.sb3_log_interval)
        episode_metrics.flush()
        result = _finish(spec, build, callbacks, run_id, started, learn_seconds)
    shutil.rmtree(checkpoints, ignore_errors=True)
    return result


@dataclass
class _Build:
    """What :func:`train` builds before it opens the MLflow run."""

    model: Agent
    val_set: ScenarioSet
    #: Steps SB3's ``learn`` runs to (an upper bound for an episode budget).
    budget_steps: int
    run_info: dict[str, Any]
    mlflow_params: dict[str, Any]
    #: What ``train.pretrain`` did before the first decision (None: not set).
    pretrain: dict[str, Any] | None = None
    #: ``train.curriculum``'s parts, each count and first step (None: not set).
    curriculum: list[dict[str, int]] | None = None
    #: What ``train.demonstrations`` did before the first decision (None: not set).
    demonstrations: dict[str, Any] | None = None


@dataclass
class _Callbacks:
    """The callbacks of one ``learn`` call, the ones :func:`_finish` reads by name."""

    recorder: EpisodeRecorder
    evaluation: PeriodicEvaluation
    all: CallbackList


def _build(spec: RunSpec, params: Params, ckpt: Checkpoint | None) -> _Build:
    """Return the data, the environment and the model: new, or restored from ``ckpt``."""
    cfg = params.train
    train_set = load_split(params, "train", spec.n_intruders)
    val_set = load_split(params, "val", spec.n_intruders, cfg.eval_episodes)
    budget_steps = spec.timesteps or cfg.budget(spec.model)
    curriculum = _curriculum(spec, params, budget_steps, train_set)
    agent = load_preset(
        spec.preset, spec.model, tuned_params_path(params, spec.model), params.agent.model_dump()
    )
    # The environment first: a curriculum set that cannot fly in it is refused here, before
    # the run folder is touched.
    conflict_env: gym.Env = ConflictEnv(
        spec.n_intruders, spec.observation, config=params.env, scenarios=train_set
    )
    if curriculum is not None:
        conflict_env = IntruderCurriculum(
            conflict_env, curriculum, steps_done=ckpt.num_timesteps if ckpt else 0
        )
    if ckpt is None:
        _clear_run_dir(spec.out)
        for name in MODEL_FILES:  # a fresh run's models are its own, never an older run's
            (spec.models / name).unlink(missing_ok=True)
    spec.out.mkdir(parents=True, exist_ok=True)
    spec.models.mkdir(parents=True, exist_ok=True)
    env = learned_reward_wrapper(
        Monitor(ReplayableReset(conflict_env)), agent.reward_scale, agent.action_change_penalty
    )
    device = resolve_device(cfg.device)
    if ckpt is None:
        model = build_model(
            spec.model,
            env,
            agent,
            seed=spec.seed,
            device=device,
            channels_last=cfg.channels_last,
            demonstrations=cfg.demonstrations,
        )
    else:
        model = ckpt.restore(
            spec.out / CHECKPOINT_DIR, env, spec.models / MODEL_BEST, device=device
        )
        _rewind_run_dir(spec.out, ckpt)
    pretrained = _pretrain(spec, params, model, train_set, ckpt)
    demonstrated = _demonstrations(spec, params, agent, model, train_set, ckpt)
    if spec.episodes is not None:
        # An upper bound; StopTrainingOnMaxEpisodes stops at the episode count.
        budget_steps = spec.episodes * _max_decisions_bound(params)
    run_info = {
        "model": spec.model,
        "observation": spec.observation,
        "actions": params.env.actions,
        "algorithm": agent.algorithm,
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
    parts = None if curriculum is None else [part.describe() for part in curriculum]
    return _Build(
        model, val_set, budget_steps, run_info, mlflow_params, pretrained, parts, demonstrated
    )


def _curriculum(
    spec: RunSpec, params: Params, budget_steps: int, own_set: Any
) -> list[Part] | None:
    """Return ``train.curriculum``'s parts (:mod:`cdr.learn.curriculum`), each with its
    count's training split (the run's own count's is ``own_set``); None when it is not set.
    Refused by name, before the run directory is touched: an episode budget, or a last count
    that is not the run's."""
    counts = params.train.curriculum
    if counts is None:
        return None
    if spec.episodes is not None:
        raise ValueError(
            "train.curriculum splits the step budget into equal parts, but the run has an "
            f"episode budget ({spec.episodes} episodes): drop --episodes, or set "
            "train.episodes: null"
        )
    if counts[-1] != spec.n_intruders:
        raise ValueError(
            f"train.curriculum {counts} ends with {counts[-1]} intruders, but the run trains "
            f"--intruders {spec.n_intruders}: its last count is the run's own (its validation "
            "set and its name)"
        )
    if budget_steps < len(counts):
        raise ValueError(
            f"train.curriculum has {len(counts)} parts, more than the run's {budget_steps} "
            "steps (train.timesteps or --timesteps)"
        )
    sets = {}
    for n in counts:
        try:
            sets[n] = own_set if n == spec.n_intruders else load_split(params, "train", n)
        except ScenarioFileError as error:
            raise ScenarioFileError(
                f"train.curriculum trains on {n} intruders (generate.intruders must have "
                f"them): {error}"
            ) from None
    # Whether every set flies in the run's environment is IntruderCurriculum's check, made
    # when _build wraps the environment, before the run folder is touched.
    starts = part_starts(budget_steps, len(counts))
    return [Part(n, start, sets[n]) for n, start in zip(counts, starts, strict=True)]


def _pretrain(
    spec: RunSpec, params: Params, model: Agent, train_set: Any, ckpt: Checkpoint | None
) -> dict[str, Any] | None:
    """Clone ``params.train.pretrain``'s teacher into a new model (:mod:`cdr.learn.pretrain`)
    and keep what was done beside the checkpoints; a resumed run reads it back from there."""
    if params.train.pretrain is None:
        return None
    kept = spec.out / CHECKPOINT_DIR / PRETRAIN_FILE
    if ckpt is not None:
        return json.loads(kept.read_text()) if kept.exists() else None
    done = pretrain(model, train_set, spec.n_intruders, spec.observation, params, spec.seed)
    kept.parent.mkdir(parents=True, exist_ok=True)
    _write_json(kept, done)
    return done


def _demonstrations(
    spec: RunSpec,
    params: Params,
    agent: AgentConfig,
    model: Agent,
    train_set: Any,
    ckpt: Checkpoint | None,
) -> dict[str, Any] | None:
    """Put ``params.train.demonstrations``' teacher's transitions in a new model's replay buffer
    and pre-train on them (:mod:`cdr.learn.demonstrations`), keeping what was done beside the
    checkpoints; a resumed run has them in its restored buffer and reads the record back."""
    if params.train.demonstrations is None:
        return None
    kept = spec.out / CHECKPOINT_DIR / DEMONSTRATIONS_FILE
    if ckpt is not None:
        return json.loads(kept.read_text()) if kept.exists() else None
    done = demonstrate(model, train_set, spec.n_intruders, spec.observation, params, agent)
    kept.parent.mkdir(parents=True, exist_ok=True)
    _write_json(kept, done)
    return done


def _rewind_run_dir(out: Path, ckpt: Checkpoint) -> None:
    """Cut the run directory back to ``ckpt``: what a kill -9 left later or half-written."""
    for stale in [*out.glob(".*.tmp"), *(out / CHECKPOINT_DIR).glob(".*.tmp")]:
        stale.unlink()  # temporaries of atomic writes (cdr.common.atomic)
    truncate_csv(out / EPISODES, ckpt.episodes)
    truncate_csv(out / EVALUATIONS, ckpt.evaluations)


def _run_tags(run_info: dict[str, Any], parent_run_id: str | None) -> dict[str, str]:
    tags = {k: str(run_info[k]) for k in ("model", "n_intruders", "seed", "preset")}
    if parent_run_id is not None:
        tags["mlflow.parentRunId"] = parent_run_id
    return tags


def _callbacks(
    spec: RunSpec,
    params: Params,
    build: _Build,
    ckpt: Checkpoint | None,
    run_id: str,
    episode_metrics: tracking.MetricsBuffer,
    on_evaluation: Callable[[int, dict[str, Any]], None] | None,
    progress: bool,
) -> _Callbacks:
    """Return the callbacks that observe SB3's loop: rows, evaluations, checkpoints, budget."""
    cfg, out = params.train, spec.out
    recorder = EpisodeRecorder(
        out / EPISODES,
        window=cfg.rolling_window,
        start_episode=ckpt.episodes if ckpt else 0,
        on_episode=_episode_logger(
            episode_metrics, cfg.mlflow_episode_every, _logged(run_id, "episode/return", ckpt)
        ),
    )
    evaluation = PeriodicEvaluation(
        validation_evaluator(params, spec, build.val_set),
        every_steps=cfg.eval_every(spec.model),
        csv_path=out / EVALUATIONS,
        best_path=spec.models / MODEL_BEST,
        start_index=ckpt.evaluations if ckpt else 0,
        best_score=ckpt.best_score if ckpt else None,
        next_step=ckpt.eval_next if ckpt else None,
        on_evaluation=_evaluation_logger(
            run_id, on_evaluation, _logged(run_id, "val/success_rate", ckpt)
        ),
        # The final evaluation in _finish covers the last step of a step budget.
        stop_at=build.budget_steps if spec.episodes is None else None,
    )
    checkpointer = Checkpointer(
        out / CHECKPOINT_DIR,
        cfg.checkpoint_every_steps,
        recorder,
        evaluation,
        mlflow_run_id=run_id,
        save_buffer=cfg.checkpoint_replay_buffer,
        # Everything before the checkpoint in MLflow: a resumed run does not fly it again.
        before_save=lambda: tracking.flush_metrics(run_id),
    )
    callbacks: list[BaseCallback] = [recorder, evaluation, checkpointer]
    if spec.episodes is not None:
        callbacks.append(StopTrainingOnMaxEpisodes(max(spec.episodes - recorder.episodes, 0)))
        total, unit, initial = spec.episodes, "episode", recorder.episodes
    else:
        total, unit, initial = build.budget_steps, "step", int(build.model.num_timesteps)
    if progress:
        callbacks.append(ProgressBar(recorder, total, unit, initial))
    return _Callbacks(recorder, evaluation, CallbackList(callbacks))


def _logged(run_id: str, key: str, ckpt: Checkpoint | None) -> int:
    """Return the last step of metric ``key`` that a stopped run logged (0 for a new run)."""
    return (tracking.last_logged_step(run_id, key) or 0) if ckpt else 0


def _learn(
    build: _Build, callbacks: _Callbacks, ckpt: Checkpoint | None, log_interval: int
) -> float:
    """Run SB3's DQN loop to the budget; return its seconds."""
    model = build.model
    remaining = max(build.budget_steps - int(model.num_timesteps), 0)
    started = time.perf_counter()
    model.learn(
        remaining,
        callback=callbacks.all,
        log_interval=log_interval,
        # A resumed model keeps its step and episode counts (the epsilon schedule's clock).
        reset_num_timesteps=ckpt is None,
    )
    return time.perf_counter() - started


def _finish(
    spec: RunSpec,
    build: _Build,
    callbacks: _Callbacks,
    run_id: str,
    started: float,
    learn_seconds: float,
) -> TrainResult:
    """Save the last model, evaluate it, write the summary and log the artifacts."""
    out, models, model = spec.out, spec.models, build.model
    recorder, evaluation = callbacks.recorder, callbacks.evaluation
    _save(model, models / MODEL_LAST)
    final = evaluation.run_evaluation() if recorder.episodes else {}
    if not (models / MODEL_BEST).exists():
        _save(model, models / MODEL_BEST)
    seconds = time.perf_counter() - started
    summary = {
        **build.run_info,
        "episodes_trained": recorder.episodes,
        "timesteps_trained": int(model.num_timesteps),
        "train_seconds": round(seconds, 1),
        "final_val": {k: v for k, v in final.items() if k != "evaluation"},
        "best_val_score": list(evaluation.best_score) if evaluation.best_score else None,
        **({} if build.pretrain is None else {"pretrain": build.pretrain}),
        **({} if build.curriculum is None else {"curriculum": build.curriculum}),
        **({} if build.demonstrations is None else {"demonstrations": build.demonstrations}),
    }
    _write_json(out / SUMMARY, summary)
    for path in [*(out / n for n in RUN_ARTIFACTS), *(models / n for n in MODEL_FILES)]:
        tracking.log_artifact_if_exists(path, run_id=run_id)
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


def _episode_logger(
    buffer: tracking.MetricsBuffer, every: int, logged: int
) -> Callable[[dict[str, Any]], None]:
    """Return the MLflow logger of every ``every``-th episode row after episode ``logged``."""

    def log(row: dict[str, Any]) -> None:
        # A resumed run replays the episodes that the stopped run had logged after the
        # checkpoint, with the same values: they are in MLflow already.
        if row["episode"] % every == 0 and row["episode"] > logged:
            buffer.add(
                {k: row[k] for k in MLFLOW_EPISODE_KEYS}, step=row["episode"], prefix="episode"
            )

    return log


def _evaluation_logger(
    run_id: str, then: Callable[[int, dict[str, Any]], None] | None, logged: int
) -> Callable[[int, dict[str, Any]], None]:
    """Return the MLflow logger of evaluation rows after step ``logged``; then call ``then``."""

    def log(index: int, row: dict[str, Any]) -> None:
        if row["timesteps"] > logged:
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
    """Delete the previous run in ``out``; refuse a folder that holds something else.

    A folder that holds only a run's work folders (:data:`WORK_DIRS`) is a previous run too:
    ``dvc repro`` deletes a train stage's outputs before it reruns it, ``run.json`` among them,
    but not the dvcignored ``sb3/`` log folder.
    """
    if not out.exists():
        return
    if not out.is_dir():
        raise ValueError(f"--out {out} is a file, not a run directory")
    leftovers = {p.name for p in out.iterdir()} - set(WORK_DIRS)
    if leftovers and not (out / RUN_INFO).is_file():
        raise ValueError(
            f"--out {out} is not a run directory (it holds no run.json) and is not empty; "
            "refusing to delete it: choose another --out"
        )
    shutil.rmtree(out)


def _resumed_spec(spec: RunSpec, out: Path) -> RunSpec:
    """Return ``spec`` checked against the run in ``out``, with its budget if none was given."""
    info = RunInfo.read(out)
    recorded = {} if info is None else {k: v for k, v in vars(info).items() if v is not None}
    for key in ("model", "observation", "n_intruders", "seed", "preset"):
        if key in recorded and recorded[key] != getattr(spec, key):
            raise ValueError(
                f"--resume: the run in {out} has {key} {recorded[key]!r}, "
                f"not {getattr(spec, key)!r}"
            )
    if spec.episodes is None and spec.timesteps is None:
        spec = replace(spec, episodes=recorded.get("episodes"), timesteps=recorded.get("timesteps"))
    return spec


__all__ = ["RunSpec", "TrainResult", "count_csv_rows", "seed_everything", "train"]
