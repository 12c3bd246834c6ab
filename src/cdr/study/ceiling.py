"""The ceiling ablation (issue 25, parts 2 and 3): its plan and the pipeline's matrices.

``studies/ceiling/plan.yaml`` holds the base (the ablation's ``best``), the seeds, the test
sets, the options (one departure at a time from the base) and the rules that will judge them,
all committed before any run. The parts that the pipeline reads were added when the pipeline
was built, before its first run: each option's training counts (``train_intruders``), whether
its runs are tested on their own count or on every set (``tests_on``), where its training sets
are (``data``), whether it is built yet (``built``: an option whose code is not written has no
stages), and the baselines flown. From those this module derives the matrices that
``studies/ceiling/dvc.yaml`` iterates over (:func:`expected_runs`, :func:`expected_tests`,
:func:`expected_baselines`), and :class:`Plan` refuses a plan whose stored matrices are not
exactly those, so that the pipeline runs what the plan says and nothing else.

Which sets a run is tested on (:func:`sets_of`), the plan's ``base.test`` in code: a run
trained on ``k`` intruders is tested on the straight set of ``k`` and on each traffic kind's
set of ``k`` (where the kinds have one); the runs of an option's largest training count are
tested on every larger set too (the 4-intruder runs on 6 and 8; on the kinds' 8). An option
with ``tests_on: every`` (training denser, a curriculum) tests each run on every set.

Each option's parameters are ``studies/ceiling/params/<option>.yaml`` (the base's too:
``params/base.yaml``), which extend the study's (``studies/ceiling/params.yaml``). Run
``python -m cdr.study.ceiling`` to print the matrices that plan.yaml must hold.
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Literal

import yaml
from pydantic import Field, NonNegativeInt, PositiveInt, model_validator

from cdr.common.config import StrictModel, read_yaml, validate
from cdr.common.names import BASELINES, BASELINES_ERRATUM, PresetName
from cdr.study.plan import Rule

#: The option every other departs from, as a stage and folder name.
BASE = "base"
#: The folder of the baselines' metrics, beside the options'.
BASELINES_GROUP = "baselines"
#: The name of the straight (exactly seen, straight-flying) test sets, beside the kinds'.
STRAIGHT = "straight"
#: Where the default pipeline's straight test sets and the ceiling's dense training sets are.
STRAIGHT_DATA = "data/scenarios"
TRAFFIC_DATA = "data/scenarios_traffic"


class CountsRule(Rule):
    """A rule over some intruder counts (``improves``' straight counts, ``traffic_target``'s
    counts of each kind): its text's numbers as data."""

    counts: list[PositiveInt] = Field(min_length=1)


class StraightRule(Rule):
    """``straight_target``: the least seed-mean success and CRR per straight count, and the
    most extra path as a multiple of the planner's."""

    least: dict[PositiveInt, float] = Field(min_length=1)
    path_factor: float = Field(gt=0)


class DecisionRule(Rule):
    """``decision_time``: the counts measured, and the most the policy's median may grow from
    the first count to the last (its text's numbers as data)."""

    counts: list[PositiveInt] = Field(min_length=2)
    growth: float = Field(gt=0)


class Rules(StrictModel):
    """plan.yaml's ``rules``: every rule the report applies or names, by name."""

    improves: CountsRule
    next_best: Rule
    straight_target: StraightRule
    traffic_target: CountsRule
    decision_time: DecisionRule
    failures: Rule
    stability: Rule


class Arm(StrictModel):
    """What the pipeline needs of the base or an option (added when the pipeline was built;
    ``curriculum`` when that option was built)."""

    train_intruders: list[PositiveInt] = Field([1, 2, 3, 4], min_length=1)
    tests_on: Literal["own", "every"] = "own"
    data: str = STRAIGHT_DATA
    built: bool = False
    curriculum: list[PositiveInt] | None = Field(
        None,
        min_length=2,
        description="The counts a run trains on in turn (train.curriculum), its last the run's "
        "own: a run then reads every count's training set of ``data``, not one.",
    )

    @model_validator(mode="after")
    def _curriculum_ends_with_the_runs_count(self) -> Arm:
        if self.curriculum is not None and self.train_intruders != [self.curriculum[-1]]:
            raise ValueError(
                f"curriculum {self.curriculum}: its runs train on its last count, so "
                f"train_intruders must be [{self.curriculum[-1]}], not {self.train_intruders}"
            )
        return self

    def train_data(self, k: int) -> str:
        """Return what a run of ``k`` intruders trains on: its count's training set of
        ``data``, or with a curriculum the whole folder (every count's set)."""
        return self.data if self.curriculum is not None else f"{self.data}/train_{k}.parquet"


class BaseSpec(Arm):
    """The base: the preset every option departs from."""

    preset: PresetName
    train: str
    test: str


class OptionSpec(Arm):
    """One departure from the base."""

    about: str
    trains_on: str


class SetsSpec(StrictModel):
    """The test sets: the straight counts, and the traffic kinds at their counts."""

    straight: list[PositiveInt] = Field(min_length=1)
    kinds: list[Literal["manoeuvring", "adsb", "radar"]]
    kind_intruders: list[PositiveInt]
    scenarios: PositiveInt


def run_label(intruders: int, seed: int) -> str:
    """Return the folder name of the run trained on ``intruders`` with ``seed``: ``cnn_4_s2``."""
    return f"cnn_{intruders}_s{seed}"


class Run(StrictModel):
    """One training run: an option (or the base) at an intruder count and a seed."""

    option: str
    intruders: PositiveInt
    seed: NonNegativeInt
    data: str
    train_data: str
    """What the run trains on, the train stage's dep (:meth:`Arm.train_data`)."""

    def key(self) -> str:
        """Return the stage item name: ``long-4-s2``."""
        return f"{self.option}-{self.intruders}-s{self.seed}"

    def label(self) -> str:
        """Return the run's folder name under its option: ``cnn_4_s2``."""
        return run_label(self.intruders, self.seed)


class RunTest(StrictModel):
    """One run flown greedily on one test set."""

    option: str
    intruders: PositiveInt
    seed: NonNegativeInt
    set: str
    n: PositiveInt
    scenarios: str

    def run_label(self) -> str:
        """Return the folder name of the run it tests (:func:`run_label`)."""
        return run_label(self.intruders, self.seed)

    def key(self) -> str:
        """Return the stage item name: ``long-4-s2-radar-8``."""
        return f"{self.option}-{self.intruders}-s{self.seed}-{self.set}-{self.n}"


class BaselineRun(StrictModel):
    """One baseline flown on every test set of one kind (or the straight sets)."""

    policy: str
    set: str

    def key(self) -> str:
        """Return the stage item name: ``planner-radar``."""
        return f"{self.policy}-{self.set}"


class PlanSpec(StrictModel):
    """The plan without its matrices: what they are derived from, checked."""

    base: BaseSpec
    seeds: list[NonNegativeInt] = Field(min_length=1)
    budget: str
    test: SetsSpec
    baselines: list[str] = Field(min_length=1)
    options: dict[str, OptionSpec]
    rules: Rules

    @model_validator(mode="after")
    def _names(self) -> PlanSpec:
        for name in self.options:
            if name in (BASE, BASELINES_GROUP) or not name.isalnum() or not name.islower():
                raise ValueError(
                    f"options: {name!r} must be lower-case letters and digits, and neither "
                    f"{BASE!r} nor {BASELINES_GROUP!r} (it names stages and folders)"
                )
        known = set(BASELINES) | set(BASELINES_ERRATUM)
        if set(self.baselines) - known:
            raise ValueError(f"baselines: unknown {sorted(set(self.baselines) - known)}")
        straight, kinds = set(self.test.straight), set(self.test.kind_intruders)
        if set(self.rules.straight_target.least) != straight:
            raise ValueError("rules.straight_target.least: one value per straight test count")
        if set(self.rules.improves.counts) - straight:
            raise ValueError("rules.improves.counts: each must be a straight test count")
        if set(self.rules.traffic_target.counts) - kinds:
            raise ValueError("rules.traffic_target.counts: each must be a kind's test count")
        for name, arm in self.arms().items():
            if name == BASE and not arm.built:
                raise ValueError("base: every option departs from it, so it must be built")
            if arm.tests_on == "own" and set(arm.train_intruders) - set(self.test.straight):
                raise ValueError(
                    f"{name}: tests_on own needs a straight test set at each training count"
                )
        return self

    def arms(self) -> dict[str, BaseSpec | OptionSpec]:
        """Return the base and every option, by name, the base first."""
        return {BASE: self.base, **self.options}


class Plan(PlanSpec):
    """``studies/ceiling/plan.yaml``, checked: every name is one the code knows and the stored
    matrices are exactly what the plan's options, counts, seeds and sets make."""

    runs: dict[str, Run]
    tests: dict[str, RunTest]
    straight_baselines: dict[str, BaselineRun]
    traffic_baselines: dict[str, BaselineRun]

    @model_validator(mode="after")
    def _matrices_are_derived(self) -> Plan:
        for field, expected in _matrices(self).items():
            stored = getattr(self, field)
            if stored != expected:
                wrong = sorted(set(stored) ^ set(expected)) or sorted(
                    k for k in stored if stored[k] != expected[k]
                )
                raise ValueError(
                    f"{field}: not what the plan makes (first differences: {wrong[:3]}); "
                    "`python -m cdr.study.ceiling` prints the matrices"
                )
        return self


def sets_of(plan: PlanSpec, arm: Arm, k: int) -> list[tuple[str, int]]:
    """Return the (set, count) pairs a run of ``arm`` trained on ``k`` intruders is tested on:
    the straight sets first, then each kind's, each in the plan's order."""
    largest = max(arm.train_intruders)

    def tested(n: int) -> bool:
        return arm.tests_on == "every" or n == k or (k == largest and n > largest)

    pairs = [(STRAIGHT, n) for n in plan.test.straight if tested(n)]
    return pairs + [
        (kind, n) for kind in plan.test.kinds for n in plan.test.kind_intruders if tested(n)
    ]


def scenario_path(test_set: str, n: int) -> str:
    """Return the stored test set of ``n`` intruders (the default pipeline's): the straight
    ``data/scenarios/test_<n>.parquet`` or a kind's ``data/scenarios_traffic/<kind>/...``."""
    if test_set == STRAIGHT:
        return f"{STRAIGHT_DATA}/test_{n}.parquet"
    return f"{TRAFFIC_DATA}/{test_set}/test_{n}.parquet"


def expected_runs(plan: PlanSpec) -> dict[str, Run]:
    """Return every training run of the built arms: arm x its training counts x seeds."""
    runs = [
        Run(option=name, intruders=k, seed=seed, data=arm.data, train_data=arm.train_data(k))
        for name, arm in plan.arms().items()
        if arm.built
        for k, seed in itertools.product(arm.train_intruders, plan.seeds)
    ]
    return {r.key(): r for r in runs}


def expected_tests(plan: PlanSpec) -> dict[str, RunTest]:
    """Return every test of every run (:func:`sets_of`)."""
    arms = plan.arms()
    tests = [
        RunTest(
            option=run.option,
            intruders=run.intruders,
            seed=run.seed,
            set=s,
            n=n,
            scenarios=scenario_path(s, n),
        )
        for run in expected_runs(plan).values()
        for s, n in sets_of(plan, arms[run.option], run.intruders)
    ]
    return {t.key(): t for t in tests}


def expected_baselines(plan: PlanSpec, *, traffic: bool) -> dict[str, BaselineRun]:
    """Return each baseline on the straight sets, or on each traffic kind's sets."""
    sets = plan.test.kinds if traffic else [STRAIGHT]
    runs = [BaselineRun(policy=p, set=s) for s in sets for p in plan.baselines]
    return {r.key(): r for r in runs}


def _matrices(plan: PlanSpec) -> dict[str, dict]:
    """Return the four matrices plan.yaml holds, by field, derived from ``plan``."""
    return {
        "runs": expected_runs(plan),
        "tests": expected_tests(plan),
        "straight_baselines": expected_baselines(plan, traffic=False),
        "traffic_baselines": expected_baselines(plan, traffic=True),
    }


def run_dir(runs: Path, run: Run) -> Path:
    """Return a run's folder (its curves and summary) under the study's ``runs`` folder
    (``studies/ceiling/runs``): ``<arm>/cnn_<k>_s<seed>``."""
    return runs / run.option / run.label()


def metrics_dir(metrics: Path, test_set: str, arm: str) -> Path:
    """Return the folder of an arm's tests on one kind of set under the report's ``metrics``
    folder (``reports/ceiling/metrics``): ``<set>/<arm>``, holding one folder per run
    (``cnn_<k>_s<seed>/test_<n>.json``, as :func:`cdr.outputs.results.load_test_metrics`
    reads them). The per-episode tables are laid out alike under ``studies/ceiling/episodes``."""
    return metrics / test_set / arm


def baseline_metrics_dir(metrics: Path, test_set: str) -> Path:
    """Return the folder of the baselines' tests on one kind of set
    (``<set>/baselines/<policy>/test_<n>.json``)."""
    return metrics / test_set / BASELINES_GROUP


def load_plan(path: str | Path) -> Plan:
    """Return the validated plan at ``path``; ConfigError naming the file and the key."""
    path = Path(path)
    data = read_yaml(path, "ceiling ablation plan", "a mapping with the base, options and rules")
    return validate(Plan, data, source=str(path))


def matrices_yaml(plan: PlanSpec) -> str:
    """Return the four matrices of ``plan`` as plan.yaml holds them (one flow mapping per
    item), derived afresh from its options."""
    blocks = []
    for field, items in _matrices(plan).items():
        lines = [f"{field}:"]
        for key, item in items.items():
            flow = yaml.safe_dump(item.model_dump(), default_flow_style=True, sort_keys=False)
            lines.append(f"  {key}: {flow.strip()}")
        blocks.append("\n".join(lines))
    return "\n".join(blocks) + "\n"


def main() -> None:
    """Print the matrices of studies/ceiling/plan.yaml (its options read without them)."""
    import sys

    path = Path(sys.argv[1] if len(sys.argv) > 1 else "studies/ceiling/plan.yaml")
    data = read_yaml(path, "ceiling ablation plan", "a mapping with the base, options and rules")
    for field in Plan.model_fields.keys() - PlanSpec.model_fields.keys():
        data.pop(field, None)
    sys.stdout.write(matrices_yaml(validate(PlanSpec, data, source=str(path))))


if __name__ == "__main__":
    main()
