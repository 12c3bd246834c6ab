"""Helpers of the ``cdr repro`` tests (test_repro, test_repro_runner, test_repro_faults): the
command run in a scratch repository, its outputs in the golden protocol's canonical form, and
Ray's health checks slowed for a starved 2-core machine."""

from __future__ import annotations

import io
import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import torch
from scratch_repo import ROOT, dvc, env, git

sys.path.insert(0, str(ROOT / "tools"))

import golden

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


def without_wall_time(markdown: str) -> str:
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
            data = without_wall_time(data.decode()).encode()
        found[rel] = data
    return found


def parameters(model_zip: Path) -> dict:
    """Return an SB3 model file's network parameters."""
    with zipfile.ZipFile(model_zip) as archive:
        return torch.load(io.BytesIO(archive.read("policy.pth")), weights_only=True)


def started(output: str) -> set[str]:
    """Return the stages a ``cdr repro`` output says it started."""
    return set(re.findall(r"\] run (\S+)", output))


def differences(a: dict[str, bytes], b: dict[str, bytes]) -> list[str]:
    return sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))


def clean(repo: Path, *targets: str) -> str:
    done = dvc(repo, "status", *(targets or ("dvc.yaml",)))
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def pipeline_repo(tmp_path: Path, pipeline: str) -> Path:
    """Return a fresh git and DVC repository at ``tmp_path/repo`` holding ``pipeline``."""
    repo = tmp_path / "repo"
    repo.mkdir()
    git(repo, "init", "-q")
    assert dvc(repo, "init", "-q").returncode == 0
    (repo / "dvc.yaml").write_text(pipeline)
    return repo
