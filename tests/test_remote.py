"""Results that travel through an S3-compatible DVC remote: ``cdr repro`` pushes each finished
stage there, a push cut off half-way fails by name and a retry sends only the rest, and a fresh
clone pulls what was pushed.

The server is moto's, in this process on loopback (``ThreadedMotoServer``), spoken to over
HTTP by DVC's own S3 client in subprocesses. The interruption is the server failing every
upload after the first few, as a dropped link or a full bucket would: the client sees real
HTTP 500s, retries them as it would any, and gives up.
"""

from __future__ import annotations

import socket
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from scratch_repo import git

DVC = Path(sys.executable).parent / "dvc"
CDR = Path(sys.executable).parent / "cdr"
BUCKET = "study"
#: The stage: 12 files of a few bytes each, from a seed (a param), so that a new seed makes
#: 12 new objects to push.
PIPELINE = """\
stages:
  make:
    cmd: >-
      python -c "import pathlib, sys; seed = int(sys.argv[1]);
      out = pathlib.Path('out'); out.mkdir(exist_ok=True);
      [(out / f'part{i:02d}.txt').write_text(f'{seed}:{i}' * 50) for i in range(12)]"
      ${seed}
    params:
      - seed
    outs:
      - out
"""


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class FailingUploads:
    """Make moto's S3 backend fail every upload after ``allowed`` more (HTTP 500)."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        from moto.s3.models import S3Backend

        self.calls = 0
        self.allowed: int | None = None  # None: every upload goes through
        self._lock = threading.Lock()
        original = S3Backend.put_object

        def put_object(backend, bucket_name, key_name, value, *args, **kwargs):
            with self._lock:
                self.calls += 1
                if self.allowed is not None:
                    if self.allowed <= 0:
                        raise RuntimeError("injected: the link to the bucket is down")
                    self.allowed -= 1
            return original(backend, bucket_name, key_name, value, *args, **kwargs)

        monkeypatch.setattr(S3Backend, "put_object", put_object)


@pytest.fixture
def s3(monkeypatch: pytest.MonkeyPatch):
    """An S3 server on loopback with one bucket; yields (endpoint, uploads counter)."""
    import boto3
    from moto.server import ThreadedMotoServer

    for key, value in {
        "AWS_ACCESS_KEY_ID": "testing",
        "AWS_SECRET_ACCESS_KEY": "testing",
        "AWS_DEFAULT_REGION": "us-east-1",
    }.items():
        monkeypatch.setenv(key, value)
    monkeypatch.delenv("AWS_PROFILE", raising=False)
    uploads = FailingUploads(monkeypatch)
    port = _free_port()
    server = ThreadedMotoServer(ip_address="127.0.0.1", port=port, verbose=False)
    server.start()
    endpoint = f"http://127.0.0.1:{port}"
    try:
        # moto's state lives in this process, across servers: start from an empty one.
        import requests

        requests.post(f"{endpoint}/moto-api/reset", timeout=30).raise_for_status()
        boto3.client("s3", endpoint_url=endpoint).create_bucket(Bucket=BUCKET)
        yield endpoint, uploads
    finally:
        server.stop()


def _objects(endpoint: str) -> set[str]:
    import boto3

    listed = boto3.client("s3", endpoint_url=endpoint).list_objects_v2(Bucket=BUCKET)
    return {o["Key"] for o in listed.get("Contents", [])}


def _run(repo: Path, *args: str, timeout: int = 600) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(a) for a in args], cwd=repo, capture_output=True, text=True, timeout=timeout
    )


@pytest.fixture
def repo(tmp_path: Path, s3) -> Path:
    endpoint, _ = s3
    repo = tmp_path / "repo"
    repo.mkdir()
    git(repo, "init", "-q")
    assert _run(repo, DVC, "init", "-q").returncode == 0
    (repo / "dvc.yaml").write_text(PIPELINE)
    (repo / "params.yaml").write_text("seed: 1\n")
    for args in (
        ("remote", "add", "-d", "bucket", f"s3://{BUCKET}/store"),
        ("remote", "modify", "bucket", "endpointurl", endpoint),
    ):
        assert _run(repo, DVC, *args).returncode == 0
    return repo


def test_cdr_repro_pushes_each_stage_to_an_s3_remote(repo: Path, s3):
    endpoint, _ = s3
    done = _run(repo, CDR, "repro", "--cpus", "1")
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    # 12 files and the folder's listing.
    assert len(_objects(endpoint)) == 13
    cloud = _run(repo, DVC, "status", "--cloud")
    assert "are in sync" in cloud.stdout, cloud.stdout


def test_an_interrupted_push_fails_by_name_and_a_retry_sends_the_rest(
    repo: Path, s3, tmp_path: Path
):
    endpoint, uploads = s3
    done = _run(repo, CDR, "repro", "--cpus", "1", "--no-push")
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert _objects(endpoint) == set()

    uploads.allowed = 5  # the link drops after 5 uploads
    cut = _run(repo, DVC, "push", "--jobs", "1")
    assert cut.returncode != 0
    assert "failed to push" in (cut.stdout + cut.stderr).lower(), cut.stderr[-2000:]
    partial = _objects(endpoint)
    assert 0 < len(partial) < 13

    uploads.allowed, before = None, uploads.calls
    retry = _run(repo, DVC, "push")
    assert retry.returncode == 0, retry.stderr[-2000:]
    assert len(_objects(endpoint)) == 13 and partial < _objects(endpoint)
    assert uploads.calls - before == 13 - len(partial)  # only what the bucket lacked

    # A fresh clone gets the outputs from the bucket and has nothing to run.
    git(repo, "add", "-A")
    git(repo, "commit", "-qm", "made")
    clone = tmp_path / "clone"
    git(tmp_path, "clone", "-q", str(repo), str(clone))
    pulled = _run(clone, DVC, "pull")
    assert pulled.returncode == 0, pulled.stderr[-2000:]
    for i in range(12):
        assert (clone / "out" / f"part{i:02d}.txt").read_text() == f"1:{i}" * 50
    status = _run(clone, DVC, "status")
    assert "up to date" in status.stdout, status.stdout
