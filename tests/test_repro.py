"""``cdr repro`` end to end on a two-node Ray cluster, on the tiny profile: the stages run in
parallel, recorded with DVC, equal to a sequential ``dvc repro``, and the results travel
through a DVC remote to a fresh clone. The runner's other promises (embedded Ray, a failing
stage, Ctrl-C, a lost node) are test_repro_runner's and test_repro_faults's: three files, so
that pytest-xdist's two workers share them.

Ray runs on loopback only: a two-node cluster of Ray's own ``cluster_utils`` in this process,
with logical CPUs and health checks slowed down for a starved 2-core machine. Outputs are
compared with the golden protocol's canonical form (``tools/golden.py``: without the fields
that record wall time and run ids).
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from repro_runs import HEALTH, cdr, clean, differences, outputs
from scratch_repo import copy_of, dvc, git, scratch_copy


@pytest.fixture(scope="module")
def sequential(tiny_reproduced: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tiny profile through a plain, sequential ``dvc repro``: the reference (a copy of the
    run's shared build, which test_pipeline reads too)."""
    return copy_of(tiny_reproduced, tmp_path_factory.mktemp("sequential") / "repo")


@pytest.fixture(scope="module")
def cluster():
    """A two-node Ray cluster on loopback (one logical CPU each), shut down afterwards."""
    from ray.cluster_utils import Cluster

    head = {"num_cpus": 1, "include_dashboard": False, "_system_config": HEALTH}
    cluster = Cluster(initialize_head=True, head_node_args=head)
    cluster.add_node(num_cpus=1)
    cluster.wait_for_nodes()
    yield cluster
    cluster.shutdown()


@pytest.fixture(scope="module")
def on_cluster(tmp_path_factory: pytest.TempPathFactory, cluster) -> tuple[Path, Path, str]:
    """The tiny profile through ``cdr repro`` on the two-node cluster, each node in a checkout
    of its own and the data through a local-directory DVC remote (no shared filesystem in
    use): the repository, the remote and the command's output."""
    repo = scratch_copy(tmp_path_factory.mktemp("cluster"))
    remote = tmp_path_factory.mktemp("remote")
    assert dvc(repo, "remote", "add", "-d", "store", str(remote)).returncode == 0
    done = cdr(repo, "repro", "--address", cluster.address, "--transfer", "remote")
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-3000:]
    return repo, remote, done.stdout


# `on_cluster` first: pytest sets fixtures up in the order they are named, and the cluster run
# takes longer than the shared sequential build that another worker may be making meanwhile.
def test_the_cluster_run_equals_a_sequential_dvc_repro(on_cluster, sequential: Path):
    repo, _, _ = on_cluster
    assert differences(outputs(sequential), outputs(repo)) == []
    # Recorded by DVC: nothing stale, and a plain dvc repro runs nothing.
    assert clean(repo) == "Data and pipelines are up to date."
    dry = dvc(repo, "repro", "--dry")
    assert "Running stage" not in dry.stdout, dry.stdout
    # The lock records the same code, params and data as the sequential run's (a model file's
    # bytes hold its wall-clock start: the canonical comparison above covers the models).
    lock = yaml.safe_load((repo / "dvc.lock").read_text())["stages"]
    reference = yaml.safe_load((sequential / "dvc.lock").read_text())["stages"]
    assert lock.keys() == reference.keys()

    def deps(entry: dict) -> list:  # the code and the params
        return [d for d in entry["deps"] if d["path"].startswith("src/") or "md5" not in d]

    for name in reference:
        assert deps(lock[name]) == deps(reference[name]), name
        assert lock[name]["cmd"] == reference[name]["cmd"], name
    assert lock["generate"]["outs"] == reference["generate"]["outs"]


def test_the_cluster_run_used_both_nodes_and_reported_each_stage(on_cluster):
    repo, _, output = on_cluster
    table = output[output.index("\nstage ") :]
    rows = [line.split() for line in table.splitlines()[2:] if line.strip() and "(" not in line]
    # Every stage of the tiny pipeline, as its lock records them (21: the default pipeline's 17,
    # the traffic kind's two and the cooperative kind's two).
    n = len(yaml.safe_load((repo / "dvc.lock").read_text())["stages"])
    assert n == 21
    assert len(rows) == n and all(r[-1] == "done" for r in rows), table
    assert len({r[1] for r in rows}) == 2, table  # stage, node, wall, result
    assert f"{n}/{n} done" in output


def test_every_worker_logged_into_one_mlflow_store(on_cluster):
    import mlflow

    repo, _, _ = on_cluster
    client = mlflow.MlflowClient(tracking_uri=f"sqlite:///{repo / 'mlflow.db'}")
    train = client.get_experiment_by_name("train")
    runs = client.search_runs([train.experiment_id], max_results=100)
    top = [r for r in runs if "mlflow.parentRunId" not in r.data.tags]
    # The four train runs of the tiny profile, each finished, from processes on both nodes.
    assert sorted(r.info.run_name for r in top) == ["cnn_1_s0", "cnn_2_s0", "mlp_1_s0", "mlp_2_s0"]
    assert {r.info.status for r in top} == {"FINISHED"}


def test_a_fresh_clone_pulls_the_results_and_has_nothing_to_run(on_cluster, tmp_path: Path):
    repo, _, _ = on_cluster
    # The remote as a user shares it: in the committed config (dvc remote add -d).
    assert "store" in (repo / ".dvc" / "config").read_text()
    git(repo, "add", "-A")
    git(repo, "commit", "-qm", "the tiny study")
    clone = tmp_path / "clone"
    git(tmp_path, "clone", "-q", str(repo), str(clone))
    assert not (clone / "models").exists()
    pulled = dvc(clone, "pull", "dvc.yaml")  # the tiny profile ran the default pipeline
    assert pulled.returncode == 0, pulled.stderr[-3000:]
    assert (clone / "models" / "cnn_1_s0" / "model_best.zip").is_file()
    assert clean(clone) == "Data and pipelines are up to date."
    dry = dvc(clone, "repro", "--allow-missing", "--dry", "dvc.yaml")
    assert "Running stage" not in dry.stdout, dry.stdout
