"""``cdr tune``: an Optuna study per model over the DQN's hyperparameters.

A trial is a short ``cdr train`` run (1 intruder by default) whose periodic validation
evaluations feed a median pruner, as rl-baselines3-zoo does; its value is the last validation
success rate, ties broken by CRR (``success_rate + tie_break_weight * crr``).

Where the trials come from: trial 0 is the ``agent`` section (Table 1), the next ones the model's
``enqueue`` points, and the rest the sampler's, a seeded multivariate TPE as rl-baselines3-zoo
builds it (worker ``i`` of a study uses ``seed + i``, so parallel workers do not propose the same
points). TPE samples at random until ``tune.sampler_startup_trials`` trials have finished, the
enqueued ones included, and models their results from then on. Each trial records its origin
(user attr ``origin``: ``Table 1``, ``enqueued #k``, ``TPE`` or ``random``, the latter TPE's
startup draws), and the summary counts them.

Errors: a pruned trial (``optuna.TrialPruned``, raised by the pruner or for an infeasible
point) is PRUNED in Optuna, and its MLflow run ends KILLED with the tag ``optuna.state=PRUNED``
(stopped on purpose before its budget: neither FINISHED, since its curves stop early, nor
FAILED). Any other exception is a bug or a broken setup: it fails the trial and stops the
study, rather than passing as one failed trial among many.

Storage: ``sqlite:///optuna.db`` (default, one process), ``journal:FILE`` (several processes on
one machine) or a PostgreSQL URL (several machines, each running ``cdr tune`` against the same
study). ``--n-workers W`` starts W local worker processes that share the study and split
``n_trials`` between them, so exactly ``n_trials`` trials run.

MLflow: the study is a parent run (experiment ``tune``) holding the best parameters and
Optuna's plots; each trial's training run is nested under it and, once the trial ends, carries
the trial's parameters, intermediate values, state and final value (:class:`MLflowTrialLogger`).
"""

from __future__ import annotations

import json
import multiprocessing as mp
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

import mlflow
import optuna
import yaml
from mlflow.tracking import MlflowClient

from cdr.common.atomic import atomic_path, write_text
from cdr.common.config import AgentConfig, Params, SearchDimension, TuneConfig
from cdr.learn import tracking
from cdr.learn.training import RunSpec, train, tuned_params_path
from cdr.outputs.records import RunInfo

EXPERIMENT = "tune"
_PARENT_ATTR = "mlflow_parent_run_id"
_RUN_ATTR = "mlflow_run_id"
# The MLflow status of a finished trial's run: MLflow has no "pruned", and a pruned run was
# stopped on purpose (KILLED), with the tag optuna.state=PRUNED saying why.
RUN_STATUS = {
    optuna.trial.TrialState.COMPLETE: "FINISHED",
    optuna.trial.TrialState.PRUNED: "KILLED",
    optuna.trial.TrialState.FAIL: "FAILED",
}


def make_storage(url: str) -> optuna.storages.BaseStorage | str:
    """Return the Optuna storage for ``url``: ``journal:FILE``, or an RDB URL as is."""
    if url.startswith("journal:"):
        path = url.removeprefix("journal:")
        backend = optuna.storages.journal.JournalFileBackend(path)
        return optuna.storages.JournalStorage(backend)
    if url.startswith("postgresql://"):
        # SQLAlchemy 2.1 defaults to psycopg 3; the pinned driver is psycopg2.
        url = "postgresql+psycopg2://" + url.removeprefix("postgresql://")
    if url.startswith(("sqlite:", "postgresql", "mysql")):
        return optuna.storages.RDBStorage(url, engine_kwargs={"pool_pre_ping": True})
    raise ValueError(
        f"unsupported Optuna storage {url!r}: expected sqlite:///FILE, journal:FILE or "
        "postgresql://..."
    )


def study_name(model: str, n_intruders: int) -> str:
    """Return the default study name, e.g. ``cdr-cnn-1i``."""
    return f"cdr-{model}-{n_intruders}i"


def make_sampler(cfg: TuneConfig, worker: int = 0) -> optuna.samplers.TPESampler:
    """Return worker ``worker``'s sampler: multivariate TPE, seeded, sized to the budget.

    As rl-baselines3-zoo's ``TPESampler(n_startup_trials=..., seed=..., multivariate=True)``:
    the multivariate TPE models the parameters jointly (they interact: the learning rate with
    the batch size, the epsilon schedule with the run's length). ``n_startup_trials`` is
    ``tune.sampler_startup_trials``; Optuna counts finished trials, enqueued ones included.
    """
    return optuna.samplers.TPESampler(
        n_startup_trials=cfg.sampler_startup_trials, seed=cfg.seed + worker, multivariate=True
    )


def make_pruner(cfg: TuneConfig) -> optuna.pruners.MedianPruner:
    """Return the median pruner: none before ``pruner_startup_trials`` trials completed."""
    return optuna.pruners.MedianPruner(
        n_startup_trials=cfg.pruner_startup_trials, n_warmup_steps=cfg.n_warmup_evaluations
    )


def enqueue_starting_points(study: optuna.Study, params: Params, model: str) -> int:
    """Enqueue a new study's first trials: Table 1 (if configured), then the model's points.

    Returns how many were enqueued. Each carries its origin as user attrs (``preset: paper``
    or ``enqueued: i``), which :func:`trial_origin` reads.
    """
    cfg = params.tune
    n = 0
    if cfg.enqueue_paper_preset:
        # Trial 0 is the params.yaml agent (Table 1 for the paper preset): its value says how
        # the paper's hyperparameters do under the same budget, next to the searched ones.
        point, adjusted = paper_point(params.agent, cfg.space_of(model))
        study.enqueue_trial(point, user_attrs={"preset": "paper", "adjusted": adjusted})
        n += 1
    # Then the configured starting points (values known to work), before TPE's own.
    for i, point in enumerate(cfg.models[model].enqueue):
        study.enqueue_trial(point, user_attrs={"enqueued": i})
        n += 1
    return n


def trial_origin(trial: optuna.Trial) -> str:
    """Return where a running trial's values come from; call it after its suggestions.

    ``Table 1`` and ``enqueued #k`` for enqueued trials; for the sampler's, ``TPE`` when TPE's
    multivariate model proposed the point and ``random`` during its startup (Optuna leaves a
    trial's relative parameters empty until ``n_startup_trials`` trials have finished).
    """
    if trial.user_attrs.get("preset") == "paper":
        return "Table 1"
    if "enqueued" in trial.user_attrs:
        return f"enqueued #{trial.user_attrs['enqueued'] + 1}"
    return "TPE" if trial.relative_params else "random"


def suggest(trial: optuna.Trial, space: dict[str, SearchDimension]) -> dict[str, Any]:
    """Return the agent parameters of ``trial``, drawn from ``space``."""
    values: dict[str, Any] = {}
    for name, dim in space.items():
        if dim.choices is not None:
            values[name] = trial.suggest_categorical(name, dim.choices)
        elif AgentConfig.model_fields[name].annotation is int:
            values[name] = trial.suggest_int(name, int(dim.low), int(dim.high), log=dim.log)
        else:
            values[name] = trial.suggest_float(name, dim.low, dim.high, log=dim.log)
    return values


def objective_value(summary: dict[str, float], tie_break_weight: float) -> float:
    """Return the trial value of a validation summary: success rate, ties broken by CRR."""
    crr = summary.get("crr")
    crr = 0.0 if crr is None or crr != crr else crr
    return float(summary["success_rate"]) + tie_break_weight * float(crr)


class Objective:
    """One trial: a short training run with the trial's agent parameters, pruned on validation."""

    def __init__(self, params: Params, model: str, workdir: Path, worker: int = 0) -> None:
        self.params, self.model, self.workdir, self.worker = params, model, workdir, worker

    def __call__(self, trial: optuna.Trial) -> float:
        trial.set_user_attr("worker", self.worker)
        cfg = self.params.tune
        budget = cfg.models[self.model]
        agent = self.params.agent.model_copy(update=suggest(trial, cfg.space_of(self.model)))
        trial.set_user_attr("origin", trial_origin(trial))
        if agent.batch_size > agent.buffer_size:
            raise optuna.TrialPruned(f"batch_size {agent.batch_size} > buffer_size")
        params = self.params.model_copy(
            update={
                "agent": agent,
                "train": self.params.train.model_copy(
                    update={
                        "eval_every_steps": budget.eval_every_steps,
                        "eval_episodes": cfg.eval_episodes,
                        "checkpoint_every_steps": budget.timesteps + 1,
                        "checkpoint_replay_buffer": False,
                    }
                ),
            }
        )
        spec = RunSpec(
            model=self.model,
            n_intruders=cfg.intruders,
            seed=cfg.train_seed,
            preset="paper",
            timesteps=budget.timesteps,
            out=self.workdir / f"trial_{trial.number}",
        )
        parent = trial.study.user_attrs.get(_PARENT_ATTR)
        last: dict[str, float] = {}

        def report(index: int, row: dict[str, Any]) -> None:
            value = objective_value(row, cfg.tie_break_weight)
            last.update(row)
            trial.report(value, step=index)
            if trial.should_prune():
                raise optuna.TrialPruned(f"pruned at evaluation {index} (value {value:.3f})")

        try:
            result = train(
                spec,
                params,
                on_evaluation=report,
                parent_run_id=parent,
                experiment=EXPERIMENT,
                progress=False,
            )
            trial.set_user_attr(_RUN_ATTR, result.run_id)
            return objective_value(result.final or last, cfg.tie_break_weight)
        finally:
            info = RunInfo.read(spec.out)
            if info is not None:
                trial.set_user_attr(_RUN_ATTR, info.mlflow_run_id)
            shutil.rmtree(spec.out, ignore_errors=True)


class MLflowTrialLogger:
    """Optuna callback: when a trial ends, record it in its MLflow run (nested in the study's).

    The trial's training run already holds the training metrics; this adds the trial number,
    its origin, its sampled parameters (``trial.<name>``), its intermediate values (metric
    ``trial/intermediate_value`` at each evaluation), its state and final value, and sets the
    run's status from the trial's state (:data:`RUN_STATUS`: a pruned trial's run, which its
    training ended FAILED when the pruner stopped it, ends KILLED). A trial pruned before
    training started gets a run of its own, so no trial is missing from MLflow.
    """

    def __init__(self, parent_run_id: str) -> None:
        self.parent_run_id = parent_run_id

    def __call__(self, study: optuna.Study, trial: optuna.trial.FrozenTrial) -> None:
        client = MlflowClient()
        status = RUN_STATUS.get(trial.state, "FAILED")
        run_id = trial.user_attrs.get(_RUN_ATTR)
        if run_id is None:
            experiment = client.get_run(self.parent_run_id).info.experiment_id
            run_id = client.create_run(
                experiment,
                run_name=f"trial-{trial.number}",
                tags={"mlflow.parentRunId": self.parent_run_id},
            ).info.run_id
            client.set_terminated(run_id, status)
        else:
            info = client.get_run(run_id).info
            if info.status != status:
                client.set_terminated(run_id, status, end_time=info.end_time)
        client.set_tag(run_id, "optuna.trial", str(trial.number))
        client.set_tag(run_id, "optuna.state", trial.state.name)
        client.set_tag(run_id, "optuna.origin", _origin(trial))
        client.set_tag(run_id, "optuna.study", study.study_name)
        existing = client.get_run(run_id).data.params
        for k, v in trial.params.items():
            if f"trial.{k}" not in existing:
                client.log_param(run_id, f"trial.{k}", v)
        for step, value in sorted(trial.intermediate_values.items()):
            client.log_metric(run_id, "trial/intermediate_value", value, step=step)
        if trial.value is not None:
            client.log_metric(run_id, "trial/value", trial.value)


def _load_study(params: Params, name: str, storage_url: str, worker: int) -> optuna.Study:
    return optuna.load_study(
        study_name=name,
        storage=make_storage(storage_url),
        sampler=make_sampler(params.tune, worker),
        pruner=make_pruner(params.tune),
    )


def run_worker(
    params: Params, model: str, name: str, storage_url: str, n_trials: int, worker: int
) -> None:
    """Run ``n_trials`` trials of the study in this process (worker ``worker``)."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = _load_study(params, name, storage_url, worker)
    parent = study.user_attrs[_PARENT_ATTR]
    with tempfile.TemporaryDirectory(prefix=f"cdr-tune-{model}-") as tmp:
        study.optimize(
            Objective(params, model, Path(tmp), worker),
            n_trials=n_trials,
            callbacks=[MLflowTrialLogger(parent)],
            # catch nothing: Optuna records TrialPruned itself, and anything else is a bug or
            # a broken setup that must stop the study, not pass as one failed trial.
        )


def _worker_entry(params_json: str, model: str, name: str, storage: str, n: int, i: int) -> None:
    run_worker(Params.model_validate_json(params_json), model, name, storage, n, i)


def tune(
    params: Params,
    model: str,
    n_trials: int | None = None,
    storage: str | None = None,
    n_workers: int | None = None,
    name: str | None = None,
    fresh: bool = False,
) -> dict[str, Any]:
    """Run (or continue) the study of ``model``; write the best parameters; return the summary.

    ``fresh`` deletes a study of the same name first (what the DVC stage does, so that a rerun
    after a parameter change never mixes in trials of the old parameters); without it, trials
    are added to an existing study, which is how several machines share one.

    The best parameters go to ``<tune.best_params_dir>/<model>.yaml`` (what the ``tuned`` preset
    reads) and a summary to ``<tune.summary_dir>/<model>.json``, both atomically.
    """
    cfg = params.tune
    if model not in cfg.models:
        raise ValueError(f"no tuning budget for model {model!r} in tune.models")
    n_trials = n_trials or cfg.models[model].n_trials
    storage = storage or cfg.storage
    n_workers = n_workers or cfg.n_workers
    name = name or study_name(model, cfg.intruders)
    started = time.perf_counter()
    if fresh:
        try:
            optuna.delete_study(study_name=name, storage=make_storage(storage))
        except KeyError:
            pass
    study = optuna.create_study(
        study_name=name,
        storage=make_storage(storage),
        direction="maximize",
        sampler=make_sampler(cfg),
        pruner=make_pruner(cfg),
        load_if_exists=True,
    )
    before = len(study.trials)
    if not study.trials:
        enqueue_starting_points(study, params, model)
    parent_id = study.user_attrs.get(_PARENT_ATTR)
    with tracking.tracked_run(
        EXPERIMENT,
        run_name=f"study-{name}",
        params={"tune": cfg.model_dump(), "study": {"name": name, "model": model}},
        tags={"model": model, "optuna.study": name},
        run_id=parent_id,
    ) as parent:
        if parent_id is None:
            study.set_user_attr(_PARENT_ATTR, parent.info.run_id)
        shares = [n_trials // n_workers + (i < n_trials % n_workers) for i in range(n_workers)]
        if n_workers == 1:
            run_worker(params, model, name, storage, n_trials, 0)
        else:
            ctx = mp.get_context("spawn")
            procs = [
                ctx.Process(
                    target=_worker_entry,
                    args=(params.model_dump_json(), model, name, storage, share, i),
                )
                for i, share in enumerate(shares)
                if share
            ]
            for p in procs:
                p.start()
            for p in procs:
                p.join()
            failed = [p.exitcode for p in procs if p.exitcode]
            if failed:
                raise RuntimeError(f"{len(failed)} tuning worker(s) failed (exit codes {failed})")
        study = optuna.load_study(study_name=name, storage=make_storage(storage))
        summary = summarize_study(study, model, n_trials, len(study.trials) - before, started)
        _write_best(params, model, summary)
        run_id = parent.info.run_id
        client = MlflowClient()
        for k, v in summary["best_params"].items():
            client.set_tag(run_id, f"best.{k}", str(v))
        if summary["best_value"] is not None:
            mlflow.log_metric("best_value", summary["best_value"], run_id=run_id)
        _log_plots(study, run_id)
    return summary


def summarize_study(
    study: optuna.Study, model: str, requested: int, ran: int, started: float
) -> dict[str, Any]:
    """Return the study's summary (``<tune.summary_dir>/<model>.json``).

    Besides the best trial (``best_trial``, its number, and ``best_origin``) it counts where
    the trials came from: ``n_enqueued`` (Table 1 and the enqueued points), ``n_sampled`` (the
    sampler's, the rest), of which ``n_tpe`` proposed by TPE's model (the others are its
    random startup draws), and lists every trial's number, origin, state and value.
    """
    states = optuna.trial.TrialState
    done = [t for t in study.trials if t.state == states.COMPLETE]
    best = study.best_trial if done else None
    paper = [t for t in study.trials if t.user_attrs.get("preset") == "paper"]
    origins = [_origin(t) for t in study.trials]
    n_enqueued = sum(_is_enqueued(t) for t in study.trials)
    return {
        "paper_preset_state": paper[0].state.name if paper else None,
        "paper_preset_value": paper[0].value if paper else None,
        "paper_preset_adjusted": paper[0].user_attrs.get("adjusted", {}) if paper else {},
        "model": model,
        "study": study.study_name,
        "n_trials": len(study.trials),
        "n_requested": requested,
        "n_ran": ran,
        "n_complete": len(done),
        "n_pruned": sum(t.state == states.PRUNED for t in study.trials),
        "n_failed": sum(t.state == states.FAIL for t in study.trials),
        "n_enqueued": n_enqueued,
        "n_sampled": len(study.trials) - n_enqueued,
        "n_tpe": origins.count("TPE"),
        "trials": [
            {"number": t.number, "origin": o, "state": t.state.name, "value": t.value}
            for t, o in zip(study.trials, origins, strict=True)
        ],
        "best_trial": best.number if best else None,
        "best_origin": _origin(best) if best else None,
        "enqueued_values": [t.value for t in study.trials if "enqueued" in t.user_attrs],
        "best_value": best.value if best else None,
        "best_params": dict(best.params) if best else {},
        "seconds": round(time.perf_counter() - started, 1),
    }


def paper_point(
    agent: AgentConfig, space: dict[str, SearchDimension]
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Return trial 0's values (the agent section) and those replaced to fit the choices.

    A value outside a numeric range is kept (Optuna runs it as given: Table 1's learning rate
    may lie outside the searched one). A value that is not one of a model's categorical choices
    (the MLP that may only take batches of 64 or 128, say) cannot be run by Optuna, so the
    nearest choice replaces it; the replaced ones are returned as ``{name: [was, now]}``
    (lists, the form JSON stores in the trial's user attrs).
    """
    point, adjusted = {}, {}
    for name, dim in space.items():
        value = getattr(agent, name)
        point[name] = dim.nearest_choice(value)
        if point[name] != value:
            adjusted[name] = [value, point[name]]
    return point, adjusted


def _is_enqueued(trial: optuna.trial.FrozenTrial) -> bool:
    # Optuna stores an enqueued trial's values as its fixed params.
    return "fixed_params" in trial.system_attrs


def _origin(trial: optuna.trial.FrozenTrial) -> str:
    """Return where a finished trial's values came from, as :func:`trial_origin` recorded it."""
    # Only a trial stopped before its suggestions (or run by older code) has none recorded.
    return trial.user_attrs.get("origin", "enqueued" if _is_enqueued(trial) else "unknown")


def _write_best(params: Params, model: str, summary: dict[str, Any]) -> None:
    if not summary["best_params"]:
        raise RuntimeError(
            f"study {summary['study']} has no completed trial: nothing to write for the tuned "
            "preset (all trials pruned or failed)"
        )
    header = (
        f"# Best parameters of Optuna study {summary['study']} (trial {summary['best_trial']}, "
        f"{summary['best_origin']}, value {summary['best_value']:.4f}), written by `cdr tune`; "
        "read by the tuned preset.\n"
    )
    write_text(
        tuned_params_path(params, model),
        header + yaml.safe_dump(summary["best_params"], sort_keys=True),
    )
    out = Path(params.tune.summary_dir) / f"{model}.json"
    write_text(out, json.dumps(summary, indent=2, sort_keys=True) + "\n")


def _log_plots(study: optuna.Study, run_id: str) -> None:
    """Log Optuna's optimization history and parameter importances as PNG artifacts."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from optuna.visualization import matplotlib as ovm

    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    plots = {"optimization_history.png": ovm.plot_optimization_history}
    if len(complete) >= 2:
        plots["param_importances.png"] = ovm.plot_param_importances
    with tempfile.TemporaryDirectory() as tmp:
        for filename, plot in plots.items():
            try:
                ax = plot(study)
            except (ValueError, RuntimeError) as err:  # e.g. importances of constant values
                optuna.logging.get_logger(__name__).warning("no %s: %s", filename, err)
                continue
            path = Path(tmp) / filename
            with atomic_path(path) as part:
                ax.figure.savefig(part, format="png", dpi=110, bbox_inches="tight")
            plt.close(ax.figure)
            MlflowClient().log_artifact(run_id, str(path), artifact_path="optuna")
