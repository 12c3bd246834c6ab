"""The readings study (issue 23): the paper's claims under each reading of what it leaves open.

``studies/readings/plan.yaml`` names every point where the paper is silent or ambiguous, with
the sentence it reads, the study's choice and the alternatives (*readings*); the rules that turn
the runs into verdicts, fixed before the runs; and the run list that ``studies/readings/
dvc.yaml`` iterates over. Each reading's parameters are ``studies/readings/params/<reading>.yaml``,
which extends the base (``studies/readings/params.yaml``: Table 1 on the study's environment)
and departs from it in one way. This module reads and checks the plan
(:func:`load_plan`, :func:`departure`); :mod:`cdr.study.report.readings` writes the report.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import Field, PositiveInt, model_validator

from cdr.common.config import (
    ConfigError,
    Params,
    StrictModel,
    flatten,
    load_params,
    read_yaml,
    validate,
)
from cdr.common.names import Model, run_label

#: Where a reading's parameter file is, relative to the plan's folder.
PARAMS_DIR = "params"


class Point(StrictModel):
    """One point the paper leaves open."""

    title: str
    paper: str = Field(description="The paper's sentence that the point reads, with where.")
    study: str = Field(description="The study's choice (the study of record's).")
    readings: dict[str, str] = Field(
        min_length=1, description="Each reading of the point: its name and what it sets."
    )


class Reading(StrictModel):
    """A reading as the screen runs it."""

    point: str
    models: list[Model] = Field(min_length=1)


class Reference(StrictModel):
    """The reference row: runs made elsewhere (the study's tuned agent)."""

    title: str
    runs_dir: str
    metrics_dir: str


class Phase(StrictModel):
    """The screen's or the confirm's seeds and intruder counts."""

    intruders: PositiveInt | list[PositiveInt]
    seeds: list[int] = Field(min_length=1)

    def counts(self) -> list[int]:
        """Return the intruder counts as a list."""
        return [self.intruders] if isinstance(self.intruders, int) else list(self.intruders)


class Run(StrictModel):
    """One training run (a train and an evaluate stage)."""

    reading: str
    model: Model
    intruders: PositiveInt
    seed: int

    def key(self) -> str:
        """Return the run's key in ``runs`` (its stages' name after the ``@``)."""
        return f"{self.reading}-{self.model}-{self.intruders}-s{self.seed}"

    def label(self) -> str:
        """Return the run's folder name, ``<model>_<n>_s<seed>``."""
        return run_label(self.model, self.intruders, self.seed)


class Plan(StrictModel):
    """``studies/readings/plan.yaml``."""

    base: str
    points: dict[str, Point] = Field(min_length=1)
    readings: dict[str, Reading] = Field(min_length=1)
    reference: Reference
    screen: Phase
    confirm: Phase
    rules: dict[str, str] = Field(min_length=1)
    added_after_data: list[str] = Field(
        default_factory=list, description="Rules added after the data they judge were seen."
    )
    runs: dict[str, Run] = Field(min_length=1)

    @model_validator(mode="after")
    def _consistent(self) -> Plan:
        named = {r: p for p, point in self.points.items() for r in point.readings}
        if set(named) != set(self.readings):
            raise ValueError(
                f"the points' readings {sorted(named)} and the screen's readings "
                f"{sorted(self.readings)} differ"
            )
        for name, reading in self.readings.items():
            if named[name] != reading.point:
                raise ValueError(f"reading {name!r} is listed under point {named[name]!r}")
        if self.base not in self.readings:
            raise ValueError(f"the base {self.base!r} is not one of the readings")
        for key, run in self.runs.items():
            if run.key() != key:
                raise ValueError(f"run {key!r} must be keyed {run.key()!r}")
            if run.reading not in self.readings:
                raise ValueError(f"run {key!r}: unknown reading {run.reading!r}")
        beyond = sorted(set(self.runs) - self.screen_runs() - self.confirm_grid())
        if beyond:
            raise ValueError(
                f"runs {beyond} are in neither the screen's nor the confirm's seeds and counts"
            )
        unknown = sorted(set(self.added_after_data) - set(self.rules))
        if unknown:
            raise ValueError(f"added_after_data names rules that do not exist: {unknown}")
        return self

    def _grid(self, phase: Phase) -> set[str]:
        return {
            Run(reading=name, model=model, intruders=k, seed=seed).key()
            for name, reading in self.readings.items()
            for model in reading.models
            for k in phase.counts()
            for seed in phase.seeds
        }

    def screen_runs(self) -> set[str]:
        """Return the keys of the screen's runs: readings x their models x the screen's seeds."""
        return self._grid(self.screen)

    def confirm_grid(self) -> set[str]:
        """Return the keys a confirm may plan: readings x their models x the confirm's counts
        and seeds (the screen's runs are among them where the phases overlap)."""
        return self._grid(self.confirm)

    def runs_of(self, reading: str) -> list[Run]:
        """Return the planned runs of ``reading``, in the plan's order."""
        return [run for run in self.runs.values() if run.reading == reading]

    def screen_runs_of(self, reading: str) -> list[Run]:
        """Return the planned screen runs of ``reading``, in the plan's order."""
        screen = self.screen_runs()
        return [run for run in self.runs_of(reading) if run.key() in screen]

    def confirmed(self) -> list[str]:
        """Return the readings whose confirm is planned (a run beyond the screen's), in the
        plan's order. Their confirm judges every planned run of theirs, the screen's too."""
        screen = self.screen_runs()
        return [
            name
            for name in self.readings
            if any(run.key() not in screen for run in self.runs_of(name))
        ]


def load_plan(path: str | Path) -> Plan:
    """Return the validated plan at ``path``; ConfigError naming the file and the key."""
    path = Path(path)
    data = read_yaml(path, "readings plan", "a mapping with points, readings, rules and runs")
    return validate(Plan, data, source=str(path))


def reading_params_path(plan_path: str | Path, reading: str) -> Path:
    """Return ``params/<reading>.yaml`` beside the plan."""
    return Path(plan_path).parent / PARAMS_DIR / f"{reading}.yaml"


def reading_params(plan_path: str | Path, reading: str) -> Params:
    """Return the validated parameters of ``reading``."""
    path = reading_params_path(plan_path, reading)
    if not path.is_file():
        raise ConfigError(f"reading {reading!r} has no parameter file {path}")
    return load_params(path)


def departure(plan_path: str | Path, reading: str, base: str) -> dict[str, tuple[Any, Any]]:
    """Return what ``reading``'s parameters set differently from ``base``'s.

    ``{dotted key: (base value, reading value)}`` over the whole validated parameters, so
    that a reading that changes more than it says (or nothing) shows it.
    """
    ours = flatten(reading_params(plan_path, reading).model_dump())
    theirs = flatten(reading_params(plan_path, base).model_dump())
    return {
        key: (theirs.get(key), value)
        for key, value in sorted(ours.items())
        if theirs.get(key) != value
    }


def stated_keys(plan_path: str | Path, reading: str) -> set[str]:
    """Return the dotted keys that ``reading``'s own file states (not those it extends)."""
    path = reading_params_path(plan_path, reading)
    data = dict(read_yaml(path, "reading parameters", "a mapping of parameter sections"))
    data.pop("extends", None)
    return set(flatten(data))


__all__ = [
    "Plan",
    "Point",
    "Reading",
    "Run",
    "departure",
    "load_plan",
    "reading_params",
    "reading_params_path",
    "stated_keys",
]
