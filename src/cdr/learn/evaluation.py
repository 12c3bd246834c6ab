"""Evaluation: one deterministic episode per stored scenario, metrics with bootstrap intervals.

## Protocol

Every scenario of a stored :class:`cdr.sim.scenarios.ScenarioSet` is flown exactly once, replayed
exactly (``reset(options={"scenario": s})``), with deterministic actions: a baseline's
:meth:`act` on the true traffic, or an SB3 model's ``predict(obs, deterministic=True)``. The
episodes run in a stable-baselines3 :class:`DummyVecEnv` of ``n_envs`` environments, each
replaying its own queue of scenarios (environment ``i`` flies scenarios ``i, i + n_envs, ...``);
an episode's result does not depend on ``n_envs``.

## Metrics

Per episode, :class:`cdr.sim.env.EpisodeAccounting` records what happened. A *nominal conflict* is
an intruder that would come closer than the separation minimum ``R`` if the ownship flew its
nominal straight route to the target (:func:`cdr.sim.scenarios.nominal_encounters`); it is
*resolved* when separation with that intruder is never lost during the episode and the episode
did not end (by failure) before the nominal loss of separation would have happened. Over the
``N`` episodes of an evaluation:

| Statistic                     | Definition                                                      |
|-------------------------------|-----------------------------------------------------------------|
| `success_rate`                | episodes that reach the target without collision / N (the      |
|                               | paper's success rate)                                           |
| `crr`                         | sum of resolved nominal conflicts / sum of nominal conflicts    |
|                               | (the paper's conflict resolution rate, pooled over episodes)    |
| `collision_rate`              | episodes ending in a collision (d < collision radius) / N      |
| `out_of_bounds_rate`          | episodes ending with the ownship off the canvas / N             |
| `timeout_rate`                | episodes truncated at the decision limit / N                    |
| `los_per_episode`             | mean number of loss-of-separation events (entries into R, an    |
|                               | intruder re-entering counts again)                              |
| `induced_los_per_episode`     | mean number of intruders that were no nominal conflict but      |
|                               | with which separation was lost (conflicts the policy created)   |
| `mean_min_separation`         | mean over episodes of the smallest distance to any intruder     |
|                               | while both flew (px); episodes without one are left out         |
| `extra_path_pct`              | mean over successful episodes of 100 (path / nominal path - 1)  |
| `extra_time_pct`              | mean over successful episodes of 100 (time / nominal time - 1)  |
| `heading_changes_per_episode` | mean number of decisions that changed the heading               |
| `speed_changes_per_episode`   | mean number of decisions that changed the speed (0 with the     |
|                               | paper's heading actions)                                        |
| `n_episodes`                  | N                                                               |
| `n_nominal_conflicts`         | sum of nominal conflicts                                        |

Each statistic except the two counts comes with a percentile bootstrap interval
(``<name>_ci_low``, ``<name>_ci_high``): episodes are resampled with replacement ``n_boot``
times and the statistic is recomputed on each resample the way it is defined (a ratio of sums
stays a ratio of sums). A statistic undefined on the data (no nominal conflict, no successful
episode) is NaN, and so are its bounds; resamples on which it is undefined are left out of the
interval.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from functools import partial
from pathlib import Path
from typing import Any, Literal, Protocol, overload

import gymnasium as gym
import numpy as np
import pandas as pd
from gymnasium import spaces
from stable_baselines3.common.vec_env import DummyVecEnv

from cdr.common.atomic import atomic_path
from cdr.common.config import (
    PAPER_OBSERVATIONS,
    EnvConfig,
    ObservationMode,
    Params,
    VerticalConfig,
    WorldConfig,
)
from cdr.common.names import MODELS, STATISTICS, STATISTICS_3D
from cdr.outputs.records import RecordedEpisode, RunInfo, write_json, write_recorded_episode
from cdr.sim.baselines import Baseline
from cdr.sim.env import ConflictEnv, EpisodeAccounting, EpisodeAccounting3D, action_index
from cdr.sim.scenarios import ScenarioSet, nominal_encounters
from cdr.sim.scenarios_3d import Scenario3D, ScenarioSet3D, nominal_conflicts_3d
from cdr.sim.traffic import TrafficSet

#: The columns of :func:`run_episodes`' table, in order.
EPISODE_COLUMNS = ("scenario_id", *(f.name for f in fields(EpisodeAccounting)))
#: The 3-D world's: the same, then what the vertical adds (:class:`EpisodeAccounting3D`).
EPISODE_COLUMNS_3D = ("scenario_id", *(f.name for f in fields(EpisodeAccounting3D)))
#: Bootstrap resamples are drawn in blocks of about this many episode indices, which bounds the
#: memory of the resample matrix for large evaluations.
_BOOTSTRAP_BLOCK = 4_000_000


class Predictor(Protocol):
    """A trained model or policy with SB3's ``predict`` (``stable_baselines3.DQN`` and others)."""

    observation_space: spaces.Space

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]:
        """Return the actions for a batch of observations and the recurrent state."""
        ...


@dataclass(frozen=True)
class EvaluationResult:
    """An evaluation's episodes and, per ``scenario_id``, the ownship's flown trajectory."""

    episodes: pd.DataFrame
    """One row per scenario, columns :data:`EPISODE_COLUMNS`."""
    trajectories: dict[int, np.ndarray] = field(default_factory=dict)
    """``(n_points, 3)`` arrays of ``(t, x, y)`` (steps, px), one point per decision boundary."""


class ScenarioReplay(gym.Wrapper):
    """Replay a fixed queue of scenarios, one per reset, and tag each finished episode.

    At the end of an episode ``info["scenario_id"]`` is the index (in ``scenarios``) of the
    scenario just flown, and, with ``record_trajectory``, ``info["trajectory"]`` the ownship's
    ``(t, x, y)`` array. Once the queue is exhausted the last scenario is flown again as filler,
    tagged ``scenario_id = None``: a vectorized environment resets on its own and needs one.
    """

    def __init__(
        self,
        env: ConflictEnv,
        scenarios: ScenarioSet,
        queue: Sequence[int],
        record_trajectory: bool = False,
    ) -> None:
        super().__init__(env)
        if len(queue) == 0:
            raise ValueError("queue must hold at least one scenario index")
        self.scenarios = scenarios
        self.queue = [int(i) for i in queue]
        self.record_trajectory = record_trajectory
        self._next = 0
        self.scenario_id: int | None = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if self._next < len(self.queue):
            self.scenario_id = self.queue[self._next]
            self._next += 1
            index = self.scenario_id
        else:
            self.scenario_id = None
            index = self.queue[-1]
        return self.env.reset(
            seed=seed, options={**(options or {}), "scenario": self.scenarios[index]}
        )

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated or truncated:
            info["scenario_id"] = self.scenario_id
            if self.record_trajectory:
                env = self.env.unwrapped
                trajectory = np.array(env.trajectory, dtype=np.float64)
                if env.altitudes:  # a 3-D world: the altitude at each point, a fourth column
                    trajectory = np.column_stack([trajectory, env.altitudes])
                info["trajectory"] = trajectory
        return obs, reward, terminated, truncated, info


def _make_replay_env(
    scenarios: ScenarioSet,
    queue: Sequence[int],
    observation: ObservationMode,
    env_config: EnvConfig,
    record_trajectory: bool,
) -> ScenarioReplay:
    env = ConflictEnv(
        n_intruders=scenarios.n_intruders,
        observation=observation,
        config=env_config,
        scenarios=scenarios,
    )
    return ScenarioReplay(env, scenarios, queue, record_trajectory)


def _check_observation_space(model: Predictor, env_space: spaces.Space, observation: str) -> None:
    model_space = model.observation_space
    if model_space != env_space:
        raise ValueError(
            f"the model's observation space {model_space} (shape {model_space.shape}) does not "
            f"match the environment's {env_space} (shape {env_space.shape}) for "
            f"observation={observation!r}"
        )


@overload
def run_episodes(
    policy: Baseline | Predictor,
    scenarios: ScenarioSet,
    observation: ObservationMode,
    env_config: EnvConfig,
    n_envs: int = ...,
    record_trajectories: Literal[False] = ...,
) -> pd.DataFrame: ...


@overload
def run_episodes(
    policy: Baseline | Predictor,
    scenarios: ScenarioSet,
    observation: ObservationMode,
    env_config: EnvConfig,
    n_envs: int = ...,
    *,
    record_trajectories: Literal[True],
) -> EvaluationResult: ...


def run_episodes(
    policy: Baseline | Predictor,
    scenarios: ScenarioSet,
    observation: ObservationMode,
    env_config: EnvConfig,
    n_envs: int = 8,
    record_trajectories: bool = False,
) -> pd.DataFrame | EvaluationResult:
    """Return one row per scenario (``scenario_id`` and the episode metrics), in scenario order.

    ``policy`` is a baseline (:mod:`cdr.sim.baselines`, anything with ``act(traffic)``) or an SB3
    model (anything with ``predict``; its observation space must equal the environment's).
    With ``record_trajectories`` an :class:`EvaluationResult` is returned instead, holding the
    same table and each episode's ownship trajectory.
    """
    n = len(scenarios)
    if n == 0:
        raise ValueError("scenarios is empty: nothing to evaluate")
    if n_envs < 1:
        raise ValueError(f"n_envs must be >= 1, got {n_envs}")
    n_envs = min(n_envs, n)
    uses_traffic = hasattr(policy, "act")
    if not uses_traffic and not hasattr(policy, "predict"):
        raise TypeError(
            f"policy must have act(traffic) (a baseline) or predict(obs) (an SB3 model), "
            f"got {type(policy).__name__}"
        )
    vec_env = DummyVecEnv(
        [
            partial(
                _make_replay_env,
                scenarios,
                range(i, n, n_envs),
                observation,
                env_config,
                record_trajectories,
            )
            for i in range(n_envs)
        ]
    )
    try:
        if not uses_traffic:
            _check_observation_space(policy, vec_env.observation_space, observation)
        rows: dict[int, dict[str, Any]] = {}
        trajectories: dict[int, np.ndarray] = {}
        obs = vec_env.reset()
        while len(rows) < n:
            if uses_traffic:
                actions = np.array(
                    [
                        action_index(env_config.actions, policy.act(t))
                        for t in vec_env.env_method("traffic")
                    ]
                )
            else:
                actions, _ = policy.predict(obs, deterministic=True)
            obs, _, dones, infos = vec_env.step(actions)
            for i in np.flatnonzero(dones):
                sid = infos[i]["scenario_id"]
                if sid is None:
                    continue
                rows[sid] = {"scenario_id": sid, **infos[i]["episode_metrics"]}
                if record_trajectories:
                    trajectories[sid] = infos[i]["trajectory"]
    finally:
        vec_env.close()
    columns = EPISODE_COLUMNS if env_config.vertical is None else EPISODE_COLUMNS_3D
    episodes = pd.DataFrame([rows[i] for i in range(n)], columns=list(columns))
    if record_trajectories:
        return EvaluationResult(episodes, dict(sorted(trajectories.items())))
    return episodes


# --------------------------------------------------------------------------------------------
# Statistics
# --------------------------------------------------------------------------------------------


def _statistics_of(episodes: pd.DataFrame) -> tuple[str, ...]:
    """Return the statistics an episode table gives: :data:`STATISTICS`, and in a 3-D world's
    table (its vertical columns) :data:`STATISTICS_3D` after them."""
    vertical = EPISODE_COLUMNS_3D[len(EPISODE_COLUMNS) :]
    return STATISTICS + (STATISTICS_3D if set(vertical) <= set(episodes.columns) else ())


def _ratio_terms(episodes: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(num, den)``, ``N x k``: each statistic of :func:`_statistics_of` is
    ``sum(num) / sum(den)``."""
    missing = [c for c in EPISODE_COLUMNS[1:] if c not in episodes.columns]
    if missing:
        raise ValueError(f"episodes lack the columns {missing}; expected those of run_episodes")
    n = len(episodes)
    ones = np.ones(n)
    success = episodes["success"].to_numpy(dtype=bool)

    def col(name: str) -> np.ndarray:
        return episodes[name].to_numpy(dtype=np.float64)

    def mean_of(name: str, where: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        v = col(name)
        ok = np.isfinite(v) & where
        return np.where(ok, v, 0.0), ok.astype(np.float64)

    terms = {
        "success_rate": (success.astype(np.float64), ones),
        "crr": (col("resolved_conflicts"), col("nominal_conflicts")),
        "collision_rate": (col("collision"), ones),
        "out_of_bounds_rate": (col("out_of_bounds"), ones),
        "timeout_rate": (col("timeout"), ones),
        "los_per_episode": (col("los_events"), ones),
        "induced_los_per_episode": (col("induced_los_intruders"), ones),
        "mean_min_separation": mean_of("min_separation", np.ones(n, dtype=bool)),
        "extra_path_pct": mean_of("extra_path_pct", success),
        "extra_time_pct": mean_of("extra_time_pct", success),
        "heading_changes_per_episode": (col("heading_changes"), ones),
        "speed_changes_per_episode": (col("speed_changes"), ones),
    }
    names = _statistics_of(episodes)
    if len(names) > len(STATISTICS):
        terms |= {
            "vertical_changes_per_episode": (col("vertical_changes"), ones),
            "altitude_deviation_ft": (col("altitude_deviation_ft"), ones),
            "off_level_rate": (col("reached_off_level"), ones),
        }
    num = np.column_stack([terms[s][0] for s in names]).reshape(n, len(names))
    den = np.column_stack([terms[s][1] for s in names]).reshape(n, len(names))
    return num, den


def _ratio(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)


def _bootstrap(
    num: np.ndarray, den: np.ndarray, n_boot: int, rng: np.random.Generator
) -> np.ndarray:
    """Return ``n_boot x k`` bootstrap replicates of the ratio statistics."""
    n = num.shape[0]
    out = np.empty((n_boot, num.shape[1]))
    block = max(1, _BOOTSTRAP_BLOCK // max(n, 1))
    for start in range(0, n_boot, block):
        b = min(block, n_boot - start)
        idx = rng.integers(0, n, size=(b, n))
        # Each resample as counts per episode: one matrix product gives every statistic's sums.
        counts = np.bincount((idx + n * np.arange(b)[:, None]).ravel(), minlength=b * n)
        counts = counts.reshape(b, n).astype(np.float64)
        out[start : start + b] = _ratio(counts @ num, counts @ den)
    return out


def summarize(
    episodes: pd.DataFrame, n_boot: int = 1000, seed: int = 0, confidence: float = 0.95
) -> dict[str, float]:
    """Return the statistics of :data:`STATISTICS` (in 3-D also :data:`STATISTICS_3D`) with
    bootstrap intervals, and the counts.

    Definitions in the module docstring. The interval is the percentile bootstrap at level
    ``confidence`` over ``n_boot`` resamples of the episodes, drawn from ``seed``.
    """
    if n_boot < 1:
        raise ValueError(f"n_boot must be >= 1, got {n_boot}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be strictly between 0 and 1, got {confidence}")
    num, den = _ratio_terms(episodes)
    n = num.shape[0]
    point = _ratio(num.sum(axis=0), den.sum(axis=0))
    if n > 0:
        boot = _bootstrap(num, den, n_boot, np.random.default_rng(seed))
        alpha = 100.0 * (1.0 - confidence) / 2.0
        with warnings.catch_warnings():
            # A statistic undefined on every resample gives NaN bounds, which is what we want.
            warnings.simplefilter("ignore", RuntimeWarning)
            low, high = np.nanpercentile(boot, [alpha, 100.0 - alpha], axis=0)
    else:
        low = high = np.full(num.shape[1], np.nan)
    summary: dict[str, float] = {}
    for k, name in enumerate(_statistics_of(episodes)):
        summary[name] = float(point[k])
        summary[f"{name}_ci_low"] = float(low[k])
        summary[f"{name}_ci_high"] = float(high[k])
    summary["n_episodes"] = n
    summary["n_nominal_conflicts"] = int(episodes["nominal_conflicts"].sum()) if n else 0
    return summary


# --------------------------------------------------------------------------------------------
# Storage
# --------------------------------------------------------------------------------------------


def write_summary(summary: Mapping[str, float], path: str | Path) -> Path:
    """Write ``summary`` as a JSON object (sorted keys, NaN as null) atomically; return the path."""
    return write_json(dict(summary), path)


def write_episodes(episodes: pd.DataFrame, path: str | Path) -> Path:
    """Write ``episodes`` atomically: CSV for a ``.csv`` path, else a JSON list of rows."""
    if Path(path).suffix == ".csv":
        with atomic_path(path) as tmp:
            episodes.to_csv(tmp, index=False)
        return Path(path)
    return write_json(episodes.to_dict(orient="records"), path)


# --------------------------------------------------------------------------------------------
# Recorded episodes: what figure 6 and the GIFs draw
# --------------------------------------------------------------------------------------------

#: The showcase rule of figure 6 and the GIFs: the first test scenario with at least this many
#: nominal conflicts, so that the picture shows more than one conflict being resolved (the
#: paper's figure 6 shows 2- and 3-intruder encounters).
SHOWCASE_MIN_CONFLICTS = 2


def showcase_scenario(
    scenarios: ScenarioSet | ScenarioSet3D,
    world: WorldConfig,
    min_conflicts: int = SHOWCASE_MIN_CONFLICTS,
    vertical_world: VerticalConfig | None = None,
) -> int:
    """Return the index of the first scenario with at least ``min_conflicts`` nominal conflicts.

    Where none has that many, the first of those with the most nominal conflicts. The rule reads
    the scenarios only, so every policy evaluated on a set records the same scenario. A 3-D set
    counts its 3-D conflicts (:func:`~cdr.sim.scenarios_3d.nominal_conflicts_3d`, in
    ``vertical_world``: the default scale where None).
    """
    if len(scenarios) == 0:
        raise ValueError("scenarios is empty: no scenario to pick")
    if isinstance(scenarios, ScenarioSet3D):
        t_los = nominal_conflicts_3d(scenarios, world, vertical_world or VerticalConfig())
        counts = np.isfinite(t_los).sum(axis=1)
    else:
        counts = nominal_encounters(scenarios, world).conflict.sum(axis=1)
    enough = np.flatnonzero(counts >= min_conflicts)
    return int(enough[0]) if enough.size else int(np.argmax(counts))


# --------------------------------------------------------------------------------------------
# The evaluate stage
# --------------------------------------------------------------------------------------------

EXPERIMENT = "evaluate"


@dataclass(frozen=True)
class EvaluationJob:
    """One scenario set to fly and where its results go (``cdr evaluate``)."""

    scenarios: Path
    out: Path
    episodes_csv: Path | None = None
    trajectory: Path | None = None


def evaluation_jobs(
    params: Params,
    scenarios: Path | None = None,
    out: Path | None = None,
    episodes_csv: Path | None = None,
    trajectory: Path | None = None,
    all_tests: Path | None = None,
    episodes_dir: Path | None = None,
    trajectories_dir: Path | None = None,
    traffic: str | None = None,
) -> list[EvaluationJob]:
    """Return the sets ``cdr evaluate`` flies: one (``scenarios`` to ``out``), or every test set.

    With ``all_tests`` (a folder), every test set of ``generate.test_intruders``: ``test_<k>``
    to ``all_tests/test_<k>.json``, its episodes to ``episodes_dir/test_<k>.csv`` and its
    showcase to ``trajectories_dir/test_<k>.json`` where those are given; with ``traffic`` (a
    kind of ``params.traffic.set_kinds``: ``traffic.kinds`` and ``cooperative``) that kind's
    test sets of ``traffic.intruders`` instead.
    ValueError for a combination that mixes the two forms or lacks a path, and for a kind
    params do not have.
    """
    from cdr.sim.scenarios import dataset_path
    from cdr.sim.traffic import traffic_set_path

    if traffic is not None:
        if all_tests is None:
            raise ValueError("--traffic KIND goes with --all-tests DIR")
        if traffic not in params.traffic.set_kinds:
            raise ValueError(
                f"unknown traffic kind {traffic!r}: params' traffic has sets of "
                f"{list(params.traffic.set_kinds)}"
            )
        if trajectories_dir is not None:
            raise ValueError(
                "--trajectories-dir is not drawn for a traffic kind yet (the figures draw "
                "straight tracks)"
            )
    if all_tests is not None:
        if any(v is not None for v in (scenarios, out, episodes_csv, trajectory)):
            raise ValueError(
                "--all-tests DIR replaces --scenarios, --out, --episodes-csv and --trajectory"
            )
        counts = params.generate.test_intruders if traffic is None else params.traffic.intruders
        return [
            EvaluationJob(
                dataset_path(params.generate.out_dir, "test", k)
                if traffic is None
                else traffic_set_path(params.traffic.out_dir_of(traffic), traffic, k),
                all_tests / f"test_{k}.json",
                episodes_dir / f"test_{k}.csv" if episodes_dir else None,
                trajectories_dir / f"test_{k}.json" if trajectories_dir else None,
            )
            for k in counts
        ]
    if scenarios is None or out is None:
        raise ValueError("give --scenarios FILE and --out FILE.json, or --all-tests DIR")
    if episodes_dir is not None or trajectories_dir is not None:
        raise ValueError("--episodes-dir and --trajectories-dir go with --all-tests")
    return [EvaluationJob(scenarios, out, episodes_csv, trajectory)]


def trained_agent(
    model_path: str | Path, model: str | None, params: Params, verb: str = "evaluate"
) -> tuple[Any, ObservationMode, RunInfo | None]:
    """Return ``(agent, observation, run info)`` of the trained ``model`` zip at ``model_path``
    (``model`` None: the network the run.json beside it names, a bare zip's the CNN): the
    observation it was trained on (that run.json's; a bare zip: the paper's for ``model``).
    ValueError for an unknown network, or for a model trained with other actions than
    ``params.env.actions`` (its action numbers would mean others), which names ``verb``, what
    was asked of it."""
    from cdr.agents import load_model

    trained = RunInfo.read(Path(model_path).parent)
    if model is None:
        model = trained.model if trained else "cnn"
    if model not in PAPER_OBSERVATIONS:
        raise ValueError(f"the network must be one of {sorted(PAPER_OBSERVATIONS)}, got {model!r}")
    agent = load_model(model_path, model)
    observation = (trained and trained.observation) or PAPER_OBSERVATIONS[model]
    actions = trained.actions if trained else "heading"
    if actions != params.env.actions:
        raise ValueError(
            f"{model_path} was trained with env.actions {actions!r}, but the params set "
            f"env.actions {params.env.actions!r}: {verb} it with the params it was trained with"
        )
    return agent, observation, trained


def evaluate_policy(
    policy: str,
    scenarios_path: str | Path,
    out: str | Path,
    params: Params,
    model_path: str | Path | None = None,
    episodes_csv: str | Path | None = None,
    limit: int | None = None,
    trajectory_out: str | Path | None = None,
) -> dict[str, Any]:
    """Evaluate ``policy`` on every scenario of a stored set, log it to MLflow; return the summary.

    The summary (the statistics of :func:`summarize` plus what was evaluated) goes to ``out`` as
    JSON, the per-episode table to ``episodes_csv`` and, to ``trajectory_out``, the
    :class:`RecordedEpisode` of the set's :func:`showcase_scenario` as this evaluation flew it
    (what figure 6 and the GIFs draw). All are written atomically, so a failed run leaves no
    partial file.
    """
    from cdr.learn import tracking
    from cdr.sim.baselines import BASELINES, BASELINES_3D, BASELINES_ERRATUM, make_baseline
    from cdr.sim.scenarios_3d import load_scenario_set

    if policy not in MODELS + BASELINES + BASELINES_ERRATUM + BASELINES_3D:
        raise ValueError(
            f"unknown policy {policy!r}: expected one of {MODELS + BASELINES + BASELINES_ERRATUM} "
            f"(3-D world: also {BASELINES_3D})"
        )
    if policy in MODELS and model_path is None:
        raise ValueError(f"policy {policy!r} needs --model PATH (a trained model zip)")
    if policy not in MODELS and model_path is not None:
        raise ValueError(f"policy {policy!r} is a baseline and takes no --model")
    cfg = params.evaluate
    scenarios = load_scenario_set(scenarios_path, params.env)
    kind = scenarios.config.kind if isinstance(scenarios, TrafficSet) else None
    if kind is not None and trajectory_out is not None:
        raise ValueError(
            f"{scenarios_path}: a {kind} traffic set; its showcase is not recorded yet (the "
            "figures draw straight tracks): evaluate it without --trajectory"
        )
    if limit is not None and limit < len(scenarios):
        scenarios = scenarios.head(limit)
    if policy in MODELS:
        agent, observation, trained = trained_agent(model_path, policy, params, "evaluate")
    else:
        agent = make_baseline(policy, params.env.world, params.env.vertical, params.env.actions)
        # A baseline reads the traffic picture, not the observation: the cheapest mode the
        # world has (the 3-D world shows altitude only in its own modes).
        observation = "positions" if params.env.vertical is None else "ego_positions"
        trained = None
    info = {
        "policy": policy,
        "n_intruders": scenarios.n_intruders,
        "n_scenarios": len(scenarios),
        "scenarios": str(scenarios_path),
        "model": str(model_path) if model_path else None,
        "train_intruders": trained.n_intruders if trained else None,
        "train_seed": trained.seed if trained else None,
        **({} if kind is None else {"traffic": kind}),
    }
    tags = {k: str(v) for k, v in info.items() if v is not None and k != "scenarios"}
    with tracking.tracked_run(
        EXPERIMENT,
        run_name=f"{policy}-{scenarios.n_intruders}i"
        + (f"-{Path(model_path).parent.name}" if model_path else ""),
        params={"evaluation": info, "evaluate": cfg.model_dump(), "env": params.env.model_dump()},
        tags=tags,
    ) as run:
        recorded = None
        if trajectory_out is None:
            episodes = run_episodes(agent, scenarios, observation, params.env, n_envs=cfg.n_envs)
        else:
            flown = run_episodes(
                agent,
                scenarios,
                observation,
                params.env,
                n_envs=cfg.n_envs,
                record_trajectories=True,
            )
            episodes = flown.episodes
            index = showcase_scenario(
                scenarios, params.env.world, vertical_world=params.env.vertical
            )
            scenario = scenarios[index]
            deep = isinstance(scenario, Scenario3D)
            recorded = RecordedEpisode(
                policy=policy,
                scenarios=str(scenarios_path),
                scenario_index=index,
                scenario=scenario.horizontal if deep else scenario,
                trajectory=flown.trajectories[index],
                episode=episodes.iloc[index].to_dict(),
                train_intruders=info["train_intruders"],
                train_seed=info["train_seed"],
                vertical=scenario if deep else None,
            )
        summary = summarize(episodes, n_boot=cfg.n_boot, seed=cfg.seed)
        summary.update({k: v for k, v in info.items() if v is not None})
        write_summary(summary, out)
        if episodes_csv is not None:
            write_episodes(episodes, episodes_csv)
        if recorded is not None:
            write_recorded_episode(recorded, trajectory_out)
        run_id = run.info.run_id
        tracking.log_metrics_row(summary, step=0, run_id=run_id)
        tracking.log_artifact_if_exists(out, run_id=run_id)
        for path in (episodes_csv, trajectory_out):
            if path is not None:
                tracking.log_artifact_if_exists(path, run_id=run_id)
    return summary
