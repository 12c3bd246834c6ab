"""The readings study (studies/readings): its plan, each reading's one departure, its run list."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest
import yaml
from scratch_repo import ROOT

from cdr.common.config import ConfigError
from cdr.common.names import STATISTICS
from cdr.study.readings import (
    Run,
    departure,
    load_plan,
    reading_params_path,
    stated_keys,
)
from cdr.study.report.readings import Row, assess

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


# The report, on synthetic runs ----------------------------------------------------------------

#: Long enough for every claim's rule: the paper's curves run to about 2,000 episodes.
N_EPISODES = 2300


def _run(runs: Path, label: str, first_success: int | None) -> None:
    """Write ``label``'s episodes: failures, then successes from ``first_success`` on."""
    run = runs / label
    run.mkdir(parents=True)
    ok = [int(first_success is not None and e >= first_success) for e in range(1, N_EPISODES + 1)]
    pd.DataFrame(
        {
            "episode": range(1, N_EPISODES + 1),
            "success": ok,
            "nominal_conflicts": [1] * N_EPISODES,
            "resolved_conflicts": ok,
        }
    ).to_csv(run / "episodes.csv", index=False)
    (run / "summary.json").write_text(json.dumps({"episodes_trained": N_EPISODES}))


def _test(metrics: Path, label: str, k: int, success: float) -> None:
    model, n, seed = label.split("_")
    data = {}
    for stat in STATISTICS:
        data.update({stat: 0.0, f"{stat}_ci_low": 0.0, f"{stat}_ci_high": 0.0})
    for stat in ("success_rate", "crr"):
        data.update({stat: success, f"{stat}_ci_low": success - 0.01, f"{stat}_ci_high": success})
    data.update(
        {"policy": model, "n_intruders": k, "train_intruders": int(n), "train_seed": int(seed[1:])}
    )
    data["n_episodes"] = 1000
    (metrics / label).mkdir(parents=True)
    (metrics / label / f"test_{k}.json").write_text(json.dumps(data))


@pytest.fixture
def synthetic(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A copy of the study's parameter files and plan, with runs of two readings: the base
    never succeeds; `lr_atari` succeeds from episode 200 on (seed 0) and 300 on (seed 1)."""
    for rel in ("params.yaml", "studies/paper/params.yaml", "studies/paper/table1.yaml"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / rel, tmp_path / rel)
    shutil.copytree(STUDY / "params", tmp_path / "studies/readings/params")
    shutil.copy(STUDY / "params.yaml", tmp_path / "studies/readings/params.yaml")
    # The screen's runs only: the tests plan a confirm themselves, whatever the real plan has.
    data = yaml.safe_load(PLAN.read_text())
    screen = load_plan(PLAN).screen_runs()
    data["runs"] = {key: run for key, run in data["runs"].items() if key in screen}
    (tmp_path / "studies/readings/plan.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    runs, metrics = tmp_path / "studies/readings/runs", tmp_path / "reports/readings/metrics"
    for model in ("cnn", "mlp"):
        for seed, first in ((0, 200), (1, 300)):
            label = f"{model}_1_s{seed}"
            _run(runs / "base", label, None)
            _test(metrics / "base", label, 1, 0.2)
            _run(runs / "lr_atari", label, first)
            _test(metrics / "lr_atari", label, 1, 0.99 if model == "cnn" else 0.97)
            # eps0_text: trained, but only one run tested; another still training.
            _run(runs / "eps0_text", label, first)
    _test(metrics / "eps0_text", "cnn_1_s0", 1, 0.99)
    (runs / "eps0_text" / "mlp_1_s1" / "summary.json").unlink()
    monkeypatch.chdir(tmp_path)  # the plan's reference paths are relative to the root
    return tmp_path


def test_the_report_judges_each_reading_and_answers_the_question(synthetic: Path):
    from cdr.study.report.readings import write_report

    (out,) = write_report("studies/readings/plan.yaml", "reports/readings/README.md")
    text = out.read_text()
    rows: dict[str, str] = {}  # the first table's rows: the verdicts
    for line in text.splitlines():
        if line.startswith("| "):
            rows.setdefault(line.split(" | ")[0].strip("| `"), line)
    base, ours = rows["base"], rows["lr_atari"]
    assert base.count("**not reproduced**") == 3 and base.count("not tested") == 3
    # Claim 1 on one intruder only, claims 2 and 3 in time; 4-6 need more counts.
    assert "**reproduced** (1 intruder only)" in ours
    assert ours.count("**reproduced**") == 3 and ours.count("not tested") == 3
    # One finished run of four: its verdicts are shown as partial, and no rule judges it.
    assert rows["eps0_text"].count("(partial: 1 of 4 runs)") == 6
    assert "- `eps0_text`: 1 of 4 runs finished; judged by the rules once all have." in text
    assert rows["reward_paper_terms"].count("not run") == 6
    assert "Yes: `lr_atari` reproduces the paper's 1-intruder curves" in text
    assert "The closest is `lr_atari` (the learning rate): final training success 1.000" in text
    assert "- `lr_atari`: moves a claim (claim 1 not reproduced -> reproduced" in text
    assert "goes to the confirm (not planned yet)." in text
    assert "so the rule calls for no combination yet." in text  # one reading moves a claim
    assert "`agent.learning_rate`: 0.025 -> 0.00025" in text
    assert "Not finished yet: `eps_linear_episode`" in text and "`eps0_text`" in text
    # The same files give the same bytes.
    again = write_report("studies/readings/plan.yaml", "reports/readings/README.md")[0]
    assert again.read_text() == text


def test_the_answer_says_so_far_only_while_a_planned_run_has_not_finished(synthetic: Path):
    from cdr.study.report.readings import write_report

    path = synthetic / "studies/readings/plan.yaml"
    data = yaml.safe_load(path.read_text())
    data["runs"] = {k: r for k, r in data["runs"].items() if r["reading"] in ("base", "lr_atari")}
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    runs = synthetic / "studies/readings/runs/lr_atari"
    shutil.rmtree(runs)
    for label in ("cnn_1_s0", "cnn_1_s1", "mlp_1_s0", "mlp_1_s1"):
        _run(runs, label, None)  # lr_atari never converges now: no reading reproduces

    text = write_report("studies/readings/plan.yaml", "reports/readings/README.md")[0].read_text()
    assert "Every planned run finished." in text
    assert "No reading reproduces the paper's curves: none has its CNN converge" in text
    assert "so the rule calls for no combination." in text

    (runs / "mlp_1_s1" / "summary.json").unlink()  # one run back to unfinished
    text = write_report("studies/readings/plan.yaml", "reports/readings/README.md")[0].read_text()
    assert "Not finished yet: `lr_atari`" in text
    assert "No reading run so far reproduces the paper's curves" in text


def _plan_the_confirm(root: Path, reading: str) -> list[Run]:
    """Add ``reading``'s confirm to the synthetic plan's runs; return the runs it adds."""
    path = root / "studies/readings/plan.yaml"
    data = yaml.safe_load(path.read_text())
    added = [
        Run(reading=reading, model=m, intruders=k, seed=s)
        for m in data["readings"][reading]["models"]
        for k in data["confirm"]["intruders"]
        for s in data["confirm"]["seeds"]
        if f"{reading}-{m}-{k}-s{s}" not in data["runs"]
    ]
    data["runs"].update({run.key(): run.model_dump() for run in added})
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return added


def test_planning_a_confirm_adds_a_row_and_leaves_the_screen_as_it_was(synthetic: Path):
    from cdr.study.report.readings import write_report

    def rows_of(text: str) -> dict[str, str]:  # the first table's rows: the verdicts
        rows: dict[str, str] = {}
        for line in text.splitlines():
            if line.startswith("| `"):
                rows.setdefault(line.split(" | ")[0].strip("| "), line)
        return rows

    plan_path, out = "studies/readings/plan.yaml", "reports/readings/README.md"
    before = rows_of(write_report(plan_path, out)[0].read_text())
    added = _plan_the_confirm(synthetic, "lr_atari")
    assert len(added) == 2 * 4 * 5 - 4  # the screen's four runs are the confirm's too
    runs = synthetic / "studies/readings/runs/lr_atari"
    metrics = synthetic / "reports/readings/metrics/lr_atari"
    # Four of the 36 finish: three at 1 intruder and the CNN's seed 0 at 2, which lets the
    # ordering claim be judged on seed 0 alone (without it: not tested).
    first = [*added[:3], next(r for r in added if (r.model, r.intruders, r.seed) == ("cnn", 2, 0))]
    for run in first:
        _run(runs, run.label(), 250)
        _test(metrics, run.label(), run.intruders, 0.9)
    text = write_report(plan_path, out)[0].read_text()
    after = rows_of(text)
    assert after["`lr_atari`"] == before["`lr_atari`"]
    assert "(partial: 8 of 40 runs)" in after["`lr_atari`, confirm"]
    assert "fragile" not in after["`lr_atari`, confirm"]  # partial: not judged for stability
    assert "goes to the confirm (8 of 40 runs finished)." in text
    assert "## The confirm" in text and "### `lr_atari`, confirm: CNN-DQN (images)" in text
    for run in (r for r in added if r not in first):  # all finish: more intruders, less success
        _run(runs, run.label(), 250 * run.intruders)
        _test(metrics, run.label(), run.intruders, 1.0 - 0.05 * run.intruders)
    confirm = rows_of(write_report(plan_path, out)[0].read_text())["`lr_atari`, confirm"]
    assert "not tested" not in confirm and "partial" not in confirm
    assert "1 intruder only" not in confirm  # claim 1 now rests on every count


def _judged(name: str, verdicts: dict[str, str]) -> Row:
    row = Row(name, name, pd.DataFrame(), pd.DataFrame(), verdicts=verdicts)
    row.planned = row.finished = 4
    return row


def test_two_readings_that_move_a_claim_the_same_way_call_for_their_combination():
    no = {"success_converges": "not reproduced", "crr_converges": "not reproduced"}
    yes = {**no, "crr_converges": "reproduced"}
    rows = [_judged("base", no), _judged("a", yes), _judged("b", yes), _judged("c", no)]

    def cnn(success: float) -> dict[str, object]:
        return {"success_rate": success, "success_rate_ci": (success - 0.01, success + 0.01)}

    numbers = {"base": cnn(0.2), "a": cnn(0.5), "b": cnn(0.21), "c": cnn(0.6)}
    a = assess(rows, "base", numbers)
    assert a.moves["a"] == [
        "claim 2 not reproduced -> reproduced",
        "CNN test success above the base's",
    ]
    assert a.moves["b"] == ["claim 2 not reproduced -> reproduced"]  # 0.21: the intervals meet
    assert a.combinations == {
        "claim 2 not reproduced -> reproduced": ["a", "b"],
        "CNN test success above the base's": ["a", "c"],
    }
    assert assess(rows[:2], "base", numbers).combinations == {}
