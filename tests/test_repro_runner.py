"""``cdr repro``'s runner, on the tiny profile and on small pipelines of its own: embedded Ray
with no configuration, Ctrl-C that records nothing half-way and stops a stage's whole command,
stages that write into the store the driver prepared, the queue as the progress lines show it,
and an embedded start that misses Ray's startup wait. (What goes wrong, a failing stage, a lost
node, deps that moved, is test_repro_faults's; the two-node cluster run is test_repro's.)
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from repro_runs import (
    cdr,
    clean,
    pipeline_repo,
    start_cdr,
    started,
)
from scratch_repo import dvc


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
