"""The scheduling rules of ``cdr repro``, by hand: the list schedule, what a stage reserves,
which command a stage runs, and where a stage's expected time comes from."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cdr.pipeline import resources, schedule, timing
from cdr.pipeline.runner import _run_dir
from cdr.pipeline.schedule import SimStage, simulate
from cdr.pipeline.stages import StageInfo


def _stage(address: str, seconds: float, cpus: float = 1.0, *upstream: str) -> SimStage:
    return SimStage(address, seconds, cpus, frozenset(upstream))


# A diamond: a (10 s) -> b (30 s), c (20 s) -> d (5 s); b and c are independent.
DIAMOND = [
    _stage("a", 10),
    _stage("b", 30, 1, "a"),
    _stage("c", 20, 1, "a"),
    _stage("d", 5, 1, "b", "c"),
]


def test_a_diamond_on_one_core_takes_the_sum_and_on_two_its_critical_path():
    assert simulate(DIAMOND, 1).wall_seconds == 65
    two = simulate(DIAMOND, 2)
    assert two.wall_seconds == 45  # a, then b beside c, then d: 10 + 30 + 5
    assert two.critical_path == ("a", "b", "d") and two.critical_seconds == 45
    assert two.bound == "critical path"
    assert two.work_cpu_seconds == 65
    assert two.starts == {"a": 0, "b": 10, "c": 10, "d": 40}


def test_the_longest_chain_starts_first():
    # Two roots on one core: x (5 s) leads to a 100 s stage, y (50 s) to nothing.
    stages = [_stage("y", 50), _stage("x", 5), _stage("z", 100, 1, "x")]
    plan = simulate(stages, 2)
    assert plan.starts["x"] == 0 and plan.starts["z"] == 5
    assert plan.wall_seconds == 105
    assert schedule.priorities(stages) == {"x": 105, "y": 50, "z": 100}


def test_a_two_cpu_stage_waits_for_two_free_cpus_and_a_small_one_fills_in():
    # On 2 cores: t1 (2 CPUs, 10 s) runs alone; e (1 CPU) and t2 (2 CPUs) follow.
    stages = [_stage("t1", 10, 2), _stage("e", 4, 1, "t1"), _stage("t2", 10, 2)]
    plan = simulate(stages, 2)
    assert plan.starts["t1"] == 0 or plan.starts["t2"] == 0
    assert plan.wall_seconds == 24  # 10 + 10 + 4: no two of them fit together
    assert simulate(stages, 4).wall_seconds == 14


def test_a_bad_core_count_or_stage_is_refused():
    with pytest.raises(ValueError, match="cores must be at least 1"):
        simulate(DIAMOND, 0)
    with pytest.raises(ValueError, match="bad: seconds -1"):
        simulate([_stage("bad", -1)], 2)


@st.composite
def dags(draw):
    n = draw(st.integers(1, 12))
    stages = []
    for i in range(n):
        ups = draw(st.sets(st.integers(0, i - 1), max_size=3)) if i else set()
        stages.append(
            _stage(
                f"s{i}",
                draw(st.integers(1, 100)),
                draw(st.sampled_from([1.0, 2.0])),
                *(f"s{u}" for u in ups),
            )
        )
    return stages


@settings(max_examples=200, deadline=None)
@given(dags(), st.integers(1, 8))
def test_a_schedule_respects_dependencies_and_the_bounds(stages, cores):
    plan = simulate(stages, cores)
    by = {s.address: s for s in stages}
    for s in stages:  # every stage starts after its upstream finished
        for u in s.upstream:
            assert plan.starts[s.address] >= plan.starts[u] + by[u].seconds
    # Never faster than the longest chain or than the work spread over the cores; never
    # slower than one stage at a time.
    assert plan.wall_seconds >= plan.critical_seconds - 1e-9
    assert plan.wall_seconds >= plan.work_cpu_seconds / cores - 1e-9
    assert plan.wall_seconds <= sum(s.seconds for s in stages) + 1e-9


@pytest.mark.parametrize(
    ("cmd", "kind"),
    [
        ("cdr train --model mlp --out runs/mlp_1_s0", "train"),
        ("cd .. && cdr ablation train --config best", "ablation train"),
        ('python -c "import a; b()" 3', "python"),
        ("cdr tune --model cnn --fresh && test cnn != cnn", "test"),
        ('python -c "unclosed', ""),
    ],
)
def test_the_command_a_stage_runs(cmd: str, kind: str):
    assert resources.command_kind(cmd) == kind


def test_a_stage_reserves_the_cpus_its_params_give_it():
    threads = {"train.torch_threads": 2}
    assert resources.cpus("cdr train --model cnn", threads) == 2
    # Declared as a section, DVC gives the value nested.
    assert resources.cpus("cd .. && cdr ablation train", {"train": {"torch_threads": 3}}) == 3
    tune = {"train.torch_threads": 2, "tune.n_workers": 3}
    assert resources.cpus("cdr tune --model mlp", tune) == 6
    assert resources.cpus("cdr evaluate --policy mlp", threads) == 1
    assert resources.cpus("cdr train --model cnn", {}) == 1


def test_a_stage_reserves_its_measured_memory_with_a_margin_else_its_kinds_default():
    measured = resources.reservation("cdr train", {}, 2 * resources.GIB)
    assert measured.memory == int(2 * resources.GIB * resources.MEMORY_MARGIN)
    assert measured.measured
    default = resources.reservation("cdr train", {}, None)
    assert default.memory == resources.DEFAULT_MEMORY["train"] and not default.measured
    assert resources.reservation("cdr figures", {}, None).memory == resources.GIB


def test_the_run_folder_of_a_train_command_holds_its_checkpoint():
    assert _run_dir("cdr train --model mlp --out runs/mlp_1_s0 --params p.yaml") == (
        "runs/mlp_1_s0"
    )
    assert _run_dir("cdr train --out=runs/x") == "runs/x"
    assert _run_dir("cdr evaluate --out runs/x") is None


def _info(address: str, cmd: str, git_outs: tuple[str, ...]) -> StageInfo:
    return StageInfo(address, address, "dvc.yaml", cmd, ".", frozenset(), (), git_outs, (), ())


def test_a_stage_time_comes_from_here_then_from_its_run_then_from_its_kind(tmp_path: Path):
    run = tmp_path / "runs" / "mlp_1_s0"
    run.mkdir(parents=True)
    (run / "summary.json").write_text(json.dumps({"train_seconds": 100.0}))
    info = _info("train@mlp-1-0", "cdr train --out runs/mlp_1_s0", ("runs/mlp_1_s0/run.json",))
    history = resources.History(tmp_path)
    assert timing.stage_seconds(tmp_path, info, history) == (
        100.0 + timing.TRAIN_OVERHEAD_S,
        "run summary",
    )
    history.add("train@mlp-1-0", 42.0, 10**9, "node", "done")
    assert timing.stage_seconds(tmp_path, info, resources.History(tmp_path)) == (
        42.0,
        "measured here",
    )
    figures = _info("figures", "cdr figures", ("reports/figures",))
    assert timing.stage_seconds(tmp_path, figures, history) == (
        timing.KIND_SECONDS["figures"],
        "kind's cost",
    )
