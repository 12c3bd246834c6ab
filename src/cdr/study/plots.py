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
| `figure6_trajectories.png` | `figure6_trajectories`  | paper figure 6: recorded trajectories   |
| `test_success_crr.png`     | `figure_test_bars`      | test success rate and CRR per policy    |
| `generalization.png`       | `figure_generalization` | train-on-k, test-on-k' success rate     |
| `episode_{cnn,mlp}.gif`    | `episode_gif`           | one test episode, animated              |

Inputs (the layout of the other stages' outputs):

* training runs: ``<runs_dir>/<model>_<k>_s<seed>/episodes.csv`` (columns of
  :data:`cdr.agents.callbacks.EPISODE_COLUMNS`);
* test evaluations: ``<metrics_dir>/<label>/test_<k>.json`` (:func:`cdr.learn.evaluation.summarize`
  plus ``policy``, ``n_intruders``, ``train_intruders``, ``train_seed``), where ``label`` is a
  run directory's name (``cnn_2_s0``) or a baseline's (``mvp``);
* recorded test episodes: ``<trajectories_dir>/<label>/test_<k>.json``
  (:class:`cdr.outputs.records.RecordedEpisode`, read by
  :func:`cdr.outputs.results.load_recorded_episodes`),
  the showcase scenario of each test set as each policy flew it in the evaluate stage.

No model file is read and no policy is flown: figure 6 and the GIFs draw the recorded episodes.
Text is set in DejaVu Sans (:data:`FONTS`), PNGs carry no software version and GIFs use one
fixed palette, so the same inputs give the same bytes.

Training curves are :func:`cdr.outputs.results.load_training_curves`: the rolling rates of
:mod:`cdr.common.rates` (NaN until a full window of episodes has been flown), recomputed from each
episode's ``success``, ``resolved_conflicts`` and ``nominal_conflicts``. Curves of several
seeds are averaged episode by episode over the episodes every seed reached, with a 95%
Student-t confidence band of the mean (no band with one seed).
"""

from __future__ import annotations

import contextlib
import logging
import math
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib as mpl
import numpy as np
import pandas as pd
import seaborn as sns
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle
from PIL import Image, ImageDraw

from cdr.common.atomic import atomic_path
from cdr.common.config import Params, TrainConfig, VerticalConfig, WorldConfig
from cdr.common.names import BASELINES, BASELINES_ERRATUM, MODELS
from cdr.outputs.aggregates import CONFIDENCE, own_test_results, seed_mean_curve
from cdr.outputs.records import RecordedEpisode
from cdr.outputs.results import (
    RunId,
    load_recorded_episodes,
    load_test_metrics,
    load_training_curves,
)
from cdr.sim import geometry
from cdr.sim.env import intruder_tracks, rendering
from cdr.sim.env.vertical_motion import VerticalMotion
from cdr.sim.scenarios import intruder_exit_step

logger = logging.getLogger(__name__)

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
#: Every figure's text in DejaVu Sans, which matplotlib ships, so that a PNG's bytes do not
#: depend on the fonts a machine has installed (seaborn's styles try Arial first).
FONTS = {
    "font.family": "sans-serif",
    "font.sans-serif": ["DejaVu Sans"],
    "mathtext.fontset": "dejavusans",
}
#: Episodes in the rolling rates unless told otherwise (the training callback's default).
DEFAULT_WINDOW = TrainConfig().rolling_window
#: The paper's figure 6 shows the 2- and 3-intruder scenarios.
SHOWCASE_INTRUDERS = (2, 3)
#: The baseline that figure 6 sets beside the learned policies.
SHOWCASE_BASELINE = "mvp"
#: Size of the animated GIF's frames (px): half the canvas keeps an episode under 2 MB.
GIF_SIZE = (400, 300)
#: Shades per drawing colour in the GIFs' fixed palette (4 colours x 62 shades + background fit
#: GIF's 256 entries).
GIF_RAMP = 63
#: Names shown in titles and legends; other labels are shown as they are.
DISPLAY_NAMES = {
    "cnn": "CNN-DQN",
    "mlp": "MLP-DQN",
    "direct": "Direct",
    "mvp": "MVP",
    "mvp_turn": "MVP (±30° turns)",
    "planner": "Planner",
    "mvp_erratum": "MVP + erratum",
    "mvp_turn_erratum": "MVP (±30° turns) + erratum",
}
#: Policies in the order of legends and bar groups, each with a fixed colour.
POLICY_ORDER = (*MODELS, *BASELINES)
_PALETTE = sns.color_palette("colorblind", 10)
POLICY_COLORS = {name: _PALETTE[i] for i, name in enumerate(POLICY_ORDER)}
# The erratum baselines take the next colours without entering POLICY_ORDER, whose length
# places the colours of other policies (_bars): the committed figures keep theirs.
POLICY_COLORS |= {n: _PALETTE[len(POLICY_ORDER) + i] for i, n in enumerate(BASELINES_ERRATUM)}

_PANEL_LETTERS = "abcdefghijklmnopqrstuvwxyz"


def _rgb(color: tuple[int, int, int]) -> tuple[float, float, float]:
    r, g, b = color
    return r / 255, g / 255, b / 255


#: Figure 6 uses the colours of the environment's own rendering (:mod:`cdr.sim.env.rendering`).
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


# --------------------------------------------------------------------------------------------
# Drawing helpers
# --------------------------------------------------------------------------------------------


@contextlib.contextmanager
def _styled() -> Iterator[None]:
    """Apply seaborn's style and :data:`FONTS` for the figure drawn inside, and only for it."""
    with sns.axes_style(STYLE), sns.plotting_context(CONTEXT), mpl.rc_context(FONTS):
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
    curves = load_training_curves(runs_dir, window, models, intruders, seeds)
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
    band = seed_mean_curve(curves, "success_rate")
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


def figure_ablation_curves(
    curves: pd.DataFrame, target: float, *, out_path: Path, window: int = DEFAULT_WINDOW
) -> Path | None:
    """Return the ablation's learning-curve figure: a panel per model, a line per config.

    ``curves`` holds ``config, model, seed, episode, success_rate`` of the single-departure
    runs (cdr.study.ablation.training_curves); ``target`` is drawn as a dashed line.
    """
    if curves.empty:
        _skip("ablation curves", "no runs")
        return None
    models = [m for m in MODELS if m in set(curves["model"])]
    with _styled():
        fig = Figure(figsize=(7.5 * len(models), 4.8), layout="constrained")
        axes = fig.subplots(1, len(models), squeeze=False, sharey=True).ravel()
        for ax, model in zip(axes, models, strict=True):
            part = curves[curves["model"] == model].assign(
                model=lambda d: d["config"], n_intruders=0
            )
            band = seed_mean_curve(part, "success_rate")
            configs = list(dict.fromkeys(part["model"]))
            colors = dict(zip(configs, sns.color_palette("tab10", len(configs)), strict=True))
            for config, b in band.groupby("model", sort=False):
                _draw_curve(ax, b, str(config), colors[config])
            ax.axhline(100 * target, color="0.3", linestyle="--", linewidth=1)
            _rate_axes(ax, "success rate (%)")
            ax.set_title(f"{display_name(model)}: one departure at a time")
            ax.legend(loc="lower right", fontsize="small")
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
    band = seed_mean_curve(curves, "crr")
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
    band = seed_mean_curve(curves, "crr")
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
    models: Sequence[str] = MODELS,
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
    band = seed_mean_curve(curves, "success_rate")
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


def showcase_episodes(
    recorded: Mapping[tuple[str, int], RecordedEpisode],
    trained_counts: Sequence[int],
    seed: int,
    intruders: Sequence[int] = SHOWCASE_INTRUDERS,
) -> dict[str, dict[int, RecordedEpisode]]:
    """Return the recorded episodes figure 6 shows: policy label -> intruder count -> episode.

    ``recorded`` is :func:`cdr.outputs.results.load_recorded_episodes` (``(label, k)`` -> episode).
    For
    each learned model, the run of ``seed`` trained on ``k`` intruders, else the one trained on
    the nearest count of ``trained_counts`` (with a warning); then :data:`SHOWCASE_BASELINE`.
    Policies with no recording for any of ``intruders`` are left out.
    """
    counts = sorted(set(trained_counts))
    out: dict[str, dict[int, RecordedEpisode]] = {}
    for model in MODELS:
        per_k = {}
        for k in intruders:
            for j in sorted({*counts, k}, key=lambda j: (abs(j - k), j)):
                label = RunId(model, j, seed).label
                if (label, k) in recorded:
                    if j != k:
                        logger.warning(
                            "figure 6: no %s run trained on %d intruders recorded: using %s",
                            model,
                            k,
                            label,
                        )
                    per_k[k] = recorded[label, k]
                    break
        if per_k:
            out[model] = per_k
    base = SHOWCASE_BASELINE
    baseline = {k: recorded[base, k] for k in intruders if (base, k) in recorded}
    if baseline:
        out[base] = baseline
    return out


def _outcome(episode: Mapping[str, Any]) -> str:
    if episode["success"]:
        end = "target reached"
    elif episode["collision"]:
        end = "collision"
    elif episode["out_of_bounds"]:
        end = "left the canvas"
    elif episode.get("reached_off_level"):  # 3-D only: the target, away from the cruise level
        end = f"target reached off level ({episode['altitude_deviation_ft']:,.0f} ft)"
    else:
        end = "timed out"
    nominal = int(episode["nominal_conflicts"])
    return f"{end}, {int(episode['resolved_conflicts'])}/{nominal} conflicts resolved"


def _draw_episode(ax: Axes, recorded: RecordedEpisode, world: WorldConfig) -> None:
    """Draw one recorded episode on the canvas, in the paper's figure 6 manner."""
    scenario, trajectory = recorded.scenario, recorded.trajectory
    t_end = float(trajectory[-1, 0])
    spawn = scenario.intruder_spawn.astype(np.float64)
    gone = intruder_exit_step(scenario, world)
    x0, y0, vx, vy = geometry.straight_track(
        scenario.intruder_x,
        scenario.intruder_y,
        scenario.intruder_heading_deg,
        scenario.intruder_speed,
        spawn,
    )

    def at(i: int, *t: float) -> tuple[np.ndarray, np.ndarray]:
        return geometry.track_position(x0[i], y0[i], vx[i], vy[i], np.array(t))

    for i in range(scenario.n_intruders):
        # Solid while the episode ran, dotted afterwards until the intruder leaves the canvas.
        flown_until = min(max(t_end, spawn[i]), gone[i])
        for a, b, style in ((spawn[i], flown_until, "-"), (flown_until, gone[i], ":")):
            if b > a:
                ax.plot(*at(i, a, b), style, color=INTRUDER_COLOR, lw=1.8)
        # An arrowhead halfway along the track shows the direction of flight.
        mid = (spawn[i] + gone[i]) / 2
        xs, ys = at(i, mid - 1.0, mid)
        ax.annotate(
            "",
            xy=(xs[1], ys[1]),
            xytext=(xs[0], ys[0]),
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
    cpa = geometry.closest_approach_on_path(trajectory[:, :3], x0, y0, vx, vy, spawn, gone)
    for i in range(scenario.n_intruders):
        if np.isfinite(cpa.t[i]):
            cx, cy = cpa.other_xy[i]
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


def _row_scenario(episodes: Mapping[str, Mapping[int, RecordedEpisode]], k: int) -> int:
    """Return the scenario index that every recorded episode of row ``k`` flew."""
    flown = {
        label: (e.scenario_index, e.scenario.own_x, e.scenario.own_y, *e.scenario.intruder_x)
        for label, per_k in episodes.items()
        if (e := per_k.get(k)) is not None
    }
    if len(set(flown.values())) != 1:
        index = {label: key[0] for label, key in flown.items()}
        raise ValueError(
            f"figure 6: the {k}-intruder episodes were recorded on different scenarios (index "
            f"by policy: {index}); expected one, cdr.learn.evaluation.showcase_scenario of one "
            "test set"
        )
    return next(iter(flown.values()))[0]


def figure6_trajectories(
    episodes: Mapping[str, Mapping[int, RecordedEpisode]],
    world: WorldConfig,
    *,
    out_path: Path,
) -> Path | None:
    """Return the path of the paper's figure 6: trajectories flown on the same test scenarios.

    Columns are the policies of ``episodes`` (label -> intruder count -> the episode the evaluate
    stage recorded, :func:`showcase_episodes`); rows are the intruder counts any of them has.
    Every episode of a row must be of the same scenario; a policy with no episode for a row
    leaves its cell empty. Nothing is flown: the figure draws the recorded data.
    """
    rows = sorted({k for per_k in episodes.values() for k in per_k})
    if not rows:
        _skip("figure 6", "no recorded episodes")
        return None
    index = {k: _row_scenario(episodes, k) for k in rows}
    labels = list(episodes)
    with _styled():
        fig = Figure(figsize=(4.8 * len(labels), 4.6 * len(rows)), layout="constrained")
        axes = fig.subplots(len(rows), len(labels), squeeze=False)
        for r, k in enumerate(rows):
            for c, label in enumerate(labels):
                ax = axes[r, c]
                recorded = episodes[label].get(k)
                head = f"({_PANEL_LETTERS[r]}) {display_name(label)}, {_intruders_label(k)}"
                if recorded is None:
                    ax.set_axis_off()
                    ax.set_title(f"{head}\nnot recorded")
                    continue
                _draw_episode(ax, recorded, world)
                if r < len(rows) - 1:
                    ax.set_xlabel("")
                if c > 0:
                    ax.set_ylabel("")
                ax.set_title(f"{head}\n{_outcome(recorded.episode)}", fontsize="medium")
        # A legend column per panel column, at most three: no wider than the panels above it.
        fig.legend(
            handles=_legend_handles(),
            loc="outside lower center",
            ncols=min(3, len(labels)),
            fontsize="small",
        )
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


def count_view(table: pd.DataFrame, stat: str) -> pd.DataFrame:
    """Return ``policy, n_intruders, mean, low, high, n`` of ``stat`` from ``table``.

    ``table`` is :func:`cdr.outputs.aggregates.own_test_results`, so that the figure shows the
    report's numbers: for a learned policy ``mean`` is the mean over seeds and ``low`` /
    ``high`` its 95% stratified bootstrap interval over seeds (rliable; with one seed, the
    run's own interval); for a baseline, its value and its bootstrap interval over test
    episodes. ``n`` is the number of seeds. A renaming view: no number is computed here.
    """
    names = {
        "k": "n_intruders",
        stat: "mean",
        f"{stat}_ci_low": "low",
        f"{stat}_ci_high": "high",
        "n_seeds": "n",
    }
    return table.rename(columns=names)[["policy", *names.values()]]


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
    :func:`count_view`); baselines on every test set.
    """
    # One aggregation (it bootstraps every statistic), two views of it.
    table = own_test_results(load_test_metrics(metrics_dir))
    success = count_view(table, "success_rate")
    if success.empty:
        _skip("test bars", f"no test_<k>.json under {metrics_dir}")
        return None
    crr = count_view(table, "crr")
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
            f"seeds, whisker = {CONFIDENCE:.0%} stratified bootstrap interval of that mean over "
            "seeds (rliable; Agarwal et al. 2021). Baselines: bar = test value, whisker = its "
            f"{CONFIDENCE:.0%} bootstrap interval over test episodes.",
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
    metrics_dir: Path, models: Sequence[str] = MODELS, *, out_path: Path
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


def episode_frames(recorded: RecordedEpisode, world: WorldConfig) -> list[np.ndarray]:
    """Return the ``(H, W, 3)`` frames of a recorded episode: its start and every decision.

    Frame ``i`` is :func:`cdr.sim.env.rendering.render_frame` of the episode up to decision ``i``,
    intruders placed by :func:`cdr.sim.env.intruder_tracks`: the picture that
    :meth:`cdr.sim.env.ConflictEnv.render` showed at that decision.
    """
    trajectory = recorded.trajectory
    ix, iy, active = intruder_tracks(recorded.scenario, world, trajectory[:, 0])
    intruders = np.stack([ix, iy], axis=-1)
    target = (float(recorded.scenario.target_x), float(recorded.scenario.target_y))
    return [
        rendering.render_frame(
            world, target, trajectory[: i + 1, 1:3], intruders[: i + 1], active[: i + 1]
        )
        for i in range(len(trajectory))
    ]


def _gif_palette() -> Image.Image:
    """Return the GIFs' fixed palette: :data:`GIF_RAMP` shades from the background to each of
    the rendering's colours, what a scaled frame's anti-aliased pixels blend between."""
    background = np.array(rendering.BACKGROUND, dtype=np.float64)
    shades = np.linspace(0.0, 1.0, GIF_RAMP)[1:, None]
    entries = [background[None]] + [
        background + shades * (np.array(c, dtype=np.float64) - background)
        for c in (rendering.OWNSHIP, rendering.INTRUDER, rendering.ZONE, rendering.TARGET)
    ]
    colours = np.rint(np.concatenate(entries)).astype(np.uint8)
    # The unused entries repeat the background, so that no pixel maps to them.
    padded = np.concatenate([colours, np.repeat(colours[:1], 256 - len(colours), axis=0)])
    palette = Image.new("P", (1, 1))
    palette.putpalette(padded.ravel().tolist())
    return palette


def episode_gif(
    recorded: RecordedEpisode,
    world: WorldConfig,
    *,
    out_path: Path,
    fps: float = 10,
    size: tuple[int, int] = GIF_SIZE,
    hold_last_s: float = 1.0,
    frames: Sequence[np.ndarray] | None = None,
) -> Path:
    """Return the path of an animated GIF of a recorded episode, one frame a decision.

    Frames are :func:`episode_frames` (or ``frames``: a 3-D episode's,
    :func:`vertical_episode_frames`) scaled to ``size`` (width, height) and mapped without
    dithering onto one fixed palette, so the bytes depend on the episode only; the last frame
    is held for ``hold_last_s`` seconds before the loop starts again.
    """
    if fps <= 0:
        raise ValueError(f"fps must be > 0, got {fps}")
    palette = _gif_palette()
    images = [
        Image.fromarray(f)
        .resize(size, Image.Resampling.LANCZOS)
        .quantize(palette=palette, dither=Image.Dither.NONE)
        for f in (episode_frames(recorded, world) if frames is None else frames)
    ]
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
            optimize=False,
        )
    return out_path


# --------------------------------------------------------------------------------------------
# The 3-D world's trajectories (issue 24): the top view beside a side view, and the GIF
# --------------------------------------------------------------------------------------------
# The top view is figure 6's (:func:`_draw_episode`); the side view draws altitude over time:
# the ownship's flown altitude (the fourth column of a 3-D record's trajectory), the band of the
# vertical minimum around it (inside it, and inside the horizontal zone, is a loss of
# separation), its cruise level, and each intruder's altitude while it is on the canvas (its
# climb or descent and level-off: VerticalMotion's profile).

#: Points per step of the side view's intruder curves (their level-offs fall between steps).
_SIDE_SAMPLES_PER_STEP = 4
#: Height of the GIF's side strip, pixels (below the top view, at the GIF's width).
GIF_STRIP_PX = 90


def _require_3d(recorded: RecordedEpisode) -> None:
    if recorded.vertical is None or recorded.trajectory.shape[1] < 4:
        raise ValueError(
            f"the {recorded.policy} episode of {recorded.scenarios} was recorded in a 2-D world: "
            "a side view needs a 3-D record (cdr evaluate --trajectory with env.vertical)"
        )


def intruder_altitudes(
    recorded: RecordedEpisode, world: WorldConfig, vertical: VerticalConfig, times: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Return each intruder's altitude (feet) at each of ``times`` and whether it is on the
    canvas then: two ``(len(times), n_intruders)`` arrays, as the episode flew them."""
    _require_3d(recorded)
    motion = VerticalMotion(vertical)
    motion.reset(recorded.vertical, recorded.scenario.intruder_spawn.astype(np.float64))
    altitudes = np.stack([motion.intruder_altitudes(float(t)) for t in times])
    _, _, active = intruder_tracks(recorded.scenario, world, times)
    return altitudes, active


def _draw_side_view(
    ax: Axes, recorded: RecordedEpisode, world: WorldConfig, vertical: VerticalConfig
) -> None:
    """Draw altitude over time: the ownship, its vertical band, its cruise level, the intruders."""
    t, z = recorded.trajectory[:, 0], recorded.trajectory[:, 3]
    cruise = float(recorded.vertical.own_altitude_ft)
    band = vertical.vertical_separation_ft
    ax.fill_between(t, z - band, z + band, color=ZONE_COLOR, alpha=0.15, lw=0)
    ax.axhline(cruise, color=TARGET_COLOR, lw=1.0, ls="--")
    dense = np.linspace(0.0, float(t[-1]), max(2, int(t[-1] * _SIDE_SAMPLES_PER_STEP) + 1))
    altitudes, active = intruder_altitudes(recorded, world, vertical, dense)
    for i in range(recorded.n_intruders):
        ax.plot(dense, np.where(active[:, i], altitudes[:, i], np.nan), "-",
                color=INTRUDER_COLOR, lw=1.8)  # fmt: skip
    ax.plot(t, z, "-", color=OWNSHIP_COLOR, lw=2.2)
    ax.plot(t[0], z[0], "s", color=OWNSHIP_COLOR, ms=6)
    span = vertical.altitude_band_ft + 2 * vertical.level_spacing_ft
    ax.set_ylim(cruise - span, cruise + span)
    ax.set_xlim(0.0, max(float(t[-1]), 1.0))
    ax.set_xlabel("time (steps)")
    ax.set_ylabel("altitude (ft)")


def figure_vertical_trajectories(
    episodes: Sequence[RecordedEpisode],
    world: WorldConfig,
    vertical: VerticalConfig,
    *,
    out_path: Path,
    labels: Sequence[str] | None = None,
    title: str = "",
) -> Path:
    """Return the path of a figure with one row per recorded 3-D episode: its top view (figure
    6's) beside its side view (altitude over time, with the band of the vertical minimum
    around the ownship and its cruise level dashed). ``labels`` name the rows (default: each
    episode's policy)."""
    if not episodes:
        raise ValueError("no recorded episodes to draw")
    for recorded in episodes:
        _require_3d(recorded)
    labels = list(labels) if labels is not None else [display_name(e.policy) for e in episodes]
    if len(labels) != len(episodes):
        raise ValueError(f"{len(labels)} labels for {len(episodes)} episodes")
    with _styled():
        fig = Figure(figsize=(11.0, 4.6 * len(episodes)), layout="constrained")
        axes = fig.subplots(len(episodes), 2, squeeze=False, width_ratios=[1.0, 1.4])
        for row, recorded, head in zip(axes, episodes, labels, strict=True):
            _draw_episode(row[0], recorded, world)
            _draw_side_view(row[1], recorded, world, vertical)
            row[0].set_title(f"{head}: top view\n{_outcome(recorded.episode)}", fontsize="medium")
            changes = recorded.episode.get("vertical_changes")
            said = "" if changes is None else f"\n{int(changes)} level changes"
            row[1].set_title(f"{head}: side view{said}", fontsize="medium")
        if title:
            fig.suptitle(title)
        return _save(fig, out_path)


def side_strip(
    recorded: RecordedEpisode,
    world: WorldConfig,
    vertical: VerticalConfig,
    upto: int,
    size: tuple[int, int] = (GIF_SIZE[0], GIF_STRIP_PX),
) -> np.ndarray:
    """Return the ``(H, W, 3)`` side view of a recorded 3-D episode up to decision ``upto``:
    time across the whole episode, altitude up, in the rendering's colours (the ownship, its
    vertical band, the intruders on the canvas, the cruise level)."""
    _require_3d(recorded)
    width, height = size
    t, z = recorded.trajectory[:, 0], recorded.trajectory[:, 3]
    cruise = float(recorded.vertical.own_altitude_ft)
    span = vertical.altitude_band_ft + 2 * vertical.level_spacing_ft
    t_end = max(float(t[-1]), 1.0)

    def px(ts: np.ndarray, zs: np.ndarray) -> list[tuple[float, float]]:
        xs = ts / t_end * (width - 1)
        ys = (0.5 - (zs - cruise) / (2 * span)) * (height - 1)
        return list(zip(xs.tolist(), ys.tolist(), strict=True))

    image = Image.new("RGB", (width, height), tuple(rendering.BACKGROUND))
    draw = ImageDraw.Draw(image)
    now = float(t[upto])
    band = vertical.vertical_separation_ft
    for dz in (-band, band):
        draw.line(px(t[: upto + 1], z[: upto + 1] + dz), fill=tuple(rendering.ZONE), width=1)
    draw.line(px(np.array([0.0, t_end]), np.array([cruise, cruise])),
              fill=tuple(rendering.TARGET), width=1)  # fmt: skip
    dense = np.linspace(0.0, now, max(2, int(now * _SIDE_SAMPLES_PER_STEP) + 1))
    altitudes, active = intruder_altitudes(recorded, world, vertical, dense)
    for i in range(recorded.n_intruders):
        on = active[:, i]
        if on.sum() >= 2:
            draw.line(px(dense[on], altitudes[on, i]), fill=tuple(rendering.INTRUDER), width=2)
    if upto >= 1:
        draw.line(px(t[: upto + 1], z[: upto + 1]), fill=tuple(rendering.OWNSHIP), width=2)
    draw.line([(0, 0), (width - 1, 0)], fill=tuple(rendering.TARGET), width=1)  # the border
    return np.asarray(image)


def vertical_episode_frames(
    recorded: RecordedEpisode, world: WorldConfig, vertical: VerticalConfig
) -> list[np.ndarray]:
    """Return the frames of a 3-D episode's GIF: each of :func:`cdr.study.plots.episode_frames`
    (the top view, as the environment rendered it) scaled to the GIF's width, above the side
    strip up to the same decision."""
    frames = []
    for i, top in enumerate(episode_frames(recorded, world)):
        view = Image.fromarray(top).resize(GIF_SIZE, Image.Resampling.LANCZOS)
        strip = side_strip(recorded, world, vertical, i, (GIF_SIZE[0], GIF_STRIP_PX))
        frames.append(np.concatenate([np.asarray(view), strip], axis=0))
    return frames


def vertical_episode_gif(
    recorded: RecordedEpisode, world: WorldConfig, vertical: VerticalConfig, *, out_path: Path
) -> Path:
    """Return the path of the animated GIF of a 3-D episode: the top view above the side strip,
    one frame a decision (:func:`cdr.study.plots.episode_gif`'s palette and timing)."""
    frames = vertical_episode_frames(recorded, world, vertical)
    size = (frames[0].shape[1], frames[0].shape[0])
    return episode_gif(recorded, world, out_path=out_path, size=size, frames=frames)


# --------------------------------------------------------------------------------------------
# The figures stage
# --------------------------------------------------------------------------------------------


def make_figures(
    params: Params,
    runs_dir: Path,
    metrics_dir: Path,
    out_dir: Path,
    seeds: Sequence[int],
    *,
    trajectories_dir: Path,
) -> list[Path]:
    """Draw every figure its inputs allow into ``out_dir``; return the written paths.

    Training curves use the runs of ``seeds``; figure 6 and the GIFs the episodes that the
    evaluate stage recorded under ``trajectories_dir`` (:func:`showcase_episodes`, with the
    first seed). Nothing is flown and no model file is read. An output of :data:`OUTPUTS` that
    could not be drawn this time is removed, so that ``out_dir`` never shows a figure of older
    inputs.
    """
    runs_dir, metrics_dir, out_dir = Path(runs_dir), Path(metrics_dir), Path(out_dir)
    seeds = list(seeds)
    cfg, world = params.train, params.env.world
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
        figure5_cnn_vs_mlp(runs_dir, MODELS, intruders, window, seeds, out_path=out_dir / FIGURE5),
    ]

    showcase = showcase_episodes(
        load_recorded_episodes(trajectories_dir), intruders, seeds[0] if seeds else 0
    )
    drawn.append(figure6_trajectories(showcase, world, out_path=out_dir / FIGURE6))
    drawn.append(figure_test_bars(metrics_dir, out_path=out_dir / TEST_BARS))
    drawn.append(figure_generalization(metrics_dir, MODELS, out_path=out_dir / GENERALIZATION))

    rows = sorted({k for per_k in showcase.values() for k in per_k})
    for model, name in (("cnn", GIF_CNN), ("mlp", GIF_MLP)):
        recorded = showcase.get(model, {}).get(rows[0]) if rows else None
        if recorded is None:
            _skip(name, f"no recorded {model} episode under {trajectories_dir}")
            continue
        drawn.append(episode_gif(recorded, world, out_path=out_dir / name))

    written = [p for p in drawn if p is not None]
    for name in OUTPUTS:
        stale = out_dir / name
        if stale not in written and stale.exists():
            logger.warning("removing %s: drawn from inputs that no longer exist", stale)
            stale.unlink()
    return written
