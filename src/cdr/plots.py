"""Figures: the paper's figures 3 to 6 from the training runs and test sets, and two of our own.

One function per figure. Each reads what the earlier stages wrote, draws a matplotlib
:class:`~matplotlib.figure.Figure` (never pyplot, so importing this module changes no backend
and leaves no figure open) in seaborn's style, saves it atomically and returns its path. A figure
whose inputs are all missing is skipped with a logged warning and ``None``: no empty picture is
written. The figures depend on their inputs only.

| File                       | Function                | What it shows                           |
|----------------------------|-------------------------|-----------------------------------------|
| `figure3_success_rate.png` | `figure3_success_rate`  | paper figure 3: training success rate,  |
|                            |                         | a line per intruder count               |
| `figure4_crr.png`          | `figure4_crr`           | paper figure 4: training CRR, 1 intruder|
| `figure4_crr_panels.png`   | `figure4_crr_panels`    | the same, a panel per intruder count    |
| `figure5_cnn_vs_mlp.png`   | `figure5_cnn_vs_mlp`    | paper figure 5: CNN-DQN vs MLP-DQN      |
| `figure6_trajectories.png` | `figure6_trajectories`  | paper figure 6: flown trajectories      |
| `test_success_crr.png`     | `figure_test_bars`      | test success rate and CRR per policy    |
| `generalization.png`       | `figure_generalization` | train-on-k, test-on-k' success rate     |
| `episode_{cnn,mlp}.gif`    | `episode_gif`           | one test episode, animated              |

Inputs (the layout of the other stages' outputs):

* training runs: ``<runs_dir>/<model>_<k>_s<seed>/episodes.csv`` (columns of
  :data:`cdr.agents.callbacks.EPISODE_COLUMNS`) and ``model_best.zip``;
* test evaluations: ``<metrics_dir>/<label>/test_<k>.json`` (:func:`cdr.evaluation.summarize`
  plus ``policy``, ``n_intruders``, ``train_intruders``, ``train_seed``), where ``label`` is a
  run directory's name (``cnn_2_s0``) or a baseline's (``mvp``);
* test scenarios: ``<generate.out_dir>/test_<k>.parquet``.

Training curves are recomputed from each episode's ``success``, ``resolved_conflicts`` and
``nominal_conflicts`` (:func:`rolling_success`, :func:`rolling_crr`), so the figures do not
depend on the rolling columns the run stored. Curves of several seeds are averaged episode by
episode over the episodes every seed reached, with a 95% Student-t confidence band of the mean
(no band with one seed).
"""

from __future__ import annotations

import contextlib
import logging
import math
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import seaborn as sns
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle
from PIL import Image
from scipy import stats

from cdr import geometry
from cdr.agents import load_model
from cdr.atomic import atomic_path
from cdr.baselines import BASELINES, Baseline, make_baseline
from cdr.config import EnvConfig, Params, TrainConfig, WorldConfig
from cdr.env import ConflictEnv, rendering
from cdr.env.conflict_env import ObservationMode
from cdr.evaluation import LEARNED, Predictor, load_test_metrics, run_episodes
from cdr.scenarios import (
    Scenario,
    ScenarioSet,
    dataset_path,
    intruder_exit_step,
    load_scenarios,
    nominal_encounters,
)

logger = logging.getLogger(__name__)

Policy = Baseline | Predictor

#: Output files of :func:`make_figures`, in the order they are drawn.
FIGURE3 = "figure3_success_rate.png"
FIGURE4 = "figure4_crr.png"
FIGURE4_PANELS = "figure4_crr_panels.png"
FIGURE5 = "figure5_cnn_vs_mlp.png"
FIGURE6 = "figure6_trajectories.png"
TEST_BARS = "test_success_crr.png"
GENERALIZATION = "generalization.png"
GIF_CNN = "episode_cnn.gif"
GIF_MLP = "episode_mlp.gif"
OUTPUTS = (
    FIGURE3,
    FIGURE4,
    FIGURE4_PANELS,
    FIGURE5,
    FIGURE6,
    TEST_BARS,
    GENERALIZATION,
    GIF_CNN,
    GIF_MLP,
)

#: Resolution of the saved PNGs (dots per inch).
DPI = 120
#: seaborn's style and context for every figure.
STYLE, CONTEXT = "whitegrid", "notebook"
#: Level of the confidence bands and intervals.
CONFIDENCE = 0.95
#: Episodes in the rolling rates unless told otherwise (the training callback's default).
DEFAULT_WINDOW = TrainConfig().rolling_window
#: The paper's figure 6 shows the 2- and 3-intruder scenarios.
SHOWCASE_INTRUDERS = (2, 3)
#: Size of the animated GIF's frames (px): half the canvas keeps an episode under 2 MB.
GIF_SIZE = (400, 300)
#: Names shown in titles and legends; other labels are shown as they are.
DISPLAY_NAMES = {
    "cnn": "CNN-DQN",
    "mlp": "MLP-DQN",
    "direct": "Direct",
    "mvp": "MVP",
    "mvp_turn": "MVP (±30° turns)",
}
#: Policies in the order of legends and bar groups, each with a fixed colour.
POLICY_ORDER = (*LEARNED, *BASELINES)
_PALETTE = sns.color_palette("colorblind", 10)
POLICY_COLORS = {name: _PALETTE[i] for i, name in enumerate(POLICY_ORDER)}

_RUN_NAME = re.compile(r"^(?P<model>[a-z]+)_(?P<k>\d+)_s(?P<seed>\d+)$")
_PANEL_LETTERS = "abcdefghijklmnopqrstuvwxyz"


def _rgb(color: tuple[int, int, int]) -> tuple[float, float, float]:
    r, g, b = color
    return r / 255, g / 255, b / 255


#: Figure 6 uses the colours of the environment's own rendering (:mod:`cdr.env.rendering`).
OWNSHIP_COLOR = _rgb(rendering.OWNSHIP)
INTRUDER_COLOR = _rgb(rendering.INTRUDER)
ZONE_COLOR = _rgb(rendering.ZONE)
TARGET_COLOR = _rgb(rendering.TARGET)


def display_name(label: str) -> str:
    """Return the name shown for a policy label (``cnn`` -> ``CNN-DQN``)."""
    return DISPLAY_NAMES.get(label, label)


def _intruders_label(k: int) -> str:
    return f"{k} intruder" if k == 1 else f"{k} intruders"


# --------------------------------------------------------------------------------------------
# Training curves
# --------------------------------------------------------------------------------------------


def _check_window(window: int) -> None:
    if isinstance(window, bool) or not isinstance(window, int | np.integer) or window < 1:
        raise ValueError(f"window must be a positive number of episodes, got {window!r}")


def rolling_success(episodes: pd.DataFrame, window: int) -> pd.Series:
    """Return the success rate (0 to 1) over the last ``window`` episodes, at every episode.

    The first ``window - 1`` episodes average the episodes so far, as the training callback does.
    """
    _check_window(window)
    rate = episodes["success"].astype(float).rolling(window, min_periods=1).mean()
    return rate.rename("success_rate")


def rolling_crr(episodes: pd.DataFrame, window: int) -> pd.Series:
    """Return the CRR over the last ``window`` episodes: sum resolved / sum nominal conflicts.

    NaN where the window holds no nominal conflict. Like the test CRR, a ratio of sums.
    """
    _check_window(window)
    resolved = episodes["resolved_conflicts"].astype(float).rolling(window, min_periods=1).sum()
    nominal = episodes["nominal_conflicts"].astype(float).rolling(window, min_periods=1).sum()
    return (resolved / nominal.where(nominal > 0)).rename("crr")


@dataclass(frozen=True)
class RunDir:
    """A training run directory ``<model>_<n_intruders>_s<seed>``."""

    model: str
    n_intruders: int
    seed: int
    path: Path


def find_runs(
    runs_dir: Path,
    models: Sequence[str],
    intruders: Sequence[int],
    seeds: Sequence[int] | None = None,
) -> list[RunDir]:
    """Return the run directories of ``models`` x ``intruders`` (x ``seeds``; None: any seed).

    Sorted by model (in the order given), intruder count, seed.
    """
    runs_dir = Path(runs_dir)
    if not runs_dir.is_dir():
        return []
    found = []
    for path in runs_dir.iterdir():
        m = _RUN_NAME.match(path.name)
        if m is None or not path.is_dir():
            continue
        run = RunDir(m["model"], int(m["k"]), int(m["seed"]), path)
        if run.model in models and run.n_intruders in intruders:
            if seeds is None or run.seed in seeds:
                found.append(run)
    order = {name: i for i, name in enumerate(models)}
    return sorted(found, key=lambda r: (order[r.model], r.n_intruders, r.seed))


def read_episodes(path: Path) -> pd.DataFrame:
    """Return a run's ``episodes.csv`` (the columns the figures need), sorted by episode.

    A last row cut short by a run still writing is dropped.
    """
    needed = ["episode", "success", "nominal_conflicts", "resolved_conflicts"]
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
    return df[needed].dropna().sort_values("episode", kind="stable").reset_index(drop=True)


def load_training_curves(
    runs_dir: Path,
    models: Sequence[str],
    intruders: Sequence[int],
    window: int = DEFAULT_WINDOW,
    seeds: Sequence[int] | None = None,
) -> pd.DataFrame:
    """Return the rolling success rate and CRR of every run found, one row per episode.

    Columns ``model, n_intruders, seed, episode, success_rate, crr`` (rates 0 to 1). Runs without
    an ``episodes.csv``, or with no episode yet, are left out.
    """
    columns = ["model", "n_intruders", "seed", "episode", "success_rate", "crr"]
    parts = []
    for run in find_runs(runs_dir, models, intruders, seeds):
        csv = run.path / "episodes.csv"
        if not csv.is_file():
            continue
        episodes = read_episodes(csv)
        if episodes.empty:
            continue
        parts.append(
            pd.DataFrame(
                {
                    "model": run.model,
                    "n_intruders": run.n_intruders,
                    "seed": run.seed,
                    "episode": episodes["episode"].astype(int),
                    "success_rate": rolling_success(episodes, window),
                    "crr": rolling_crr(episodes, window),
                }
            )
        )
    if not parts:
        return pd.DataFrame(columns=columns)
    return pd.concat(parts, ignore_index=True)[columns]


def seed_band(curves: pd.DataFrame, value: str, confidence: float = CONFIDENCE) -> pd.DataFrame:
    """Return the mean of ``value`` over seeds per episode and its Student-t confidence band.

    One row per ``(model, n_intruders, episode)`` with ``mean``, ``low``, ``high`` and
    ``n_seeds`` (the seeds with a defined value there). Only the episodes every seed of that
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


# --------------------------------------------------------------------------------------------
# Drawing helpers
# --------------------------------------------------------------------------------------------


@contextlib.contextmanager
def _styled() -> Iterator[None]:
    """Apply seaborn's style for the figure drawn inside, and only for it."""
    with sns.axes_style(STYLE), sns.plotting_context(CONTEXT):
        yield


def _save(fig: Figure, out_path: Path) -> Path:
    """Save ``fig`` as a PNG atomically (temporary file beside it, then rename); return the path."""
    out_path = Path(out_path)
    with atomic_path(out_path) as tmp:
        # No "Software" entry: the bytes depend on the figure, not on the matplotlib version.
        fig.savefig(tmp, format="png", dpi=DPI, bbox_inches="tight", metadata={"Software": None})
    return out_path


def _skip(figure: str, why: str) -> None:
    logger.warning("%s skipped: %s", figure, why)


def _grid(n: int) -> tuple[int, int]:
    """Return (rows, columns) of a panel grid for ``n`` panels: two columns from 2 on."""
    return (1, 1) if n <= 1 else (math.ceil(n / 2), 2)


def _panels(fig: Figure, n: int) -> list[Axes]:
    rows, cols = _grid(n)
    axes = fig.subplots(rows, cols, squeeze=False, sharex=False, sharey=True).ravel()
    for ax in axes[n:]:
        ax.set_visible(False)
    return list(axes[:n])


def _draw_curve(ax: Axes, band: pd.DataFrame, label: str, color: Any, **line: Any) -> None:
    """Draw a mean curve in percent and, where defined, its confidence band."""
    x = band["episode"].to_numpy(dtype=float)
    ax.plot(x, 100 * band["mean"].to_numpy(dtype=float), color=color, label=label, **line)
    low = band["low"].to_numpy(dtype=float)
    if np.isfinite(low).any():
        high = band["high"].to_numpy(dtype=float)
        ax.fill_between(
            x, 100 * np.clip(low, 0, 1), 100 * np.clip(high, 0, 1), color=color, alpha=0.2, lw=0
        )


def _rate_axes(ax: Axes, ylabel: str) -> None:
    ax.set_xlabel("training episode")
    ax.set_ylabel(ylabel)
    ax.set_ylim(-3, 103)
    ax.set_xlim(left=0)


def _band_note(band: pd.DataFrame, window: int) -> str:
    n = int(band["n_seeds"].max()) if not band.empty else 0
    spread = (
        f"mean over {n} seeds, band: {CONFIDENCE:.0%} confidence interval of the mean (Student t)"
        if n > 1
        else "one seed"
    )
    return f"Rolling rate over the last {window} episodes; {spread}."


def _note(fig: Figure, text: str) -> None:
    fig.text(0.5, -0.01, text, ha="center", va="top", fontsize="small", wrap=True)


def _curves_or_skip(
    figure: str,
    runs_dir: Path,
    models: Sequence[str],
    intruders: Sequence[int],
    window: int,
    seeds: Sequence[int] | None,
) -> pd.DataFrame | None:
    curves = load_training_curves(runs_dir, models, intruders, window, seeds)
    if curves.empty:
        _skip(
            figure,
            f"no episodes.csv under {runs_dir} for models {tuple(models)} and intruders "
            f"{tuple(intruders)}" + (f", seeds {tuple(seeds)}" if seeds is not None else ""),
        )
        return None
    return curves


# --------------------------------------------------------------------------------------------
# Figures 3 to 5: training curves
# --------------------------------------------------------------------------------------------


def figure3_success_rate(
    runs_dir: Path,
    models: Sequence[str] = ("cnn",),
    intruders: Sequence[int] = (1, 2, 3, 4),
    window: int = DEFAULT_WINDOW,
    seeds: Sequence[int] | None = None,
    *,
    out_path: Path,
) -> Path | None:
    """Return the path of the paper's figure 3: training success rate, a line per intruder count.

    Several ``models`` share the axes, told apart by line style.
    """
    curves = _curves_or_skip("figure 3", runs_dir, models, intruders, window, seeds)
    if curves is None:
        return None
    band = seed_band(curves, "success_rate")
    ks = sorted(band["n_intruders"].unique())
    colors = dict(zip(ks, sns.color_palette("viridis", len(ks)), strict=True))
    styles = dict(zip(models, ("-", "--", ":", "-."), strict=False))
    with _styled():
        fig = Figure(figsize=(7.5, 4.5), layout="constrained")
        ax = fig.subplots()
        for (model, k), b in band.groupby(["model", "n_intruders"], sort=False):
            label = _intruders_label(k)
            if len(models) > 1:
                label = f"{display_name(model)}, {label}"
            _draw_curve(ax, b, label, colors[k], linestyle=styles.get(model, "-"))
        _rate_axes(ax, "success rate (%)")
        names = " and ".join(display_name(m) for m in models)
        ax.set_title(f"Evolution of the success rate during training ({names})")
        ax.legend(title="scenario", loc="lower right")
        _note(fig, _band_note(band, window))
        return _save(fig, out_path)


def figure4_crr(
    runs_dir: Path,
    model: str = "cnn",
    n_intruders: int = 1,
    window: int = DEFAULT_WINDOW,
    seeds: Sequence[int] | None = None,
    *,
    out_path: Path,
) -> Path | None:
    """Return the path of the paper's figure 4: training CRR for one intruder count (1)."""
    curves = _curves_or_skip("figure 4", runs_dir, (model,), (n_intruders,), window, seeds)
    if curves is None:
        return None
    band = seed_band(curves, "crr")
    with _styled():
        fig = Figure(figsize=(7.5, 4.5), layout="constrained")
        ax = fig.subplots()
        _draw_curve(ax, band, display_name(model), POLICY_COLORS.get(model, _PALETTE[0]))
        _rate_axes(ax, "conflict resolution rate (%)")
        ax.set_title(
            f"Evolution of the conflict resolution rate for the {n_intruders}-intruder "
            f"scenario ({display_name(model)})"
        )
        _note(fig, _band_note(band, window))
        return _save(fig, out_path)


def figure4_crr_panels(
    runs_dir: Path,
    model: str = "cnn",
    intruders: Sequence[int] = (1, 2, 3, 4),
    window: int = DEFAULT_WINDOW,
    seeds: Sequence[int] | None = None,
    *,
    out_path: Path,
) -> Path | None:
    """Return the path of figure 4 for every intruder count: one panel each (2 x 2 for 1-4)."""
    curves = _curves_or_skip("figure 4 (panels)", runs_dir, (model,), intruders, window, seeds)
    if curves is None:
        return None
    band = seed_band(curves, "crr")
    ks = sorted(band["n_intruders"].unique())
    color = POLICY_COLORS.get(model, _PALETTE[0])
    with _styled():
        rows, cols = _grid(len(ks))
        fig = Figure(figsize=(5.5 * cols, 3.6 * rows), layout="constrained")
        for i, (ax, k) in enumerate(zip(_panels(fig, len(ks)), ks, strict=True)):
            _draw_curve(ax, band[band["n_intruders"] == k], display_name(model), color)
            _rate_axes(ax, "CRR (%)")
            ax.set_title(f"({_PANEL_LETTERS[i]}) {_intruders_label(k)}")
        fig.suptitle(
            f"Evolution of the conflict resolution rate during training ({display_name(model)})"
        )
        _note(fig, _band_note(band, window))
        return _save(fig, out_path)


def figure5_cnn_vs_mlp(
    runs_dir: Path,
    models: Sequence[str] = ("cnn", "mlp"),
    intruders: Sequence[int] = (1, 2, 3, 4),
    window: int = DEFAULT_WINDOW,
    seeds: Sequence[int] | None = None,
    *,
    out_path: Path,
) -> Path | None:
    """Return the path of the paper's figure 5: CNN-DQN vs MLP-DQN success rate, per count."""
    curves = _curves_or_skip("figure 5", runs_dir, models, intruders, window, seeds)
    if curves is None:
        return None
    band = seed_band(curves, "success_rate")
    ks = sorted(band["n_intruders"].unique())
    with _styled():
        rows, cols = _grid(len(ks))
        fig = Figure(figsize=(5.5 * cols, 3.6 * rows), layout="constrained")
        for i, (ax, k) in enumerate(zip(_panels(fig, len(ks)), ks, strict=True)):
            for model in models:
                b = band[(band["n_intruders"] == k) & (band["model"] == model)]
                if not b.empty:
                    color = POLICY_COLORS.get(model, _PALETTE[i % len(_PALETTE)])
                    _draw_curve(ax, b, display_name(model), color)
            _rate_axes(ax, "success rate (%)")
            ax.set_title(f"({_PANEL_LETTERS[i]}) {_intruders_label(k)}")
            ax.legend(loc="lower right")
        fig.suptitle("Success rate during training: " + " vs ".join(map(display_name, models)))
        _note(fig, _band_note(band, window))
        return _save(fig, out_path)


# --------------------------------------------------------------------------------------------
# Figure 6: trajectories
# --------------------------------------------------------------------------------------------


def observation_of(policy: Policy) -> ObservationMode:
    """Return the observation a policy reads: a baseline's ``positions`` (it reads the traffic
    anyway), an SB3 model's ``image`` for a ``(frames, H, W)`` space, else ``positions``."""
    if hasattr(policy, "act"):
        return "positions"
    space = getattr(policy, "observation_space", None)
    if space is None or space.shape is None:
        raise TypeError(
            f"policy must be a baseline (act) or an SB3 model (observation_space, predict), "
            f"got {type(policy).__name__}"
        )
    return "image" if len(space.shape) == 3 else "positions"


def pick_showcase_scenario(
    scenarios: ScenarioSet, world: WorldConfig, min_conflicts: int = 2
) -> int:
    """Return the index of the first scenario with at least ``min_conflicts`` nominal conflicts.

    Where none has that many, the first of those with the most nominal conflicts.
    """
    if len(scenarios) == 0:
        raise ValueError("scenarios is empty: no scenario to pick")
    counts = nominal_encounters(scenarios, world).conflict.sum(axis=1)
    enough = np.flatnonzero(counts >= min_conflicts)
    return int(enough[0]) if enough.size else int(np.argmax(counts))


def one_scenario(scenarios: ScenarioSet, index: int) -> ScenarioSet:
    """Return the set holding only scenario ``index`` of ``scenarios``."""
    if not -len(scenarios) <= index < len(scenarios):
        raise IndexError(f"scenario index {index} out of range for a set of {len(scenarios)}")
    index %= len(scenarios)
    return ScenarioSet(
        **{f.name: getattr(scenarios, f.name)[index : index + 1] for f in fields(scenarios)}
    )


@dataclass(frozen=True)
class ClosestApproach:
    """Where the ownship came closest to each intruder during an episode (arrays of ``M``)."""

    t: np.ndarray
    """Step of the closest approach (NaN: the two never flew at the same time)."""
    distance: np.ndarray
    """Separation then (px)."""
    own_xy: np.ndarray
    """``(M, 2)`` ownship position then (px)."""
    intruder_xy: np.ndarray
    """``(M, 2)`` intruder position then (px)."""


def intruder_position(scenario: Scenario, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """Return the intruders' positions ``(x, y)`` at step ``t``, on their straight tracks (px)."""
    vx, vy = geometry.heading_vector(scenario.intruder_heading_deg)
    vx, vy = vx * scenario.intruder_speed, vy * scenario.intruder_speed
    dt = np.asarray(t, dtype=np.float64) - scenario.intruder_spawn
    return scenario.intruder_x + vx * dt, scenario.intruder_y + vy * dt


def closest_approach(
    trajectory: np.ndarray, scenario: Scenario, world: WorldConfig
) -> ClosestApproach:
    """Return the ownship's exact closest approach to each intruder along a flown trajectory.

    ``trajectory`` is the ``(n, 3)`` array of ``(t, x, y)`` at decision boundaries
    (:class:`cdr.evaluation.EvaluationResult`); within a decision both aircraft fly straight, so
    the minimum over each segment is the closest point of approach clipped to the part of it
    during which the intruder is on the canvas (from its spawn to its exit step).
    """
    traj = np.asarray(trajectory, dtype=np.float64)
    m = scenario.n_intruders
    t_best = np.full(m, np.nan)
    d_best = np.full(m, np.nan)
    own = np.full((m, 2), np.nan)
    intr = np.full((m, 2), np.nan)
    if traj.shape[0] >= 2:
        t0, x0, y0 = traj[:-1, 0], traj[:-1, 1], traj[:-1, 2]
        dt = np.diff(traj[:, 0])
        with np.errstate(divide="ignore", invalid="ignore"):
            ovx = np.where(dt > 0, np.diff(traj[:, 1]) / dt, 0.0)
            ovy = np.where(dt > 0, np.diff(traj[:, 2]) / dt, 0.0)
        hx, hy = geometry.heading_vector(scenario.intruder_heading_deg)
        ivx, ivy = hx * scenario.intruder_speed, hy * scenario.intruder_speed
        spawn = scenario.intruder_spawn.astype(np.float64)
        gone = intruder_exit_step(scenario, world)
        ix, iy = intruder_position(scenario, t0[:, None])
        lo = np.maximum(spawn[None] - t0[:, None], 0.0)
        hi = np.minimum(gone[None] - t0[:, None], dt[:, None])
        tau, d = geometry.min_distance_on_interval(
            ix - x0[:, None],
            iy - y0[:, None],
            ivx[None] - ovx[:, None],
            ivy[None] - ovy[:, None],
            lo,
            hi,
        )
        seg = np.argmin(d, axis=0)
        cols = np.arange(m)
        ok = np.isfinite(d[seg, cols])
        t_at = t0[seg] + tau[seg, cols]
        t_best = np.where(ok, t_at, np.nan)
        d_best = np.where(ok, d[seg, cols], np.nan)
        own_x = x0[seg] + ovx[seg] * tau[seg, cols]
        own_y = y0[seg] + ovy[seg] * tau[seg, cols]
        own = np.where(ok[:, None], np.column_stack([own_x, own_y]), np.nan)
        px, py = intruder_position(scenario, t_at)
        intr = np.where(ok[:, None], np.column_stack([px, py]), np.nan)
    return ClosestApproach(t_best, d_best, own, intr)


def fly(
    policy: Policy, scenarios: ScenarioSet, index: int, env_config: EnvConfig
) -> tuple[np.ndarray, pd.Series]:
    """Return the ownship's ``(t, x, y)`` trajectory and the episode row of one flown scenario."""
    result = run_episodes(
        policy,
        one_scenario(scenarios, index),
        observation_of(policy),
        env_config,
        n_envs=1,
        record_trajectories=True,
    )
    return result.trajectories[0], result.episodes.iloc[0]


def _outcome(row: pd.Series) -> str:
    if row["success"]:
        end = "target reached"
    elif row["collision"]:
        end = "collision"
    elif row["out_of_bounds"]:
        end = "left the canvas"
    else:
        end = "timed out"
    nominal = int(row["nominal_conflicts"])
    return f"{end}, {int(row['resolved_conflicts'])}/{nominal} conflicts resolved"


def _draw_episode(ax: Axes, scenario: Scenario, trajectory: np.ndarray, world: WorldConfig) -> None:
    """Draw one flown episode on the canvas, in the paper's figure 6 manner."""
    t_end = float(trajectory[-1, 0])
    spawn = scenario.intruder_spawn.astype(np.float64)
    gone = intruder_exit_step(scenario, world)
    for i in range(scenario.n_intruders):
        # Solid while the episode ran, dotted afterwards until the intruder leaves the canvas.
        flown_until = min(max(t_end, spawn[i]), gone[i])
        for a, b, style in ((spawn[i], flown_until, "-"), (flown_until, gone[i], ":")):
            if b > a:
                xs, ys = intruder_position(scenario, np.array([a, b])[:, None])
                ax.plot(xs[:, i], ys[:, i], style, color=INTRUDER_COLOR, lw=1.8)
        # An arrowhead halfway along the track shows the direction of flight.
        mid = (spawn[i] + gone[i]) / 2
        xs, ys = intruder_position(scenario, np.array([mid - 1.0, mid])[:, None])
        ax.annotate(
            "",
            xy=(xs[1, i], ys[1, i]),
            xytext=(xs[0, i], ys[0, i]),
            arrowprops={
                "arrowstyle": "-|>",
                "color": INTRUDER_COLOR,
                "lw": 0,
                "mutation_scale": 14,
            },
        )
        ax.plot(
            scenario.intruder_x[i],
            scenario.intruder_y[i],
            "o",
            mfc="white",
            mec=INTRUDER_COLOR,
            mew=1.5,
            ms=5,
        )
    cpa = closest_approach(trajectory, scenario, world)
    for i in range(scenario.n_intruders):
        if np.isfinite(cpa.t[i]):
            cx, cy = cpa.intruder_xy[i]
            ax.add_patch(
                Circle((cx, cy), world.separation_px, fill=False, ec=ZONE_COLOR, lw=1.2, ls="--")
            )
            ax.plot(cx, cy, "o", color=INTRUDER_COLOR, ms=5)
            ax.plot(*cpa.own_xy[i], "o", mfc="none", mec=OWNSHIP_COLOR, ms=5)
    ax.plot(trajectory[:, 1], trajectory[:, 2], "-", color=OWNSHIP_COLOR, lw=2.2)
    ax.plot(trajectory[0, 1], trajectory[0, 2], "s", color=OWNSHIP_COLOR, ms=6)
    ax.plot(scenario.target_x, scenario.target_y, "x", color=TARGET_COLOR, ms=12, mew=3)
    ax.set_xlim(0, world.width)
    ax.set_ylim(0, world.height)
    ax.set_aspect("equal")
    ax.set_xlabel("x (px)")
    ax.set_ylabel("y (px)")


def _legend_handles() -> list[Line2D]:
    return [
        Line2D([], [], color=OWNSHIP_COLOR, lw=2.2, marker="s", label="ownship (from its start)"),
        Line2D(
            [],
            [],
            color=INTRUDER_COLOR,
            lw=1.8,
            marker="o",
            mfc="white",
            ms=5,
            label="intruders (from spawn)",
        ),
        Line2D([], [], color=INTRUDER_COLOR, lw=1.8, ls=":", label="intruders after the episode"),
        Line2D([], [], ls="none", marker="x", color=TARGET_COLOR, ms=10, mew=3, label="target"),
        Line2D(
            [],
            [],
            ls="--",
            color=ZONE_COLOR,
            marker="o",
            mfc=INTRUDER_COLOR,
            mec=INTRUDER_COLOR,
            label="intruder and its protected zone (radius R) at the closest approach",
        ),
        Line2D([], [], ls="none", marker="o", mfc="none", mec=OWNSHIP_COLOR, label="ownship then"),
    ]


def figure6_trajectories(
    policies: Mapping[str, Policy | Mapping[int, Policy]],
    scenarios: Mapping[int, ScenarioSet],
    params: Params,
    scenario_index: Mapping[int, int] | None = None,
    *,
    out_path: Path,
) -> Path | None:
    """Return the path of the paper's figure 6: trajectories flown on the same test scenarios.

    Columns are ``policies`` (label -> a policy for every row, or a mapping intruder count ->
    policy, e.g. the model trained on that count); rows are the ``scenarios`` sets (intruder
    count -> set), each flown on the scenario ``scenario_index[k]`` (default
    :func:`pick_showcase_scenario`). A policy missing for a row leaves its cell empty.
    """
    rows = sorted(k for k, s in scenarios.items() if s is not None and len(s) > 0)
    if not rows or not policies:
        _skip("figure 6", "no test scenarios" if not rows else "no policies")
        return None
    world = params.env.world
    index = {k: pick_showcase_scenario(scenarios[k], world) for k in rows}
    index.update({k: v for k, v in (scenario_index or {}).items() if k in index})
    labels = list(policies)
    with _styled():
        fig = Figure(figsize=(4.8 * len(labels), 4.6 * len(rows)), layout="constrained")
        axes = fig.subplots(len(rows), len(labels), squeeze=False)
        for r, k in enumerate(rows):
            scenario = scenarios[k][index[k]]
            for c, label in enumerate(labels):
                ax = axes[r, c]
                entry = policies[label]
                policy = entry.get(k) if isinstance(entry, Mapping) else entry
                head = f"({_PANEL_LETTERS[r]}) {display_name(label)}, {_intruders_label(k)}"
                if policy is None:
                    ax.set_axis_off()
                    ax.set_title(f"{head}\nno model")
                    continue
                trajectory, row = fly(policy, scenarios[k], index[k], params.env)
                _draw_episode(ax, scenario, trajectory, world)
                if r < len(rows) - 1:
                    ax.set_xlabel("")
                if c > 0:
                    ax.set_ylabel("")
                ax.set_title(f"{head}\n{_outcome(row)}", fontsize="medium")
        fig.legend(handles=_legend_handles(), loc="outside lower center", ncols=3, fontsize="small")
        fig.suptitle(
            "Trajectories on the same test scenarios\n"
            + "; ".join(
                f"({_PANEL_LETTERS[r]}) scenario {index[k]} of the {k}-intruder test set"
                for r, k in enumerate(rows)
            )
            + f"; R = {world.separation_px:g} px"
        )
        return _save(fig, out_path)


# --------------------------------------------------------------------------------------------
# Test-set figures
# --------------------------------------------------------------------------------------------


def own_count_summary(metrics: pd.DataFrame, stat: str) -> pd.DataFrame:
    """Return ``stat`` per policy and test intruder count: learned policies on their own count.

    Learned policies (trained on the count they are tested on) are averaged over seeds: ``mean``
    of the per-seed values, ``low`` / ``high`` the lowest and highest bound of the per-seed 95%
    bootstrap intervals (an envelope of test-set and seed variation). A baseline's row is its
    value and interval. Columns ``policy, n_intruders, mean, low, high, n``, in
    :data:`POLICY_ORDER`.
    """
    columns = ["policy", "n_intruders", "mean", "low", "high", "n"]
    if metrics.empty:
        return pd.DataFrame(columns=columns)
    learned = metrics["policy"].isin(LEARNED)
    own = learned & (metrics["train_intruders"] == metrics["n_intruders"])
    baseline = ~learned & metrics["train_intruders"].isna()
    rows = metrics[own | baseline]
    if rows.empty:
        return pd.DataFrame(columns=columns)
    out = (
        rows.groupby(["policy", "n_intruders"])
        .agg(
            mean=(stat, "mean"),
            low=(f"{stat}_ci_low", "min"),
            high=(f"{stat}_ci_high", "max"),
            n=(stat, "count"),
        )
        .reset_index()
    )
    rank = {p: i for i, p in enumerate(POLICY_ORDER)}
    out["_rank"] = out["policy"].map(lambda p: rank.get(p, len(rank)))
    return out.sort_values(["_rank", "policy", "n_intruders"])[columns].reset_index(drop=True)


def _bars(ax: Axes, summary: pd.DataFrame, ylabel: str) -> None:
    ks = sorted(summary["n_intruders"].unique())
    policies = list(dict.fromkeys(summary["policy"]))
    width = 0.8 / len(policies)
    for j, policy in enumerate(policies):
        s = summary[(summary["policy"] == policy) & summary["mean"].notna()]
        s = s.set_index("n_intruders").reindex(ks).dropna(subset=["mean"])
        if s.empty:
            continue
        x = (
            np.array([ks.index(k) for k in s.index], dtype=float)
            + (j - (len(policies) - 1) / 2) * width
        )
        mean = 100 * s["mean"].to_numpy(dtype=float)
        low = np.nan_to_num(mean - 100 * s["low"].to_numpy(dtype=float), nan=0.0).clip(min=0)
        high = np.nan_to_num(100 * s["high"].to_numpy(dtype=float) - mean, nan=0.0).clip(min=0)
        color = POLICY_COLORS.get(policy, _PALETTE[(len(POLICY_ORDER) + j) % len(_PALETTE)])
        ax.bar(x, mean, width, yerr=[low, high], capsize=3, color=color, label=display_name(policy))
    ax.set_xticks(range(len(ks)), [_intruders_label(k) for k in ks])
    ax.set_xlabel("intruders in the test set")
    ax.set_ylabel(ylabel)
    ax.set_ylim(0, 105)


def figure_test_bars(metrics_dir: Path, *, out_path: Path) -> Path | None:
    """Return the path of the test-set success rate and CRR of every policy, as grouped bars.

    Learned policies on the intruder count they were trained on, averaged over seeds (see
    :func:`own_count_summary`); baselines on every test set.
    """
    metrics = load_test_metrics(metrics_dir)
    success = own_count_summary(metrics, "success_rate")
    if success.empty:
        _skip("test bars", f"no test_<k>.json under {metrics_dir}")
        return None
    crr = own_count_summary(metrics, "crr")
    with _styled():
        fig = Figure(figsize=(12, 4.6), layout="constrained")
        ax_sr, ax_crr = fig.subplots(1, 2)
        _bars(ax_sr, success, "success rate (%)")
        ax_sr.set_title("Success rate on the test sets")
        _bars(ax_crr, crr, "conflict resolution rate (%)")
        ax_crr.set_title("Conflict resolution rate on the test sets")
        handles, labels = ax_sr.get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside right upper", title="policy")
        _note(
            fig,
            "Learned policies trained and tested on the same intruder count: bar = mean over "
            f"seeds, whisker = lowest to highest bound of the per-seed {CONFIDENCE:.0%} bootstrap "
            f"intervals. Baselines: bar = test value, whisker = its {CONFIDENCE:.0%} bootstrap "
            "interval.",
        )
        return _save(fig, out_path)


def generalization_matrix(
    metrics: pd.DataFrame, model: str, stat: str = "success_rate"
) -> pd.DataFrame:
    """Return ``stat`` of ``model`` averaged over seeds: rows trained on k, columns tested on k'."""
    rows = metrics[(metrics["policy"] == model) & metrics["train_intruders"].notna()]
    if rows.empty:
        return pd.DataFrame()
    matrix = rows.pivot_table(
        index="train_intruders", columns="n_intruders", values=stat, aggfunc="mean", dropna=False
    )
    matrix.index = matrix.index.astype(int)
    matrix.columns = matrix.columns.astype(int)
    return matrix.sort_index().sort_index(axis=1)


def figure_generalization(
    metrics_dir: Path, models: Sequence[str] = LEARNED, *, out_path: Path
) -> Path | None:
    """Return the path of the train-on-k, test-on-k' success-rate heatmaps, one per model."""
    metrics = load_test_metrics(metrics_dir)
    matrices = {m: generalization_matrix(metrics, m) for m in models}
    matrices = {m: x for m, x in matrices.items() if not x.empty}
    if not matrices:
        _skip("generalization", f"no learned-policy test_<k>.json under {metrics_dir}")
        return None
    with _styled():
        n = len(matrices)
        fig = Figure(figsize=(4.6 * n + 0.8, 4.4), layout="constrained")
        *axes, cbar_ax = fig.subplots(1, n + 1, width_ratios=[1.0] * n + [0.05])
        for i, (ax, (model, matrix)) in enumerate(zip(axes, matrices.items(), strict=True)):
            last = i == n - 1
            sns.heatmap(
                100 * matrix,
                ax=ax,
                vmin=0,
                vmax=100,
                cmap="viridis",
                annot=True,
                fmt=".0f",
                square=True,
                linewidths=0.5,
                cbar=last,
                cbar_ax=cbar_ax if last else None,
                cbar_kws={"label": "test success rate (%)"},
            )
            ax.set_title(display_name(model))
            ax.set_xlabel("intruders in the test set (k')")
            ax.set_ylabel("intruders in training (k)")
            ax.tick_params(axis="y", rotation=0)
        fig.suptitle("Generalization across intruder counts: test success rate, mean over seeds")
        return _save(fig, out_path)


# --------------------------------------------------------------------------------------------
# Animated episode
# --------------------------------------------------------------------------------------------


def episode_frames(
    policy: Policy, scenario: Scenario, observation: ObservationMode | None, env_config: EnvConfig
) -> list[np.ndarray]:
    """Return the rendered ``(H, W, 3)`` frames of one episode: the start and every decision."""
    observation = observation or observation_of(policy)
    env = ConflictEnv(
        n_intruders=scenario.n_intruders,
        observation=observation,
        config=env_config,
        render_mode="rgb_array",
    )
    uses_traffic = hasattr(policy, "act")
    if not uses_traffic and policy.observation_space != env.observation_space:
        raise ValueError(
            f"the model's observation space {policy.observation_space} does not match the "
            f"environment's {env.observation_space} for observation={observation!r}"
        )
    try:
        obs, _ = env.reset(options={"scenario": scenario})
        frames = [env.render()]
        done = False
        while not done:
            if uses_traffic:
                action = policy.act(env.traffic())
            else:
                action, _ = policy.predict(obs, deterministic=True)
            obs, _, terminated, truncated, _ = env.step(int(np.asarray(action).item()))
            frames.append(env.render())
            done = terminated or truncated
    finally:
        env.close()
    return frames


def episode_gif(
    policy: Policy,
    scenario: Scenario,
    observation: ObservationMode | None,
    params: Params,
    *,
    out_path: Path,
    fps: float = 10,
    size: tuple[int, int] = GIF_SIZE,
    hold_last_s: float = 1.0,
) -> Path:
    """Return the path of an animated GIF of ``policy`` flying ``scenario``, one frame a decision.

    ``observation`` is what the policy reads (None: :func:`observation_of`). Frames are the
    environment's own rendering scaled to ``size`` (width, height); the last is held for
    ``hold_last_s`` seconds before the loop starts again.
    """
    if fps <= 0:
        raise ValueError(f"fps must be > 0, got {fps}")
    frames = episode_frames(policy, scenario, observation, params.env)
    images = [Image.fromarray(f).resize(size, Image.Resampling.LANCZOS) for f in frames]
    frame_ms = round(1000 / fps)
    durations = [frame_ms] * (len(images) - 1) + [max(frame_ms, round(1000 * hold_last_s))]
    out_path = Path(out_path)
    with atomic_path(out_path) as tmp:
        images[0].save(
            tmp,
            format="GIF",
            save_all=True,
            append_images=images[1:],
            duration=durations,
            loop=0,
        )
    return out_path


# --------------------------------------------------------------------------------------------
# The figures stage
# --------------------------------------------------------------------------------------------


def _test_set(params: Params, k: int) -> ScenarioSet | None:
    path = dataset_path(params.generate.out_dir, "test", k)
    if not path.is_file():
        logger.warning("no %d-intruder test set at %s", k, path)
        return None
    return load_scenarios(path, params.env.world)


class _ModelCache:
    """Best models of the runs, loaded once each; a missing one falls back to a near count."""

    def __init__(self, runs_dir: Path, counts: Sequence[int], seed: int) -> None:
        self.runs_dir, self.counts, self.seed = runs_dir, sorted(counts), seed
        self._loaded: dict[Path, Predictor] = {}
        self._warned: set[str] = set()

    def _warn(self, message: str) -> None:
        if message not in self._warned:
            self._warned.add(message)
            logger.warning(message)

    def path(self, model: str, k: int) -> Path | None:
        """Return the best model of ``model`` trained on ``k`` intruders, else the nearest count."""
        for j in sorted(set(self.counts) | {k}, key=lambda j: (abs(j - k), j)):
            p = self.runs_dir / f"{model}_{j}_s{self.seed}" / "model_best.zip"
            if p.is_file():
                if j != k:
                    self._warn(f"no {model} model trained on {k} intruders: using {p}")
                return p
        self._warn(f"no {model}_<k>_s{self.seed}/model_best.zip under {self.runs_dir}")
        return None

    def get(self, model: str, k: int) -> Predictor | None:
        """Return the loaded model for ``k`` intruders, or None when there is none."""
        p = self.path(model, k)
        if p is None:
            return None
        if p not in self._loaded:
            self._loaded[p] = load_model(p, model)
        return self._loaded[p]


def make_figures(
    params: Params, runs_dir: Path, metrics_dir: Path, out_dir: Path, seeds: Sequence[int]
) -> list[Path]:
    """Draw every figure its inputs allow into ``out_dir``; return the written paths.

    Training curves use the runs of ``seeds``; figure 6 and the GIFs the best models of the
    first seed (``model_best.zip`` of ``<model>_<k>_s<seed>``, k the scenario's intruder count or
    the nearest one trained). An output of :data:`OUTPUTS` that could not be drawn this time is
    removed, so that ``out_dir`` never shows a figure of older inputs.
    """
    runs_dir, metrics_dir, out_dir = Path(runs_dir), Path(metrics_dir), Path(out_dir)
    seeds = list(seeds)
    cfg = params.train
    intruders, window = tuple(cfg.intruders), cfg.rolling_window
    crr_k = 1 if 1 in intruders else min(intruders)
    drawn: list[Path | None] = [
        figure3_success_rate(
            runs_dir, ("cnn",), intruders, window, seeds, out_path=out_dir / FIGURE3
        ),
        figure4_crr(runs_dir, "cnn", crr_k, window, seeds, out_path=out_dir / FIGURE4),
        figure4_crr_panels(
            runs_dir, "cnn", intruders, window, seeds, out_path=out_dir / FIGURE4_PANELS
        ),
        figure5_cnn_vs_mlp(runs_dir, LEARNED, intruders, window, seeds, out_path=out_dir / FIGURE5),
    ]

    test_sets = {k: s for k in SHOWCASE_INTRUDERS if (s := _test_set(params, k)) is not None}
    models = _ModelCache(runs_dir, intruders, seeds[0] if seeds else 0)
    policies: dict[str, Policy | dict[int, Policy]] = {}
    for model in LEARNED:
        per_row = {k: p for k in test_sets if (p := models.get(model, k)) is not None}
        if per_row:
            policies[model] = per_row
    policies["mvp"] = make_baseline("mvp", params.env.world)
    drawn.append(figure6_trajectories(policies, test_sets, params, out_path=out_dir / FIGURE6))
    drawn.append(figure_test_bars(metrics_dir, out_path=out_dir / TEST_BARS))
    drawn.append(figure_generalization(metrics_dir, LEARNED, out_path=out_dir / GENERALIZATION))

    gif_k = next(iter(test_sets), None)
    for model, name in (("cnn", GIF_CNN), ("mlp", GIF_MLP)):
        policy = models.get(model, gif_k) if gif_k is not None else None
        if policy is None:
            _skip(name, "no test scenarios" if gif_k is None else f"no {model} model")
            continue
        s = test_sets[gif_k]
        scenario = s[pick_showcase_scenario(s, params.env.world)]
        drawn.append(
            episode_gif(policy, scenario, observation_of(policy), params, out_path=out_dir / name)
        )

    written = [p for p in drawn if p is not None]
    for name in OUTPUTS:
        stale = out_dir / name
        if stale not in written and stale.exists():
            logger.warning("removing %s: drawn from inputs that no longer exist", stale)
            stale.unlink()
    return written
