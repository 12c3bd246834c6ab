"""``cdr repro``'s runner, on the tiny profile and on small pipelines of its own: embedded Ray
with no configuration, a failing stage that skips its dependents only, Ctrl-C that records
nothing half-way, a train stage lost with its node that resumes on another, deps that moved
while a stage ran, the queue as the progress lines show it, and an embedded start that misses
Ray's startup wait. (The two-node cluster run is test_repro's.)
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
import yaml
from repro_runs import (
    HEALTH,
    cdr,
    clean,
    differences,
    outputs,
    parameters,
    pipeline_repo,
    start_cdr,
    started,
)
from scratch_repo import dvc, scratch_copy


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
    ran = started(done.stdout)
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
    ran = started(again.stdout)
    assert ran == {"tune@mlp", "train@mlp-1-0"}
    assert clean(subset, "train@mlp-1-0") == "Data and pipelines are up to date."


def _freeze(cwd: Path, needle: str) -> None:
    """SIGSTOP the process group of the command running in ``cwd`` whose command line holds
    ``needle``: the stage's shell and everything under it. The kill that follows (the lost
    node's) ends a stopped group as it ends a running one."""
    root = os.path.realpath(cwd)
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
            here = os.path.realpath(entry / "cwd") == root
            if here and needle in cmdline:
                os.killpg(os.getpgid(int(entry.name)), signal.SIGSTOP)
                return
        except (OSError, ProcessLookupError):
            continue  # gone, or not ours to read
    raise AssertionError(f"no process in {cwd} runs {needle!r}")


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
    tensors = {name: parameters(subset / name) for name in models}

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
        # Frozen, the run cannot finish while the node it moves to starts (a loaded machine
        # once took longer to add that node than the run's last 7,000 steps took to train).
        _freeze(subset, "--out runs/cnn_1_s0")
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
        after = parameters(subset / name)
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
    repo = pipeline_repo(tmp_path, SLOW_STAGE)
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
    repo = pipeline_repo(tmp_path, LONG_STAGE)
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
    repo = pipeline_repo(tmp_path, TWO_STAGES)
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


class _Starts:
    """``ray.init`` that fails with ``errors`` in turn, then starts."""

    def __init__(self, *errors: Exception):
        self.errors, self.calls, self.shutdowns = list(errors), [], 0

    def init(self, **kwargs):
        self.calls.append(kwargs)
        if self.errors:
            raise self.errors.pop(0)
        return "started"

    def shutdown(self):
        self.shutdowns += 1


TIMEOUT = Exception(
    "The current node timed out during startup. This could happen because some of the raylet "
    "failed to startup or the GCS has become overloaded."
)


def _patched(monkeypatch: pytest.MonkeyPatch, starts: _Starts) -> None:
    import ray

    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    monkeypatch.setattr(ray, "init", starts.init)
    monkeypatch.setattr(ray, "shutdown", starts.shutdown)


def test_an_embedded_start_that_misses_ray_s_timeout_is_started_again(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
):
    from cdr.pipeline import runner

    starts, said = _Starts(TIMEOUT), []
    _patched(monkeypatch, starts)
    assert runner._init_ray(runner.Options(), tmp_path, said.append) == "started"
    assert len(starts.calls) == 2 and starts.shutdowns == 1
    assert starts.calls[0] == starts.calls[1] and starts.calls[0]["address"] == "local"
    assert said == [
        "Ray's local node did not start within Ray's 30 s (start 1 of 3; is the machine "
        "loaded?): starting it again"
    ]


def test_embedded_starts_are_bounded_and_other_errors_are_not_retried(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
):
    from cdr.pipeline import runner

    starts = _Starts(*[TIMEOUT] * runner.EMBEDDED_STARTS)
    _patched(monkeypatch, starts)
    with pytest.raises(Exception, match="timed out during startup"):
        runner._init_ray(runner.Options(), tmp_path, lambda _: None)
    assert len(starts.calls) == runner.EMBEDDED_STARTS == 3
    other = _Starts(ValueError("object_store_memory is too large"))
    _patched(monkeypatch, other)
    with pytest.raises(ValueError, match="object_store_memory"):
        runner._init_ray(runner.Options(), tmp_path, lambda _: None)
    assert len(other.calls) == 1 and other.shutdowns == 0
