"""The vertical study's figures (``cdr vertical figures``): its recorded test episodes drawn
with a side view beside the top view, and a GIF of each agent flying with altitude.

Per intruder count ``k``, ``trajectories_<k>.png`` draws the showcase episode of the
``k``-intruder test set (the same scenario for every policy:
:func:`cdr.learn.evaluation.showcase_scenario`) as each agent flew it with each action set (its
seed :data:`FIGURE_SEED` run) and as the rivals of each other action set flew it (plan.yaml's
``rivals``: the strongest MVP and the planner); ``episode_<agent>_<action set>_<k>.gif``
animates an agent's episode with the action sets that can climb and descend. A policy whose
episode is not recorded yet is left out; nothing is flown.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

from cdr.common.config import load_params
from cdr.outputs.records import RecordedEpisode
from cdr.outputs.results import load_recorded_episode
from cdr.study import plots
from cdr.study.vertical import (
    BaselineRun,
    Plan,
    baseline_trajectory_path,
    load_plan,
    trajectory_path,
)

#: The seed whose runs the figures draw (each agent's first).
FIGURE_SEED = 0


class Row(NamedTuple):
    """One row of a trajectories figure: who flew, with which action set, and the episode."""

    policy: str
    actions: str
    learned: bool
    episode: RecordedEpisode

    @property
    def label(self) -> str:
        return f"{self.policy}, {self.actions}"


def recorded_rows(plan: Plan, trajectories: Path, k: int) -> list[Row]:
    """Return every recorded showcase episode of ``k`` intruders, in the figure's order: each
    agent with each action set, then each other set's rivals."""
    wanted = [
        (run.agent, run.actions, True, trajectory_path(trajectories, run))
        for run in plan.runs.values()
        if run.intruders == k and run.seed == FIGURE_SEED
    ]
    for actions in plan.others():
        for rival in plan.rivals[actions]:
            baseline = BaselineRun(policy=rival, actions=actions)
            wanted.append(
                (rival, actions, False, baseline_trajectory_path(trajectories, baseline, k))
            )
    return [
        Row(policy, actions, learned, load_recorded_episode(path))
        for policy, actions, learned, path in wanted
        if path.is_file()
    ]


def write_figures(plan_path: str | Path, trajectories: str | Path, out: str | Path) -> list[Path]:
    """Write the study's figures to the folder ``out`` from the recorded episodes under
    ``trajectories``; return the paths written. The world's scale is the study's params
    (``params.yaml`` beside the plan)."""
    plan_path, trajectories, out = Path(plan_path), Path(trajectories), Path(out)
    plan = load_plan(plan_path)
    env = load_params(plan_path.parent / "params.yaml").env
    if env.vertical is None:
        raise ValueError(f"{plan_path.parent / 'params.yaml'} is a 2-D world: no side view to draw")
    written = []
    for k in plan.intruders:
        rows = recorded_rows(plan, trajectories, k)
        if not rows:
            continue
        for row in rows:
            if row.learned and row.actions in plan.others():
                gif = out / f"episode_{row.policy}_{row.actions}_{k}.gif"
                written.append(
                    plots.vertical_episode_gif(row.episode, env.world, env.vertical, out_path=gif)
                )
        title = (
            f"The showcase scenario of the {k}-intruder 3-D test set "
            f"(scenario {rows[0].episode.scenario_index}), as each policy flew it"
        )
        written.append(
            plots.figure_vertical_trajectories(
                [row.episode for row in rows],
                env.world,
                env.vertical,
                out_path=out / f"trajectories_{k}.png",
                labels=[row.label for row in rows],
                title=title,
            )
        )
    return written
