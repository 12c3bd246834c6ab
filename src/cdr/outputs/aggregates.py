"""Aggregates over seeds: mean and interquartile mean with stratified bootstrap intervals.

The field's practice for a handful of runs (Agarwal et al., "Deep Reinforcement Learning at the
Edge of the Statistical Precipice", NeurIPS 2021), computed with their library rliable 1.2.0:
the mean and the interquartile mean (IQM, the 25% trimmed mean) over runs, each with a 95%
percentile interval from a stratified bootstrap over runs.

The score matrix rliable takes has shape ``(n_seeds, n_tasks)``. Here a task is one (policy,
intruder count) and each aggregate covers one, so ``n_tasks == 1`` and the stratified
bootstrap simply resamples the seeds with replacement.

Also the two seed aggregates that the figures and the report share, defined once here:
:func:`own_test_results` (every policy on its own test set, over seeds) and
:func:`seed_mean_curve` (a training curve's mean over seeds, with its band).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from cdr.common.names import MODELS, STATISTICS
from cdr.outputs.results import policy_order

#: Coverage of the intervals.
CONFIDENCE = 0.95
#: Bootstrap resamples: the default of ``Params.evaluate.n_boot``.
N_BOOT = 1000


@dataclass(frozen=True)
class SeedAggregate:
    """The mean and the IQM of one statistic over seeds, each with its 95% interval."""

    mean: float
    mean_low: float
    mean_high: float
    iqm: float
    iqm_low: float
    iqm_high: float
    n_seeds: int


@functools.cache
def _rliable() -> tuple[ModuleType, ModuleType]:
    """Return rliable's ``library`` and ``metrics`` modules, imported on first use."""
    import pandas.util._decorators as pandas_decorators

    # rliable 1.2.0 needs arch < 8 (arch 8 rejects its random_state), and arch 7.2.0 calls
    # pandas' private deprecate_kwarg with its pre-3.0 signature (no warning class) while it
    # is imported. Give it that signature for the import only.
    original = pandas_decorators.deprecate_kwarg

    def old_signature(*args, **kwargs):
        if args and isinstance(args[0], str):
            return original(FutureWarning, *args, **kwargs)
        return original(*args, **kwargs)

    pandas_decorators.deprecate_kwarg = old_signature
    try:
        from rliable import library, metrics
    finally:
        pandas_decorators.deprecate_kwarg = original
    return library, metrics


def seed_aggregate(
    values: Sequence[float] | np.ndarray,
    own_interval: tuple[float, float] | None = None,
    reps: int = N_BOOT,
    seed: int = 0,
) -> SeedAggregate:
    """Return the mean and IQM of ``values`` (one per seed) with 95% stratified bootstrap intervals.

    Computed with ``rliable.library.get_interval_estimates`` on the ``(n_seeds, 1)`` score
    matrix with ``rliable.metrics.aggregate_mean`` and ``aggregate_iqm``: with one task the
    stratified bootstrap resamples seeds, ``reps`` times, and the interval is the percentile
    interval. rliable 1.2.0 draws its resamples from NumPy's global random state (it ignores
    its ``random_state`` argument), so that state is seeded with ``seed`` for the call and
    restored after it: the same values and seed give the same intervals.

    The IQM is ``scipy.stats.trim_mean(values, 0.25)``: it drops ``floor(n / 4)`` values at each
    end, so with 2 or 3 seeds it equals the mean, and with 4 it is the mean of the middle two.

    With one seed a bootstrap over seeds is degenerate (every resample is that seed). Then
    both intervals are ``own_interval``, the run's own interval (its bootstrap over test
    episodes), or NaN when it is not given. NaN values (a statistic undefined on a seed) are
    left out; with none left every field is NaN.
    """
    scores = np.asarray(values, dtype=np.float64).ravel()
    scores = scores[~np.isnan(scores)]
    n = len(scores)
    if n == 0:
        return SeedAggregate(*([float("nan")] * 6), n_seeds=0)
    if n == 1:
        low, high = own_interval if own_interval is not None else (float("nan"),) * 2
        value = float(scores[0])
        return SeedAggregate(value, float(low), float(high), value, float(low), float(high), 1)
    return _bootstrap(tuple(scores.tolist()), reps, seed)


@functools.lru_cache(maxsize=4096)
def _bootstrap(scores: tuple[float, ...], reps: int, seed: int) -> SeedAggregate:
    """Return :func:`seed_aggregate` of two or more values; cached, as the report asks often."""
    library, metrics = _rliable()

    def mean_and_iqm(matrix: np.ndarray) -> np.ndarray:
        return np.array([metrics.aggregate_mean(matrix), metrics.aggregate_iqm(matrix)])

    # rliable's StratifiedBootstrap draws with np.random.choice, whatever random_state says.
    state = np.random.get_state()  # noqa: NPY002
    np.random.seed(seed)  # noqa: NPY002
    try:
        points, intervals = library.get_interval_estimates(
            {"runs": np.array(scores)[:, None]},
            mean_and_iqm,
            reps=reps,
            confidence_interval_size=CONFIDENCE,
        )
    finally:
        np.random.set_state(state)  # noqa: NPY002
    (mean, iqm), ((mean_low, iqm_low), (mean_high, iqm_high)) = points["runs"], intervals["runs"]
    return SeedAggregate(
        float(mean),
        float(mean_low),
        float(mean_high),
        float(iqm),
        float(iqm_low),
        float(iqm_high),
        len(scores),
    )


# --------------------------------------------------------------------------------------------
# The seed aggregates of the figures and the report
# --------------------------------------------------------------------------------------------


def own_test_results(
    tests: pd.DataFrame,
    n_boot: int = N_BOOT,
    seed: int = 0,
    statistics: Sequence[str] = STATISTICS,
) -> pd.DataFrame:
    """Return one row per (policy, k) on its own test set, aggregated over seeds.

    ``tests`` is :func:`cdr.outputs.results.load_test_metrics`. Learned agents count only on the
    test
    set with ``n_intruders == train_intruders``. For each statistic ``s`` of a learned agent
    (:func:`cdr.outputs.aggregates.seed_aggregate`): ``s`` the mean over seeds, ``s_iqm`` the
    interquartile mean over seeds, ``s_ci_low`` / ``s_ci_high`` the 95% stratified bootstrap
    interval of the mean over seeds (rliable, ``n_boot`` resamples seeded with ``seed``: the
    defaults of ``Params.evaluate``), ``s_std`` the seeds' standard deviation (NaN for one
    seed). With one seed the interval is that run's own. A baseline (one evaluation, no seeds)
    keeps its own episode-bootstrap interval, and its ``s_iqm`` is ``s``. Also ``n_seeds`` and
    ``n_episodes`` (test episodes per seed). Sorted by policy (learned agents, then baselines)
    and ``k``. ``statistics``: the columns of ``tests`` to aggregate (as
    :func:`~cdr.outputs.results.load_test_metrics`'s).
    """
    columns = ["policy", "k", "n_seeds", "n_episodes"]
    for s in statistics:
        columns += [s, f"{s}_iqm", f"{s}_std", f"{s}_ci_low", f"{s}_ci_high"]
    if tests.empty:
        return pd.DataFrame(columns=columns)
    learned = tests["policy"].isin(MODELS)
    own = tests[~learned | (tests["train_intruders"] == tests["n_intruders"])]
    rows = []
    for (policy, k), group in own.groupby(["policy", "n_intruders"], sort=False):
        row: dict[str, Any] = {
            "policy": policy,
            "k": int(k),
            "n_seeds": len(group),
            "n_episodes": group["n_episodes"].mean(),
        }
        for s in statistics:
            row[f"{s}_std"] = group[s].std(ddof=1) if len(group) > 1 else math.nan
            first = group.iloc[0]
            own_interval = (first[f"{s}_ci_low"], first[f"{s}_ci_high"])
            if policy not in MODELS:
                row[s] = row[f"{s}_iqm"] = first[s]
                row[f"{s}_ci_low"], row[f"{s}_ci_high"] = own_interval
                continue
            agg = seed_aggregate(group[s].to_numpy(), own_interval, reps=n_boot, seed=seed)
            row[s], row[f"{s}_iqm"] = agg.mean, agg.iqm
            row[f"{s}_ci_low"], row[f"{s}_ci_high"] = agg.mean_low, agg.mean_high
        rows.append(row)
    frame = pd.DataFrame(rows, columns=columns)
    frame["_order"] = [policy_order(p) for p in frame["policy"]]
    return frame.sort_values(["_order", "k"]).drop(columns="_order").reset_index(drop=True)


def seed_mean_curve(
    curves: pd.DataFrame, value: str, confidence: float = CONFIDENCE
) -> pd.DataFrame:
    """Return the mean of the training curve ``value`` over seeds per episode, with its band.

    ``curves`` is :func:`cdr.outputs.results.load_training_curves`. One row per ``(model,
    n_intruders,
    episode)`` with ``mean``, ``low``, ``high`` (the Student-t ``confidence`` band of the mean)
    and ``n_seeds`` (the seeds with a defined value there). Only the episodes every seed of that
    (model, intruders) pair reached are kept, so that the mean does not jump where a shorter run
    ends. With fewer than two seeds the band is NaN.
    """
    columns = ["model", "n_intruders", "episode", "mean", "low", "high", "n_seeds"]
    if curves.empty:
        return pd.DataFrame(columns=columns)
    parts = []
    for (model, k), group in curves.groupby(["model", "n_intruders"], sort=False):
        last = group.groupby("seed")["episode"].max().min()
        g = group[group["episode"] <= last].groupby("episode")[value]
        mean, std, n = g.mean(), g.std(ddof=1), g.count()
        with np.errstate(invalid="ignore", divide="ignore"):
            t = stats.t.ppf(0.5 + confidence / 2, (n - 1).where(n > 1))
            half = t * std / np.sqrt(n)
        parts.append(
            pd.DataFrame(
                {
                    "model": model,
                    "n_intruders": k,
                    "episode": mean.index.to_numpy(),
                    "mean": mean.to_numpy(),
                    "low": (mean - half).to_numpy(),
                    "high": (mean + half).to_numpy(),
                    "n_seeds": n.to_numpy(),
                }
            )
        )
    return pd.concat(parts, ignore_index=True)[columns]
