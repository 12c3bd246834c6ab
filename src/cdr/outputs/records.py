"""The records that stages hand each other on disk, each written and read in one place.

* :class:`RunInfo`: what a training run trained (``run.json``, in its run folder and beside its
  models), written by ``cdr train`` and read by ``cdr train --resume``, ``cdr evaluate`` and
  ``cdr tune``;
* :class:`RecordedEpisode`: one greedy test episode as the figures draw it, written by the
  evaluate stage and read by the figures stage;
* :func:`write_json`: the JSON form of both and of the evaluation summaries (sorted keys, NaN
  as null, atomic).

Low in the package (it imports only :mod:`cdr.common.atomic`, :mod:`cdr.common.names`,
:mod:`cdr.sim.scenarios` and :mod:`cdr.sim.scenarios_3d`), so that the figures and the report
read these records without importing the evaluation, the agents or the environment.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from cdr.common.atomic import write_text
from cdr.common.names import RUN_INFO
from cdr.sim.scenarios import Scenario
from cdr.sim.scenarios_3d import Scenario3D

# --------------------------------------------------------------------------------------------
# JSON
# --------------------------------------------------------------------------------------------


def jsonable(value: Any) -> Any:
    """Return ``value`` as plain JSON types; NaN and infinities become ``None`` (null)."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [jsonable(v) for v in value]
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    if value is None or isinstance(value, str):
        return value
    if value is pd.NA:
        return None
    raise TypeError(f"cannot write a {type(value).__name__} ({value!r}) to JSON")


def write_json(data: Any, path: str | Path) -> Path:
    """Write ``data`` as JSON (sorted keys, indent 2, NaN as null) atomically; return the path."""
    text = json.dumps(jsonable(data), sort_keys=True, indent=2, allow_nan=False) + "\n"
    return write_text(path, text)


# --------------------------------------------------------------------------------------------
# Recorded episodes: what figure 6 and the GIFs draw
# --------------------------------------------------------------------------------------------

#: Fields of :class:`cdr.sim.scenarios.Scenario` stored as arrays of one value per intruder.
_INTRUDER_FIELDS = tuple(f.name for f in fields(Scenario) if f.name.startswith("intruder_"))
#: A recorded trajectory's columns: time (steps), position (px) and, in 3-D, altitude (feet).
_TRAJECTORY_COLUMNS = ("t", "x", "y", "z")
#: A 3-D record's vertical fields: the ownship's cruise level and the intruders' profiles.
_VERTICAL_FIELDS = tuple(f.name for f in fields(Scenario3D) if f.name != "horizontal")


@dataclass(frozen=True)
class RecordedEpisode:
    """One greedy test episode as the figures draw it: the scenario, the flown path, the outcome.

    The evaluate stage writes one per policy and test set (:func:`write_recorded_episode`), so
    that figure 6 and the GIFs are drawn from data and need no model file.
    """

    policy: str
    """The policy flown (``cnn``, ``mvp``, ...)."""
    scenarios: str
    """The scenario set the episode comes from."""
    scenario_index: int
    """Index of the scenario in that set (:func:`showcase_scenario`)."""
    scenario: Scenario
    """The scenario's initial conditions: with :mod:`cdr.sim.geometry`, every intruder's track."""
    trajectory: np.ndarray
    """``(n_points, 3)`` ownship ``(t, x, y)`` (steps, px), one point per decision boundary; in
    a 3-D world ``(n_points, 4)``, its altitude ``z`` (feet) the fourth column."""
    episode: dict[str, Any]
    """The episode's row of :func:`run_episodes` (NaN stored as None)."""
    train_intruders: int | None = None
    """Intruder count the learned policy was trained on (None for a baseline)."""
    train_seed: int | None = None
    """Seed of the learned policy's training run (None for a baseline)."""
    vertical: Scenario3D | None = None
    """In a 3-D world, the scenario with its vertical fields (its ``horizontal`` is
    :attr:`scenario`): the side view draws the intruders' altitudes from it. None in 2-D."""

    @property
    def n_intruders(self) -> int:
        """Return the scenario's intruder count."""
        return self.scenario.n_intruders

    def to_json(self) -> dict[str, Any]:
        """Return the record as plain JSON types (the trajectory as columns ``t``, ``x``, ``y``)."""
        traj = np.asarray(self.trajectory, dtype=np.float64)
        data = {
            "policy": self.policy,
            "n_intruders": self.n_intruders,
            "scenarios": self.scenarios,
            "scenario_index": self.scenario_index,
            "train_intruders": self.train_intruders,
            "train_seed": self.train_seed,
            "scenario": {f.name: getattr(self.scenario, f.name) for f in fields(Scenario)},
            "episode": self.episode,
            "trajectory": dict(zip(_TRAJECTORY_COLUMNS, traj.T, strict=False)),
        }
        if self.vertical is not None:  # a 2-D record keeps its bytes
            data["vertical"] = {name: getattr(self.vertical, name) for name in _VERTICAL_FIELDS}
        return jsonable(data)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> RecordedEpisode:
        """Return the record that :meth:`to_json` wrote; ``KeyError`` or ``ValueError`` if bad."""
        s = data["scenario"]
        scenario = Scenario(
            **{
                f.name: (
                    np.asarray(s[f.name], dtype=np.int64 if f.name == "intruder_spawn" else float)
                    if f.name in _INTRUDER_FIELDS
                    else float(s[f.name])
                )
                for f in fields(Scenario)
            }
        )
        t = data["trajectory"]
        columns = _TRAJECTORY_COLUMNS if "z" in t else _TRAJECTORY_COLUMNS[:3]
        trajectory = np.column_stack([np.asarray(t[c], dtype=np.float64) for c in columns])
        vertical = None
        if "vertical" in data:
            v = data["vertical"]
            profiles = (np.asarray(v[k], dtype=float) for k in _VERTICAL_FIELDS[1:])
            vertical = Scenario3D(scenario, float(v["own_altitude_ft"]), *profiles)
        if trajectory.shape[0] < 1:
            raise ValueError("trajectory is empty: expected at least the starting point")
        if int(data["n_intruders"]) != scenario.n_intruders:
            raise ValueError(
                f"n_intruders is {data['n_intruders']} but the scenario has "
                f"{scenario.n_intruders} intruders"
            )
        return cls(
            policy=str(data["policy"]),
            scenarios=str(data["scenarios"]),
            scenario_index=int(data["scenario_index"]),
            scenario=scenario,
            trajectory=trajectory,
            episode=dict(data["episode"]),
            train_intruders=data.get("train_intruders"),
            train_seed=data.get("train_seed"),
            vertical=vertical,
        )


def write_recorded_episode(recorded: RecordedEpisode, path: str | Path) -> Path:
    """Write ``recorded`` as JSON (sorted keys, exact floats) atomically; return the path."""
    return write_json(recorded.to_json(), path)


# --------------------------------------------------------------------------------------------
# run.json: what a training run trained
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RunInfo:
    """What one training run trained: the ``run.json`` of its run folder and models folder.

    Files written before a field existed lack it; :meth:`read` gives it its default, which is
    what those runs did (the paper's observation for their model, the heading actions).
    """

    model: str
    """``cnn`` or ``mlp``."""
    n_intruders: int
    """Intruders per training scenario."""
    seed: int
    """The run's seed."""
    preset: str | None = None
    """The hyperparameter preset (``paper``, ``tuned``, ``best``)."""
    observation: str | None = None
    """What the network read (``image``, ``positions``, ...); None: the paper's for the model."""
    actions: str = "heading"
    """``env.actions`` of the run."""
    algorithm: str | None = None
    """``dqn`` or ``qrdqn``."""
    episodes: int | None = None
    """The episode budget, or None for a step budget."""
    timesteps: int | None = None
    """The step budget, or None for an episode budget."""
    mlflow_run_id: str | None = None
    """The run's MLflow run (None until the run started)."""

    def write(self, folder: str | Path) -> Path:
        """Write ``folder/run.json`` atomically (sorted keys); return its path."""
        path = Path(folder) / RUN_INFO
        write_text(path, json.dumps(asdict(self), indent=2, sort_keys=True) + "\n")
        return path

    @classmethod
    def read(cls, folder: str | Path) -> RunInfo | None:
        """Return the ``run.json`` of ``folder``, or None where there is none.

        Raises ValueError naming the file when it is not JSON, lacks a required field or has
        one this record does not know.
        """
        path = Path(folder) / RUN_INFO
        if not path.is_file():
            return None
        try:
            data = json.loads(path.read_text())
        except json.JSONDecodeError as err:
            raise ValueError(f"{path}: corrupt run description ({err})") from None
        known = {f.name for f in fields(cls)}
        if not isinstance(data, dict) or not {"model", "n_intruders", "seed"} <= data.keys():
            raise ValueError(f"{path}: expected an object with model, n_intruders and seed")
        unknown = sorted(data.keys() - known)
        if unknown:
            raise ValueError(f"{path}: unknown fields {unknown}; expected some of {sorted(known)}")
        return cls(**data)
