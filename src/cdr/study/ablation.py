"""The ablation (issue 12): what a learned agent needs in order to beat MVP, by measurement.

Each *configuration* departs from the study's agent (the ``tuned`` preset, the shaped reward,
the paper's observation of its model) in one way, named in ``ablation/params.yaml``, and is
trained with every ablation seed on one intruder. The departures that improve on their model's
own base are then combined into ``best`` (:func:`select_best`, which leaves out the ones that
conflict), which is trained with 1-4
intruders and tested with every test set, beside the baselines. Everything is
``ablation/dvc.yaml``'s, with the same ``cdr`` code as the default study::

    ablation/runs/configs/<config>/<model>_<n>_s<seed>/    episodes.csv, evaluations.csv, ...
    ablation/models/configs/<config>/<model>_<n>_s<seed>/  the models (DVC's cache)
    reports/ablation/metrics/configs/<config>/<model>_<n>_s<seed>/test_<k>.json
    ablation/runs/best/..., ablation/models/best/..., reports/ablation/metrics/best/...
    reports/ablation/episodes/best/<run>/test_<k>.csv  the best runs' test episodes
    reports/ablation/baselines/<baseline>/test_<k>.json
    reports/ablation/best.yaml                       the ``best`` preset (cdr train --preset best)
    reports/ablation/README.md, summary.json, learning_curves.png

A configuration's parameters are ``params.yaml`` with its overrides merged in
(:func:`config_params`) and validated like any params file (:class:`cdr.common.config.Params`, whose
rules include :func:`cdr.common.config.shift_conflict`), so an impossible combination is refused by
name before anything trains, and ``cdr train`` refuses the same ones.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd
import yaml
from pydantic import Field, model_validator

from cdr.agents.presets import Departure, best_params, merge, read_best
from cdr.common import rates
from cdr.common.atomic import write_text
from cdr.common.config import (
    PAPER_OBSERVATIONS,
    ConfigError,
    Params,
    StrictModel,
    read_yaml,
    shift_conflict,
    validate,
)
from cdr.common.names import EPISODES, MODEL_BEST, MODELS, Model, run_label
from cdr.outputs.aggregates import seed_aggregate
from cdr.outputs.results import read_episodes, read_test_summary, training_curve
from cdr.study.plan import combine

# The best preset's reading lives with the other presets (cdr.agents.presets), so that the
# default study's train stage does not depend on this module; re-exported here.
__all__ = ["BEST", "AblationConfig", "Departure", "best_params", "merge", "read_best"]

#: The name of the combined configuration, and of its preset.
BEST = "best"


class BestConfig(StrictModel):
    """The ``best`` configuration's runs."""

    intruders: list[int] = Field([1, 2, 3, 4], min_length=1, description="Training counts.")
    test_intruders: list[int] = Field(
        [1, 2, 3, 4, 6, 8], min_length=1, description="Test sets of every best run."
    )


class Targets(StrictModel):
    """The targets of issue 12, which the report judges ``best`` by."""

    rolling_rate: float = Field(
        0.95, gt=0, le=1, description="Rolling success rate whose lasting crossing is reported."
    )
    success: float = Field(0.95, gt=0, le=1, description="1 intruder: test success at least.")
    crr: float = Field(0.95, gt=0, le=1, description="1 intruder: test CRR at least.")
    episodes: int = Field(
        500, ge=1, description="1 intruder: rolling success >= rolling_rate from this episode on."
    )
    success_slack: float = Field(
        0.02, ge=0, le=1, description="2-4 intruders: success at most this below the reference."
    )
    reference: Literal[
        "direct", "mvp", "mvp_turn", "planner", "mvp_erratum", "mvp_turn_erratum"
    ] = Field("mvp_turn", description="The baseline the targets compare with (one of baselines).")


class AblationConfig(StrictModel):
    """``ablation/params.yaml``."""

    params: str = Field("params.yaml", description="The study's params file the configs extend.")
    intruders: int = Field(1, ge=1, description="Intruders of the single-departure runs.")
    seeds: list[int] = Field([0, 1, 2], min_length=1, description="Seeds of every config.")
    preset: Literal["paper", "tuned"] = Field(
        "tuned", description="The agent every config starts from."
    )
    test_scenarios: int | None = Field(
        None, ge=1, description="Test scenarios per set (None: all 1,000)."
    )
    runs_dir: str = "ablation/runs"
    models_dir: str = "ablation/models"
    reports_dir: str = "reports/ablation"
    baselines: list[
        Literal["direct", "mvp", "mvp_turn", "planner", "mvp_erratum", "mvp_turn_erratum"]
    ] = Field(["mvp_turn", "planner"], description="Baselines tested on the same sets.")
    bases: dict[Model, str] = Field(
        default_factory=lambda: {m: m for m in MODELS},
        description="The configuration each model's departures are compared with.",
    )
    configs: dict[str, Departure] = Field(min_length=1)
    best: BestConfig = Field(default_factory=BestConfig)
    targets: Targets = Field(default_factory=Targets)

    @model_validator(mode="after")
    def _consistent(self) -> AblationConfig:
        if self.targets.reference not in self.baselines:
            raise ValueError(
                f"targets.reference {self.targets.reference!r} must be one of baselines "
                f"{self.baselines}"
            )
        if BEST in self.configs:
            raise ValueError(f"configs: {BEST!r} is the combination's name, not a config's")
        for model, name in self.bases.items():
            if name not in self.configs:
                raise ValueError(f"bases.{model} names {name!r}, which is not in configs")
            if self.configs[name].model != model or self.configs[name].params:
                raise ValueError(f"bases.{model}: {name!r} must be a {model} without overrides")
        unbased = sorted(n for n, d in self.configs.items() if d.model not in self.bases)
        if unbased:
            raise ValueError(f"configs {unbased} have a model without a base in bases")
        return self

    def runs_of(self, name: str) -> list[tuple[int, int]]:
        """Return the ``(intruders, seed)`` runs of configuration ``name``."""
        counts = self.best.intruders if name == BEST else [self.intruders]
        return [(n, s) for n in counts for s in self.seeds]

    def tests_of(self, name: str, n_train: int) -> list[int]:
        """Return the test sets of a run of ``name`` trained with ``n_train`` intruders.

        Every run is tested on its own count; the best runs of the largest training count
        also on the denser test-only sets (6 and 8 intruders), which no run trains on.
        """
        if name != BEST or n_train != max(self.best.intruders):
            return [n_train]
        return [n_train, *(k for k in self.best.test_intruders if k > n_train)]

    def baseline_tests(self) -> list[int]:
        """Return every test set that some run is tested on (the baselines fly them all)."""
        tests = {self.intruders, *self.best.intruders, *self.best.test_intruders}
        return sorted(tests)


def load_ablation(path: str | Path) -> AblationConfig:
    """Return the validated ablation parameters in ``path``."""
    data = read_yaml(path, "ablation params file", "a mapping (configs, seeds, ...)")
    return validate(AblationConfig, data, source=str(path))


def best_path(ablation: AblationConfig) -> Path:
    return Path(ablation.reports_dir) / "best.yaml"


def departure(ablation: AblationConfig, name: str) -> Departure:
    """Return configuration ``name``; ``best`` is read from the file the selection wrote."""
    if name == BEST:
        return read_best(best_path(ablation))
    if name not in ablation.configs:
        raise ConfigError(
            f"unknown ablation config {name!r}: expected one of {[*ablation.configs, BEST]}"
        )
    return ablation.configs[name]


def _combined(base: Params, model: str, overrides: dict[str, Any]) -> dict[str, Any]:
    """Return ``base`` with ``overrides``, training ``model`` only, as data (not validated)."""
    data = merge(base.model_dump(mode="json"), overrides)
    data["train"]["models"] = [model]
    return data


def config_params(base: Params, ablation: AblationConfig, name: str) -> Params:
    """Return the params of configuration ``name``: ``base`` with its overrides and folders,
    validated once (:class:`cdr.common.config.Params` refuses an impossible combination by name)."""
    dep = departure(ablation, name)
    source = f"ablation config {name!r}"
    data = _combined(base, dep.model, dep.params)
    data["train"]["out_dir"] = str(runs_dir(ablation, name))
    data["train"]["models_dir"] = str(models_dir(ablation, name))
    data["evaluate"]["test_scenarios"] = ablation.test_scenarios
    return validate(Params, data, source=source)


def check_configs(base: Params, ablation: AblationConfig) -> None:
    """Validate every configuration's params: an impossible one is refused before any run."""
    for name in ablation.configs:
        config_params(base, ablation, name)


# --- results -----------------------------------------------------------------------------


def group(name: str) -> Path:
    """Return the sub-path of configuration ``name`` in every folder: ``configs/<name>`` or
    ``best`` (apart, so that the selection can depend on all single configs and not on best)."""
    return Path(BEST) if name == BEST else Path("configs") / name


def runs_dir(ablation: AblationConfig, name: str) -> Path:
    return Path(ablation.runs_dir) / group(name)


def models_dir(ablation: AblationConfig, name: str) -> Path:
    return Path(ablation.models_dir) / group(name)


def metrics_dir(ablation: AblationConfig, name: str) -> Path:
    return Path(ablation.reports_dir) / "metrics" / group(name)


def baseline_dir(ablation: AblationConfig, policy: str) -> Path:
    return Path(ablation.reports_dir) / "baselines" / policy


def episodes_dir(ablation: AblationConfig) -> Path:
    """Return where the best runs' per-episode test results go (the failure analysis)."""
    return Path(ablation.reports_dir) / "episodes" / BEST


#: Rates of the table, each with ``_ci_low`` / ``_ci_high`` in the evaluation summaries.
TABLE_METRICS = (
    "success_rate",
    "crr",
    "collision_rate",
    "los_per_episode",
    "extra_path_pct",
    "heading_changes_per_episode",
)


def seed_mean(summaries: list[dict[str, Any]], key: str) -> tuple[float, float, float]:
    """Return the mean of ``key`` over seeds and the 95% stratified bootstrap interval of it.

    :func:`cdr.outputs.aggregates.seed_aggregate` (rliable; Agarwal et al. 2021), as the study's
    report aggregates seeds: the interval resamples the seeds, so it is the uncertainty of the
    mean over seeds. With one seed it is that run's own bootstrap interval over test episodes.
    """
    first = summaries[0]
    agg = seed_aggregate(
        [s[key] for s in summaries], (first[f"{key}_ci_low"], first[f"{key}_ci_high"])
    )
    return agg.mean, agg.mean_low, agg.mean_high


def config_results(
    ablation: AblationConfig, name: str, model: str, window: int
) -> list[dict[str, Any]]:
    """Return one row per (training count, test count) of ``name``: seed means, intervals.

    ``window`` is the rolling window of the training curves (``train.rolling_window``).
    """
    rows = []
    runs = ablation.runs_of(name)
    for n_train in sorted({n for n, _ in runs}):
        seeds = [s for n, s in runs if n == n_train]
        episodes_to = [
            _episodes_to_target(
                runs_dir(ablation, name) / run_label(model, n_train, s) / EPISODES,
                ablation.targets.rolling_rate,
                window,
            )
            for s in seeds
        ]
        for k in ablation.tests_of(name, n_train):
            summaries = [
                read_test_summary(
                    metrics_dir(ablation, name) / run_label(model, n_train, s) / f"test_{k}.json"
                )
                for s in seeds
            ]
            own = k == n_train
            row: dict[str, Any] = {
                "config": name,
                "model": model,
                "train_intruders": n_train,
                "test_intruders": k,
                "n_seeds": len(seeds),
                "n_episodes": int(sum(s["n_episodes"] for s in summaries)),
                "success_min": float(min(s["success_rate"] for s in summaries)),
                "success_max": float(max(s["success_rate"] for s in summaries)),
                "episodes_to_95": _mean_or_none(episodes_to) if own else None,
                "episodes_to_95_per_seed": episodes_to if own else None,
            }
            for key in TABLE_METRICS:
                row[key], row[f"{key}_ci_low"], row[f"{key}_ci_high"] = seed_mean(summaries, key)
            rows.append(row)
    return rows


def baseline_results(ablation: AblationConfig, policy: str) -> list[dict[str, Any]]:
    rows = []
    for k in ablation.baseline_tests():
        s = read_test_summary(baseline_dir(ablation, policy) / f"test_{k}.json")
        row: dict[str, Any] = {
            "config": policy,
            "model": None,
            "train_intruders": None,
            "test_intruders": k,
            "n_seeds": None,
            "n_episodes": int(s["n_episodes"]),
            "success_min": None,
            "success_max": None,
            "episodes_to_95": None,
            "episodes_to_95_per_seed": None,
        }
        for key in TABLE_METRICS:
            row[key], row[f"{key}_ci_low"], row[f"{key}_ci_high"] = (
                float(s[key]),
                float(s[f"{key}_ci_low"]),
                float(s[f"{key}_ci_high"]),
            )
        rows.append(row)
    return rows


def _mean_or_none(values: list[int | None]) -> float | None:
    """Return the mean over seeds, or None if any seed never reached the target rate."""
    if not values or any(v is None for v in values):
        return None
    return float(np.mean(values))


def _episodes_to_target(episodes_csv: Path, rate: float, window: int) -> int | None:
    if not episodes_csv.is_file():
        raise FileNotFoundError(f"{episodes_csv} is missing: run its ablation train stage first")
    curve = training_curve(read_episodes(episodes_csv), window)
    return rates.episodes_to_threshold(curve["success_rate"], rate, curve["episode"])


def score(row: dict[str, Any], tie_break_weight: float) -> float:
    """Return the selection's objective of a result row, the tune stage's: success, then CRR."""
    return float(row["success_rate"]) + tie_break_weight * float(row["crr"])


def select_best(
    base: Params, ablation: AblationConfig, results: dict[str, list[dict[str, Any]]]
) -> dict[str, Any]:
    """Return the ``best`` preset: each model's improving departures combined; the better one.

    A departure *improves* when its seed-mean test score (success rate +
    ``tune.tie_break_weight`` x CRR, the tune stage's objective) on the ablation's intruder
    count beats its model's base. The model whose best single configuration scored highest gives
    the preset. Its improving departures are merged by :func:`cdr.study.plan.combine`, the
    larger gain first, one left out (under ``skipped``, with the reason) when it sets a key that
    a larger gain set (two observation modes, say), or when the merge is refused: by
    :func:`cdr.common.config.shift_conflict` (random shift on the diagram, whose gain was
    measured on the paper's image) or by :class:`cdr.common.config.Params`. If no departure
    improved, the preset is that model's base. Whether the merged ones add up is what the best
    runs measure.
    """
    scores = {name: score(rows[0], base.tune.tie_break_weight) for name, rows in results.items()}
    best_model = max(
        ablation.bases,
        key=lambda m: max(scores[c] for c, d in ablation.configs.items() if d.model == m),
    )
    base_name = ablation.bases[best_model]
    gains = sorted(
        (
            (scores[c] - scores[base_name], c)
            for c, d in ablation.configs.items()
            if d.model == best_model and c != base_name and scores[c] > scores[base_name]
        ),
        reverse=True,
    )
    # The shift rule first, in its own words (the reason best.yaml records), then the params.
    params, chosen, skipped = combine(
        ((name, ablation.configs[name].params) for _, name in gains),
        lambda merged: _combined(base, best_model, merged),
        lambda data: shift_conflict(
            data["agent"]["augmentation"],
            data["train"]["observations"].get(best_model, PAPER_OBSERVATIONS[best_model]),
            best_model,
        ),
    )
    about = (
        f"{best_model} with " + ", ".join(chosen)
        if chosen
        else f"{best_model}: no departure improved"
    )
    if skipped:
        about += " (not combined: " + ", ".join(skipped) + ")"
    return {
        "model": best_model,
        "about": about,
        "params": params,
        "departures": chosen,
        "skipped": skipped,
        "scores": {c: round(scores[c], 6) for c in sorted(scores)},
        "base": base_name,
    }


def write_best(ablation: AblationConfig, best: dict[str, Any]) -> Path:
    path = best_path(ablation)
    header = (
        "# The 'best' preset (cdr train --preset best): written by `cdr ablation select` from\n"
        "# the ablation's test results. Generated; do not edit.\n"
    )
    write_text(path, header + yaml.safe_dump(best, sort_keys=False))
    return path


def collect(
    ablation: AblationConfig, window: int, with_best: bool = True
) -> dict[str, list[dict[str, Any]]]:
    """Return every configuration's result rows (and the baselines'), by name.

    ``window`` is the rolling window of the training curves (``train.rolling_window``).
    """
    out = {
        name: config_results(ablation, name, d.model, window)
        for name, d in ablation.configs.items()
    }
    if with_best:
        best = read_best(best_path(ablation))
        out[BEST] = config_results(ablation, BEST, best.model, window)
    for policy in ablation.baselines:
        out[policy] = baseline_results(ablation, policy)
    return out


def summary(ablation: AblationConfig, results: dict[str, list[dict[str, Any]]]) -> dict[str, Any]:
    """Return ``summary.json``: per config and test count, the seed means (and mvp_turn's)."""
    configs: dict[str, Any] = {}
    for name, rows in results.items():
        configs[name] = {
            str(r["test_intruders"]): {
                "success_rate": r["success_rate"],
                "crr": r["crr"],
                "episodes_to_95": r["episodes_to_95"],
                "train_intruders": r["train_intruders"],
                "n_episodes": r["n_episodes"],
            }
            for r in rows
        }
    return {
        "targets": ablation.targets.model_dump(),
        "intruders": ablation.intruders,
        "seeds": ablation.seeds,
        "test_scenarios": ablation.test_scenarios,
        "configs": configs,
    }


def evaluate_jobs(ablation: AblationConfig, name: str) -> list[tuple[int, int, int]]:
    """Return ``(train intruders, seed, test intruders)`` of every test of config ``name``."""
    return [(n, seed, k) for n, seed in ablation.runs_of(name) for k in ablation.tests_of(name, n)]


def run_config(
    base: Params,
    ablation: AblationConfig,
    name: str,
    train_one: Callable[..., Any],
) -> None:
    """Train every run of configuration ``name`` (``train_one(spec, params)`` each)."""
    from cdr.learn.training import RunSpec

    p = config_params(base, ablation, name)
    model = p.train.models[0]
    for n, seed in ablation.runs_of(name):
        label = run_label(model, n, seed)
        spec = RunSpec(
            model=model,
            n_intruders=n,
            seed=seed,
            preset=ablation.preset,
            out=Path(p.train.out_dir) / label,
            models_out=Path(p.train.models_dir) / label,
        )
        train_one(spec, p)


# --- the stages ----------------------------------------------------------------------------


def train_stage(base: Params, ablation: AblationConfig, name: str) -> None:
    """Train every run of configuration ``name``."""
    from cdr.learn.training import train

    check_configs(base, ablation)
    # One MLflow experiment per configuration: its runs side by side in the UI.
    run_config(base, ablation, name, lambda spec, p: train(spec, p, experiment=f"ablation-{name}"))


def evaluate_stage(base: Params, ablation: AblationConfig, name: str) -> list[Path]:
    """Test every run of ``name`` on its test sets; write the summaries (and best's episodes)."""
    from cdr.learn.evaluation import evaluate_policy
    from cdr.sim.scenarios import dataset_path

    p = config_params(base, ablation, name)
    model = p.train.models[0]
    written = []
    for n, seed, k in evaluate_jobs(ablation, name):
        label = run_label(model, n, seed)
        out = metrics_dir(ablation, name) / label / f"test_{k}.json"
        episodes = episodes_dir(ablation) / label / f"test_{k}.csv" if name == BEST else None
        evaluate_policy(
            model,
            dataset_path(p.generate.out_dir, "test", k),
            out,
            p,
            model_path=Path(p.train.models_dir) / label / MODEL_BEST,
            episodes_csv=episodes,
            limit=ablation.test_scenarios,
        )
        written.append(out)
    return written


def baselines_stage(base: Params, ablation: AblationConfig) -> list[Path]:
    """Fly every ablation baseline over every test set the ablation's runs are tested on."""
    from cdr.learn.evaluation import evaluate_policy
    from cdr.sim.scenarios import dataset_path

    written = []
    for policy in ablation.baselines:
        for k in ablation.baseline_tests():
            out = baseline_dir(ablation, policy) / f"test_{k}.json"
            evaluate_policy(
                policy,
                dataset_path(base.generate.out_dir, "test", k),
                out,
                base,
                limit=ablation.test_scenarios,
            )
            written.append(out)
    return written


def select_stage(ablation: AblationConfig, base: Params) -> dict[str, Any]:
    """Write the ``best`` preset from the single-departure results; return it.

    ``base`` is the study's params that the configs extend (``ablation.params``, or the file
    that ``cdr ablation select --params`` names: the one every other ablation stage reads).
    """
    window = base.train.rolling_window
    results = {
        name: config_results(ablation, name, d.model, window)
        for name, d in ablation.configs.items()
    }
    best = select_best(base, ablation, results)
    write_best(ablation, best)
    return best


def training_curves(ablation: AblationConfig, names: Iterable[str], window: int) -> pd.DataFrame:
    """Return the rolling success rate of every run of ``names``, one row per episode.

    ``window`` is the rolling window (``train.rolling_window``).
    """
    parts = []
    for name in names:
        model = departure(ablation, name).model
        for n, seed in ablation.runs_of(name):
            path = runs_dir(ablation, name) / run_label(model, n, seed) / EPISODES
            curve = training_curve(read_episodes(path), window)
            curve["config"], curve["model"], curve["n_intruders"], curve["seed"] = (
                name,
                model,
                n,
                seed,
            )
            parts.append(curve)
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()
