"""The ceiling ablation's pipeline (studies/ceiling, issue 25 parts 2 and 3): its plan's arms,
the matrices derived from them, the test-set rule, and the parameter files of each arm."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from scratch_repo import ROOT

from cdr.common.config import ConfigError, load_params, merge
from cdr.common.names import STATISTICS
from cdr.study import ceiling
from cdr.study.ceiling import STRAIGHT, load_plan, sets_of
from cdr.study.plan import combine
from cdr.study.report import ceiling as report

STUDY = ROOT / "studies" / "ceiling"
PLAN = STUDY / "plan.yaml"


def _pipeline() -> dict:
    return yaml.safe_load((STUDY / "dvc.yaml").read_text())


def _data() -> dict:
    return yaml.safe_load(PLAN.read_text())


# The plan's matrices --------------------------------------------------------------------------


def test_the_plan_runs_every_built_arm_at_its_counts_and_seeds():
    plan = load_plan(PLAN)
    built = [name for name, arm in plan.arms().items() if arm.built]
    assert built[0] == ceiling.BASE
    expected = sum(len(plan.arms()[a].train_intruders) for a in built) * len(plan.seeds)
    assert len(plan.runs) == expected
    assert {r.option for r in plan.runs.values()} == set(built)
    # An option whose code is not written has no stages.
    assert not {r.option for r in plan.runs.values()} & {
        n for n, a in plan.options.items() if not a.built
    }
    # The dense arm trains on its own 8-intruder sets; every other on the default ones.
    assert {(r.intruders, r.data) for r in plan.runs.values() if r.option == "dense"} == {
        (8, "data/scenarios_dense")
    }


def test_a_run_is_tested_on_its_own_count_and_the_largest_count_on_every_larger_set():
    plan = load_plan(PLAN)
    base = plan.base
    assert sets_of(plan, base, 2) == [(STRAIGHT, 2)]
    assert sets_of(plan, base, 1) == [
        (STRAIGHT, 1),
        ("manoeuvring", 1),
        ("adsb", 1),
        ("radar", 1),
    ]
    four = sets_of(plan, base, 4)
    assert [n for s, n in four if s == STRAIGHT] == [4, 6, 8]
    assert {(s, n) for s, n in four if s != STRAIGHT} == {
        (kind, n) for kind in plan.test.kinds for n in (4, 8)
    }
    # `every`: each set, straight and every kind's.
    dense = sets_of(plan, plan.options["dense"], 8)
    assert len(dense) == len(plan.test.straight) + len(plan.test.kinds) * len(
        plan.test.kind_intruders
    )


def test_every_set_of_every_count_is_flown_by_each_arm_and_baseline():
    """Each straight set and each kind's set is tested by every built arm (some seed-0 run of
    the arm) and flown by every baseline: the report compares them all on each set."""
    plan = load_plan(PLAN)
    sets = {(STRAIGHT, n) for n in plan.test.straight} | {
        (k, n) for k in plan.test.kinds for n in plan.test.kind_intruders
    }
    for arm in {r.option for r in plan.runs.values()}:
        tested = {(t.set, t.n) for t in plan.tests.values() if t.option == arm and t.seed == 0}
        assert tested == sets, arm
    flown = {(b.policy, b.set) for b in plan.straight_baselines.values()} | {
        (b.policy, b.set) for b in plan.traffic_baselines.values()
    }
    assert flown == {(p, s) for p in plan.baselines for s in [STRAIGHT, *plan.test.kinds]}


def test_the_tests_fly_the_default_pipelines_sets():
    """The sets the tests and baselines read are ones that the default pipeline generates
    (params.yaml's generate and traffic sections), and each baseline is flown there too."""
    plan, params = load_plan(PLAN), load_params(ROOT / "params.yaml")
    for test in plan.tests.values():
        if test.set == STRAIGHT:
            assert test.n in params.generate.test_intruders
            assert test.scenarios == f"{params.generate.out_dir}/test_{test.n}.parquet"
        else:
            assert test.set in params.traffic.kinds and test.n in params.traffic.intruders
            assert Path(test.scenarios).parent == Path(params.traffic.out_dir) / test.set
    assert set(plan.test.straight) == set(params.generate.test_intruders)
    assert set(plan.baselines) <= set(params.traffic.baselines)


def test_the_rules_numbers_are_the_numbers_of_their_texts():
    """The numbers that the report applies, added as data when the pipeline was built, are the
    ones the rules' texts (committed before) state."""
    rules = load_plan(PLAN).rules
    text = rules.straight_target.text
    for least in set(rules.straight_target.least.values()):
        assert f"at least {least}" in text
    assert f"at most {rules.straight_target.path_factor} times the planner's" in text
    assert "(4 and 8 intruders)" in rules.traffic_target.text
    assert rules.traffic_target.counts == [4, 8]
    assert rules.improves.counts == [1, 2, 3, 4] and "over 1-4 intruders" in rules.improves.text
    decision = rules.decision_time
    assert decision.counts == [1, 4, 8] and "at 1, 4 and 8 intruders" in decision.text
    assert f"at most {decision.growth} times its median at 1" in decision.text


def test_the_stored_matrices_are_what_the_module_prints():
    printed = subprocess.run(
        [sys.executable, "-m", "cdr.study.ceiling", str(PLAN)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    data = _data()
    assert yaml.safe_load(printed) == {
        k: data[k] for k in ("runs", "tests", "straight_baselines", "traffic_baselines")
    }


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d["runs"].pop("base-1-s0"), "runs: not what the plan makes"),
        (lambda d: d["runs"]["long-2-s1"].update(seed=7), "runs: not what the plan makes"),
        (lambda d: d["tests"].pop("base-4-s0-straight-8"), "tests: not what"),
        (lambda d: d["options"]["long"].update(train_intruders=[5]), "tests_on own needs"),
        (lambda d: d["options"]["attention"].update(built=False), "runs: not what"),
        (lambda d: d["options"]["curriculum"].update(curriculum=[1, 4]), "must be \\[4\\]"),
        (lambda d: d["traffic_baselines"].pop("planner-radar"), "traffic_baselines"),
        (lambda d: d["baselines"].append("mvp_sideways"), "baselines: unknown"),
        (lambda d: d["rules"].pop("traffic_target"), "rules.traffic_target"),
        (lambda d: d["rules"]["straight_target"]["least"].pop(8), "one value per straight"),
        (lambda d: d["rules"]["traffic_target"]["counts"].append(2), "a kind's test count"),
        (lambda d: d["options"].update(base=d["options"]["long"]), "neither 'base'"),
        (lambda d: d["base"].update(built=False), "must be built"),
        (lambda d: d["options"]["long"].update(tests_on="some"), "tests_on"),
    ],
)
def test_an_inconsistent_plan_is_refused_by_name(tmp_path: Path, change, message):
    data = _data()
    change(data)
    path = tmp_path / "plan.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=message):
        load_plan(path)


# The pipeline and the arms' parameters -------------------------------------------------------


def test_the_pipeline_iterates_over_the_plans_matrices():
    pipeline = _pipeline()
    assert pipeline["vars"] == ["plan.yaml:runs,tests,straight_baselines,traffic_baselines"]
    stages = pipeline["stages"]
    assert stages["train"]["foreach"] == "${runs}"
    assert stages["test"]["foreach"] == "${tests}"
    assert stages["baselines"]["foreach"] == "${straight_baselines}"
    assert stages["baselines_traffic"]["foreach"] == "${traffic_baselines}"
    # Each test reads the model its run's train stage writes, and the set it names.
    train, test = stages["train"]["do"], stages["test"]["do"]
    model = "models/${item.option}/cnn_${item.intruders}_s${item.seed}/model_best.zip"
    assert model in train["outs"] and model in test["deps"]
    assert "--scenarios ${item.scenarios}" in test["cmd"]
    assert "../../${item.scenarios}" in test["deps"]
    # The dense arm's sets are the output of the stage that makes them.
    runs = load_plan(PLAN).runs.values()
    for arm in ("dense", "curriculum"):
        data = {r.data for r in runs if r.option == arm}
        assert [f"../../{d}" for d in data] == stages[f"generate_{arm}"]["outs"]
    # A run depends on what it trains on: its count's set, or a curriculum's whole folder.
    assert "../../${item.train_data}" in train["deps"]
    assert {r.train_data for r in runs if r.option == "curriculum"} == {"data/scenarios_curriculum"}
    assert {r.train_data for r in runs if r.option == "base" and r.intruders == 2} == {
        "data/scenarios/train_2.parquet"
    }


def test_each_built_arm_has_a_params_file_that_states_its_departure():
    plan = load_plan(PLAN)
    shared = load_params(STUDY / "params.yaml")
    assert shared.evaluate.test_scenarios is None  # all 1,000 scenarios of each set
    assert shared.train.seeds == plan.seeds
    arms = {r.option for r in plan.runs.values()}
    files = {p.stem for p in (STUDY / "params").glob("*.yaml")}
    assert arms == files
    p = {arm: load_params(STUDY / "params" / f"{arm}.yaml") for arm in arms}
    base = p[ceiling.BASE]
    assert base == shared  # the base departs from nothing
    assert p["long"].train.timesteps["cnn"] == 4 * base.train.timesteps["cnn"]
    assert p["dense"].generate.out_dir == plan.options["dense"].data
    assert p["dense"].train.intruders == plan.options["dense"].train_intruders
    assert (p["manoeuvring"].train.traffic, p["radar"].train.traffic) == ("manoeuvring", "radar")
    assert p["attention"].train.observation_of("cnn") == "ssd_set"
    assert p["attention"].env.observation.max_intruders >= max(plan.test.straight)
    curriculum = plan.options["curriculum"]
    assert p["curriculum"].train.curriculum == curriculum.curriculum
    assert p["curriculum"].train.intruders == curriculum.train_intruders
    assert p["curriculum"].generate.out_dir == curriculum.data
    # Every count of the curriculum has a training set in its folder.
    assert set(curriculum.curriculum) <= set(p["curriculum"].generate.intruders)
    # Everything else is the base's: each file changes only what its option names.
    for arm, changed in {
        "long": {"train"},
        "dense": {"generate", "train"},
        "curriculum": {"generate", "train"},
        "manoeuvring": {"train"},
        "radar": {"train"},
        "attention": {"train"},
    }.items():
        same = set(type(base).model_fields) - changed
        assert all(getattr(p[arm], f) == getattr(base, f) for f in same), arm


def _resolve(template: str, item: dict) -> str:
    for key, value in item.items():
        template = template.replace(f"${{item.{key}}}", str(value))
    return template


def test_the_pipelines_paths_are_where_the_module_says():
    """dvc.yaml writes each run's summary, each test's metrics and episodes, and each
    baseline's, where :mod:`cdr.study.ceiling` says they are."""
    plan, stages = load_plan(PLAN), _pipeline()["stages"]
    metrics, episodes = Path("../../reports/ceiling/metrics"), Path("episodes")
    run = plan.runs["long-4-s2"]
    summary = _resolve(next(iter(stages["train"]["do"]["metrics"][0])), run.model_dump())
    assert Path(summary) == ceiling.run_dir(Path("runs"), run) / "summary.json"
    test = plan.tests["long-4-s2-radar-8"]
    do = stages["test"]["do"]
    out = Path(_resolve(next(iter(do["metrics"][0])), test.model_dump()))
    assert out == ceiling.metrics_dir(metrics, "radar", "long") / run.label() / "test_8.json"
    csv = Path(_resolve(do["outs"][0], test.model_dump()))
    assert csv == ceiling.metrics_dir(episodes, "radar", "long") / run.label() / "test_8.csv"
    for stage, item in (
        ("baselines", plan.straight_baselines["planner-straight"]),
        ("baselines_traffic", plan.traffic_baselines["planner-radar"]),
    ):
        do = stages[stage]["do"]
        folder = Path(_resolve(next(iter(do["metrics"][0])), item.model_dump()))
        assert folder == ceiling.baseline_metrics_dir(metrics, item.set) / "planner"
        assert Path(_resolve(do["outs"][0], item.model_dump())) == (
            ceiling.baseline_metrics_dir(episodes, item.set) / "planner"
        )


# The report's rules, on synthetic test metrics ----------------------------------------------


def _summary(policy: str, n: int, values: dict, half: float = 0.005, **extra) -> dict:
    """A test summary as `cdr evaluate` writes it: each statistic with an interval of +-half."""
    data = {"policy": policy, "n_intruders": n, "n_episodes": 1000, **extra}
    for stat in STATISTICS:
        v = values.get(stat, 0.0)
        data |= {stat: v, f"{stat}_ci_low": v - half, f"{stat}_ci_high": v + half}
    return data


def _study(tmp_path: Path, arm_values, planner_values=None) -> Path:
    """Copy the plan and the study's params into tmp_path, and write every test of the plan
    with ``arm_values(test)`` (None: not written) and every baseline's with
    ``planner_values(set, n)`` (the planner's; the other baselines get zeros)."""
    study = tmp_path / "studies" / "ceiling"
    shutil.copytree(STUDY / "params", study / "params")
    (study / "params.yaml").write_text(
        (STUDY / "params.yaml").read_text().replace("../../params.yaml", str(ROOT / "params.yaml"))
    )
    shutil.copy(PLAN, study / "plan.yaml")
    plan = load_plan(PLAN)
    metrics = tmp_path / "reports" / "ceiling" / "metrics"
    for test in plan.tests.values():
        values = arm_values(test)
        if values is None:
            continue
        path = ceiling.metrics_dir(metrics, test.set, test.option)
        path = path / f"cnn_{test.intruders}_s{test.seed}" / f"test_{test.n}.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        summary = _summary("cnn", test.n, values, train_intruders=test.intruders,
                           train_seed=test.seed)  # fmt: skip
        path.write_text(json.dumps(summary))
    for b in [*plan.straight_baselines.values(), *plan.traffic_baselines.values()]:
        counts = plan.test.straight if b.set == STRAIGHT else plan.test.kind_intruders
        for n in counts:
            values = planner_values(b.set, n) if planner_values and b.policy == "planner" else {}
            path = ceiling.baseline_metrics_dir(metrics, b.set) / b.policy / f"test_{n}.json"
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(_summary(b.policy, n, values, half=0.01)))
    return study


def _report(study: Path) -> str:
    out = study.parents[1] / "reports" / "ceiling" / "README.md"
    report.write_report(study / "plan.yaml", out)
    return out.read_text()


def _line(text: str, *cells: str) -> str:
    """Return the one table line that holds every one of ``cells``."""
    found = [line for line in text.splitlines() if all(c in line for c in cells)]
    assert len(found) == 1, (cells, found)
    return found[0]


def _planner(test_set: str, n: int) -> dict:
    return {"success_rate": 0.80, "crr": 0.80, "extra_path_pct": 10.0}


def test_the_targets_cells_follow_the_plans_rules(tmp_path: Path):
    def values(test):
        safe = 0.995 if test.n <= 4 else 0.96
        if test.option == "long":  # safe, but twice the planner's extra path: no path cell
            return {"success_rate": safe, "crr": safe, "extra_path_pct": 20.0}
        if test.option == "dense" and test.n == 8:  # below 0.95 at 8 only
            return {"success_rate": 0.94, "crr": 0.99, "extra_path_pct": 12.0}
        if test.option == "radar" and test.set != STRAIGHT:  # overlaps the planner's interval
            return {"success_rate": 0.805, "crr": 0.99, "extra_path_pct": 12.0}
        return {"success_rate": safe, "crr": safe, "extra_path_pct": 12.0}

    text = _report(_study(tmp_path, values, _planner))
    assert _line(text, "| `base` |", "12 of 12", "6 of 6")
    assert _line(text, "| `long` |", "6 of 12")
    assert _line(text, "| `dense` |", "11 of 12", "6 of 6")
    assert _line(text, "| `radar` |", "12 of 12", "0 of 6")
    assert "| `dense` | 8 | 0.940" in _line(text, "| `dense` | 8 |", "0.95 | not met")
    assert _line(text, "| `radar` | `adsb` | 4 |", "| not met |")
    # Every option scores against the base on the straight sets at 1-4 intruders.
    assert _line(text, "| `long` |", "does not improve")
    assert "Improving: none." in text


def test_a_cell_that_one_seed_decides_is_fragile_and_a_missing_seed_is_not_run(tmp_path: Path):
    def values(test):
        if test.option == "base" and test.set == STRAIGHT and test.n == 1:
            # seeds 0.999, 0.999, 0.97: mean 0.989 (not met); without seed 2, met.
            return {"success_rate": 0.97 if test.seed == 2 else 0.999, "crr": 1.0}
        if test.option == "long" and test.seed == 2:
            return None  # long's seed 2 has not run
        return {"success_rate": 0.999, "crr": 0.999}

    text = _report(_study(tmp_path, values, _planner))
    assert _line(text, "| `base` | 1 |", "| not met (fragile) |")
    assert _line(text, "| `base` | 11 of 12 | 6 of 6 | not run | 1 |")  # one cell, fragile
    assert _line(text, "| `long` | not run | not run | not run | 0 |")
    assert _line(text, "| `long` | 2 |", "| not run |")
    assert "| `long` | 2 | 0.999 " in text  # the results: two of its three seeds
    # The base's seed 2 lowers its score: every option with all its seeds scores above it.
    assert _line(text, "| `manoeuvring` |", "**improves**")
    assert (
        "Improving: `dense`, `curriculum`, `attention`, `demonstrations`, `pretrain`, "
        "`manoeuvring`, `radar`." in text
    )
    # The report is deterministic: the same files give the same bytes.
    assert _report(tmp_path / "studies" / "ceiling") == text


def test_the_cells_read_only_the_cell_statistics_and_each_aggregate_stands_alone(tmp_path: Path):
    """A left-out seed's aggregate holds only ``CELL_STATISTICS``: the cells must come out the
    same from it as from every statistic, and a statistic's numbers must not depend on which
    others were aggregated with it (each bootstrap is seeded on its own)."""

    def values(test):
        spread = 0.01 * test.seed
        return {"success_rate": 0.97 + spread, "crr": 0.96 + spread,
                "extra_path_pct": 11.0 + test.seed, "collision_rate": 0.02 - spread}  # fmt: skip

    study = _study(tmp_path, values, _planner)
    plan = load_plan(study / "plan.yaml")
    tests = report.arm_tests(plan, tmp_path / "reports" / "ceiling" / "metrics")
    baselines = report.baseline_rows(plan, tmp_path / "reports" / "ceiling" / "metrics")
    every = report.aggregate(plan, tests, leave_out=1, statistics=STATISTICS)
    cells = report.aggregate(plan, tests, leave_out=1, statistics=report.CELL_STATISTICS)
    assert set(report.CELL_STATISTICS) < set(report.REPORTED) <= set(STATISTICS)
    for arm in plan.arms():
        assert report.straight_cells(plan, cells, baselines, arm) == report.straight_cells(
            plan, every, baselines, arm
        )
        assert report.traffic_cells(plan, cells, baselines, arm) == report.traffic_cells(
            plan, every, baselines, arm
        )
    assert not cells.empty and cells.equals(every[list(cells.columns)])


# The rule next_best: the improving options combined, and its verdict ----------------------

#: The committed plan's combination, in its order of gain (its `combined` entry's `about`),
#: which `select` requires to match its selection: the mechanism is tested on it, whatever
#: the study's data made of it.
CHOSEN = load_plan(PLAN).options["combined"].about.rsplit(": ", 1)[1].split(" + ")
#: Seed-mean scores per option (success and CRR alike) that make the chosen options improve
#: on the base, in that order of gain, and the others not.
NEXT_BEST_SCORES = {"base": 0.94, **{n: round(0.99 - 0.01 * i, 2) for i, n in enumerate(CHOSEN)}}


def _scored(test) -> dict:
    rate = NEXT_BEST_SCORES.get(test.option, 0.90)
    return {"success_rate": rate, "crr": rate, "extra_path_pct": 12.0}


def _select(study: Path) -> Path:
    out = study / "params" / "combined.yaml"
    out.unlink(missing_ok=True)
    metrics = study.parents[1] / "reports" / "ceiling" / "metrics"
    return report.write_combined(study / "plan.yaml", metrics, out)[0]


def test_the_improving_options_are_combined_the_larger_gain_first(tmp_path: Path):
    study = _study(tmp_path, _scored, _planner)
    written = yaml.safe_load(_select(study).read_text())
    parts = {n: load_params(study / "params" / f"{n}.yaml") for n in ("long", "demonstrations",
             "curriculum", "attention", "combined")}  # fmt: skip
    combined = parts["combined"]
    assert written["extends"] == "../params.yaml"
    # Each chosen option's departure, and nothing else changed from the study's params.
    assert combined.train.timesteps == parts["long"].train.timesteps
    assert combined.train.demonstrations == parts["demonstrations"].train.demonstrations
    assert combined.train.curriculum == parts["curriculum"].train.curriculum
    assert combined.generate == parts["curriculum"].generate
    assert combined.train.observations == parts["attention"].train.observations
    assert set(written) == {"extends", "train", "generate"}
    header = (study / "params" / "combined.yaml").read_text().splitlines()[:4]
    assert " + ".join(CHOSEN) in header[3]
    gains = header[2]
    assert [gains.index(f"{n} +") for n in CHOSEN] == sorted(gains.index(f"{n} +") for n in CHOSEN)
    # The selection is the plan's option, which trains as a curriculum run.
    plan = load_plan(study / "plan.yaml")
    plan_dir, metrics = study, tmp_path / "reports" / "ceiling" / "metrics"
    selection = report.select_next_best(plan, plan_dir, metrics, 0.5)
    assert selection["chosen"] == CHOSEN
    assert selection["arm"]["curriculum"] == plan.options["curriculum"].curriculum
    assert selection["arm"]["train_intruders"] == plan.options["combined"].train_intruders


def test_a_departure_that_sets_a_key_a_larger_gain_set_or_that_is_refused_is_left_out():
    study = load_params(STUDY / "params.yaml").model_dump(mode="json")
    params, chosen, skipped = combine(
        [
            ("long", {"train": {"timesteps": {"cnn": 48000}}}),
            ("longer", {"train": {"timesteps": {"cnn": 96000}}}),
            ("bad", {"train": {"timesteps": {"cnn": -1}}}),
            ("teachers", {"train": {"pretrain": {}}}),
            ("dueling", {"agent": {"dueling": True}}),
            ("demos", {"train": {"demonstrations": {}}}),
        ],
        lambda merged: merge(study, merged),
    )
    assert chosen == ["long", "teachers", "dueling"]
    assert skipped["longer"] == "sets train.timesteps.cnn, as long did"
    assert "train.timesteps" in skipped["bad"]  # the params refuse it, by name
    # Two ways to learn from the teacher are refused when the params are read, so here too.
    assert "train.demonstrations and train.pretrain are both set" in skipped["demos"]
    assert params["agent"] == {"dueling": True}
    assert set(params["train"]) == {"timesteps", "pretrain"}


def test_a_plan_whose_combined_option_is_not_the_selection_is_refused(tmp_path: Path):
    # Only long improves: the combination is long alone, trained at 1-4 as the base, not the
    # plan's curriculum run through 8.
    def values(test):
        rate = {"base": 0.95, "long": 0.99}.get(test.option, 0.90)
        return {"success_rate": rate, "crr": rate, "extra_path_pct": 12.0}

    study = _study(tmp_path, values, _planner)
    with pytest.raises(ValueError, match="combines \\['long'\\]") as err:
        _select(study)
    for field in ("train_intruders: [1, 2, 3, 4]", "tests_on: 'own'", "curriculum: None",
                  "about: ending ': long'"):  # fmt: skip
        assert field in str(err.value)
    assert not (study / "params" / "combined.yaml").exists()  # nothing written


def test_a_selection_of_nothing_is_refused(tmp_path: Path):
    study = _study(tmp_path, lambda test: {"success_rate": 0.9, "crr": 0.9}, _planner)
    with pytest.raises(ValueError, match="no option improves on the base"):
        _select(study)
    assert not (study / "params" / "combined.yaml").exists()


def test_the_selection_waits_for_every_option(tmp_path: Path):
    def values(test):
        return None if test.option == "pretrain" and test.seed == 1 else _scored(test)

    study = _study(tmp_path, values, _planner)
    with pytest.raises(ValueError, match="\\['pretrain'\\] have not finished"):
        _select(study)
    assert not (study / "params" / "combined.yaml").exists()


@pytest.mark.parametrize(("combined", "path", "verdict"), [
    (0.999, 12.0, "it meets 18 of 18 cells against the base's 6, so it **replaces `best`**"),
    (0.93, 50.0, "it meets 6 of 18 cells against the base's 6, so it does not replace `best`"),
])  # fmt: skip
def test_the_combined_run_replaces_best_only_if_it_meets_more_cells(
    tmp_path: Path, combined: float, path: float, verdict: str
):
    # Every arm but the combined one flies 50% extra path (no path cell, the planner's bound
    # being 15%) and is above the planner's 0.80 on the traffic kinds (their 6 cells); the
    # base at 0.94 meets no safety cell.
    def values(test):
        if test.option == "combined":
            return {"success_rate": combined, "crr": combined, "extra_path_pct": path}
        return {**_scored(test), "extra_path_pct": 50.0}

    text = _report(_study(tmp_path, values, _planner))
    assert _line(text, "| `base` |", "0 of 12", "6 of 6")
    improving = [a for a in load_plan(PLAN).options if a in CHOSEN]  # in the plan's order
    assert f"Improving: {', '.join(f'`{a}`' for a in improving)}." in text
    assert f"Verdict: {verdict}" in text
    # The combined run is no option of the rule improves: it is not scored against the base.
    improves = text.split("## Which options improve")[1].split("## Decision time")[0]
    assert "| `combined` |" not in improves


def test_the_select_stage_reads_every_scored_option_and_the_combined_run_trains_on_its_output():
    plan, stages = load_plan(PLAN), _pipeline()["stages"]
    deps = stages["select"]["deps"]
    scored = ["base", *report.scored_options(plan)]
    assert [d for d in deps if d.startswith("../../reports/")] == [
        f"../../reports/ceiling/metrics/{STRAIGHT}/{arm}" for arm in scored
    ]
    assert [d for d in deps if d.startswith("params/")] == [f"params/{a}.yaml" for a in scored]
    # Their runs' run.json: a run that flew another observation than its params give is refused.
    assert [d for d in deps if d.startswith("runs/")] == [f"runs/{a}" for a in scored]
    assert stages["select"]["outs"] == [{f"params/{report.COMBINED}.yaml": {"cache": False}}]
    # The combined runs read the params it writes, as every run reads its option's.
    assert {r.option for r in plan.runs.values()} >= {report.COMBINED}
    assert "--params studies/ceiling/params/${item.option}.yaml" in stages["train"]["do"]["cmd"]


def test_an_empty_study_reports_every_cell_not_run(tmp_path: Path):
    text = _report(_study(tmp_path, lambda test: None))
    plan = load_plan(PLAN)
    assert f"Runs finished: 0 of {len(plan.runs)}" in text
    assert f"tests: 0 of {len(plan.tests)}" in text
    assert _line(text, "| `base` |", "not run | not run | not run | 0 |")
    assert "_Not run: no run has finished and the stage `decision_time` has not run._" in text
    assert "_Not run: `cdr ceiling failures` has not run._" in text


# The failures by encounter class and the decision time, on synthetic records -----------------


def _counts(episodes: dict[str, int], failures: dict[str, int]) -> dict:
    from cdr.study.failures import CLASSES

    return {c: {"episodes": episodes.get(c, 0), "failures": failures.get(c, 0), "collision": 0,
                "out_of_bounds": failures.get(c, 0), "timeout": 0} for c in CLASSES}  # fmt: skip


def test_failures_by_class_are_a_row_per_run_with_wilson_intervals_and_a_one_sided_mark(
    tmp_path: Path,
):
    study = _study(tmp_path, lambda test: None)
    sides = {"crossing-left": 100, "crossing-right": 100}
    classes = {"head-on": 50, **sides, "converging": 0, "overtaking": 0}
    record = {"straight": {"1": {
        "classes": {**classes, "no conflict": 0, "not detected": 0},
        "policies": {
            # seed 0 blind on the right (30 of 100 against 2 of 100), seed 1 even
            "base/cnn_1_s0": _counts(classes, {"crossing-left": 2, "crossing-right": 30}),
            "base/cnn_1_s1": _counts(classes, {"crossing-left": 10, "crossing-right": 10}),
            "baselines/planner": _counts(classes, {}),
        },
    }}}  # fmt: skip
    reports = tmp_path / "reports" / "ceiling"
    (reports / "failures.json").write_text(json.dumps({"sets": record}))
    text = _report(study)
    section = text[text.index("## Failures by encounter class") :]
    assert "| Policy | head-on (50) | crossing-left (100) | crossing-right (100) |" in section
    # Wilson's 95% intervals, by hand: 2 of 100 is [0.0055, 0.0700], 30 of 100 [0.2190, 0.3959].
    seed_0 = _line(section, "| `base` cnn_1_s0 |")
    assert "| 0.020 [0.006, 0.070] | 0.300 [0.219, 0.396] |" in seed_0
    assert seed_0.endswith("| right |")
    assert _line(section, "| `base` cnn_1_s1 |").endswith("| no |")
    # 0 of 100 is [0, 0.037]; a class without episodes has no rate.
    assert _line(section, "| `planner` |").endswith("| 0.000 [0.000, 0.037] | n/a | n/a | no |")
    assert "_Not run: this set has not been classed._" in section  # every other set
    assert "`long`" not in section  # no test of it in the record: no row


def test_a_failures_file_that_is_not_one_is_refused_by_name(tmp_path: Path):
    study = _study(tmp_path, lambda test: None)
    path = tmp_path / "reports" / "ceiling" / "failures.json"
    classes = {"head-on": 5, "crossing-left": 5, "crossing-right": 0, "converging": 0,
               "overtaking": 0, "no conflict": 0, "not detected": 0}  # fmt: skip
    over = _counts(classes, {"head-on": 6})  # 6 failures of 5 episodes
    path.write_text(json.dumps({"sets": {"straight": {"1": {
        "classes": classes, "policies": {"baselines/planner": over}}}}}))  # fmt: skip
    with pytest.raises(ValueError, match=r"failures\.json: baselines/planner, head-on: counts"):
        _report(study)
    path.write_text(json.dumps({"sets": {"straight": {"1": {"classes": classes}}}}))
    with pytest.raises(ValueError, match=r"failures\.json: not a failures file"):
        _report(study)


def _decision_record(policy_1: float, policy_8: float, planner_8: float) -> dict:
    def row(name, n, median, learned):
        return {"policy": name, "n_intruders": n, "learned": learned, "episodes": 10,
                "decisions": 100,
                "median_ms": median, "p90_ms": median * 1.2,
                "network_ms": median * 0.8 if learned else None,
                "observation_ms": median * 0.2 if learned else None}  # fmt: skip

    results = [row("cnn_4_s0", 1, policy_1, True), row("cnn_4_s0", 8, policy_8, True),
               row("planner", 1, 0.3, False), row("planner", 8, planner_8, False)]  # fmt: skip
    return {"cpu": "Test CPU", "cores": 2, "torch_threads": 1, "model": "m.zip",
            "observation": "ssd", "episodes": 100, "results": results}  # fmt: skip


def _flew(study: Path, arm: str, observation: str) -> None:
    """Write the run.json of every run of ``arm``, as a run that flew ``observation`` does."""
    for run in load_plan(PLAN).runs.values():
        if run.option == arm:
            path = ceiling.run_dir(study / "runs", run) / "run.json"
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps({"observation": observation, "seed": run.seed}))


def _timed(study: Path, observation: str, record: dict) -> None:
    folder = study.parents[1] / "reports" / "ceiling" / "decision_time"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{observation}.json").write_text(json.dumps({**record, "observation": observation}))


@pytest.mark.parametrize(
    ("medians", "cell"),
    [
        ((1.0, 1.2, 1.5), "met"),  # grows 1.2 times, below the planner's 1.5
        ((1.0, 1.6, 2.0), "not met"),  # grows more than 1.5 times
        ((1.0, 1.2, 1.1), "not met"),  # above the planner's at 8
        ((1.0, 1.5, 1.6), "met"),  # exactly 1.5 times: "at most"
        ((1.0, 1.2, 1.2), "not met"),  # equal to the planner's: not below it
    ],
)
def test_the_decision_time_cell_follows_its_rule(tmp_path: Path, medians, cell):
    study = _study(tmp_path, lambda test: None)
    _flew(study, "base", "ssd")
    _timed(study, "ssd", _decision_record(*medians))
    text = _report(study)
    assert _line(text, "| `base` |", f"| {cell} (`ssd`) |")
    assert f"Cell: **{cell}**. Measured on Test CPU (2 cores" in text
    assert _line(text, "| `planner` | 8 | 10 | 100 |")


def test_each_arm_gets_the_decision_time_cell_of_the_network_it_flies(tmp_path: Path):
    study = _study(tmp_path, lambda test: None)
    _flew(study, "base", "ssd")
    _flew(study, "long", "ssd")
    _flew(study, "attention", "ssd_set")
    _timed(study, "ssd", _decision_record(1.0, 1.2, 1.5))  # met
    text = _report(study)
    assert _line(text, "| `base` |", "| met (`ssd`) |")
    assert _line(text, "| `long` |", "| met (`ssd`) |")
    # The attention network is not timed yet: its arm's cell is not run, not the SSD CNN's.
    assert _line(text, "| `attention` |", "| not run (`ssd_set`) |")
    assert _line(text, "| `dense` | not run | not run | not run | 0 |")  # no run has finished
    section = text.split("## Decision time")[1].split("\n## ")[0]
    assert "### `ssd`\n\nArms that fly it: `base`, `long`." in section
    assert "_Not run: the stage `decision_time@ssd_set` has not run._" in section
    _timed(study, "ssd_set", _decision_record(1.0, 1.6, 2.0))  # grows too much: not met
    text = _report(study)
    assert _line(text, "| `attention` |", "| not met (`ssd_set`) |")
    assert _line(text, "| `base` |", "| met (`ssd`) |")


def test_a_decision_time_record_that_is_not_one_is_refused_by_name(tmp_path: Path):
    study = _study(tmp_path, lambda test: None)
    record = _decision_record(1.0, 1.2, 1.5)
    del record["results"][0]["median_ms"]
    _timed(study, "ssd", record)
    path = tmp_path / "reports" / "ceiling" / "decision_time" / "ssd.json"
    with pytest.raises(ValueError, match=r"ssd\.json: a decision-time record without"):
        _report(study)
    path.write_text("{not json")
    with pytest.raises(ValueError, match=r"ssd\.json: not a record"):
        _report(study)
    # A record filed under another network's name.
    path.write_text(json.dumps(_decision_record(1.0, 1.2, 1.5)))
    path.rename(path.with_name("ssd_set.json"))
    with pytest.raises(ValueError, match=r"ssd_set\.json: the record of a network on 'ssd'"):
        _report(study)


def test_an_arm_whose_runs_flew_two_observations_is_left_out_and_a_bad_record_refused(
    tmp_path: Path,
):
    study = _study(tmp_path, lambda test: None)
    _flew(study, "long", "ssd")
    path = ceiling.run_dir(study / "runs", next(
        r for r in load_plan(PLAN).runs.values() if r.option == "long")) / "run.json"  # fmt: skip
    path.write_text(json.dumps({"observation": "image"}))  # one run rerun after a change
    assert "`long` (its runs flew `image`, `ssd`, but `params/long.yaml`" in _report(study)
    path.write_text("{not json")
    with pytest.raises(ValueError, match=r"run\.json: not a run's record of its observation"):
        _report(study)


def test_an_arm_whose_runs_flew_another_observation_than_its_params_give_is_left_out(
    tmp_path: Path,
):
    # Session 30's attention runs: the best preset's merge gave them the base's ssd.
    study = _study(tmp_path, lambda test: {"success_rate": 0.9, "crr": 0.9, "extra_path_pct": 5})
    _flew(study, "base", "ssd")
    _flew(study, "attention", "ssd")
    text = _report(study)
    assert (
        "**Left out until rerun, their runs not being the arm's:** `attention` (its runs flew "
        "`ssd`, but `params/attention.yaml` with the `best` preset gives `ssd_set`)." in text
    )
    assert _line(text, "| `attention` | not run | not run | not run | 0 |")
    assert _line(text, "| `base` |", "0 of 12")
    # The selection scores it: refused, naming it, with nothing written.
    with pytest.raises(ValueError, match=r"rule next_best: \*\*Left out until rerun.*`attention`"):
        _select(study)
    assert not (study / "params" / "combined.yaml").exists()
    _flew(study, "attention", "ssd_set")
    text = _report(study)
    assert "Left out until rerun" not in text
    assert not _line(text, "| `attention` |", "of 12").startswith("| `attention` | not run")


def test_the_reports_decision_keys_are_the_benchmarks_fields():
    from dataclasses import fields

    from cdr.bench import DecisionBenchResult

    assert report.DECISION_KEYS == tuple(f.name for f in fields(DecisionBenchResult))
