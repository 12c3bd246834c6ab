"""MLflow tracking: where runs are stored, what every run is tagged with, the run context, and
the stable-baselines3 logger output that sends SB3's diagnostics to the active run.

Runs are stored in a SQLite database at the repository root (``mlflow.db``) unless
``MLFLOW_TRACKING_URI`` says otherwise; artifacts of experiments created here go next to that
database, under ``mlartifacts/<experiment>/``. Browse them with::

    mlflow ui --backend-store-uri sqlite:///mlflow.db

Every run carries the git commit it was produced from, whether the working tree was dirty, the
versions of the packages that shape the numbers, and the DVC stage that launched it, so a metric
in the UI can be traced back to the code and the pipeline step behind it.
"""

from __future__ import annotations

import math
import numbers
import os
import platform
import re
import subprocess
import sys
import time
import warnings
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from importlib import metadata
from pathlib import Path
from typing import Any

import mlflow
import numpy as np
from mlflow.entities import Metric, Param, RunStatus, SourceType
from mlflow.exceptions import MlflowException
from mlflow.tracking import MlflowClient
from mlflow.utils.async_logging.run_operations import RunOperations
from mlflow.utils.mlflow_tags import (
    MLFLOW_GIT_BRANCH,
    MLFLOW_GIT_COMMIT,
    MLFLOW_GIT_DIRTY,
    MLFLOW_SOURCE_NAME,
    MLFLOW_SOURCE_TYPE,
)
from mlflow.utils.validation import (
    MAX_ENTITY_KEY_LENGTH,
    MAX_METRICS_PER_BATCH,
    MAX_PARAM_VAL_LENGTH,
    MAX_PARAMS_TAGS_PER_BATCH,
)
from sqlalchemy.engine import make_url
from stable_baselines3.common.logger import (
    HumanOutputFormat,
    KVWriter,
    Logger,
    make_output_format,
)

#: File name of the tracking database at the repository root.
DB_FILENAME = "mlflow.db"
#: The tracking URI used when ``MLFLOW_TRACKING_URI`` is unset, relative to the repository root;
#: :func:`tracking_uri` turns it into an absolute path so that it does not depend on the cwd.
DEFAULT_TRACKING_URI = f"sqlite:///{DB_FILENAME}"
#: Folder, next to the SQLite database, holding the artifacts of experiments created here.
ARTIFACTS_DIRNAME = "mlartifacts"
#: Environment variable that overrides the tracking URI (MLflow's own).
TRACKING_URI_ENV = "MLFLOW_TRACKING_URI"
#: Set by DVC (``dvc.stage.run.prepare_kwargs``, DVC >= 3) for every stage command it runs.
DVC_STAGE_ENV = "DVC_STAGE"
#: Set by DVC for commands of a named experiment (``dvc exp run --name ...``, queued runs).
DVC_EXP_NAME_ENV = "DVC_EXP_NAME"
#: Distributions whose versions are recorded as ``version.<name>`` tags, when installed.
TRACKED_PACKAGES = (
    "cdr",
    "stable-baselines3",
    "gymnasium",
    "torch",
    "numpy",
    "mlflow",
    "optuna",
    "dvc",
)
#: Tag value for the git fields when the code does not run from a git checkout.
UNKNOWN = "unknown"
#: Seconds a git query may take before the commit is reported as unknown.
GIT_TIMEOUT_S = 10.0
#: SB3 logger exclusion name that keeps a key out of MLflow, e.g.
#: ``logger.record("train/x", x, exclude="mlflow")``.
MLFLOW_FORMAT_NAME = "mlflow"

_INVALID_NAME_CHARS = re.compile(r"[^/\w.\- :]")


def tracking_uri(root: Path | None = None) -> str:
    """Return the tracking URI: ``$MLFLOW_TRACKING_URI`` if set, else ``<root>/mlflow.db``.

    :param root: repository root holding the database; defaults to the current working
        directory, which is the repository root when run by DVC.
    """
    env_uri = os.environ.get(TRACKING_URI_ENV)
    if env_uri:
        return env_uri
    root = Path.cwd() if root is None else Path(root)
    return f"sqlite:///{(root.resolve() / DB_FILENAME).as_posix()}"


def _experiment_slug(name: str) -> str:
    """Return ``name`` as a single, safe folder name."""
    return re.sub(r"[^\w.\-]+", "_", name).strip("._") or "experiment"


def _artifact_location(uri: str, experiment: str) -> str | None:
    """Return the artifact URI for a new experiment, or None to leave it to MLflow.

    Only a SQLite file store gets one (``mlartifacts/<experiment>`` next to the database);
    MLflow's own default there is ``./mlruns`` in whatever the cwd happens to be. Servers and
    other databases manage or configure their artifact store themselves.
    """
    if not uri.startswith("sqlite:"):
        return None
    database = make_url(uri).database
    if not database or database == ":memory:":
        return None
    folder = Path(database).resolve().parent / ARTIFACTS_DIRNAME / _experiment_slug(experiment)
    return folder.as_uri()


def setup_experiment(name: str, root: Path | None = None) -> str:
    """Return the id of experiment ``name``, made the active one (created if missing).

    Sets MLflow's tracking URI to :func:`tracking_uri` first.

    :param name: experiment name, e.g. ``"train"``.
    :param root: repository root, see :func:`tracking_uri`.
    """
    uri = tracking_uri(root)
    mlflow.set_tracking_uri(uri)
    experiment = mlflow.get_experiment_by_name(name)
    if experiment is not None:
        experiment_id = experiment.experiment_id
    else:
        try:
            experiment_id = mlflow.create_experiment(
                name, artifact_location=_artifact_location(uri, name)
            )
        except MlflowException:
            # Another stage created it between our lookup and our create.
            experiment = mlflow.get_experiment_by_name(name)
            if experiment is None:
                raise
            experiment_id = experiment.experiment_id
    mlflow.set_experiment(experiment_id=experiment_id)
    return experiment_id


def _git(args: Sequence[str], cwd: Path) -> str | None:
    """Return git's stripped stdout, or None when git fails or ``cwd`` is not a checkout."""
    try:
        result = subprocess.run(
            ["git", *args],
            cwd=cwd,
            capture_output=True,
            text=True,
            timeout=GIT_TIMEOUT_S,
            check=False,
        )
    except (OSError, subprocess.TimeoutExpired):
        return None
    return result.stdout.strip() if result.returncode == 0 else None


def package_versions() -> dict[str, str]:
    """Return ``{"version.<dist>": version}`` for the installed :data:`TRACKED_PACKAGES`.

    Versions come from the installed distributions' metadata, so nothing (torch in particular)
    is imported for this.
    """
    versions = {"version.python": platform.python_version()}
    for dist in TRACKED_PACKAGES:
        try:
            versions[f"version.{dist}"] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            continue
    return versions


def run_tags(extra: Mapping[str, Any] | None = None, root: Path | None = None) -> dict[str, str]:
    """Return the provenance tags of a run: git state, package versions, DVC stage, ``extra``.

    * ``git.commit``: ``git rev-parse HEAD`` in ``root``, ``"unknown"`` outside a checkout;
    * ``git.dirty``: ``"true"`` if ``git status --porcelain`` lists anything, else ``"false"``
      (``"unknown"`` outside a checkout);
    * MLflow's standard ``mlflow.source.git.commit`` (which the UI shows) and
      ``mlflow.source.git.dirty``, with the values above (they replace what MLflow guesses from
      the script's folder), ``mlflow.source.git.branch`` inside a checkout on a branch, and
      ``mlflow.source.name`` (the command, e.g. ``cdr``) and ``mlflow.source.type`` (``LOCAL``);
    * ``version.<dist>``: see :func:`package_versions`;
    * ``dvc.stage`` / ``dvc.exp_name``: from ``$DVC_STAGE`` / ``$DVC_EXP_NAME``, only when DVC
      runs the command;
    * ``extra``: added last, so it wins on a clash; values are converted with ``str``.

    :param extra: further tags, e.g. ``{"seed": 3}``.
    :param root: folder git is asked about; defaults to the current working directory.
    """
    root = Path.cwd() if root is None else Path(root)
    commit = _git(["rev-parse", "HEAD"], root)
    # --no-optional-locks: a status query must not take the index lock from a concurrent git.
    status = _git(["--no-optional-locks", "status", "--porcelain"], root)
    dirty = UNKNOWN if commit is None or status is None else str(bool(status)).lower()
    tags = {
        "git.commit": commit or UNKNOWN,
        "git.dirty": dirty,
        MLFLOW_GIT_COMMIT: commit or UNKNOWN,
        MLFLOW_GIT_DIRTY: dirty,
        MLFLOW_SOURCE_NAME: Path(sys.argv[0]).name or "python",
        MLFLOW_SOURCE_TYPE: SourceType.to_string(SourceType.LOCAL),
        **package_versions(),
    }
    branch = _git(["rev-parse", "--abbrev-ref", "HEAD"], root) if commit else None
    if branch and branch != "HEAD":  # "HEAD": a detached checkout has no branch
        tags[MLFLOW_GIT_BRANCH] = branch
    for env_name, tag in ((DVC_STAGE_ENV, "dvc.stage"), (DVC_EXP_NAME_ENV, "dvc.exp_name")):
        if os.environ.get(env_name):
            tags[tag] = os.environ[env_name]
    tags.update({str(key): str(value) for key, value in (extra or {}).items()})
    return tags


def flatten_params(params: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Return ``params`` with nested mappings flattened to dotted keys (``env.world.width``).

    Leaves (numbers, strings, lists, None) are kept as they are; an empty mapping vanishes.
    """
    flat: dict[str, Any] = {}
    for key, value in params.items():
        name = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, Mapping):
            flat.update(flatten_params(value, name))
        else:
            flat[name] = value
    return flat


def _param_value(value: Any) -> str:
    """Return ``value`` as MLflow stores a param: a string cut to its length limit."""
    return str(value)[:MAX_PARAM_VAL_LENGTH]


def log_run_params(params: Mapping[str, Any], run_id: str) -> dict[str, str]:
    """Return the params newly logged to run ``run_id``: flattened, batched, resume-safe.

    Params the run already has with the same value are skipped. Ones it has with a *different*
    value are not logged either (MLflow params are immutable) but are reported in a warning,
    since a resumed run whose configuration changed is usually a mistake.

    :param params: possibly nested mapping, e.g. ``Config.model_dump(mode="json")``.
    :param run_id: the run to log to.
    """
    client = MlflowClient()
    existing = client.get_run(run_id).data.params
    flat = {_mlflow_key(key): _param_value(value) for key, value in flatten_params(params).items()}
    changed = sorted(k for k, v in flat.items() if k in existing and existing[k] != v)
    if changed:
        warnings.warn(
            f"run {run_id} already has params {changed} with other values; keeping the logged "
            "ones (MLflow params cannot change)",
            stacklevel=2,
        )
    new = {key: value for key, value in flat.items() if key not in existing}
    items = [Param(key, value) for key, value in new.items()]
    for start in range(0, len(items), MAX_PARAMS_TAGS_PER_BATCH):
        client.log_batch(run_id, params=items[start : start + MAX_PARAMS_TAGS_PER_BATCH])
    return new


def _end_run(run_id: str, status: RunStatus) -> None:
    """End run ``run_id`` with ``status``, whether or not it is still the active run."""
    active = mlflow.active_run()
    if active is not None and active.info.run_id == run_id:
        mlflow.end_run(RunStatus.to_string(status))
    elif MlflowClient().get_run(run_id).info.status == RunStatus.to_string(RunStatus.RUNNING):
        MlflowClient().set_terminated(run_id, RunStatus.to_string(status))


@contextmanager
def tracked_run(
    experiment: str,
    run_name: str | None = None,
    params: Mapping[str, Any] | None = None,
    tags: Mapping[str, Any] | None = None,
    run_id: str | None = None,
    nested: bool = False,
    root: Path | None = None,
) -> Iterator[mlflow.ActiveRun]:
    """Yield an active MLflow run with ``params`` and provenance tags logged; always end it.

    The run ends FINISHED when the block completes, KILLED on ``KeyboardInterrupt`` and FAILED on
    any other exception, which then propagates. A process killed by a signal other than SIGINT
    cannot end its run; resuming it with ``run_id`` marks it RUNNING again.

    :param experiment: experiment name, created if missing (see :func:`setup_experiment`).
    :param run_name: display name of a new run; for a resumed run, renames it unless None.
    :param params: possibly nested params, logged with dotted names (see :func:`log_run_params`).
    :param tags: extra tags, added to :func:`run_tags`.
    :param run_id: resume this run (``cdr train --resume``): same run, status back to RUNNING,
        params it already has are left alone.
    :param nested: start the run as a child of the active run (e.g. one Optuna trial).
    :param root: repository root, see :func:`tracking_uri`.
    """
    setup_experiment(experiment, root)
    run = mlflow.start_run(run_id=run_id, run_name=run_name, nested=nested)
    current_id = run.info.run_id
    try:
        mlflow.set_tags(run_tags(tags, root))
        log_run_params(params or {}, current_id)
        yield run
    except KeyboardInterrupt:
        _flush_pending(current_id)
        _end_run(current_id, RunStatus.KILLED)
        raise
    except BaseException:
        _flush_pending(current_id)
        _end_run(current_id, RunStatus.FAILED)
        raise
    _flush_pending(current_id)
    _end_run(current_id, RunStatus.FINISHED)


def _mlflow_key(name: str) -> str:
    """Return ``name`` made valid as an MLflow metric or param key.

    Characters other than letters, digits, ``_ - . / : `` and space become ``_``; empty, ``.``
    and ``..`` path segments are dropped or replaced, since MLflow rejects names that would
    resolve to another path.
    """
    cleaned = _INVALID_NAME_CHARS.sub("_", str(name))
    segments = ["_" if s in (".", "..") else s for s in cleaned.split("/") if s]
    return "/".join(segments)[:MAX_ENTITY_KEY_LENGTH] or "_"


def _as_metric_value(value: Any) -> float | None:
    """Return ``value`` as a finite float (bools as 0/1), or None if it is not one."""
    if isinstance(value, bool | np.bool_):
        return float(int(value))
    if isinstance(value, str) or not isinstance(value, numbers.Real):
        return None
    number = float(value)
    return number if math.isfinite(number) else None


def _require_run_id(run_id: str | None) -> str:
    """Return ``run_id``, or the active run's id; refuse to let MLflow start a stray run."""
    if run_id is not None:
        return run_id
    active = mlflow.active_run()
    if active is None:
        raise RuntimeError(
            "no active MLflow run and no run_id given; log inside `with tracked_run(...)`"
        )
    return active.info.run_id


def last_logged_step(run_id: str, key: str) -> int | None:
    """Return the highest step of metric ``key`` in run ``run_id`` (None if it has none)."""
    return max((m.step for m in MlflowClient().get_metric_history(run_id, key)), default=None)


def log_metrics_row(
    row: Mapping[str, Any], step: int, prefix: str = "", run_id: str | None = None
) -> dict[str, float]:
    """Return the metrics logged from ``row`` at ``step``: its finite numeric entries.

    Bools become 0/1; strings, None, NaN and infinities are skipped. Names are made valid
    for MLflow.

    :param row: one record, e.g. an episode's or an evaluation's summary.
    :param step: MLflow step, e.g. the episode index or the training timestep.
    :param prefix: joined to each key with ``/`` (``prefix="eval"`` gives ``eval/crr``).
    :param run_id: run to log to; defaults to the active run.
    """
    target = _require_run_id(run_id)
    head = prefix.rstrip("/")
    metrics = {}
    for key, value in row.items():
        number = _as_metric_value(value)
        if number is not None:
            metrics[_mlflow_key(f"{head}/{key}" if head else str(key))] = number
    if metrics:
        mlflow.log_metrics(metrics, step=step, run_id=target)
    return metrics


#: Metric buffers by run id, flushed when :func:`tracked_run` ends that run.
_PENDING: dict[str, list[MetricsBuffer]] = {}


def flush_metrics(run_id: str) -> None:
    """Send every metric queued for ``run_id`` and wait until the store has them all.

    ``cdr train`` calls it before it commits a checkpoint, so that a killed run has logged
    everything up to its checkpoint.
    """
    for buffer in _PENDING.get(run_id, []):
        buffer.flush()
        buffer.wait()


def _flush_pending(run_id: str) -> None:
    """Flush the metrics of ``run_id`` (:func:`flush_metrics`) and forget its buffers."""
    flush_metrics(run_id)
    _PENDING.pop(run_id, None)


class MetricsBuffer:
    """Collects metric rows and sends them to one run in batches, written in the background.

    Logging every training episode with :func:`log_metrics_row` costs one store round trip per
    episode, several milliseconds with SQLite; batching keeps the training loop near bare SB3.
    The batches go through MLflow's own asynchronous logging (``log_batch(synchronous=False)``,
    a background thread that writes them in order). ``cdr bench train`` measured this as fast
    as the hand-written writer thread it replaced, and MLflow's asynchronous logging of every
    row unbatched (``mlflow.log_metrics(..., synchronous=False)``) at about half the speed of
    either: each row was a store write (see the README).

    :param run_id: run to log to.
    :param flush_every: rows kept before they are sent.
    """

    def __init__(self, run_id: str, flush_every: int = 50) -> None:
        self.run_id, self.flush_every = run_id, flush_every
        self._client = MlflowClient()
        self._metrics: list[Metric] = []
        self._rows = 0
        self._sent: list[RunOperations] = []
        # What is still queued when the run ends is sent by tracked_run, before it closes.
        _PENDING.setdefault(run_id, []).append(self)

    def add(self, row: Mapping[str, Any], step: int, prefix: str = "") -> None:
        """Queue the finite numeric entries of ``row`` at ``step``; flush when the batch is full."""
        head = prefix.rstrip("/")
        now = int(time.time() * 1000)
        for key, value in row.items():
            number = _as_metric_value(value)
            if number is not None:
                name = _mlflow_key(f"{head}/{key}" if head else str(key))
                self._metrics.append(Metric(name, number, now, int(step)))
        self._rows += 1
        if self._rows >= self.flush_every:
            self.flush()

    def flush(self) -> None:
        """Hand the queued metrics to MLflow's background writer (in chunks MLflow accepts)."""
        metrics, self._metrics, self._rows = self._metrics, [], 0
        for i in range(0, len(metrics), MAX_METRICS_PER_BATCH):
            chunk = metrics[i : i + MAX_METRICS_PER_BATCH]
            self._sent.append(self._client.log_batch(self.run_id, metrics=chunk, synchronous=False))

    def wait(self) -> None:
        """Block until every batch handed over so far is in the store (re-raising its error)."""
        for operations in self._sent:
            operations.wait()
        self._sent.clear()


class MLflowOutputFormat(KVWriter):
    """SB3 logger output that logs each dump's numeric values as metrics of an MLflow run.

    As in SB3's documentation (Integrations, MLflow): keys recorded with
    ``exclude="mlflow"`` and non-numeric values (strings, arrays, videos, figures) are skipped;
    so are NaN and infinite values (e.g. ``rollout/ep_rew_mean`` before the first episode).

    SB3 dumps every few episodes; each dump is queued in a :class:`MetricsBuffer` and sent
    ``flush_every`` dumps at a time (one store write instead of one per dump), and whatever is
    left when the run ends is sent by :func:`tracked_run` or by :meth:`close`.

    :param run_id: run to log to; defaults to the run active at the first dump.
    :param flush_every: dumps sent per batch.
    """

    def __init__(self, run_id: str | None = None, flush_every: int = 25) -> None:
        self.run_id, self.flush_every = run_id, flush_every
        self._buffer: MetricsBuffer | None = None

    def write(
        self,
        key_values: dict[str, Any],
        key_excluded: dict[str, tuple[str, ...]],
        step: int = 0,
    ) -> None:
        """Log the numeric ``key_values`` at ``step`` to the run; returns nothing."""
        metrics = {}
        for key, value in key_values.items():
            excluded = key_excluded.get(key)
            if excluded is not None and MLFLOW_FORMAT_NAME in excluded:
                continue
            number = _as_metric_value(value)
            if number is not None:
                metrics[_mlflow_key(key)] = number
        if metrics:
            if self._buffer is None:
                self._buffer = MetricsBuffer(_require_run_id(self.run_id), self.flush_every)
            self._buffer.add(metrics, step=step)

    def close(self) -> None:
        """Send what is queued; the run itself belongs to whoever started it."""
        if self._buffer is not None:
            self._buffer.flush()
            self._buffer.wait()


def sb3_logger_with_mlflow(
    folder: str | Path | None,
    formats: Sequence[str] = ("csv",),
    run_id: str | None = None,
) -> Logger:
    """Return an SB3 ``Logger`` writing ``formats`` in ``folder`` plus :class:`MLflowOutputFormat`.

    Use as ``model.set_logger(sb3_logger_with_mlflow(run_dir))``. File formats (``csv``,
    ``json``, ``log``, ``tensorboard``) need ``folder`` and are left out without one; ``stdout``
    works either way. SB3 opens ``progress.csv`` for writing, so a resumed run starts a fresh CSV
    while its MLflow history continues.

    :param folder: SB3 log folder, e.g. the run's output directory; None for MLflow only.
    :param formats: SB3 format names, see ``stable_baselines3.common.logger.make_output_format``.
    :param run_id: passed to :class:`MLflowOutputFormat`.
    """
    writers: list[KVWriter] = []
    for name in formats:
        if name == "stdout":
            writers.append(HumanOutputFormat(sys.stdout))
        elif folder is not None:
            writers.append(make_output_format(name, str(folder)))
    writers.append(MLflowOutputFormat(run_id))
    return Logger(folder=None if folder is None else str(folder), output_formats=writers)


def log_artifact_if_exists(
    path: str | Path, artifact_path: str | None = None, run_id: str | None = None
) -> bool:
    """Return True if ``path`` existed and was logged as an artifact (a folder: its contents).

    :param path: file or folder to log.
    :param artifact_path: folder inside the run's artifacts; None for the top level.
    :param run_id: run to log to; defaults to the active run.
    """
    path = Path(path)
    if not path.exists():
        return False
    target = _require_run_id(run_id)
    if path.is_dir():
        mlflow.log_artifacts(str(path), artifact_path, run_id=target)
    else:
        mlflow.log_artifact(str(path), artifact_path, run_id=target)
    return True
