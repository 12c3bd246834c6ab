"""The names every layer shares: the models, the policies, the statistics and the files of a run.

The bottom of the package, with no import of it: the training code, the evaluation, the results
layer, the figures and the report all spell a model, a statistic or a file name through here, so
that adding a model or renaming a file touches one line (as SB3 keeps its shared constants in
``common/``). A figure or report stage that imports these names pulls in nothing of training.
"""

from __future__ import annotations

from typing import Literal

#: The learning agents, in the order every table and figure lists them.
Model = Literal["cnn", "mlp"]
MODELS: tuple[Model, ...] = ("cnn", "mlp")

#: Epsilon schedules (:mod:`cdr.agents.exploration`): the paper's decay as the study reads it,
#: SB3's linear anneal, and the readings study's two other readings of the paper's decay.
ExplorationKind = Literal["paper", "linear", "linear_episode", "multiplicative_step"]
EXPLORATION_KINDS: tuple[ExplorationKind, ...] = (
    "paper",
    "linear",
    "linear_episode",
    "multiplicative_step",
)
#: The CNN's convolution stacks (:mod:`cdr.agents.networks`).
CnnArchitecture = Literal["nature", "kernels_20_12_7"]
CNN_ARCHITECTURES: tuple[CnnArchitecture, ...] = ("nature", "kernels_20_12_7")

#: The agent presets (:mod:`cdr.agents.presets`): Table 1's, the tune stage's, and ``best``, the
#: ablation's winning combination (cdr.study.ablation) on top of ``tuned``.
PresetName = Literal["paper", "tuned", "best"]
PRESETS: tuple[PresetName, ...] = ("paper", "tuned", "best")

#: The geometric baselines over the same actions (:mod:`cdr.sim.baselines`), in order.
BASELINES = ("direct", "mvp", "mvp_turn", "planner")
#: ``mvp`` and ``mvp_turn`` with BlueSky's erratum factor
#: (:func:`cdr.sim.mvp.mvp_velocity_change`), flown where a params list names them. Kept
#: out of :data:`BASELINES`, which sets the order and the colours of the committed tables and
#: figures, so that those stay as they are.
BASELINES_ERRATUM = ("mvp_erratum", "mvp_turn_erratum")
#: A 2-D world's baseline: one of :data:`BASELINES` and :data:`BASELINES_ERRATUM`.
Baseline2D = Literal["direct", "mvp", "mvp_turn", "planner", "mvp_erratum", "mvp_turn_erratum"]

#: Statistics of an evaluation that come with a bootstrap interval, in order
#: (:func:`cdr.learn.evaluation.summarize`).
STATISTICS = (
    "success_rate",
    "crr",
    "collision_rate",
    "out_of_bounds_rate",
    "timeout_rate",
    "los_per_episode",
    "induced_los_per_episode",
    "mean_min_separation",
    "extra_path_pct",
    "extra_time_pct",
    "heading_changes_per_episode",
    "speed_changes_per_episode",
)
#: What a 3-D world's evaluation adds to :data:`STATISTICS` (docs/vertical.md): level changes
#: per episode, the altitude deviation at the end (feet), and the share of episodes that reach
#: the target away from the cruise level.
STATISTICS_3D = ("vertical_changes_per_episode", "altitude_deviation_ft", "off_level_rate")

#: Files of a training run: in its run folder (git) ...
EPISODES = "episodes.csv"
EVALUATIONS = "evaluations.csv"
SUMMARY = "summary.json"
RUN_INFO = "run.json"
#: ... and in its models folder (DVC's cache), beside a copy of ``RUN_INFO``.
MODEL_BEST = "model_best.zip"
MODEL_LAST = "model_last.zip"
#: A run folder's files, in the order a run writes them.
RUN_ARTIFACTS = (EPISODES, EVALUATIONS, SUMMARY, RUN_INFO)
MODEL_FILES = (MODEL_BEST, MODEL_LAST)


def run_label(model: str, n_intruders: int, seed: int) -> str:
    """Return a training run's name, ``<model>_<n_intruders>_s<seed>`` (``cnn_2_s0``).

    The name of its run and models folders, of its metrics folder and of its MLflow run.
    """
    return f"{model}_{n_intruders}_s{seed}"
