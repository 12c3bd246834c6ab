"""``cdr repro``'s runner when something goes wrong, on the tiny profile and on a small pipeline
of its own: a failing stage that skips its dependents only, a train stage lost with its node
that resumes on another, and deps that moved while a stage ran. (The runner's other promises
are test_repro_runner's, the two-node cluster run test_repro's: three files, so that
pytest-xdist's two workers share them.)
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import time
from pathlib import Path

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
)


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
