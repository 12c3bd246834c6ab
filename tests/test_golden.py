"""tools/golden.py's choice of what a record renews (the builds themselves are the protocol's
own run: docs/refactoring.md)."""

from __future__ import annotations

import sys

from scratch_repo import ROOT

sys.path.insert(0, str(ROOT / "tools"))

import golden

PIPELINE = "studies/readings/dvc.yaml"
CODE_CHANGED = [{"changed deps": {"../../src/cdr/sim/geometry.py": "modified"}}]
ONLY_MISSING = [
    {"changed outs": {"models/x/model_best.zip": "not in cache"}},
    {"changed deps": {"../../data/scenarios/test_1.parquet": "deleted"}},
]


def test_a_stage_whose_code_changed_is_renewed_and_one_that_only_lacks_data_is_not():
    status = {f"{PIPELINE}:train@a": CODE_CHANGED, f"{PIPELINE}:train@b": ONLY_MISSING}
    assert golden.stale(status, {"train@a", "train@b"}) == [f"{PIPELINE}:train@a"]


def test_a_stage_never_run_is_left_alone_whatever_its_status():
    # A study's unfinished run: dvc status lists it as changed, but it has no lock entry, and
    # committing it would record outputs that do not exist.
    status = {f"{PIPELINE}:train@done": CODE_CHANGED, f"{PIPELINE}:train@never": CODE_CHANGED}
    assert golden.stale(status, {"train@done"}) == [f"{PIPELINE}:train@done"]


def test_stages_of_the_root_pipeline_are_named_without_a_file():
    assert golden.stale({"report": CODE_CHANGED}, {"report"}) == ["report"]


def test_every_pipeline_of_the_real_stages_is_an_input_of_the_build_key():
    for pipeline in golden.REAL_STAGES:
        assert any(pipeline == i or pipeline.startswith(i + "/") for i in golden.INPUTS), pipeline
