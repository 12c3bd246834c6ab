"""``cdr repro`` end to end, on the tiny profile: the stages run in parallel on Ray, recorded
with DVC, equal to a sequential ``dvc repro``; a stage lost with its node is retried and
resumes; a failing stage skips its dependents only; Ctrl-C records nothing half-way; the
results travel through a DVC remote to a fresh clone.

Ray runs on loopback only: embedded (``ray.init`` in ``cdr repro``) or a two-node cluster of
Ray's own ``cluster_utils`` in this process, with logical CPUs and health checks slowed down
for a starved 2-core machine. Outputs are compared with the golden protocol's canonical form
(``tools/golden.py``: without the fields that record wall time and run ids).
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest
import torch
import yaml
from scratch_repo import copy_of, dvc, env, git, scratch_copy

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

import golden  # noqa: E402

CDR = Path(sys.executable).parent / "cdr"
#: Ray's health checks, slowed for a 2-core machine that runs the test suite beside the
#: cluster (the defaults declare a busy node dead), still quick enough to see a removed node.
HEALTH = {
    "health_check_initial_delay_ms": 5000,
    "health_check_period_ms": 2000,
    "health_check_timeout_ms": 10000,
    "health_check_failure_threshold": 5,
}
#: What a report states in wall time, not a result: the total training time, and the last
#: column of a table headed "Seconds" (the tuning table's).
WALL_TIME_LINE = "| Total training time |"
WALL_TIME_COLUMN = "Seconds"


def _without_wall_time(markdown: str) -> str:
    """Return a report without what states wall time (see ``WALL_TIME_LINE``)."""
    out, timed_table = [], False
    for line in markdown.split("\n"):
        if line.startswith(WALL_TIME_LINE):
            continue
        if not line.startswith("|"):
            timed_table = False
        elif line.rstrip().endswith(f"| {WALL_TIME_COLUMN} |"):
            timed_table = True
        if timed_table:
            line = line.rstrip().rstrip("|").rsplit("|", 1)[0] + "|"
        out.append(line)
    return "\n".join(out)


def cdr(repo: Path, *args: str, extra_env: dict[str, str] | None = None, timeout: int = 1200):
    """Return the finished ``cdr ARGS`` run in ``repo``."""
    return subprocess.run(
        [str(CDR), *args],
        cwd=repo,
        env={**env(repo), **(extra_env or {})},
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def start_cdr(repo: Path, *args: str) -> subprocess.Popen:
    """Return a running ``cdr ARGS`` in ``repo``, its output (stdout and stderr) a pipe."""
    return subprocess.Popen(
        [str(CDR), *args],
        cwd=repo,
        env=env(repo),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def outputs(repo: Path, dvcfile: str = "dvc.yaml") -> dict[str, bytes]:
    """Return every output file of ``dvcfile``'s stages, in the golden protocol's canonical
    form (the report's wall-time line left out)."""
    from dvc.repo import Repo

    outs: list[str] = []
    with Repo(str(repo)) as dvc_repo:
        for stage in dvc_repo.index.stages:
            if stage.dvcfile.path == str(repo / dvcfile):
                outs += [os.path.relpath(o.fs_path, repo) for o in stage.outs]
    found = {}
    for rel, path in golden.files(repo, outs).items():
        data = golden.canonical(path)
        if path.suffix == ".md":
            data = _without_wall_time(data.decode()).encode()
        found[rel] = data
    return found


def _parameters(model_zip: Path) -> dict:
    """Return an SB3 model file's network parameters."""
    with zipfile.ZipFile(model_zip) as archive:
        return torch.load(io.BytesIO(archive.read("policy.pth")), weights_only=True)


def stages_run(output: str) -> set[str]:
    """Return the stages a ``cdr repro`` output says it started."""
    return set(re.findall(r"\] run (\S+)", output))


def differences(a: dict[str, bytes], b: dict[str, bytes]) -> list[str]:
    return sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))


def clean(repo: Path, *targets: str) -> str:
    done = dvc(repo, "status", *(targets or ("dvc.yaml",)))
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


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
    _, _, output = on_cluster
    table = output[output.index("\nstage ") :]
    rows = [line.split() for line in table.splitlines()[2:] if line.strip() and "(" not in line]
    assert len(rows) == 17 and all(r[-1] == "done" for r in rows), table
    assert len({r[1] for r in rows}) == 2, table  # stage, node, wall, result
    assert "17/17 done" in output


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


@pytest.fixture
def subset(tmp_path: Path) -> Path:
    """A tiny-profile copy for runs of a few stages."""
    return scratch_copy(tmp_path / "repo")


def test_embedded_ray_runs_with_no_configuration_and_pushes_to_the_remote(
    subset: Path, tmp_path: Path
):
    remote = tmp_path / "remote"
    assert dvc(subset, "remote", "add", "-d", "store", str(remote)).returncode == 0
    done = cdr(subset, "repro", "train@mlp-1-0", extra_env={"RAY_ADDRESS": ""})
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    ran = stages_run(done.stdout)
    assert ran == {"generate", "tune@mlp", "train@mlp-1-0"}
    assert clean(subset, "train@mlp-1-0") == "Data and pipelines are up to date."
    # Each finished stage went to the remote: nothing is left to push.
    cloud = dvc(subset, "status", "--cloud", "train@mlp-1-0")
    assert cloud.returncode == 0 and "are in sync" in cloud.stdout, cloud.stdout
    assert len([p for p in remote.rglob("*") if p.is_file()]) >= 4  # 3 model files + data
    # And a second call runs nothing.
    again = cdr(subset, "repro", "train@mlp-1-0", extra_env={"RAY_ADDRESS": ""})
    assert again.returncode == 0 and "] run " not in again.stdout, again.stdout


def test_a_failing_stage_skips_its_dependents_and_the_others_are_recorded(subset: Path):
    # Plant a failure: tune@cnn's command exits 1 after it ran.
    pipeline = subset / "dvc.yaml"
    text = pipeline.read_text()
    planted = "cmd: cdr tune --model ${item} --fresh --params params.yaml"
    assert planted in text
    pipeline.write_text(text.replace(planted, planted + ' && test "${item}" != cnn'))
    done = cdr(subset, "repro", "train@mlp-1-0", "train@cnn-1-0")
    assert done.returncode == 1, done.stdout[-3000:]
    assert "FAILED tune@cnn: exit status 1" in done.stdout
    assert 'command: cdr tune --model cnn --fresh --params params.yaml && test "cnn" != cnn' in (
        done.stdout
    )
    assert "log tail:" in done.stdout
    assert "skip train@cnn-1-0: an upstream stage failed" in done.stdout
    # The others finished and are recorded; the failed stage and its dependent are not.
    assert clean(subset, "train@mlp-1-0") == "Data and pipelines are up to date."
    lock = yaml.safe_load((subset / "dvc.lock").read_text())["stages"]
    assert {"generate", "tune@mlp", "train@mlp-1-0"} <= lock.keys()
    assert "tune@cnn" not in lock and "train@cnn-1-0" not in lock
    assert not (subset / "runs" / "cnn_1_s0" / "run.json").exists()


def test_ctrl_c_records_nothing_half_way_and_the_next_call_continues(subset: Path):
    proc = start_cdr(subset, "repro", "train@mlp-1-0")
    lines = []
    for line in proc.stdout:  # interrupt once the tune stage is running
        lines.append(line)
        if "] run tune@mlp" in line:
            proc.send_signal(signal.SIGINT)
            break
    rest, _ = proc.communicate(timeout=300)
    output = "".join(lines) + rest
    assert proc.returncode == 130, output[-3000:]
    assert "Interrupted" in output
    lock = yaml.safe_load((subset / "dvc.lock").read_text())["stages"]
    assert "generate" in lock and "tune@mlp" not in lock and "train@mlp-1-0" not in lock
    again = cdr(subset, "repro", "train@mlp-1-0")
    assert again.returncode == 0, again.stdout[-3000:]
    ran = stages_run(again.stdout)
    assert ran == {"tune@mlp", "train@mlp-1-0"}
    assert clean(subset, "train@mlp-1-0") == "Data and pipelines are up to date."


def test_a_train_stage_lost_with_its_node_resumes_on_another_with_the_same_outputs(
    subset: Path,
):
    """The node running a train stage is removed after its first checkpoint: the stage is
    retried on a new node, resumes from the checkpoint, and its outputs equal those of the
    uninterrupted run of the same stage in the same copy."""
    from ray.cluster_utils import Cluster

    params = yaml.safe_load((subset / "params.yaml").read_text())
    # Long enough to be caught between checkpoints: 8 checkpoints of a CNN run. With 4 (about
    # 20 s of training) a loaded machine once finished the run while the test was still adding
    # the node that the stage moves to, so the node was removed after the stage was done.
    params["train"]["timesteps"] = {"cnn": 8000, "mlp": 300}
    params["train"]["checkpoint_every_steps"] = 1000
    params["train"]["checkpoint_replay_buffer"] = True  # what makes a resume exact
    params["train"]["eval_every_steps"] = 2000
    (subset / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    stage = "train@cnn-1-0"
    first = cdr(subset, "repro", stage)
    assert first.returncode == 0, first.stdout[-3000:]
    reference = {k: v for k, v in outputs(subset).items() if "cnn_1_s0" in k}
    assert len(reference) >= 5
    models = ("models/cnn_1_s0/model_last.zip", "models/cnn_1_s0/model_best.zip")
    tensors = {name: _parameters(subset / name) for name in models}

    # The head has no CPUs: the driver attaches to its raylet (loopback nodes share one IP, and
    # a driver attached to the doomed node's raylet would die with it), and the stage waits
    # for a node with a CPU, which joins once the stage is dispatched.
    head = {"num_cpus": 0, "include_dashboard": False, "_system_config": HEALTH}
    cluster = Cluster(initialize_head=True, head_node_args=head)
    try:
        proc = start_cdr(subset, "repro", "--force", "-s", stage, "--address", cluster.address)
        lines = []
        for line in proc.stdout:
            lines.append(line)
            if f"] queue {stage}" in line:
                break
        doomed = cluster.add_node(num_cpus=1)
        state = subset / "runs" / "cnn_1_s0" / "checkpoint" / "state.json"
        deadline = time.monotonic() + 600
        while not state.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)
        assert state.exists(), "no checkpoint appeared"
        cluster.add_node(num_cpus=1)
        cluster.remove_node(doomed, allow_graceful=False)
        # A lost machine takes every process with it; on loopback the Ray worker that runs the
        # stage outlives its raylet, so it is killed as the machine's death would (the reaper
        # beside the command then kills the command's process group).
        log = subset / ".dvc" / "tmp" / "cdr-repro" / "logs" / f"{stage}.log"
        worker = int(re.search(r"pid (\d+) holds", log.read_text(errors="replace")).group(1))
        with contextlib.suppress(ProcessLookupError):
            os.kill(worker, signal.SIGKILL)
        rest, _ = proc.communicate(timeout=900)
        output = "".join(lines) + rest
    finally:
        cluster.shutdown()
    events = "\n".join(ln for ln in output.splitlines() if ln.startswith(("[", "  ", "stage")))
    assert proc.returncode == 0, events[-4000:]
    assert f"{stage}: lost" in output and f"retry {stage}" in output, events[-4000:]
    assert "done (resumed) after 2 attempts" in output
    again = {k: v for k, v in outputs(subset).items() if "cnn_1_s0" in k}
    # Equal as cdr train --resume promises (tests/test_training.py): every file, and the
    # models' parameters. A model saved after the resume also keeps SB3's bookkeeping of the
    # resumed process in its zip: the last always, the best where an evaluation after the
    # resume improved on it (a node lost before the second checkpoint).
    assert set(differences(reference, again)) <= set(models)
    for name in models:
        after = _parameters(subset / name)
        assert tensors[name].keys() == after.keys(), name
        assert all(torch.equal(tensors[name][k], after[k]) for k in after), name
    assert clean(subset, stage) == "Data and pipelines are up to date."


WRITER = """
import sys, mlflow
mlflow.set_tracking_uri(sys.argv[1])
mlflow.set_experiment("train")
with mlflow.start_run(run_name=f"writer{sys.argv[2]}") as run:
    for step in range(40):
        mlflow.log_metric("loss", 1.0 / (step + 1), step=step)
"""


def test_stages_started_together_write_into_the_store_the_driver_prepared(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
):
    import mlflow

    from cdr.pipeline.runner import prepare_tracking

    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    prepare_tracking(tmp_path)  # as cdr repro does before any stage starts
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    writers = [
        subprocess.Popen([sys.executable, "-c", WRITER, uri, str(i)], cwd=tmp_path)
        for i in range(4)
    ]
    assert [w.wait(timeout=300) for w in writers] == [0, 0, 0, 0]
    client = mlflow.MlflowClient(tracking_uri=uri)
    train = client.get_experiment_by_name("train")
    runs = client.search_runs([train.experiment_id])
    assert sorted(r.info.run_name for r in runs) == [f"writer{i}" for i in range(4)]
    for run in runs:
        assert run.info.status == "FINISHED"
        assert len(client.get_metric_history(run.info.run_id, "loss")) == 40


def _pipeline_repo(tmp_path: Path, pipeline: str) -> Path:
    """Return a fresh git and DVC repository at ``tmp_path/repo`` holding ``pipeline``."""
    repo = tmp_path / "repo"
    repo.mkdir()
    git(repo, "init", "-q")
    assert dvc(repo, "init", "-q").returncode == 0
    (repo / "dvc.yaml").write_text(pipeline)
    return repo


SLOW_STAGE = """\
stages:
  copy:
    cmd: python -c "import time; time.sleep(8); open('out.txt', 'w').write(open('in.txt').read())"
    deps:
      - in.txt
    outs:
      - out.txt
"""


def test_a_stage_whose_deps_moved_while_it_ran_is_refused_and_not_recorded(tmp_path: Path):
    repo = _pipeline_repo(tmp_path, SLOW_STAGE)
    (repo / "in.txt").write_text("before")
    proc = start_cdr(repo, "repro", "--cpus", "1")
    lines = []
    for line in proc.stdout:
        lines.append(line)
        if "] run copy" in line:
            (repo / "in.txt").write_text("after")  # while the command sleeps
            break
    rest, _ = proc.communicate(timeout=300)
    output = "".join(lines) + rest
    assert proc.returncode == 1, output
    assert "REFUSED copy: copy: its deps changed while it ran (in.txt)" in output
    assert not (repo / "dvc.lock").exists()
    # Run again: now recorded, with the deps it ran on.
    again = cdr(repo, "repro", "--cpus", "1")
    assert again.returncode == 0, again.stdout[-2000:]
    assert (repo / "out.txt").read_text() == "after"
    assert clean(repo) == "Data and pipelines are up to date."


#: A stage whose command, like `cd ../.. && cdr train ...`, runs under the shell (not in its
#: place): the process that does the work is the Ray worker's grandchild.
LONG_STAGE = """\
stages:
  long:
    cmd: cd . && python work.py
    deps:
      - work.py
    outs:
      - out.txt
"""
WORK = "import os, time\nopen('pid', 'w').write(str(os.getpid()))\ntime.sleep(120)\n"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with contextlib.suppress(OSError):  # a zombie has exited: it only waits for its parent
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[1][0] != "Z"
    return False


def test_ctrl_c_stops_the_stages_whole_command_with_the_driver(tmp_path: Path):
    repo = _pipeline_repo(tmp_path, LONG_STAGE)
    (repo / "work.py").write_text(WORK)
    proc = start_cdr(repo, "repro", "--cpus", "1")
    deadline = time.monotonic() + 300
    while not (repo / "pid").is_file() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    time.sleep(0.5)  # the pid is written
    pid = int((repo / "pid").read_text())
    proc.send_signal(signal.SIGINT)
    output, _ = proc.communicate(timeout=300)
    assert proc.returncode == 130, output[-3000:]
    deadline = time.monotonic() + 30
    while _alive(pid) and time.monotonic() < deadline:
        time.sleep(0.2)
    alive = _alive(pid)
    if alive:
        os.kill(pid, signal.SIGKILL)
    assert not alive, "the stage's command outlived `cdr repro`"
    assert not (repo / "dvc.lock").exists()


TWO_STAGES = """\
stages:
  first:
    cmd: python -c "import time; time.sleep(4); open('a.txt', 'w').write('a')"
    outs:
      - a.txt
  second:
    cmd: python -c "import time; time.sleep(4); open('b.txt', 'w').write('b')"
    outs:
      - b.txt
"""


def test_a_stage_waiting_for_a_cpu_is_shown_queued_until_it_starts(tmp_path: Path):
    repo = _pipeline_repo(tmp_path, TWO_STAGES)
    done = cdr(repo, "repro", "--cpus", "1")
    assert done.returncode == 0, done.stdout[-3000:]
    lines = done.stdout.splitlines()
    # Both are handed to Ray at once (one dispatch round); one CPU runs one at a time.
    queued = [ln for ln in lines if "] queue " in ln]
    started = [ln for ln in lines if "] run " in ln]
    assert len(queued) == 2 and len(started) == 2, done.stdout
    after_both_queued = lines[lines.index(queued[1]) + 1]
    assert "0/2 done, 0 running, 2 queued" in after_both_queued, after_both_queued
    after_first_start = lines[lines.index(started[0]) + 1]
    assert "1 running, 1 queued" in after_first_start, after_first_start
    # Never both at once on one CPU (a task that waited on Ray once lent its CPU to the next).
    assert not any("2 running" in ln for ln in lines), done.stdout
    assert lines.index(started[1]) > next(i for i, ln in enumerate(lines) if "] done " in ln)
