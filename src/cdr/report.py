"""``reports/README.md`` from the pipeline's outputs: what was run, the results, the paper's claims.

Every number in the report is read from a file the pipeline wrote; none is typed in here. The
inputs, any of which may be missing (that part of the report then says "not run"):

| Input                                      | Written by       | Read by                       |
|--------------------------------------------|------------------|-------------------------------|
| `<runs>/<model>_<k>_s<seed>/summary.json`  | `cdr train`      | :func:`load_run_summaries`    |
| `<runs>/<model>_<k>_s<seed>/episodes.csv`  | `cdr train`      | :func:`load_training_curves`  |
| `<metrics>/<label>/test_<k>.json`          | `cdr evaluate`   | :func:`load_test_metrics`     |
| tuned parameters (a YAML file or folder)   | the tune stage   | :func:`load_tuned`            |
| `<tune>/<model>.json`                      | the tune stage   | :func:`load_tuning_summaries` |
| `<figures>/*.png`, `*.gif`                 | the plots stage  | :func:`figures_section`       |

The report is deterministic: rows are sorted, floats have fixed formats and nothing depends on
the clock, so two builds from the same files give the same bytes.

How results are aggregated and compared:

* A learned agent is tested on every test set; its *own* test set is the one with as many
  intruders as it was trained on. Over the seeds of one (model, intruder count) the report gives
  the mean, the standard deviation, and the range ``[lowest lower bound, highest upper bound]``
  of the seeds' 95% bootstrap intervals (the *seed envelope*).
* Two policies are compared on a rate by their intervals (a learned agent's seed envelope, a
  baseline's bootstrap interval): **better** if the first lies entirely above the second,
  **worse** if entirely below, otherwise **not distinguishable** (:func:`compare_intervals`).
* A training curve is the rolling success rate (or CRR) over the last ``train.rolling_window``
  episodes, defined once a full window has been flown, averaged over seeds on the episodes that
  every seed reached (:func:`seed_mean_curve`).
"""

from __future__ import annotations

import itertools
import json
import math
import os
import re
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd
import yaml

from cdr import evaluation
from cdr.atomic import write_text
from cdr.baselines import BASELINES
from cdr.config import AgentConfig, Params
from cdr.evaluation import LEARNED, STATISTICS

Verdict = Literal["reproduced", "not reproduced", "not tested"]
Comparison = Literal["better", "worse", "not distinguishable"]

#: A rate "converges to 100%" (paper section 5) when it reaches this and stays there.
CONVERGED = 0.95
#: A timing claim ("after about N episodes") holds when the curve converges by this many times N.
EPISODE_TOLERANCE = 1.5
#: Episodes to convergence that the paper reports (section 5, figures 3 and 4).
PAPER_SUCCESS_EPISODES_1_INTRUDER = 1000
PAPER_CRR_EPISODES_1_INTRUDER = 1500
#: Length of the paper's training curves: its figures 3-5 span about 1000-2000 episodes.
PAPER_TRAINING_EPISODES = 2000
#: Intruder counts of the paper's scenarios.
PAPER_INTRUDERS = (1, 2, 3, 4)
#: The paper's figure 5, read per intruder count: CNN-DQN vs MLP-DQN on success rate.
PAPER_CNN_VS_MLP: dict[int, Comparison] = {
    1: "better",
    2: "better",
    3: "not distinguishable",
    4: "worse",
}
#: Baselines the learned agents are judged against.
REFERENCE_BASELINES = ("mvp", "mvp_turn")
#: Rolling sums carry rounding error; a rate within this of a threshold counts as reaching it.
_TOLERANCE = 1e-9

#: Columns of the results table: statistic, header, decimals.
RESULT_COLUMNS = (
    ("success_rate", "Success rate", 3),
    ("crr", "CRR", 3),
    ("collision_rate", "Collision rate", 3),
    ("los_per_episode", "LoS / episode", 3),
    ("extra_path_pct", "Extra path %", 1),
    ("heading_changes_per_episode", "Heading changes / episode", 2),
)
#: Table 1 of the paper: the AgentConfig fields it gives, with their symbols, in its order.
TABLE1 = (
    ("learning_rate", "α, learning rate"),
    ("gamma", "γ, discount factor"),
    ("eps0", "ϵ0, initial ϵ"),
    ("eps_min", "ϵmin, minimum ϵ"),
    ("eps_decay", "ϵdecay, decay of ϵ"),
    ("adam_beta1", "β1, Adam's 1st moment decay"),
    ("adam_beta2", "β2, Adam's 2nd moment decay"),
)
#: Figures the plots stage draws, in report order, with what each shows.
FIGURES = (
    (
        "figure3_success_rate.png",
        "Rolling success rate during training, one curve per intruder count (paper Fig. 3).",
    ),
    ("figure4_crr.png", "Rolling CRR during training with one intruder (paper Fig. 4)."),
    (
        "figure4_crr_panels.png",
        "Rolling CRR during training for every intruder count (paper Fig. 4, extended to 1-4 "
        "intruders).",
    ),
    (
        "figure5_cnn_vs_mlp.png",
        "Rolling success rate of CNN-DQN and MLP-DQN during training, per intruder count "
        "(paper Fig. 5).",
    ),
    (
        "figure6_trajectories.png",
        "Trajectories flown by CNN-DQN and MLP-DQN with 2 and 3 intruders (paper Fig. 6).",
    ),
    (
        "test_success_crr.png",
        "Test-set success rate and CRR with 95% intervals, every policy and intruder count "
        "(beyond the paper, which reports training curves only).",
    ),
    (
        "generalization.png",
        "Test success rate of agents trained on k intruders and tested on k' (beyond the paper).",
    ),
    ("episode_cnn.gif", "One test episode flown by CNN-DQN, animated (beyond the paper)."),
    ("episode_mlp.gif", "One test episode flown by MLP-DQN, animated (beyond the paper)."),
)
_FIGURE_SUFFIXES = (".png", ".gif")
_RUN_LABEL = re.compile(r"^(?P<model>[a-z]+)_(?P<k>\d+)_s(?P<seed>\d+)$")
NOT_RUN = "Not run"


@dataclass(frozen=True)
class Claim:
    """One claim of the paper next to what this study measured."""

    statement: str
    """The claim, quoted or closely paraphrased, with where the paper makes it."""
    measured: str
    """What this study measured, with the numbers."""
    verdict: Verdict
    """``reproduced``, ``not reproduced`` or ``not tested``."""
    rule: str
    """How the verdict follows from the measurement."""
    title: str = ""
    """A few words naming the claim (the report's heading)."""


# --------------------------------------------------------------------------------------------
# Formatting
# --------------------------------------------------------------------------------------------


def _is_missing(value: Any) -> bool:
    return value is None or (isinstance(value, float | np.floating) and math.isnan(value))


def fmt(value: Any, digits: int = 3) -> str:
    """Return ``value`` with ``digits`` decimals, or ``n/a`` when it is missing or NaN."""
    return "n/a" if _is_missing(value) else f"{float(value):.{digits}f}"


def fmt_ci(value: Any, low: Any, high: Any, digits: int = 3, spread: Any = None) -> str:
    """Return ``0.953 [0.940, 0.965]``, or ``0.953 ± 0.012 [0.930, 0.970]`` with a spread."""
    text = fmt(value, digits)
    if not _is_missing(spread):
        text += f" ± {fmt(spread, digits)}"
    if not (_is_missing(low) and _is_missing(high)):
        text += f" [{fmt(low, digits)}, {fmt(high, digits)}]"
    return text


def _fmt_param(value: Any) -> str:
    if value is None:
        return "–"
    if isinstance(value, bool) or not isinstance(value, float):
        return str(value)
    return f"{value:.6g}"


def _fmt_duration(seconds: float) -> str:
    hours, minutes = divmod(round(seconds / 60), 60)
    return f"{hours} h {minutes:02d} min ({seconds:,.0f} s)"


def _markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def _ints(values: Sequence[Any]) -> str:
    return ", ".join(str(v) for v in sorted({int(v) for v in values}))


def _not_run(what: str) -> str:
    return f"_{NOT_RUN}: {what}._"


def _policy_order(policy: str) -> tuple[int, str]:
    order = (*LEARNED, *BASELINES)
    return (order.index(policy), "") if policy in order else (len(order), policy)


# --------------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------------


def _read_json(path: Path) -> dict[str, Any] | None:
    """Return the JSON object in ``path``, or None (with a warning) if it is not one."""
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        warnings.warn(f"report: skipping {path}: {err}", stacklevel=3)
        return None
    if not isinstance(data, dict):
        warnings.warn(f"report: skipping {path}: expected a JSON object", stacklevel=3)
        return None
    return data


def _number(value: Any) -> float:
    """Return ``value`` as a float; null and non-numbers are NaN."""
    if isinstance(value, bool):
        return float(value)
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def parse_run_label(label: str) -> tuple[str, int, int] | None:
    """Return ``(model, intruders, seed)`` of a run directory name like ``cnn_2_s0``, else None."""
    match = _RUN_LABEL.match(label)
    if match is None:
        return None
    return match["model"], int(match["k"]), int(match["seed"])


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


def _run_dirs(runs_dir: Path) -> list[Path]:
    """Return the finished run directories (those with a ``summary.json``), sorted by name."""
    if not runs_dir.is_dir():
        return []
    return sorted(p for p in runs_dir.iterdir() if (p / "summary.json").is_file())


def load_run_summaries(runs_dir: str | Path) -> pd.DataFrame:
    """Return one row per finished training run, columns :data:`SUMMARY_COLUMNS`.

    Model, intruders and seed come from ``summary.json``, or from the directory name when the
    file lacks them; runs without a ``summary.json`` (unfinished) are left out.
    """
    rows = []
    for run in _run_dirs(Path(runs_dir)):
        data = _read_json(run / "summary.json")
        if data is None:
            continue
        parsed = parse_run_label(run.name)
        model = data.get("model") or (parsed[0] if parsed else None)
        k = data.get("n_intruders", parsed[1] if parsed else None)
        seed = data.get("seed", parsed[2] if parsed else None)
        if model is None or k is None or seed is None:
            warnings.warn(f"report: skipping {run}: no model, intruders or seed", stacklevel=2)
            continue
        final = data.get("final_val") or {}
        rows.append(
            {
                "run": run.name,
                "model": str(model),
                "n_intruders": int(k),
                "seed": int(seed),
                "preset": str(data.get("preset", "")),
                "episodes_trained": _number(data.get("episodes_trained")),
                "timesteps_trained": _number(data.get("timesteps_trained")),
                "train_seconds": _number(data.get("train_seconds")),
                "val_success_rate": _number(final.get("success_rate")),
                "val_crr": _number(final.get("crr")),
            }
        )
    frame = pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))
    return frame.sort_values(["model", "n_intruders", "seed"], ignore_index=True)


def rolling_rates(episodes: pd.DataFrame, window: int) -> pd.DataFrame:
    """Return ``episode, success_rate, crr``: rates over the last ``window`` episodes.

    As :class:`cdr.agents.callbacks.EpisodeRecorder` computes them (the CRR is a ratio of
    sums over the window), but defined only once a full window has been flown (NaN before).
    """
    if window < 1:
        raise ValueError(f"window must be >= 1, got {window}")
    if "episode" in episodes.columns:
        episode = episodes["episode"].astype(int).to_numpy()
    else:
        episode = np.arange(1, len(episodes) + 1)
    success = episodes["success"].astype(float)
    resolved = episodes["resolved_conflicts"].astype(float).rolling(window, window).sum()
    nominal = episodes["nominal_conflicts"].astype(float).rolling(window, window).sum()
    return pd.DataFrame(
        {
            "episode": episode,
            "success": success.to_numpy(),
            "success_rate": success.rolling(window, window).mean().to_numpy(),
            "crr": (resolved / nominal.where(nominal > 0)).to_numpy(),
        }
    )


#: Columns of :func:`load_training_curves`.
CURVE_COLUMNS = ("model", "n_intruders", "seed", "episode", "success", "success_rate", "crr")


def load_training_curves(runs_dir: str | Path, window: int) -> pd.DataFrame:
    """Return the rolling training curves of every finished run, one row per episode.

    Columns :data:`CURVE_COLUMNS`; ``success`` is the episode's own outcome (0/1), the rates
    are those of :func:`rolling_rates` over ``window`` episodes.
    """
    frames = []
    needed = {"success", "nominal_conflicts", "resolved_conflicts"}
    summaries = load_run_summaries(runs_dir).set_index("run")
    for run in _run_dirs(Path(runs_dir)):
        path = run / "episodes.csv"
        if run.name not in summaries.index or not path.is_file():
            continue
        try:
            episodes = pd.read_csv(path)
        except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as err:
            warnings.warn(f"report: skipping {path}: {err}", stacklevel=2)
            continue
        if not needed <= set(episodes.columns) or episodes.empty:
            warnings.warn(f"report: skipping {path}: lacks {sorted(needed)}", stacklevel=2)
            continue
        curve = rolling_rates(episodes, window)
        info = summaries.loc[run.name]
        curve.insert(0, "seed", int(info["seed"]))
        curve.insert(0, "n_intruders", int(info["n_intruders"]))
        curve.insert(0, "model", info["model"])
        frames.append(curve)
    if not frames:
        return pd.DataFrame(columns=list(CURVE_COLUMNS))
    return pd.concat(frames, ignore_index=True)[list(CURVE_COLUMNS)]


#: Columns of :func:`load_test_metrics` besides the statistics and their intervals.
TEST_KEY_COLUMNS = ("label", "policy", "k", "train_intruders", "seed", "n_episodes")


def load_test_metrics(metrics_dir: str | Path) -> pd.DataFrame:
    """Return :func:`cdr.evaluation.load_test_metrics` in the report's terms and order.

    ``k`` is the test set's intruder count and ``seed`` the training seed (NaN for a
    baseline); rows are sorted by policy (learned agents, then baselines), training intruders,
    seed and ``k``.
    """
    frame = evaluation.load_test_metrics(metrics_dir).rename(
        columns={"n_intruders": "k", "train_seed": "seed"}
    )
    if frame.empty:
        return frame
    frame["_order"] = [_policy_order(p) for p in frame["policy"]]
    frame = frame.sort_values(["_order", "train_intruders", "seed", "k", "label"])
    return frame.drop(columns="_order").reset_index(drop=True)


def load_tuned(tuned_path: str | Path, models: Sequence[str] = LEARNED) -> dict[str, dict]:
    """Return ``{model: {AgentConfig field: tuned value}}`` from the tune stage's output.

    ``tuned_path`` is a YAML file holding one mapping per model (``cnn:`` / ``mlp:``) or one
    mapping shared by all ``models``, or a folder of ``<model>.yaml`` files. Missing or
    unreadable input gives an empty mapping.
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
            warnings.warn(f"report: skipping {file}: {err}", stacklevel=2)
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


def load_tuning_summaries(tune_dir: str | Path, models: Sequence[str] = LEARNED) -> dict:
    """Return ``{model: summary}`` for each ``<tune_dir>/<model>.json`` that exists."""
    root = Path(tune_dir)
    out = {}
    for model in models:
        path = root / f"{model}.json"
        data = _read_json(path) if path.is_file() else None
        if data is not None:
            out[model] = data
    return out


# --------------------------------------------------------------------------------------------
# Aggregation and comparison
# --------------------------------------------------------------------------------------------


def own_test_results(tests: pd.DataFrame) -> pd.DataFrame:
    """Return one row per (policy, k) on its own test set, aggregated over seeds.

    Learned agents count only on the test set with ``k == train_intruders``. For each statistic
    ``s``: ``s`` the mean over seeds, ``s_std`` their standard deviation (NaN for one seed),
    ``s_ci_low`` / ``s_ci_high`` the seed envelope (for a baseline: its own interval). Also
    ``n_seeds`` and ``n_episodes`` (test episodes per seed).
    """
    columns = ["policy", "k", "n_seeds", "n_episodes"]
    for s in STATISTICS:
        columns += [s, f"{s}_std", f"{s}_ci_low", f"{s}_ci_high"]
    if tests.empty:
        return pd.DataFrame(columns=columns)
    learned = tests["policy"].isin(LEARNED)
    own = tests[~learned | (tests["train_intruders"] == tests["k"])]
    rows = []
    for (policy, k), group in own.groupby(["policy", "k"], sort=False):
        row: dict[str, Any] = {
            "policy": policy,
            "k": int(k),
            "n_seeds": len(group),
            "n_episodes": group["n_episodes"].mean(),
        }
        for s in STATISTICS:
            row[s] = group[s].mean()
            row[f"{s}_std"] = group[s].std(ddof=1) if len(group) > 1 else math.nan
            row[f"{s}_ci_low"] = group[f"{s}_ci_low"].min()
            row[f"{s}_ci_high"] = group[f"{s}_ci_high"].max()
        rows.append(row)
    frame = pd.DataFrame(rows, columns=columns)
    frame["_order"] = [_policy_order(p) for p in frame["policy"]]
    return frame.sort_values(["_order", "k"]).drop(columns="_order").reset_index(drop=True)


def compare_intervals(
    a: tuple[float, float], b: tuple[float, float], higher_is_better: bool = True
) -> Comparison:
    """Return how interval ``a`` stands to interval ``b``.

    ``better`` if ``a`` lies entirely on the better side of ``b`` (above it, or below it when
    ``higher_is_better`` is False), ``worse`` if entirely on the other side, otherwise (also
    when a bound is NaN) ``not distinguishable``.
    """
    (a_low, a_high), (b_low, b_high) = a, b
    if not higher_is_better:
        (a_low, a_high), (b_low, b_high) = (-a_high, -a_low), (-b_high, -b_low)
    if a_low > b_high:
        return "better"
    if a_high < b_low:
        return "worse"
    return "not distinguishable"


def _interval(row: Mapping[str, Any], stat: str) -> tuple[float, float]:
    return float(row[f"{stat}_ci_low"]), float(row[f"{stat}_ci_high"])


def _row_text(row: Mapping[str, Any], stat: str, digits: int = 3) -> str:
    return fmt_ci(row[stat], row[f"{stat}_ci_low"], row[f"{stat}_ci_high"], digits)


def _lookup(own: pd.DataFrame, policy: str, k: int) -> pd.Series | None:
    hit = own[(own["policy"] == policy) & (own["k"] == k)]
    return None if hit.empty else hit.iloc[0]


def seed_mean_curve(curves: pd.DataFrame, model: str, n_intruders: int) -> pd.DataFrame:
    """Return ``episode, success_rate, crr, n_seeds``: the rolling curves averaged over seeds.

    Only episodes that every seed reached are kept, so each point averages the same runs.
    """
    columns = ["episode", "success_rate", "crr", "n_seeds"]
    sub = curves[(curves["model"] == model) & (curves["n_intruders"] == n_intruders)]
    if sub.empty:
        return pd.DataFrame(columns=columns)
    last = sub.groupby("seed")["episode"].max().min()
    sub = sub[sub["episode"] <= last]
    grouped = sub.groupby("episode")
    out = grouped[["success_rate", "crr"]].mean()
    out["n_seeds"] = grouped["seed"].nunique()
    return out.reset_index()[columns]


def convergence_episode(
    episodes: Sequence[int], rates: Sequence[float], threshold: float = CONVERGED
) -> int | None:
    """Return the first episode from which ``rates`` stay >= ``threshold`` to the end, or None.

    NaN (an undefined rate, e.g. before a full window) counts as below the threshold.
    """
    rates = np.asarray(rates, dtype=np.float64)
    if rates.size == 0:
        return None
    below = ~(rates >= threshold - _TOLERANCE)
    if below[-1]:
        return None
    failing = np.flatnonzero(below)
    start = 0 if failing.size == 0 else int(failing[-1]) + 1
    return int(np.asarray(episodes)[start])


def final_training_success(curves: pd.DataFrame, window: int) -> pd.DataFrame:
    """Return ``model, n_intruders, seed, episodes, final_success``: success of the last window.

    ``final_success`` is the fraction of successful episodes among each run's last ``window``
    episodes (all of them when the run is shorter).
    """
    columns = ["model", "n_intruders", "seed", "episodes", "final_success"]
    if curves.empty:
        return pd.DataFrame(columns=columns)
    rows = []
    for (model, k, seed), run in curves.groupby(["model", "n_intruders", "seed"]):
        run = run.sort_values("episode")
        rows.append(
            {
                "model": model,
                "n_intruders": int(k),
                "seed": int(seed),
                "episodes": int(run["episode"].max()),
                "final_success": float(run["success"].tail(window).mean()),
            }
        )
    return pd.DataFrame(rows, columns=columns)


# --------------------------------------------------------------------------------------------
# Sections
# --------------------------------------------------------------------------------------------


def provenance(root: str | Path | None = None) -> dict[str, str]:
    """Return the git commit (``git.commit``) and package versions (``version.<dist>``).

    Only fields that stay the same between two builds from the same checkout: no timestamps,
    and not ``git.dirty``, which writing the report itself can flip.
    """
    from cdr.tracking import run_tags

    tags = run_tags(root=None if root is None else Path(root))
    return {k: v for k, v in tags.items() if k == "git.commit" or k.startswith("version.")}


def header_section(
    params: Params, summaries: pd.DataFrame, profile: str, prov: Mapping[str, str]
) -> str:
    """Return the title and the "What was run" section."""
    cfg = params.train
    lines = [
        "# Reproduction report: CNN-DQN for airborne conflict detection and resolution",
        "",
        "Generated by `cdr.report.build_report` from the pipeline's outputs. Every number in this "
        "file is read from a file the pipeline wrote; none is typed in by hand.",
        "",
        "## What was run",
        "",
    ]
    expected = {(m, k, s) for m in cfg.models for k in cfg.intruders for s in cfg.seeds}
    found = set(zip(summaries["model"], summaries["n_intruders"], summaries["seed"], strict=True))
    missing = sorted(expected - found)
    presets = sorted(set(summaries["preset"]) - {""})
    rows = [
        ("Profile", f"`{profile}`"),
        ("Models", ", ".join(cfg.models)),
        ("Intruder counts", _ints(cfg.intruders)),
        ("Seeds", _ints(cfg.seeds)),
        ("Training budget", f"{_budget_text(cfg)} environment steps (decisions) per run"),
        ("Agent preset", f"`{cfg.preset}`"),
        ("Reward", _reward_text(params)),
        ("MLP-DQN observation", _positions_text(params)),
        ("Rolling window", f"{cfg.rolling_window} episodes (training curves)"),
        ("Test scenarios", _test_scenarios(params)),
    ]
    if summaries.empty:
        rows.append(("Training runs", f"{NOT_RUN} (no summary.json found)"))
    else:
        episodes = summaries["episodes_trained"].dropna()
        steps = summaries["timesteps_trained"].dropna()
        rows += [
            ("Training runs finished", f"{len(summaries)} of {len(expected)} in the matrix"),
            ("Presets of the runs", ", ".join(f"`{p}`" for p in presets) or "n/a"),
            ("Episodes trained per run", _range_text(episodes)),
            ("Steps trained per run", _range_text(steps)),
            ("Total training time", _fmt_duration(float(summaries["train_seconds"].sum()))),
        ]
    if missing:
        names = ", ".join(f"`{m}_{k}_s{s}`" for m, k, s in missing)
        rows.append(("Runs of the matrix not run", names))
    rows.append(("Git commit", f"`{prov.get('git.commit', 'unknown')}`"))
    versions = sorted((k.removeprefix("version."), v) for k, v in prov.items() if k != "git.commit")
    rows.append(("Packages", ", ".join(f"{name} {v}" for name, v in versions) or "n/a"))
    lines.append(_markdown_table(["", ""], [list(r) for r in rows]))
    return "\n".join(lines)


def _range_text(values: pd.Series) -> str:
    if values.empty:
        return "n/a"
    low, high = int(values.min()), int(values.max())
    return f"{low:,}" if low == high else f"{low:,} to {high:,}"


def _test_scenarios(params: Params) -> str:
    split = params.generate.splits.get("test")
    limit = params.evaluate.test_scenarios
    if split is None:
        return "n/a"
    count = split.count if limit is None else min(limit, split.count)
    return f"{count:,} per intruder count (test split, seed {split.seed})"


def results_table(tests: pd.DataFrame) -> str:
    """Return the markdown table of every policy on its own test set (see the module docstring)."""
    own = own_test_results(tests)
    if own.empty:
        return _not_run("no test metrics")
    header = ["Policy", "Intruders", "Seeds", "Test episodes", *(h for _, h, _ in RESULT_COLUMNS)]
    rows = []
    for _, r in own.iterrows():
        learned = r["policy"] in LEARNED
        cells = [
            f"`{r['policy']}`",
            str(r["k"]),
            str(r["n_seeds"]) if learned else "–",
            fmt(r["n_episodes"], 0),
        ]
        for stat, _, digits in RESULT_COLUMNS:
            spread = r[f"{stat}_std"] if learned else None
            cells.append(fmt_ci(r[stat], r[f"{stat}_ci_low"], r[f"{stat}_ci_high"], digits, spread))
        rows.append(cells)
    return _markdown_table(header, rows)


def per_run_table(tests: pd.DataFrame) -> str:
    """Return success rate and CRR of each learned run on its own test set, with its interval."""
    learned = tests[tests["policy"].isin(LEARNED) & (tests["train_intruders"] == tests["k"])]
    if learned.empty:
        return _not_run("no test metrics of trained runs")
    rows = [
        [f"`{r['label']}`", str(r["k"]), _row_text(r, "success_rate"), _row_text(r, "crr")]
        for _, r in learned.iterrows()
    ]
    return _markdown_table(["Run", "Intruders", "Success rate", "CRR"], rows)


def results_section(tests: pd.DataFrame) -> str:
    """Return the "Results" section: the table on own test sets, then the runs one by one."""
    return "\n".join(
        [
            "## Results on the test sets",
            "",
            "Each policy on its own test set (a learned agent: the test set with as many intruders "
            "as it was trained on). Learned agents: mean over seeds ± standard deviation over "
            "seeds, then [lowest, highest] bound of the seeds' 95% bootstrap intervals. Baselines: "
            "value [95% bootstrap interval]. Extra path % is over successful episodes; n/a: "
            "undefined on the data.",
            "",
            results_table(tests),
            "",
            "### Each trained run",
            "",
            per_run_table(tests),
        ]
    )


def _compared(verdict: Comparison) -> str:
    phrase = {"better": "better than", "worse": "worse than"}.get(
        verdict, "not distinguishable from"
    )
    return f"**{phrase}**"


def _intruders(k: int) -> str:
    return f"{k} intruder" if k == 1 else f"{k} intruders"


def baseline_verdicts(tests: pd.DataFrame) -> list[str]:
    """Return one sentence per (learned agent, intruders, baseline): success rate and CRR verdicts.

    Judged by :func:`compare_intervals` on the seed envelope and the baseline's interval.
    """
    own = own_test_results(tests)
    sentences = []
    for _, agent in own[own["policy"].isin(LEARNED)].iterrows():
        for baseline in REFERENCE_BASELINES:
            ref = _lookup(own, baseline, agent["k"])
            if ref is None:
                continue
            parts = []
            for stat, name in (("success_rate", "success rate"), ("crr", "CRR")):
                verdict = compare_intervals(_interval(agent, stat), _interval(ref, stat))
                parts.append(
                    f"{_compared(verdict)} `{baseline}` on {name} "
                    f"({_row_text(agent, stat)} vs {_row_text(ref, stat)})"
                )
            sentences.append(
                f"With {_intruders(agent['k'])}, `{agent['policy']}` is "
                + " and ".join(parts)
                + "."
            )
    return sentences


def verdicts_section(tests: pd.DataFrame) -> str:
    """Return the "Learned agents against the MVP baselines" section."""
    sentences = baseline_verdicts(tests)
    body = (
        "\n".join(f"- {s}" for s in sentences)
        if sentences
        else _not_run("needs test metrics of a learned agent and of `mvp` or `mvp_turn`")
    )
    return "\n".join(
        [
            "## Learned agents against the MVP baselines",
            "",
            "Rule: **better** when the learned agent's seed envelope of 95% intervals lies "
            "entirely above the baseline's 95% interval, **worse** when entirely below, "
            "**not distinguishable** when they overlap.",
            "",
            body,
        ]
    )


def generalization_table(tests: pd.DataFrame, model: str) -> str:
    """Return ``model``'s test success rate, trained on k (rows) and tested on k' (columns).

    Cells: mean over seeds ± standard deviation; the own test set (k = k') is in bold.
    """
    sub = tests[(tests["policy"] == model) & tests["train_intruders"].notna()]
    if sub.empty:
        return _not_run(f"no test metrics of `{model}`")
    test_ks = sorted(int(k) for k in sub["k"].unique())
    rows = []
    for train_k, group in sub.groupby("train_intruders"):
        cells = [f"trained on {int(train_k)}"]
        for k in test_ks:
            values = group.loc[group["k"] == k, "success_rate"]
            if values.empty:
                cells.append("–")
                continue
            spread = values.std(ddof=1) if len(values) > 1 else None
            text = fmt_ci(values.mean(), None, None, spread=spread)
            cells.append(f"**{text}**" if k == int(train_k) else text)
        rows.append(cells)
    return _markdown_table([f"`{model}`", *(f"tested on {k}" for k in test_ks)], rows)


def generalization_section(tests: pd.DataFrame) -> str:
    """Return the "Generalization" section: one train-k by test-k' matrix per learned model."""
    lines = [
        "## Generalization across intruder counts",
        "",
        "Test success rate (mean over seeds ± standard deviation) of agents trained with k "
        "intruders and tested with k'. The diagonal (bold) is the own test set.",
        "",
    ]
    for model in LEARNED:
        lines += [generalization_table(tests, model), ""]
    return "\n".join(lines).rstrip()


def hyperparameter_table(params: Params, tuned: Mapping[str, Mapping[str, Any]]) -> str:
    """Return Table 1 next to the ``paper`` preset of params.yaml and the tuned values.

    Rows: Table 1's parameters in its order, then the other searched ones, sorted. Table 1's
    column is :class:`cdr.config.AgentConfig`'s defaults, which are the paper's values.
    """
    table1 = AgentConfig()
    names = dict(TABLE1)
    searched = sorted({k for values in tuned.values() for k in values} - set(names))
    models = [m for m in LEARNED if m in tuned]
    header = ["Parameter", "Table 1", "`paper` preset (params.yaml)"]
    header += [f"tuned `{m}`" for m in models]
    rows = []
    for field in [*names, *searched]:
        paper = getattr(table1, field) if field in names else None
        cells = [
            f"`{field}` ({names[field]})" if field in names else f"`{field}`",
            _fmt_param(paper),
            _fmt_param(getattr(params.agent, field, None)),
        ]
        cells += [_fmt_param(tuned[m].get(field)) for m in models]
        rows.append(cells)
    return _markdown_table(header, rows)


def tuning_table(summaries: Mapping[str, Mapping[str, Any]]) -> str:
    """Return one row per tuned model: trials, complete, pruned, best objective, seconds."""
    if not summaries:
        return _not_run("no tuning summaries")
    rows = []
    for model in sorted(summaries, key=_policy_order):
        s = summaries[model]
        best = fmt(_number(s.get("best_trial")), 0)
        if s.get("best_origin"):
            best += f" ({s['best_origin']})"
        rows.append(
            [
                f"`{model}`",
                fmt(_number(s.get("n_trials")), 0),
                fmt(_number(s.get("n_complete")), 0),
                fmt(_number(s.get("n_pruned")), 0),
                best,
                fmt(_number(s.get("best_value")), 4),
                fmt(_number(s.get("paper_preset_value")), 4),
                fmt(_number(s.get("seconds")), 0),
            ]
        )
    header = [
        "Model",
        "Trials",
        "Complete",
        "Pruned",
        "Best trial",
        "Best objective",
        "Table 1's objective",
        "Seconds",
    ]
    return _markdown_table(header, rows)


def hyperparameters_section(
    params: Params,
    tuned: Mapping[str, Mapping[str, Any]],
    tuning: Mapping[str, Mapping[str, Any]],
) -> str:
    """Return the "Hyperparameters" section: the values table and the tuning summary."""
    note = (
        "The tuned columns list only the parameters the search changed; the others keep the "
        "preset's values."
        if tuned
        else _not_run("no tuned parameters")
    )
    return "\n".join(
        [
            "## Hyperparameters",
            "",
            f"Training used the `{params.train.preset}` preset. {note}",
            "",
            hyperparameter_table(params, tuned),
            "",
            "### Tuning",
            "",
            tuning_table(tuning),
            *_adjusted_notes(tuning),
        ]
    )


def _adjusted_notes(tuning: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """Return a note per model whose Table 1 trial had values moved onto the model's choices."""
    notes = []
    for model in sorted(tuning, key=_policy_order):
        adjusted = tuning[model].get("paper_preset_adjusted") or {}
        if adjusted:
            moved = ", ".join(f"`{k}` {was} -> {now}" for k, (was, now) in sorted(adjusted.items()))
            notes.append(
                f"`{model}`'s Table 1 trial ran with {moved}: the values outside Table 1 that "
                "are not among this model's search choices, which Optuna cannot run."
            )
    return ["", *notes] if notes else []


# --------------------------------------------------------------------------------------------
# Claims
# --------------------------------------------------------------------------------------------


def _episode_text(episode: int | None) -> str:
    return "never" if episode is None else f"episode {episode:,}"


def _converges_text(episode: int | None) -> str:
    return "never converges" if episode is None else f"converges at episode {episode:,}"


def _budget_note(last_episode: int) -> str:
    if last_episode >= PAPER_TRAINING_EPISODES:
        return ""
    return (
        f" This study's runs end at episode {last_episode:,}, before the ~"
        f"{PAPER_TRAINING_EPISODES:,} episodes of the paper's training curves."
    )


def _seed_mean(values: pd.Series) -> str:
    return f"{fmt(values.mean())} (seeds: {', '.join(fmt(v) for v in values)})"


def claim_success_converges(
    curves: pd.DataFrame,
    tests: pd.DataFrame,
    window: int,
    model: str = "cnn",
    threshold: float = CONVERGED,
) -> Claim:
    """Return the claim that the final success rate converges to 100% with 1-4 intruders."""
    title = "Success rate converges to 100% with 1-4 intruders"
    statement = (
        "In all scenarios (1-4 intruders) the final success rate converges to 100% "
        "(section 5, figure 3)."
    )
    rule = (
        f"Reproduced if, for every intruder count trained, both the final training success "
        f"(successful episodes among each run's last {window}, mean over seeds) and the test "
        f"success rate (mean over seeds) are >= {threshold:.2f}."
    )
    final = final_training_success(curves, window)
    final = final[final["model"] == model]
    own = own_test_results(tests)
    own = own[own["policy"] == model]
    ks = sorted({*final["n_intruders"], *own["k"]})
    if not ks:
        return Claim(
            statement,
            _not_run(f"no training curves or test metrics of `{model}`"),
            "not tested",
            rule,
            title,
        )
    parts, passed = [], True
    for k in ks:
        train = final.loc[final["n_intruders"] == k, "final_success"]
        test = own.loc[own["k"] == k, "success_rate"]
        train_text = _seed_mean(train) if not train.empty else "not run"
        test_text = fmt(test.iloc[0]) if not test.empty else "not run"
        parts.append(f"{_intruders(k)}: training {train_text}, test {test_text}")
        for values in (train, test):
            if not values.empty and not values.mean() >= threshold - _TOLERANCE:
                passed = False
    untested = sorted(set(PAPER_INTRUDERS) - set(ks))
    measured = f"`{model}`: " + "; ".join(parts) + "."
    if untested:
        measured += f" Not run with {_ints(untested)} intruders."
    if not final.empty:
        measured += _budget_note(int(final["episodes"].min()))
    return Claim(statement, measured, "reproduced" if passed else "not reproduced", rule, title)


def _timing_claim(
    curves: pd.DataFrame,
    model: str,
    k: int,
    column: str,
    paper_episodes: int,
    threshold: float,
) -> tuple[int | None, list[int | None], int, Verdict] | None:
    """Return (mean-curve episode, per-seed episodes, last common episode, verdict), or None."""
    mean = seed_mean_curve(curves, model, k)
    if mean.empty:
        return None
    episode = convergence_episode(mean["episode"], mean[column], threshold)
    sub = curves[(curves["model"] == model) & (curves["n_intruders"] == k)]
    per_seed = [
        convergence_episode(run["episode"], run[column], threshold)
        for _, run in sub.groupby("seed")
    ]
    last = int(mean["episode"].max())
    deadline = EPISODE_TOLERANCE * paper_episodes
    if episode is not None:
        verdict: Verdict = "reproduced" if episode <= deadline else "not reproduced"
    else:
        verdict = "not reproduced" if last >= deadline else "not tested"
    return episode, per_seed, last, verdict


def _timing_rule(name: str, window: int, threshold: float, paper_episodes: int) -> str:
    deadline = EPISODE_TOLERANCE * paper_episodes
    return (
        f"The rolling {name} (last {window} episodes, mean over seeds) converges at the first "
        f"episode from which it stays >= {threshold:.2f} to the end of training. Reproduced if "
        f"that happens by episode {deadline:,.0f} ({EPISODE_TOLERANCE:g} x the paper's "
        f"{paper_episodes:,}); not reproduced if later or never; not tested if the runs end "
        f"before episode {deadline:,.0f} without converging."
    )


def claim_crr_converges(
    curves: pd.DataFrame,
    tests: pd.DataFrame,
    window: int,
    model: str = "cnn",
    threshold: float = CONVERGED,
) -> Claim:
    """Return the claim that the CRR converges to 100% after ~1500 episodes with one intruder."""
    title = "CRR converges to 100% after ~1,500 episodes (1 intruder)"
    paper = PAPER_CRR_EPISODES_1_INTRUDER
    statement = (
        f"With one intruder the CRR converges to 100% after approximately {paper:,} training "
        "episodes (section 5, figure 4)."
    )
    rule = _timing_rule("CRR", window, threshold, paper) + (
        f" Where it was run, the test CRR (mean over seeds) must also be >= {threshold:.2f}."
    )
    timing = _timing_claim(curves, model, 1, "crr", paper, threshold)
    test = _lookup(own_test_results(tests), model, 1)
    test_text = "not run" if test is None else _row_text(test, "crr")
    if timing is None:
        measured = f"Training curves of `{model}` with 1 intruder: not run. Test CRR: {test_text}."
        return Claim(statement, measured, "not tested", rule, title)
    episode, per_seed, last, verdict = timing
    if verdict == "reproduced" and test is not None and not test["crr"] >= threshold - _TOLERANCE:
        verdict = "not reproduced"
    measured = (
        f"`{model}`, 1 intruder: the rolling CRR {_converges_text(episode)} "
        f"(seeds: {', '.join(_episode_text(e) for e in per_seed)}); test CRR {test_text}."
        + _budget_note(last)
    )
    return Claim(statement, measured, verdict, rule, title)


def claim_success_speed(
    curves: pd.DataFrame, window: int, model: str = "cnn", threshold: float = CONVERGED
) -> Claim:
    """Return the claim that the success rate converges at ~1000 episodes with one intruder."""
    title = "Success rate converges at ~1,000 episodes (1 intruder)"
    paper = PAPER_SUCCESS_EPISODES_1_INTRUDER
    statement = (
        f"With one intruder the model converges to the maximum success rate at about {paper:,} "
        "episodes (section 5, figure 3)."
    )
    rule = _timing_rule("success rate", window, threshold, paper)
    timing = _timing_claim(curves, model, 1, "success_rate", paper, threshold)
    if timing is None:
        return Claim(
            statement,
            _not_run(f"no training curves of `{model}`, 1 intruder"),
            "not tested",
            rule,
            title,
        )
    episode, per_seed, last, verdict = timing
    measured = (
        f"`{model}`, 1 intruder: the rolling success rate {_converges_text(episode)} "
        f"(seeds: {', '.join(_episode_text(e) for e in per_seed)})." + _budget_note(last)
    )
    return Claim(statement, measured, verdict, rule, title)


def claim_slower_with_more_intruders(
    curves: pd.DataFrame, window: int, model: str = "cnn", threshold: float = CONVERGED
) -> Claim:
    """Return the claim that learning is slower with more intruders."""
    title = "Learning is slower with more intruders"
    statement = "Learning is slower when the number of intruders increases (section 5, figure 3)."
    rule = (
        f"Per intruder count, the episode from which the rolling success rate (last {window} "
        f"episodes, mean over seeds) stays >= {threshold:.2f}. Reproduced if it does not "
        "decrease as the count grows (a count that never converges is the slowest) and at "
        "least one count converges; not tested with fewer than two counts or none converging."
    )
    sub = curves[curves["model"] == model]
    ks = sorted(int(k) for k in sub["n_intruders"].unique())
    found: dict[int, int | None] = {}
    lasts = []
    for k in ks:
        mean = seed_mean_curve(curves, model, k)
        found[k] = convergence_episode(mean["episode"], mean["success_rate"], threshold)
        lasts.append(int(mean["episode"].max()))
    if len(ks) < 2:
        return Claim(
            statement,
            _not_run(f"needs training curves of `{model}` for two counts"),
            "not tested",
            rule,
            title,
        )
    measured = (
        f"`{model}`: "
        + "; ".join(f"{_intruders(k)}: {_episode_text(found[k])}" for k in ks)
        + "."
        + _budget_note(min(lasts))
    )
    order = [math.inf if found[k] is None else found[k] for k in ks]
    if all(e == math.inf for e in order):
        return Claim(statement, measured, "not tested", rule, title)
    slower = all(a <= b for a, b in itertools.pairwise(order))
    return Claim(statement, measured, "reproduced" if slower else "not reproduced", rule, title)


def claim_cnn_vs_mlp(tests: pd.DataFrame) -> Claim:
    """Return the claim that CNN-DQN is ahead of MLP-DQN with 1-2 intruders, behind with 4."""
    title = "CNN-DQN ahead of MLP-DQN with 1-2 intruders, behind with 4"
    statement = (
        "CNN-DQN reaches higher success rates than MLP-DQN with 1 and 2 intruders, similar ones "
        "with 3 and lower ones with 4 (section 5, figure 5)."
    )
    expected = "; ".join(f"{k}: {v}" for k, v in PAPER_CNN_VS_MLP.items())
    rule = (
        f"Per intruder count, `cnn`'s seed envelope of 95% intervals on the test success rate "
        f"against `mlp`'s (better / worse / not distinguishable). Reproduced if every count "
        f"tested gives the paper's ordering ({expected}). The paper compares training curves; "
        "this compares the trained agents on the test sets."
    )
    return _cnn_vs_mlp_claim(
        tests,
        "success_rate",
        PAPER_CNN_VS_MLP.items(),
        statement,
        rule,
        title,
        higher_is_better=True,
        digits=3,
        wording={},
    )


def claim_fewer_turns(tests: pd.DataFrame) -> Claim:
    """Return the claim that CNN-DQN's trajectories turn less than MLP-DQN's with 2 intruders."""
    title = "CNN-DQN turns less than MLP-DQN with 2 intruders"
    statement = (
        "With 2 intruders the CNN-DQN's trajectories have fewer turns than MLP-DQN's; with 3 "
        "they are very close (section 5, figure 6, one scenario each)."
    )
    rule = (
        "Heading changes per test episode, `cnn`'s seed envelope of 95% intervals against "
        "`mlp`'s: reproduced if entirely below with 2 intruders and overlapping with 3 "
        "(each count that was tested)."
    )
    return _cnn_vs_mlp_claim(
        tests,
        "heading_changes_per_episode",
        ((2, "better"), (3, "not distinguishable")),
        statement,
        rule,
        title,
        higher_is_better=False,
        digits=2,
        wording={"better": "fewer turns", "worse": "more turns"},
    )


def _cnn_vs_mlp_claim(
    tests: pd.DataFrame,
    stat: str,
    expected: Iterable[tuple[int, Comparison]],
    statement: str,
    rule: str,
    title: str,
    higher_is_better: bool,
    digits: int,
    wording: dict[str, str],
) -> Claim:
    """Return a claim that compares ``cnn`` with ``mlp`` on ``stat`` per intruder count."""
    own = own_test_results(tests)
    parts, matches = [], []
    for k, paper in expected:
        cnn, mlp = _lookup(own, "cnn", k), _lookup(own, "mlp", k)
        if cnn is None or mlp is None:
            continue
        verdict = compare_intervals(
            _interval(cnn, stat), _interval(mlp, stat), higher_is_better=higher_is_better
        )
        matches.append(verdict == paper)
        shown = wording.get(verdict, verdict)
        note = "" if wording else f" (paper: {paper})"
        parts.append(
            f"{_intruders(k)}: cnn {_row_text(cnn, stat, digits)} vs mlp "
            f"{_row_text(mlp, stat, digits)}: {shown}{note}"
        )
    if not parts:
        return Claim(
            statement, _not_run("needs test metrics of `cnn` and `mlp`"), "not tested", rule, title
        )
    verdict: Verdict = "reproduced" if all(matches) else "not reproduced"
    return Claim(statement, "; ".join(parts) + ".", verdict, rule, title)


def paper_claims(curves: pd.DataFrame, tests: pd.DataFrame, window: int) -> list[Claim]:
    """Return the paper's section-5 claims, each with this study's measurement and verdict."""
    return [
        claim_success_converges(curves, tests, window),
        claim_crr_converges(curves, tests, window),
        claim_success_speed(curves, window),
        claim_slower_with_more_intruders(curves, window),
        claim_cnn_vs_mlp(tests),
        claim_fewer_turns(tests),
    ]


def _reward_text(params: Params) -> str:
    """Return the reward's settings in one line (the README explains each term)."""
    r, w = params.env.reward, params.env.world
    text = (
        f"proximity {r.proximity_weight:g} x (d_critical - d) / d_critical within "
        f"{w.d_critical_px:g} px (d: the {'smallest' if r.proximity_distance == 'min' else 'end'}"
        f" separation of the decision), collision {r.collision:g}, out of bounds "
        f"{r.out_of_bounds:g}, target +{r.target:g}, time -{r.time_penalty:g} per late decision"
    )
    if r.progress_weight:
        text += f", progress shaping {r.progress_weight:g} per decision flown (not in the paper)"
    if r.loss_of_separation:
        text += f", {r.loss_of_separation:g} per loss of separation (not in the paper)"
    return text


def _positions_text(params: Params) -> str:
    """Return what the MLP-DQN's positions observation holds."""
    if params.env.observation.positions_frame == "relative":
        return (
            "own x-y, then the target's and intruders' offsets from the ownship, over the last "
            f"{params.env.observation.n_frames} decisions (not the paper's absolute positions)"
        )
    return (
        "x-y positions of the ownship, target and intruders over the last "
        f"{params.env.observation.n_frames} decisions (the paper's, plus the target)"
    )


def _budget_text(cfg: Any) -> str:
    """Return the training budget: one number, or one per model."""
    if isinstance(cfg.timesteps, dict):
        return ", ".join(f"{cfg.timesteps[m]:,} ({m})" for m in cfg.models)
    return f"{cfg.timesteps:,}"


def claims_section(claims: Sequence[Claim], params: Params) -> str:
    """Return the "The paper's claims" section: a summary table, then each claim in full."""
    lines = [
        "## The paper's claims",
        "",
        f"The paper's training curves run to about {PAPER_TRAINING_EPISODES:,} episodes; this "
        f"study's budget is {_budget_text(params.train)} steps per run (see What was run). A rate "
        f"counts as converged to 100% at >= {CONVERGED:.2f}.",
        "",
        _markdown_table(
            ["#", "Claim", "Verdict"],
            [[str(i), c.statement, f"**{c.verdict}**"] for i, c in enumerate(claims, 1)],
        ),
    ]
    for i, c in enumerate(claims, 1):
        lines += [
            "",
            f"### {i}. {c.title}: {c.verdict}" if c.title else f"### {i}. {c.verdict}",
            "",
            f"- Paper: {c.statement}",
            f"- Measured: {c.measured}",
            f"- Rule: {c.rule}",
        ]
    return "\n".join(lines)


def figures_section(figures_dir: str | Path, report_dir: str | Path) -> str:
    """Return the "Figures" section: the figures that exist, linked relative to ``report_dir``."""
    root = Path(figures_dir)
    known = dict(FIGURES)
    present = sorted(p.name for p in root.iterdir()) if root.is_dir() else []
    present = [n for n in present if n.endswith(_FIGURE_SUFFIXES) and (root / n).is_file()]
    ordered = [n for n, _ in FIGURES if n in present] + [n for n in present if n not in known]
    lines = ["## Figures", ""]
    if not ordered:
        lines.append(_not_run(f"no figures in `{root.as_posix()}`"))
    for name in ordered:
        link = Path(os.path.relpath(root / name, Path(report_dir))).as_posix()
        caption = known.get(name, "A figure this report has no caption for.")
        lines += [f"![{Path(name).stem}]({link})", "", f"_`{name}`: {caption}_", ""]
    return "\n".join(lines).rstrip()


def footer_section(inputs: Mapping[str, str | Path], profile: str) -> str:
    """Return the "How to regenerate" footer naming the report's inputs."""
    listed = "\n".join(f"- {what}: `{Path(p).as_posix()}`" for what, p in inputs.items())
    return "\n".join(
        [
            "## How to regenerate",
            "",
            "`make repro` (sets up the environment, then runs `dvc repro`), or `dvc repro` in a "
            f"ready environment. This file is rebuilt from the parameters of profile `{profile}` "
            "and:",
            "",
            listed,
            "",
            "Every number in this file comes from the pipeline's outputs; none is written by hand.",
        ]
    )


def build_report(
    params: Params,
    runs_dir: Path,
    metrics_dir: Path,
    figures_dir: Path,
    tuned_path: Path,
    tune_dir: Path,
    out: Path,
    profile: str = "default",
) -> Path:
    """Write the study's report (``reports/README.md``) atomically from its inputs; return ``out``.

    Any input may be missing: its section then says "Not run". See the module docstring.
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    window = params.train.rolling_window
    summaries = load_run_summaries(runs_dir)
    curves = load_training_curves(runs_dir, window)
    tests = load_test_metrics(metrics_dir)
    tuned = load_tuned(tuned_path)
    tuning = load_tuning_summaries(tune_dir)
    sections = [
        header_section(params, summaries, profile, provenance(out.parent)),
        results_section(tests),
        verdicts_section(tests),
        generalization_section(tests),
        hyperparameters_section(params, tuned, tuning),
        claims_section(paper_claims(curves, tests, window), params),
        figures_section(figures_dir, out.parent),
        footer_section(
            {
                "Training runs": runs_dir,
                "Test metrics": metrics_dir,
                "Tuned parameters": tuned_path,
                "Tuning summaries": tune_dir,
                "Figures": figures_dir,
            },
            profile,
        ),
    ]
    return write_text(out, "\n\n".join(sections) + "\n")
