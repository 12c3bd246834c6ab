"""The vertical study (issue 24, part 4): what altitude-corrective actions add.

``studies/vertical/plan.yaml`` names the learned agents (the ablation's ``best`` and the
paper's CNN-DQN), the two action sets flown in the same 3-D world (``heading``: 2-D
resolution; ``heading_altitude``: with CLIMB and DESCEND), the baselines with the action sets
each is flown with, the rules that turn the runs into verdicts (fixed before the runs), and the
matrices that ``studies/vertical/dvc.yaml`` iterates over. Each action set's parameters are
``studies/vertical/params/<action set>.yaml``, which extends the study's 3-D world
(``studies/vertical/params.yaml``). This module reads and checks the plan (:func:`load_plan`)
and says where each run's outputs are; :mod:`cdr.study.report.vertical` writes the report.
"""

from __future__ import annotations

import itertools
from pathlib import Path

from pydantic import Field, NonNegativeInt, PositiveInt, model_validator

from cdr.common.config import StrictModel, read_yaml, validate
from cdr.common.names import BASELINES, BASELINES_ERRATUM, STATISTICS, STATISTICS_3D, PresetName
from cdr.sim.baselines import BASELINES_3D
from cdr.sim.env import ACTIONS_OF
from cdr.study.plan import Rule

#: The folder of the baselines' test metrics, beside the agents' (:func:`baseline_metrics_dir`).
BASELINES_GROUP = "baselines"
#: The rules the report applies, each by name (plan.yaml's ``rules``).
RULES = ("adds", "answer", "against_rules", "use")


class Agent(StrictModel):
    """A learned agent: the preset it trains with, and what it is."""

    preset: PresetName
    about: str


class Statistic(StrictModel):
    """A statistic the report judges: its name there, and whether smaller is better."""

    name: str
    lower: bool = False


class BaselineSpec(StrictModel):
    """The action sets a baseline is flown with."""

    actions: list[str] = Field(min_length=1)


class Run(StrictModel):
    """One training run: an agent with an action set, an intruder count and a seed."""

    agent: str
    preset: PresetName
    actions: str
    intruders: PositiveInt
    seed: NonNegativeInt

    def key(self) -> str:
        """Return the run's stage item name: ``best-heading_altitude-4-s2``."""
        return f"{self.agent}-{self.actions}-{self.intruders}-s{self.seed}"


class BaselineRun(StrictModel):
    """One baseline flown with one action set."""

    policy: str
    actions: str

    def key(self) -> str:
        """Return the stage item name: ``planner-heading_altitude``."""
        return f"{self.policy}-{self.actions}"


class Plan(StrictModel):
    """``studies/vertical/plan.yaml``, checked: the matrices are exactly what the plan's
    agents, action sets, counts, seeds and baselines make, and every name is one the code
    knows."""

    agents: dict[str, Agent] = Field(min_length=1)
    action_sets: dict[str, str] = Field(min_length=2)
    reference: str
    intruders: list[PositiveInt] = Field(min_length=1)
    seeds: list[NonNegativeInt] = Field(min_length=1)
    baselines: dict[str, BaselineSpec]
    rivals: dict[str, list[str]]
    statistics: dict[str, Statistic] = Field(min_length=1)
    described: list[str]
    rules: dict[str, Rule]
    runs: dict[str, Run]
    baseline_runs: dict[str, BaselineRun]

    @model_validator(mode="after")
    def _consistent(self) -> Plan:
        if BASELINES_GROUP in self.agents:
            raise ValueError(f"agents: {BASELINES_GROUP!r} names the baselines' metrics folder")
        for name in self.agents:
            if not name.isalnum() or not name.islower():
                raise ValueError(f"agents: {name!r} must be lower-case letters and digits (it "
                                 "names stages, folders and figures)")  # fmt: skip
        unknown = set(self.action_sets) - set(ACTIONS_OF)
        if unknown:
            raise ValueError(f"action_sets: unknown {sorted(unknown)}; known: {list(ACTIONS_OF)}")
        if self.reference not in self.action_sets:
            raise ValueError(f"reference {self.reference!r} is not one of the action_sets")
        policies = set(BASELINES) | set(BASELINES_ERRATUM) | set(BASELINES_3D)
        for name, spec in self.baselines.items():
            if name not in policies:
                raise ValueError(f"baselines: unknown {name!r}; known: {sorted(policies)}")
            if set(spec.actions) - set(self.action_sets):
                raise ValueError(f"baselines.{name}: an action set not in action_sets")
        for actions, names in self.rivals.items():
            flown = {b for b, spec in self.baselines.items() if actions in spec.actions}
            if set(names) - flown:
                raise ValueError(f"rivals.{actions}: {sorted(set(names) - flown)} not flown so")
        if set(self.rivals) != set(self.action_sets):
            raise ValueError("rivals: one list per action set")
        if set(self.statistics) - set(STATISTICS):
            raise ValueError(f"statistics: each must be one of {STATISTICS}")
        if set(self.described) - set(STATISTICS_3D):
            raise ValueError(f"described: each must be one of {STATISTICS_3D}")
        missing = set(RULES) - set(self.rules)
        if missing:
            raise ValueError(f"rules: missing {sorted(missing)}")
        expected = {r.key(): r for r in self.matrix()}
        if self.runs != expected:
            wrong = sorted(set(self.runs) ^ set(expected)) or sorted(
                k for k in self.runs if self.runs[k] != expected[k]
            )
            raise ValueError(
                f"runs: not the product of agents x action_sets x intruders x seeds "
                f"(first differences: {wrong[:3]})"
            )
        if any(k != r.key() for k, r in self.baseline_runs.items()) or {
            (r.policy, r.actions) for r in self.baseline_runs.values()
        } != {(b, a) for b, spec in self.baselines.items() for a in spec.actions}:
            raise ValueError("baseline_runs: not each baseline with each of its action sets")
        return self

    def matrix(self) -> list[Run]:
        """Return every run the plan's agents, action sets, counts and seeds make, in order."""
        return [
            Run(agent=agent, preset=spec.preset, actions=actions, intruders=k, seed=seed)
            for (agent, spec), actions, k, seed in itertools.product(
                self.agents.items(), self.action_sets, self.intruders, self.seeds
            )
        ]

    def others(self) -> list[str]:
        """Return the action sets compared with the reference, in order."""
        return [a for a in self.action_sets if a != self.reference]


def load_plan(path: str | Path) -> Plan:
    """Return the validated plan at ``path``; ConfigError naming the file and the key."""
    path = Path(path)
    data = read_yaml(path, "vertical study plan", "a mapping with agents, action sets and rules")
    return validate(Plan, data, source=str(path))


def run_dir(runs: Path, run: Run) -> Path:
    """Return a run's folder (its curves and summary) under the study's ``runs`` folder
    (``studies/vertical/runs``): ``<agent>/<action set>/cnn_<k>_s<seed>``."""
    return runs / run.agent / run.actions / f"cnn_{run.intruders}_s{run.seed}"


def metrics_dir(metrics: Path, agent: str, actions: str) -> Path:
    """Return the folder of an agent's test metrics with an action set under the report's
    ``metrics`` folder (``reports/vertical/metrics``): one folder per run, as dvc.yaml
    writes them (``cnn_<k>_s<seed>/test_<k>.json``)."""
    return metrics / agent / actions


def trajectory_path(trajectories: Path, run: Run) -> Path:
    """Return where a run's test records its showcase episode under the report's
    ``trajectories`` folder (``reports/vertical/trajectories``), as dvc.yaml writes it."""
    label = f"cnn_{run.intruders}_s{run.seed}"
    return trajectories / run.agent / run.actions / label / f"test_{run.intruders}.json"


def baseline_trajectory_path(trajectories: Path, baseline: BaselineRun, k: int) -> Path:
    """Return where a baseline's test of ``k`` intruders records its showcase episode."""
    return trajectories / BASELINES_GROUP / baseline.actions / baseline.policy / f"test_{k}.json"


def baseline_metrics_dir(metrics: Path, actions: str) -> Path:
    """Return the folder of the baselines' test metrics with an action set
    (``<policy>/test_<k>.json``)."""
    return metrics / BASELINES_GROUP / actions
