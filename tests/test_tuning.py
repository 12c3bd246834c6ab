"""Tuning: the search space, the objective, storages, MLflow nesting, and two workers against a
real PostgreSQL server started on loopback by the test."""

from __future__ import annotations

import glob
import os
import shutil
import socket
import subprocess
import tempfile
from pathlib import Path

import mlflow
import optuna
import pytest
import yaml
from mlflow.tracking import MlflowClient

from cdr.agents import load_preset
from cdr.config import AgentConfig, Params, SearchDimension, load_params
from cdr.scenarios import dataset_path, generate_set, split_seed
from cdr.training import tuned_params_path
from cdr.tuning import make_storage, objective_value, paper_point, suggest, tune


@pytest.fixture
def tiny(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Params:
    """A tiny profile in tmp_path: 1-intruder data, 4 short mlp trials, a temp MLflow store."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{tmp_path / 'mlflow.db'}")
    mlflow.set_tracking_uri(f"sqlite:///{tmp_path / 'mlflow.db'}")
    base = load_params(Path(__file__).parents[1] / "params.yaml").model_dump(mode="json")
    base["generate"].update(out_dir=str(tmp_path / "data"), intruders=[1])
    base["agent"]["learning_starts"] = 100
    base["tune"].update(
        best_params_dir=str(tmp_path / "tuned"),
        summary_dir=str(tmp_path / "tune"),
        storage=f"sqlite:///{tmp_path / 'optuna.db'}",
        eval_episodes=8,
        n_startup_trials=10,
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
    for child in children:
        assert "trial.learning_rate" in child.data.params
        assert "trial/intermediate_value" in child.data.metrics
        assert child.info.status in ("FINISHED", "FAILED")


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
