"""The readings study (studies/readings): its plan, each reading's one departure, its run list."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from scratch_repo import ROOT

from cdr.common.config import ConfigError
from cdr.study.readings import (
    Run,
    departure,
    load_plan,
    reading_params_path,
    stated_keys,
)

STUDY = ROOT / "studies" / "readings"
PLAN = STUDY / "plan.yaml"


@pytest.fixture(scope="module")
def plan():
    return load_plan(PLAN)


def test_the_runs_are_the_screens_and_then_the_confirms(plan):
    runs = set(plan.runs)
    assert plan.screen_runs() <= runs
    confirm = {
        Run(reading=r, model=m, intruders=k, seed=s).key()
        for r, reading in plan.readings.items()
        for m in reading.models
        for k in plan.confirm.counts()
        for s in plan.confirm.seeds
    }
    assert runs - plan.screen_runs() <= confirm


@pytest.mark.parametrize("reading", sorted(load_plan(PLAN).readings))
def test_each_reading_departs_from_the_base_in_what_its_file_states_only(plan, reading):
    changed = departure(PLAN, reading, plan.base)
    stated = stated_keys(PLAN, reading)
    assert set(changed) == stated
    assert bool(stated) == (reading != plan.base)


def test_every_reading_has_its_file_and_only_the_network_reading_skips_the_mlp(plan):
    for name, reading in plan.readings.items():
        assert reading_params_path(PLAN, name).is_file()
        cnn_only = plan.points[reading.point].title.startswith("The network")
        assert reading.models == (["cnn"] if cnn_only else ["cnn", "mlp"]), name


def test_the_pipeline_iterates_over_the_plans_runs():
    pipeline = yaml.safe_load((STUDY / "dvc.yaml").read_text())
    assert pipeline["vars"] == ["plan.yaml:runs"]
    for stage in ("train", "evaluate"):
        assert pipeline["stages"][stage]["foreach"] == "${runs}"


def test_a_plan_that_disagrees_with_itself_is_refused(tmp_path: Path):
    data = yaml.safe_load(PLAN.read_text())
    data["readings"]["lr_atari"]["point"] = "reward"
    bad = tmp_path / "plan.yaml"
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match="lr_atari"):
        load_plan(bad)
    data = yaml.safe_load(PLAN.read_text())
    data["runs"]["base-cnn-1-s0"]["seed"] = 7
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match="base-cnn-1-s7"):
        load_plan(bad)
