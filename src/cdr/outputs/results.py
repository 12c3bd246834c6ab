"""The one reader of what the pipeline writes: runs, test metrics, tuning results, figures.

:mod:`cdr.study.report`, :mod:`cdr.study.plots` and the notebooks read the pipeline's outputs
through this
module and nothing else, so each file's layout is known in one place:

| Output                                  | Written by     | Read by                          |
|-----------------------------------------|----------------|----------------------------------|
| `<runs>/<model>_<k>_s<seed>/`           | `cdr train`    | :func:`find_runs` (:class:`RunId`) |
| `<run>/summary.json`                    | `cdr train`    | :func:`load_run_summaries`       |
| `<run>/episodes.csv`                    | `cdr train`    | :func:`load_training_curves`     |
| `<run>/evaluations.csv`                 | `cdr train`    | :func:`read_evaluations`         |
| `<metrics>/<label>/test_<k>.json`       | `cdr evaluate` | :func:`load_test_metrics`,       |
|                                         |                | :func:`read_test_summary`        |
| `<tuned>/<model>.yaml` (or one file)    | `cdr tune`     | :func:`load_tuned`               |
| `<tune>/<model>.json`                   | `cdr tune`     | :func:`load_tuning_summaries`    |
| `<trajectories>/<label>/test_<k>.json`  | `cdr evaluate` | :func:`load_recorded_episodes`   |
| `<figures>/*.png`, `*.gif`              | `cdr figures`  | :func:`list_figures`             |

A run's identity (model, intruder count, seed) is a :class:`RunId`; its folder name is
:attr:`RunId.label`, parsed back by :meth:`RunId.parse`, and nowhere else. The training curves
are recomputed from each episode's outcome with :mod:`cdr.common.rates`, not read from the rolling
columns the run stored.
"""

from __future__ import annotations

import json
import math
import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from cdr.common import rates
from cdr.common.names import (
    BASELINES,
    BASELINES_ERRATUM,
    EPISODES,
    EVALUATIONS,
    MODEL_BEST,
    MODELS,
    STATISTICS,
    SUMMARY,
    run_label,
)
from cdr.outputs.records import RecordedEpisode

#: Figure files the report lists.
FIGURE_SUFFIXES = (".png", ".gif")

_RUN_LABEL = re.compile(r"^(?P<model>[a-z]+)_(?P<k>0|[1-9]\d*)_s(?P<seed>0|[1-9]\d*)$")
_TEST_FILE = re.compile(r"^test_(?P<k>\d+)\.json$")


@dataclass(frozen=True, order=True)
class RunId:
    """Which training run: the model, the intruder count it was trained on, the seed."""

    model: str
    """Lower-case letters only (``cnn``, ``mlp``)."""
    n_intruders: int
    seed: int

    def __post_init__(self) -> None:
        if not re.fullmatch(r"[a-z]+", self.model):
            raise ValueError(f"RunId model must be lower-case letters, got {self.model!r}")
        for name in ("n_intruders", "seed"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
                raise ValueError(f"RunId {name} must be an integer >= 0, got {value!r}")

    @property
    def label(self) -> str:
        """Return the run's folder name, ``<model>_<n_intruders>_s<seed>`` (``cnn_2_s0``)."""
        return run_label(self.model, self.n_intruders, self.seed)

    @classmethod
    def parse(cls, label: str) -> RunId:
        """Return the run named by ``label`` (a folder name like ``cnn_2_s0``).

        Raises ValueError for a name that is not a run label.
        """
        run = cls.try_parse(label)
        if run is None:
            raise ValueError(f"{label!r} is not a run label; expected <model>_<k>_s<seed>")
        return run

    @classmethod
    def try_parse(cls, label: str) -> RunId | None:
        """Return the run named by ``label``, or None for another name (a baseline's, ``mvp``)."""
        match = _RUN_LABEL.match(label)
        if match is None:
            return None
        return cls(match["model"], int(match["k"]), int(match["seed"]))


@dataclass(frozen=True)
class RunDir:
    """A training run's folder and its identity."""

    id: RunId
    path: Path

    @property
    def model(self) -> str:
        return self.id.model

    @property
    def n_intruders(self) -> int:
        return self.id.n_intruders

    @property
    def seed(self) -> int:
        return self.id.seed

    @property
    def summary(self) -> Path:
        return self.path / SUMMARY

    @property
    def episodes(self) -> Path:
        return self.path / EPISODES

    @property
    def evaluations(self) -> Path:
        return self.path / EVALUATIONS


def run_dir(runs_dir: str | Path, run: RunId) -> RunDir:
    """Return the folder of ``run`` under ``runs_dir`` (which need not exist)."""
    return RunDir(run, Path(runs_dir) / run.label)


def best_model(models_dir: str | Path, run: RunId) -> Path:
    """Return the path of ``run``'s best model under ``models_dir`` (absent from a fresh clone).

    Models live apart from the run folders (``train.models_dir``), in DVC's cache: nothing the
    figures and the report read is a model file.
    """
    return Path(models_dir) / run.label / MODEL_BEST


def find_runs(
    runs_dir: str | Path,
    models: Sequence[str] | None = None,
    intruders: Sequence[int] | None = None,
    seeds: Sequence[int] | None = None,
) -> list[RunDir]:
    """Return the run folders under ``runs_dir`` of ``models`` x ``intruders`` x ``seeds``.

    None selects every value. Sorted by model (in the order given, else by name), intruder
    count and seed. Folders whose name is not a run label are left out.
    """
    root = Path(runs_dir)
    if not root.is_dir():
        return []
    found = []
    for path in root.iterdir():
        run = RunId.try_parse(path.name)
        if run is None or not path.is_dir():
            continue
        if models is not None and run.model not in models:
            continue
        if intruders is not None and run.n_intruders not in intruders:
            continue
        if seeds is not None and run.seed not in seeds:
            continue
        found.append(RunDir(run, path))
    order = {name: i for i, name in enumerate(models or ())}
    return sorted(found, key=lambda r: (order.get(r.model, len(order)), r.id))


# --------------------------------------------------------------------------------------------
# Run summaries
# --------------------------------------------------------------------------------------------


def _read_json(path: Path) -> dict[str, Any] | None:
    """Return the JSON object in ``path``, or None (with a warning naming it) if it is not one."""
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        warnings.warn(f"results: skipping {path}: {err}", stacklevel=3)
        return None
    if not isinstance(data, dict):
        warnings.warn(f"results: skipping {path}: expected a JSON object", stacklevel=3)
        return None
    return data


def number(value: Any) -> float:
    """Return ``value`` as a float; null and non-numbers are NaN."""
    if isinstance(value, bool):
        return float(value)
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


#: Columns of :func:`load_run_summaries`.
SUMMARY_COLUMNS = (
    "run",
    "model",
    "n_intruders",
    "seed",
    "preset",
    "episodes_trained",
    "timesteps_trained",
    "train_seconds",
    "val_success_rate",
    "val_crr",
)


def load_run_summaries(runs_dir: str | Path) -> pd.DataFrame:
    """Return one row per finished training run, columns :data:`SUMMARY_COLUMNS`.

    A run is finished when its folder holds a readable ``summary.json``; its identity is the
    folder's :class:`RunId`. Sorted by model, intruder count, seed.
    """
    rows = []
    for run in find_runs(runs_dir):
        if not run.summary.is_file():
            continue
        data = _read_json(run.summary)
        if data is None:
            continue
        final = data.get("final_val") or {}
        rows.append(
            {
                "run": run.id.label,
                "model": run.model,
                "n_intruders": run.n_intruders,
                "seed": run.seed,
                "preset": str(data.get("preset", "")),
                "episodes_trained": number(data.get("episodes_trained")),
                "timesteps_trained": number(data.get("timesteps_trained")),
                "train_seconds": number(data.get("train_seconds")),
                "val_success_rate": number(final.get("success_rate")),
                "val_crr": number(final.get("crr")),
            }
        )
    frame = pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))
    return frame.sort_values(["model", "n_intruders", "seed"], ignore_index=True)


# --------------------------------------------------------------------------------------------
# Episodes and training curves
# --------------------------------------------------------------------------------------------

#: Columns of :func:`read_episodes`: what the training curves are computed from.
EPISODE_FIELDS = ("episode", "success", "nominal_conflicts", "resolved_conflicts")


def read_episodes(path: str | Path) -> pd.DataFrame:
    """Return a run's ``episodes.csv`` (columns :data:`EPISODE_FIELDS`), sorted by episode.

    A last row cut short by a run still writing is dropped; an empty file gives no rows. A file
    without those columns raises ValueError naming it.
    """
    needed = list(EPISODE_FIELDS)
    try:
        df = pd.read_csv(path)
    except pd.errors.EmptyDataError:
        return pd.DataFrame(columns=needed)
    missing = [c for c in needed if c not in df.columns]
    if missing:
        raise ValueError(
            f"{path}: missing columns {missing}; expected those of "
            "cdr.agents.callbacks.EPISODE_COLUMNS"
        )
    df = df[needed].dropna().sort_values("episode", kind="stable").reset_index(drop=True)
    return df.astype({c: int for c in needed})


def read_evaluations(path: str | Path) -> pd.DataFrame:
    """Return a run's ``evaluations.csv``: one row per validation pass during training."""
    try:
        return pd.read_csv(path)
    except pd.errors.EmptyDataError:
        return pd.DataFrame()


def training_curve(episodes: pd.DataFrame, window: int) -> pd.DataFrame:
    """Return ``episode, success, success_rate, crr`` of one run's episodes (cdr.common.rates).

    ``success`` is the episode's own outcome (0/1); the rates are over the last ``window``
    episodes, NaN until ``window`` episodes have been flown.
    """
    window = rates.check_window(window)
    if "episode" in episodes.columns:
        episode = episodes["episode"].astype(int).to_numpy()
    else:
        episode = np.arange(1, len(episodes) + 1)
    success = episodes["success"].to_numpy(dtype=np.float64)
    resolved = episodes["resolved_conflicts"].to_numpy(dtype=np.float64)
    nominal = episodes["nominal_conflicts"].to_numpy(dtype=np.float64)
    return pd.DataFrame(
        {
            "episode": episode,
            "success": success,
            "success_rate": rates.rolling_success_rate(success, window),
            "crr": rates.rolling_crr(resolved, nominal, window),
        }
    )


#: Columns of :func:`load_training_curves`.
CURVE_COLUMNS = ("model", "n_intruders", "seed", "episode", "success", "success_rate", "crr")


def load_training_curves(
    runs_dir: str | Path,
    window: int,
    models: Sequence[str] | None = None,
    intruders: Sequence[int] | None = None,
    seeds: Sequence[int] | None = None,
) -> pd.DataFrame:
    """Return the rolling training curves of the runs found, one row per episode.

    Columns :data:`CURVE_COLUMNS` (:func:`training_curve` of each run), runs in the order of
    :func:`find_runs`. Runs without an ``episodes.csv``, or with no episode yet, are left out;
    a run still training counts with the episodes it has written.
    """
    rates.check_window(window)
    frames = []
    for run in find_runs(runs_dir, models, intruders, seeds):
        if not run.episodes.is_file():
            continue
        episodes = read_episodes(run.episodes)
        if episodes.empty:
            continue
        curve = training_curve(episodes, window)
        curve.insert(0, "seed", run.seed)
        curve.insert(0, "n_intruders", run.n_intruders)
        curve.insert(0, "model", run.model)
        frames.append(curve)
    if not frames:
        return pd.DataFrame(columns=list(CURVE_COLUMNS))
    return pd.concat(frames, ignore_index=True)[list(CURVE_COLUMNS)]


# --------------------------------------------------------------------------------------------
# Test metrics
# --------------------------------------------------------------------------------------------

#: Columns of :func:`load_test_metrics` besides the statistics and their intervals.
TEST_KEY_COLUMNS = ("label", "policy", "n_intruders", "train_intruders", "train_seed", "n_episodes")


def policy_order(policy: str) -> tuple[int, str]:
    """Return a sort key: learned agents, then baselines, in their order, then any other."""
    order = (*MODELS, *BASELINES, *BASELINES_ERRATUM)
    return (order.index(policy), "") if policy in order else (len(order), policy)


def read_test_summary(path: str | Path) -> dict[str, Any]:
    """Return the summary that ``cdr evaluate`` wrote to ``path`` (``test_<k>.json``), as it is.

    A missing file raises FileNotFoundError, one that is not a JSON object ValueError, each
    naming the file.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{path} is missing: run the stage that evaluates it") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not valid JSON ({err})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a JSON object, got {type(data).__name__}")
    return data


def load_test_metrics(
    metrics_dir: str | Path, statistics: Sequence[str] = STATISTICS
) -> pd.DataFrame:
    """Return one row per ``<metrics_dir>/<label>/test_<k>.json``, sorted by label and ``k``.

    Columns ``label, policy, n_intruders`` (of the test set), ``train_intruders, train_seed``
    (NaN for baselines; from the file, else the label's :class:`RunId`) and every one of
    ``statistics`` (:data:`cdr.common.names.STATISTICS`; a 3-D study adds
    :data:`~cdr.common.names.STATISTICS_3D`) with its ``_ci_low`` / ``_ci_high`` (JSON null or
    absent -> NaN). A missing folder gives an empty table; an unreadable file raises ValueError
    naming it.
    """
    stat_columns = [f"{s}{suffix}" for s in statistics for suffix in ("", "_ci_low", "_ci_high")]
    columns = [*TEST_KEY_COLUMNS, *stat_columns]
    root = Path(metrics_dir)
    rows = []
    paths = sorted(root.glob("*/test_*.json")) if root.is_dir() else []
    for path in paths:
        name = _TEST_FILE.match(path.name)
        if name is None:
            continue
        data = read_test_summary(path)
        label = path.parent.name
        run = RunId.try_parse(label)
        row = {
            "label": label,
            "policy": data.get("policy") or (run.model if run else label),
            "n_intruders": int(data.get("n_intruders") or name["k"]),
            "train_intruders": number(
                data.get("train_intruders", run.n_intruders if run else None)
            ),
            "train_seed": number(data.get("train_seed", run.seed if run else None)),
            "n_episodes": number(data.get("n_episodes")),
        }
        row.update({c: number(data.get(c)) for c in stat_columns})
        rows.append(row)
    return pd.DataFrame(rows, columns=columns)


# --------------------------------------------------------------------------------------------
# Tuning
# --------------------------------------------------------------------------------------------


def load_tuned(tuned_path: str | Path, models: Sequence[str] = MODELS) -> dict[str, dict]:
    """Return ``{model: {AgentConfig field: tuned value}}`` from the tune stage's output.

    ``tuned_path`` is a folder of ``<model>.yaml`` files, or one YAML file holding a mapping per
    model (``cnn:`` / ``mlp:``) or one mapping shared by all ``models``. Missing or unreadable
    input gives an empty mapping (with a warning naming an unreadable file).
    """
    path = Path(tuned_path)
    files = {m: path / f"{m}.yaml" for m in models} if path.is_dir() else {"": path}
    tuned: dict[str, dict] = {}
    for model, file in files.items():
        if not file.is_file():
            continue
        try:
            data = yaml.safe_load(file.read_text()) or {}
        except (OSError, yaml.YAMLError) as err:
            warnings.warn(f"results: skipping {file}: {err}", stacklevel=2)
            continue
        if not isinstance(data, dict):
            continue
        if model:
            tuned[model] = dict(data)
        elif any(m in data for m in models):
            tuned.update({m: dict(data[m]) for m in models if isinstance(data.get(m), dict)})
        else:
            tuned.update({m: dict(data) for m in models})
    return tuned


def load_tuning_summaries(
    tune_dir: str | Path, models: Sequence[str] = MODELS
) -> dict[str, dict[str, Any]]:
    """Return ``{model: summary}`` for each ``<tune_dir>/<model>.json`` that exists.

    A summary holds at least ``n_trials``, ``best_value`` and ``best_trial`` (the winning
    trial's number); newer ones also ``n_sampled`` (trials the sampler proposed, not enqueued)
    and ``best_origin``. Keys a file lacks are absent, not guessed.
    """
    root = Path(tune_dir)
    out = {}
    for model in models:
        path = root / f"{model}.json"
        data = _read_json(path) if path.is_file() else None
        if data is not None:
            out[model] = data
    return out


# --------------------------------------------------------------------------------------------
# Recorded episodes
# --------------------------------------------------------------------------------------------


def load_recorded_episode(path: str | Path) -> RecordedEpisode:
    """Return the episode that ``cdr evaluate --trajectories-dir`` recorded in ``path``.

    A file that is not one (unreadable JSON, a missing key) raises ValueError naming it.
    """
    try:
        return RecordedEpisode.from_json(json.loads(Path(path).read_text()))
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as err:
        raise ValueError(
            f"{path}: not a recorded episode of cdr evaluate ({type(err).__name__}: {err})"
        ) from None


def load_recorded_episodes(trajectories_dir: str | Path) -> dict[tuple[str, int], RecordedEpisode]:
    """Return every ``<trajectories_dir>/<label>/test_<k>.json``, keyed by ``(label, k)``.

    ``label`` is a run's :attr:`RunId.label` or a baseline's name, ``k`` the test set's intruder
    count. A missing folder gives an empty mapping.
    """
    root = Path(trajectories_dir)
    paths = sorted(root.glob("*/test_*.json")) if root.is_dir() else []
    return {
        (path.parent.name, int(name["k"])): load_recorded_episode(path)
        for path in paths
        if (name := _TEST_FILE.match(path.name)) is not None
    }


# --------------------------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------------------------


def list_figures(figures_dir: str | Path) -> list[str]:
    """Return the names of the figure files (``.png``, ``.gif``) in ``figures_dir``, sorted."""
    root = Path(figures_dir)
    if not root.is_dir():
        return []
    return sorted(
        p.name for p in root.iterdir() if p.name.endswith(FIGURE_SUFFIXES) and p.is_file()
    )
