"""Tuning: the search space, the sampler, the objective, storages (a journal file, and two workers
against a real PostgreSQL server started on loopback by the test), MLflow nesting and statuses."""

from __future__ import annotations

import glob
import json
import math
import os
import shutil
import socket
import subprocess
import tempfile
import time
from pathlib import Path

import mlflow
import optuna
import pytest
import yaml
from mlflow.tracking import MlflowClient

import cdr.learn.tuning
from cdr.agents import load_preset
from cdr.common.config import AgentConfig, Params, SearchDimension, load_params
from cdr.learn import tracking
from cdr.learn.training import tuned_params_path
from cdr.learn.tuning import (
    MLflowTrialLogger,
    enqueue_starting_points,
    make_pruner,
    make_sampler,
    make_storage,
    objective_value,
    paper_point,
    suggest,
    summarize_study,
    trial_origin,
    tune,
)
from cdr.sim.scenarios import dataset_path, generate_set, split_seed

PARAMS_YAML = Path(__file__).parents[1] / "params.yaml"
COMPLETE, PRUNED, FAIL = (
    optuna.trial.TrialState.COMPLETE,
    optuna.trial.TrialState.PRUNED,
    optuna.trial.TrialState.FAIL,
)


@pytest.fixture
def tiny(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Params:
    """A tiny profile in tmp_path: 1-intruder data, 4 short mlp trials, a temp MLflow store."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{tmp_path / 'mlflow.db'}")
    mlflow.set_tracking_uri(f"sqlite:///{tmp_path / 'mlflow.db'}")
    base = load_params(PARAMS_YAML).model_dump(mode="json")
    base["generate"].update(out_dir=str(tmp_path / "data"), intruders=[1])
    base["agent"]["learning_starts"] = 100
    base["tune"].update(
        best_params_dir=str(tmp_path / "tuned"),
        summary_dir=str(tmp_path / "tune"),
        storage=f"sqlite:///{tmp_path / 'optuna.db'}",
        eval_episodes=8,
        pruner_startup_trials=10,  # no pruning: every trial trains its whole budget
        sampler_startup_trials=2,  # the two enqueued trials: trial 2 is TPE's
        models={
            "mlp": {
                "n_trials": 3,
                "timesteps": 400,
                "eval_every_steps": 200,
                "search_space": {"train_freq": {"choices": [2, 4]}},
                "enqueue": [{"learning_rate": 1e-3, "n_steps": 3}],
            },
            "cnn": {"n_trials": 1, "timesteps": 200, "eval_every_steps": 200},
        },
    )
    base["tune"]["search_space"]["learning_starts"] = {"choices": [100, 200]}
    params = Params.model_validate(base)
    for split, count in (("train", 40), ("val", 8)):
        seed = split_seed(params.generate.splits[split].seed, 1)
        generate_set(
            count,
            1,
            seed,
            dataset_path(params.generate.out_dir, split, 1),
            params.scenarios,
            params.env.world,
        )
    yield params
    mlflow.set_tracking_uri(None)
    os.environ.pop("MLFLOW_TRACKING_URI", None)
    os.environ.pop("MLFLOW_EXPERIMENT_ID", None)


def test_suggest_draws_inside_the_configured_ranges():
    space = {
        "learning_rate": SearchDimension(low=1e-4, high=1e-2, log=True),
        "eps_threshold_episodes": SearchDimension(low=0, high=10),
        "batch_size": SearchDimension(choices=[32, 64]),
    }
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    for _ in range(20):
        trial = study.ask()
        values = suggest(trial, space)
        assert 1e-4 <= values["learning_rate"] <= 1e-2
        assert isinstance(values["eps_threshold_episodes"], int)
        assert 0 <= values["eps_threshold_episodes"] <= 10
        assert values["batch_size"] in (32, 64)
        AgentConfig(**values)  # every draw is a valid agent
        study.tell(trial, 0.0)


def test_objective_is_success_rate_with_crr_breaking_ties():
    assert objective_value({"success_rate": 0.9, "crr": 0.5}, 1e-3) == pytest.approx(0.9005)
    # A higher success rate always wins over any CRR, at the step of 1/eval_episodes.
    better = objective_value({"success_rate": 0.91, "crr": 0.0}, 1e-3)
    assert better > objective_value({"success_rate": 0.9, "crr": 1.0}, 1e-3)
    assert objective_value({"success_rate": 0.5, "crr": float("nan")}, 1e-3) == 0.5


def test_search_space_rejects_unknown_fields_and_bad_ranges():
    with pytest.raises(ValueError, match="learning_rat"):
        Params.model_validate({"tune": {"search_space": {"learning_rat": {"low": 0, "high": 1}}}})
    with pytest.raises(ValueError, match="low <= high"):
        SearchDimension(low=2, high=1)
    with pytest.raises(ValueError, match="either choices or"):
        SearchDimension(low=1, high=2, choices=[1])
    with pytest.raises(ValueError, match="log range needs low > 0"):
        SearchDimension(low=0, high=1, log=True)


def test_trial_0_is_the_agent_section_moved_onto_a_model_s_choices_only_where_it_must():
    space = {
        "learning_rate": SearchDimension(low=1e-5, high=1e-3, log=True),
        "batch_size": SearchDimension(choices=[64, 128]),
        "train_freq": SearchDimension(choices=[2, 4, 8]),
        "n_steps": SearchDimension(choices=[3]),
    }
    agent = AgentConfig(learning_rate=0.025, batch_size=32, train_freq=4, n_steps=1)
    point, adjusted = paper_point(agent, space)
    # Table 1's learning rate stays outside the range (Optuna runs it as given); the batch of
    # 32 and the one-step returns are not among the choices, so the nearest choices replace them.
    assert point == {"learning_rate": 0.025, "batch_size": 64, "train_freq": 4, "n_steps": 3}
    assert adjusted == {"batch_size": [32, 64], "n_steps": [1, 3]}
    assert SearchDimension(choices=[64, 128]).nearest_choice(100) == 128
    assert SearchDimension(choices=["a", "b"]).nearest_choice("c") == "a"
    assert SearchDimension(low=0.9, high=0.99).nearest_choice(0.5) == 0.5


def test_unsupported_storage_is_refused_by_name():
    with pytest.raises(ValueError, match=r"unsupported Optuna storage 'redis://x'"):
        make_storage("redis://x")


def _fake_study(params: Params, model: str, n_trials: int) -> optuna.Study:
    """Return a study of ``model`` run as tune() runs it, on a cheap objective of known optimum.

    The value peaks at learning_rate = 1e-3, so a reader can rank the trials by hand.
    """
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(
        direction="maximize", sampler=make_sampler(params.tune), pruner=make_pruner(params.tune)
    )
    enqueue_starting_points(study, params, model)
    space = params.tune.space_of(model)

    def objective(trial: optuna.Trial) -> float:
        values = suggest(trial, space)
        trial.set_user_attr("origin", trial_origin(trial))
        return -abs(math.log10(values["learning_rate"]) + 3)

    study.optimize(objective, n_trials=n_trials)
    return study


def test_default_profile_s_tpe_proposes_every_trial_after_the_two_enqueued():
    params = load_params(PARAMS_YAML)
    budget = params.tune.models["mlp"]
    assert params.tune.sampler_startup_trials == 2
    study = _fake_study(params, "mlp", budget.n_trials)
    trials = study.trials
    origins = [t.user_attrs["origin"] for t in trials]
    n = budget.n_trials
    assert origins == ["Table 1", "enqueued #1"] + ["TPE"] * (n - 2)
    # Optuna's own record (TPE writes the point its model proposed into the trial's system
    # attrs) agrees: the enqueued trials counted as TPE's startup, so trial 2 on is modelled.
    modelled = [t.number for t in trials if "tpe:relative_params:0" in t.system_attrs]
    assert modelled == list(range(2, n))
    # Multivariate: one joint proposal covers every searched parameter that has a choice to
    # make (the MLP's batch of 64 or 128 included).
    joint = json.loads(trials[2].system_attrs["tpe:relative_params:0"])
    space = params.tune.space_of("mlp")
    assert set(joint) == {k for k, d in space.items() if d.choices is None or len(d.choices) > 1}
    assert trials[2].params == {**trials[2].params, **joint}

    summary = summarize_study(study, "mlp", n, n, time.perf_counter())
    assert (summary["n_enqueued"], summary["n_sampled"], summary["n_tpe"]) == (2, n - 2, n - 2)
    assert summary["n_pruned"] == 0
    best = max(trials, key=lambda t: t.value)
    assert summary["best_trial"] == best.number
    assert summary["best_origin"] == origins[best.number]
    assert summary["best_value"] == best.value
    assert [t["origin"] for t in summary["trials"]] == origins


def test_tpe_samples_at_random_until_its_startup_trials_have_finished():
    base = load_params(PARAMS_YAML).model_dump(mode="json")
    base["tune"]["sampler_startup_trials"] = 4
    study = _fake_study(Params.model_validate(base), "cnn", 6)
    origins = [t.user_attrs["origin"] for t in study.trials]
    assert origins == ["Table 1", "enqueued #1", "random", "random", "TPE", "TPE"]
    summary = summarize_study(study, "cnn", 6, 6, time.perf_counter())
    assert (summary["n_enqueued"], summary["n_sampled"], summary["n_tpe"]) == (2, 4, 2)


def test_params_yaml_names_the_sampler_s_and_the_pruner_s_startup_apart():
    with pytest.raises(ValueError, match="n_startup_trials"):
        Params.model_validate({"tune": {"n_startup_trials": 3}})
    cfg = load_params(PARAMS_YAML).tune
    assert make_pruner(cfg)._n_startup_trials == cfg.pruner_startup_trials == 3
    assert make_sampler(cfg)._n_startup_trials == cfg.sampler_startup_trials == 2


def test_tuned_preset_is_refused_until_tuning_wrote_it(tiny: Params):
    with pytest.raises(ValueError, match="cdr tune"):
        load_preset("tuned", "mlp", tuned_params_path(tiny, "mlp"))


def test_study_writes_the_tuned_preset_and_nests_trials_in_mlflow(tiny: Params):
    summary = tune(tiny, "mlp")
    assert summary["n_trials"] == 3
    assert summary["n_complete"] + summary["n_pruned"] == 3
    tuned_file = tuned_params_path(tiny, "mlp")
    best = yaml.safe_load(tuned_file.read_text())
    assert best == summary["best_params"]
    assert set(best) == set(tiny.tune.search_space)
    agent = load_preset("tuned", "mlp", tuned_file, tiny.agent.model_dump())
    assert agent.learning_rate == pytest.approx(best["learning_rate"])
    assert (Path(tiny.tune.summary_dir) / "mlp.json").exists()
    # Trial 0 is the params' agent (Table 1), trial 1 the enqueued point (the rest drawn), and
    # every trial draws train_freq from the MLP's own choices.
    study = optuna.load_study(study_name="cdr-mlp-1i", storage=tiny.tune.storage)
    trials = sorted(study.trials, key=lambda t: t.number)
    assert trials[0].params["learning_rate"] == pytest.approx(tiny.agent.learning_rate)
    assert trials[1].params["learning_rate"] == pytest.approx(1e-3)
    assert trials[1].params["n_steps"] == 3
    assert {t.params["train_freq"] for t in trials} <= {2, 4}

    client = MlflowClient()
    experiment = client.get_experiment_by_name("tune")
    runs = client.search_runs([experiment.experiment_id])
    parents = [r for r in runs if r.data.tags.get("mlflow.runName") == "study-cdr-mlp-1i"]
    assert len(parents) == 1
    parent = parents[0]
    assert parent.info.status == "FINISHED"
    assert "best_value" in parent.data.metrics
    artifacts = {a.path for a in client.list_artifacts(parent.info.run_id, "optuna")}
    assert "optuna/optimization_history.png" in artifacts
    children = [r for r in runs if r.data.tags.get("mlflow.parentRunId") == parent.info.run_id]
    assert sorted(int(r.data.tags["optuna.trial"]) for r in children) == [0, 1, 2]
    states = {t.number: t.state.name for t in trials}
    assert states == dict.fromkeys(range(3), "COMPLETE")  # the pruner waits for 10 trials
    for child in children:
        assert "trial.learning_rate" in child.data.params
        assert "trial/intermediate_value" in child.data.metrics
        assert child.info.status == "FINISHED"
    origins = {int(r.data.tags["optuna.trial"]): r.data.tags["optuna.origin"] for r in children}
    assert origins == {0: "Table 1", 1: "enqueued #1", 2: "TPE"}
    assert (summary["n_enqueued"], summary["n_sampled"], summary["n_tpe"]) == (2, 1, 1)
    assert summary["best_trial"] == study.best_trial.number
    on_disk = json.loads((Path(tiny.tune.summary_dir) / "mlp.json").read_text())
    assert on_disk["best_trial"] == summary["best_trial"]
    assert on_disk["best_origin"] == origins[summary["best_trial"]]


def test_journal_storage_holds_a_study_that_a_second_call_continues(tiny: Params):
    journal = Path("optuna.journal")
    first = tune(tiny, "mlp", n_trials=2, storage=f"journal:{journal}", name="j")
    assert journal.stat().st_size > 0
    again = tune(tiny, "mlp", n_trials=1, storage=f"journal:{journal}", name="j")
    # A fresh storage object reads the file back: the 2 trials of the first call, then the
    # third (TPE's, the enqueued points being taken), with the values each call reported.
    study = optuna.load_study(study_name="j", storage=make_storage(f"journal:{journal}"))
    trials = sorted(study.trials, key=lambda t: t.number)
    assert [t.number for t in trials] == [0, 1, 2]
    assert [t.state for t in trials] == [COMPLETE] * 3
    assert [t.user_attrs["origin"] for t in trials] == ["Table 1", "enqueued #1", "TPE"]
    assert trials[1].params["learning_rate"] == pytest.approx(1e-3)
    assert first["n_trials"] == 2 and first["n_ran"] == 2
    assert (again["n_trials"], again["n_ran"], again["n_tpe"]) == (3, 1, 1)
    assert [t["value"] for t in again["trials"]] == [t.value for t in trials]
    assert again["best_trial"] == max(trials, key=lambda t: t.value).number


def test_pruned_trials_are_pruned_in_optuna_and_killed_in_mlflow(tiny: Params):
    """A trial pruned during training (its run ended FAILED by the exception), one pruned
    before training (no run yet) and a complete one, through the study's real callback."""
    with tracking.tracked_run("tune", run_name="study") as parent:
        parent_id = parent.info.run_id

    def objective(trial: optuna.Trial) -> float:
        if trial.number == 1:
            raise optuna.TrialPruned("infeasible point")
        with tracking.tracked_run("tune", run_name=f"t{trial.number}") as run:
            trial.set_user_attr("mlflow_run_id", run.info.run_id)
            trial.report(0.5, step=1)
            if trial.number == 0:
                raise optuna.TrialPruned("pruned at evaluation 1")
        return 0.5

    study = optuna.create_study(direction="maximize")
    study.optimize(objective, n_trials=3, callbacks=[MLflowTrialLogger(parent_id)])
    assert [t.state for t in study.trials] == [PRUNED, PRUNED, COMPLETE]

    client = MlflowClient()
    runs = client.search_runs([client.get_experiment_by_name("tune").experiment_id])
    by_trial = {int(r.data.tags["optuna.trial"]): r for r in runs if "optuna.trial" in r.data.tags}
    assert {k: r.info.status for k, r in by_trial.items()} == {
        0: "KILLED",
        1: "KILLED",
        2: "FINISHED",
    }
    assert {k: r.data.tags["optuna.state"] for k, r in by_trial.items()} == {
        0: "PRUNED",
        1: "PRUNED",
        2: "COMPLETE",
    }
    assert by_trial[1].data.tags["mlflow.parentRunId"] == parent_id
    assert by_trial[0].data.metrics["trial/intermediate_value"] == 0.5
    summary = summarize_study(study, "mlp", 3, 3, time.perf_counter())
    assert (summary["n_pruned"], summary["n_complete"], summary["best_trial"]) == (2, 1, 2)


def test_a_bug_in_a_trial_stops_the_study_instead_of_failing_one_trial(
    tiny: Params, monkeypatch: pytest.MonkeyPatch
):
    def broken_train(*args, **kwargs):
        raise ValueError("a bug in training")

    monkeypatch.setattr(cdr.learn.tuning, "train", broken_train)
    with pytest.raises(ValueError, match="a bug in training"):
        tune(tiny, "mlp", n_trials=3)
    study = optuna.load_study(study_name="cdr-mlp-1i", storage=tiny.tune.storage)
    # Trial 0 failed and stopped the study: the enqueued trial 1 still waits, trial 2 never was.
    assert [t.state for t in study.trials] == [FAIL, optuna.trial.TrialState.WAITING]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _pg_bin(name: str) -> str | None:
    found = shutil.which(name)
    if found:
        return found
    candidates = sorted(glob.glob(f"/usr/lib/postgresql/*/bin/{name}"))
    return candidates[-1] if candidates else None


@pytest.fixture
def postgres():
    """A throwaway PostgreSQL server on 127.0.0.1 (run as the postgres user when root)."""
    initdb, pg_ctl = _pg_bin("initdb"), _pg_bin("pg_ctl")
    if not (initdb and pg_ctl):
        if os.environ.get("CI"):
            pytest.fail("PostgreSQL is not installed: `make test` installs it with apt-get")
        pytest.skip("PostgreSQL server binaries not found (make test installs them)")
    # Not under pytest's tmp_path: its parents are private to root, and the server runs as
    # the postgres user when the tests run as root (it refuses to run as root).
    base = Path(tempfile.mkdtemp(prefix="cdr-pg-"))
    base.chmod(0o755)
    data = base / "pgdata"
    data.mkdir(mode=0o700)
    prefix: list[str] = []
    if os.geteuid() == 0:
        shutil.chown(data, "postgres")
        prefix = ["runuser", "-u", "postgres", "--"]
    port = _free_port()
    subprocess.run(
        [*prefix, initdb, "-D", str(data), "-U", "postgres", "--auth=trust", "-E", "UTF8"],
        check=True,
        capture_output=True,
    )
    opts = f"-p {port} -k {data} -c listen_addresses=127.0.0.1"
    subprocess.run(
        [*prefix, pg_ctl, "-D", str(data), "-o", opts, "-w", "-l", str(data / "log"), "start"],
        check=True,
        capture_output=True,
    )
    url = f"postgresql://postgres@127.0.0.1:{port}/postgres"
    try:
        yield url
    finally:
        subprocess.run(
            [*prefix, pg_ctl, "-D", str(data), "-m", "fast", "-w", "stop"], capture_output=True
        )
        shutil.rmtree(base, ignore_errors=True)


def test_two_workers_share_one_postgresql_study(tiny: Params, postgres: str):
    summary = tune(tiny, "mlp", n_trials=4, storage=postgres, n_workers=2, name="pg-study")
    study = optuna.load_study(study_name="pg-study", storage=make_storage(postgres))
    numbers = sorted(t.number for t in study.trials)
    assert numbers == [0, 1, 2, 3]  # none lost, none run twice
    states = {t.state for t in study.trials}
    assert states <= {optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED}
    assert summary["n_trials"] == 4
    assert summary["n_ran"] == 4
    # Both workers took part, two trials each, with their own sampler seeds.
    assert sorted(t.user_attrs["worker"] for t in study.trials) == [0, 0, 1, 1]
    assert len({t.params["learning_rate"] for t in study.trials}) == 4
