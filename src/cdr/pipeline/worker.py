"""The Ray task that runs one stage's command on a node, and what it sends back.

A stage runs in one of two places:

- **shared** (the default): the repository the driver runs in, which the node sees at the same
  path (this machine, or a cluster whose nodes mount the repository, e.g. over NFS). The
  command writes its outputs in place; the driver records them.
- **remote**: a checkout of its own on the node, for a cluster without a shared filesystem.
  The code comes as Ray's ``working_dir`` (the repository's git-tracked files, uploaded once
  by Ray), the lock files and the git-kept outputs of upstream stages come with the task, the
  cached deps come from the DVC remote (``dvc pull``); the node records the stage with
  ``dvc commit --force``, pushes its cached outputs to the remote, and sends back its lock
  entry and its git-kept outputs. No file moves any other way.

The command's environment is the driver's, not the Ray worker's (Ray sets ``OMP_NUM_THREADS``
to a task's CPUs; a stage's float results depend on its thread counts, which its params
record). Its output goes to a log file; the last lines come back with a failure.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: Lines of a failed stage's log shown with the failure.
LOG_TAIL_LINES = 30
#: A stage's command is started by a small executor that has left the Ray worker's process
#: tree, and that kills the command's whole process group (its shell and every process under
#: it) when the worker ends first: a Ctrl-C of ``cdr repro``, a cancelled task, a lost node.
#: Ray SIGKILLs a dead worker's children, so a command or a watcher among them would be
#: killed while the ``cdr train`` under the shell went on, unrecorded. The executor's first
#: process opens a pidfd on the worker (its parent, alive: it waits for it) and forks; the
#: fork starts the command and waits on both pidfds (Linux 5.3), so that the command never
#: runs unwatched. It sends the command's pid, then its exit status and peak memory, back
#: through its stdout, and kills what the command left running in its group once it ends.
_EXECUTOR = """
import json, os, select, signal, subprocess, sys
spec = json.loads(sys.stdin.read())
if os.getppid() != spec["worker"]:  # the worker is gone already: run nothing
    sys.exit(1)
worker = os.pidfd_open(spec["worker"])
if os.fork():
    os._exit(0)
os.setsid()
with open(spec["log"], "ab") as out:
    proc = subprocess.Popen(
        spec["cmd"], shell=True, cwd=spec["cwd"], env=spec["env"], stdout=out,
        stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, start_new_session=True,
        pass_fds=spec["keep_fds"],
    )
print(proc.pid, flush=True)
ready, _, _ = select.select([os.pidfd_open(proc.pid), worker], [], [])
if worker in ready:
    os.killpg(proc.pid, signal.SIGKILL)
_, status, usage = os.wait4(proc.pid, 0)
try:
    os.killpg(proc.pid, signal.SIGKILL)
except ProcessLookupError:
    pass
print(json.dumps([os.waitstatus_to_exitcode(status), usage.ru_maxrss]), flush=True)
"""
#: How often an interrupted ``dvc push`` is retried before the stage fails; DVC sends only
#: what the remote lacks, so each try resumes where the last stopped.
PUSH_TRIES = 3
#: How long a retried stage waits for an earlier attempt that still runs (on a node the
#: driver lost but that did not die) to exit, before it fails.
LOCK_WAIT_S = 600.0


class StartLog:
    """The addresses of the stages whose tasks have started, in order (a Ray actor on the
    driver's node; :meth:`drain` gives those since the last call)."""

    def __init__(self) -> None:
        self.started: list[tuple[str, int]] = []

    def note(self, address: str, attempt: int) -> None:
        """Record that ``address``'s task, its ``attempt``-th, has started."""
        self.started.append((address, attempt))

    def drain(self) -> list[tuple[str, int]]:
        """Return the ``(address, attempt)`` pairs noted since the last call."""
        out, self.started = self.started, []
        return out


@dataclass(frozen=True)
class Job:
    """One stage to run, as the driver dispatches it."""

    address: str
    cmd: str
    #: The folder the command runs in, relative to the repository root.
    wdir: str
    #: The driver's repository root (the shared filesystem's path to it).
    root: str
    #: The command's environment: the whole of it, or (``node_env``) the variables laid over
    #: the node's own environment.
    env: dict[str, str]
    #: Where the command's output goes (shared mode; remote mode writes it in its checkout).
    log: str
    #: ``shared`` or ``remote`` (see the module docstring).
    transfer: str = "shared"
    #: Remote mode: files to write into the node's checkout before the run (the lock files,
    #: git-kept outputs of upstream stages), path relative to the root -> bytes.
    files: dict[str, bytes] = field(default_factory=dict)
    #: Remote mode: cached deps to pull, and the DVC remote's name and config section.
    pull: tuple[str, ...] = ()
    remote: str | None = None
    remote_config: dict[str, Any] = field(default_factory=dict)
    #: Remote mode: the stage's git-kept outputs, sent back as bytes.
    git_outs: tuple[str, ...] = ()
    #: Remote mode: the stage's ``dvc.yaml`` and name, for ``dvc commit`` and ``dvc push``.
    dvcfile: str = "dvc.yaml"
    name: str = ""
    node_env: bool = False
    #: A :class:`StartLog` actor that the task tells its address when it starts, so that the
    #: driver can tell the stages that run from those Ray still queues.
    started: Any = None
    #: Which attempt at the stage this is (1, then each retry), told with the start.
    attempt: int = 1
    #: Shared mode: a lock file that one attempt of the stage holds while its command runs
    #: (the command inherits it), so that a retry waits for an attempt on a lost node that is
    #: still running; and a train stage's checkpoint state file: where it exists once the lock
    #: is held, the command resumes from it (``--resume``).
    lock: str = ""
    resume_state: str = ""

    def environment(self) -> dict[str, str]:
        """Return the command's environment on this node."""
        if not self.node_env:
            return dict(self.env)
        env = {**os.environ, **self.env}
        if "OMP_NUM_THREADS" not in self.env:  # Ray's, set to the task's CPUs
            env.pop("OMP_NUM_THREADS", None)
        # `cdr` and `dvc` are those of the Python environment that runs this Ray worker.
        scripts = str(Path(sys.executable).parent)
        if scripts not in env.get("PATH", "").split(os.pathsep):
            env["PATH"] = os.pathsep.join([scripts, env.get("PATH", "")])
        return env


@dataclass
class Outcome:
    """What a finished task sends back."""

    address: str
    returncode: int
    seconds: float
    #: The peak resident memory of the command (its largest process), in bytes.
    peak_rss: int
    node: str
    log_tail: str = ""
    #: Remote mode: the lock entry the node's DVC wrote, and the git-kept outputs.
    lock_entry: dict[str, Any] | None = None
    files: dict[str, bytes] = field(default_factory=dict)
    #: Remote mode: what went wrong after the command (pull, commit, push), if anything.
    error: str = ""
    #: Whether the command resumed a checkpoint.
    resumed: bool = False


def _tail(path: Path, lines: int = LOG_TAIL_LINES) -> str:
    try:
        text = path.read_text(errors="replace")
    except OSError:
        return ""
    return "\n".join(text.splitlines()[-lines:])


def _node() -> str:
    """Return the node as ``IP/node-id prefix`` (loopback nodes share an IP)."""
    try:
        import ray

        node_id = ray.get_runtime_context().get_node_id()
        return f"{ray.util.get_node_ip_address()}/{node_id[:6]}"
    except Exception:  # outside Ray (tests of this module)
        return socket.gethostname()


def execute(
    cmd: str, cwd: Path, env: dict[str, str], log: Path, keep_fds: tuple[int, ...] = ()
) -> tuple[int, float, int]:
    """Run ``cmd`` in a shell in ``cwd``, output to ``log``; return its exit status, its wall
    seconds and the peak resident memory of its largest process (bytes). ``keep_fds`` stay
    open in the command (a lock it holds until it exits)."""
    log.parent.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    with log.open("ab") as out:
        out.write(f"$ {cmd}\n".encode())
    spec = {
        "cmd": cmd,
        "cwd": str(cwd),
        "env": env,
        "log": str(log),
        "keep_fds": list(keep_fds),
        "worker": os.getpid(),
    }
    executor = subprocess.Popen(
        [sys.executable, "-c", _EXECUTOR],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        pass_fds=keep_fds,
    )
    assert executor.stdin is not None and executor.stdout is not None
    group = None
    try:
        executor.stdin.write(json.dumps(spec).encode())
        executor.stdin.close()
        executor.wait()  # its first process leaves at once; its fork runs the command
        first = executor.stdout.readline()
        group = int(first) if first.strip() else None
        last = executor.stdout.readline()
    except BaseException:
        if group is not None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(group, signal.SIGKILL)
        raise
    finally:
        executor.stdout.close()
    if group is None or not last.strip():
        raise RuntimeError(f"the executor of {cmd!r} ended without the command's exit status")
    code, max_rss_kib = json.loads(last)
    # ru_maxrss is in KiB on Linux; for a waited-for child it covers its own children too.
    return int(code), time.perf_counter() - started, int(max_rss_kib) * 1024


def run_stage(job: Job) -> Outcome:
    """Run ``job``'s stage; return its outcome (a failed command is an outcome, not an
    exception: the driver reports it and skips the stage's dependents)."""
    if job.started is not None:
        # Not waited for: a task blocked in ray.get lends its CPUs to the next task, and Ray
        # then runs more stages at once than the node has cores.
        job.started.note.remote(job.address, job.attempt)
    if job.transfer == "remote":
        return _run_remote(job)
    root = Path(job.root)
    log = Path(job.log)
    with _held(Path(job.lock) if job.lock else None, log) as fds:
        resumed = bool(job.resume_state) and Path(job.resume_state).exists()
        cmd = f"{job.cmd} --resume" if resumed else job.cmd
        code, seconds, rss = execute(cmd, root / job.wdir, job.environment(), log, fds)
    return Outcome(
        job.address,
        code,
        seconds,
        rss,
        _node(),
        log_tail="" if code == 0 else _tail(log),
        resumed=resumed,
    )


@contextmanager
def _held(lock: Path | None, log: Path, wait_s: float = LOCK_WAIT_S) -> Iterator[tuple[int, ...]]:
    """Hold ``lock`` (an exclusive ``flock``) and yield its descriptor for the command to
    inherit; wait while an earlier attempt holds it (its command still running on a node the
    driver lost), failing after ``wait_s``."""
    if lock is None:
        yield ()
        return
    lock.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        deadline = time.monotonic() + wait_s
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() > deadline:
                    raise TimeoutError(
                        f"{lock}: an earlier attempt of this stage still holds it after "
                        f"{wait_s:.0f} s"
                    ) from None
                time.sleep(1.0)
        log.parent.mkdir(parents=True, exist_ok=True)
        with log.open("ab") as out:
            out.write(f"[{socket.gethostname()} pid {os.getpid()} holds {lock}]\n".encode())
        yield (fd,)
    finally:
        os.close(fd)


def _dvc(args: list[str], cwd: Path, env: dict[str, str], log: Path) -> None:
    code, _, _ = execute(" ".join(["dvc", *args]), cwd, env, log)
    if code != 0:
        raise RuntimeError(f"dvc {' '.join(args)} exited {code}")


def _run_remote(job: Job) -> Outcome:
    """Run the stage in a checkout of its own (see the module docstring)."""
    source = Path.cwd()  # Ray's copy of the working_dir, shared by the job's tasks on a node
    work = Path(tempfile.mkdtemp(prefix="cdr-repro-"))
    checkout = work / "repo"
    shutil.copytree(source, checkout, symlinks=True)
    log = checkout / ".dvc" / "tmp" / "cdr-repro.log"
    env = job.environment()
    # The checkout's code, not the node's installed copy: the code whose hashes DVC records.
    env["PYTHONPATH"] = os.pathsep.join(
        p for p in [str(checkout / "src"), env.get("PYTHONPATH", "")] if p
    )
    try:
        for rel, data in job.files.items():
            target = checkout / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
        _write_remote_config(checkout, job)
        try:
            if job.pull:
                _dvc(["pull", *job.pull], checkout, env, log)
        except RuntimeError as err:
            return Outcome(job.address, 1, 0.0, 0, _node(), _tail(log), error=str(err))
        code, seconds, rss = execute(job.cmd, checkout / job.wdir, env, log)
        if code != 0:
            return Outcome(job.address, code, seconds, rss, _node(), _tail(log))
        target = f"{job.dvcfile}:{job.name}"
        try:
            _dvc(["commit", "--force", target], checkout, env, log)
            for attempt in range(PUSH_TRIES):
                try:
                    _dvc(
                        ["push", *(["-r", job.remote] if job.remote else []), target],
                        checkout,
                        env,
                        log,
                    )
                    break
                except RuntimeError:
                    if attempt == PUSH_TRIES - 1:
                        raise
        except RuntimeError as err:
            return Outcome(job.address, 1, seconds, rss, _node(), _tail(log), error=str(err))
        from dvc.utils.serialize import load_yaml

        lock = load_yaml(str(checkout / Path(job.dvcfile).with_name("dvc.lock")))
        entry = lock["stages"][job.name]
        files = read_files(checkout, job.git_outs)
        return Outcome(job.address, 0, seconds, rss, _node(), lock_entry=entry, files=files)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def read_files(root: Path, paths: tuple[str, ...]) -> dict[str, bytes]:
    """Return the bytes of every file at or under ``paths`` (relative to ``root``), keyed by
    its path relative to ``root``: what travels with a task or its outcome."""
    files = {}
    for rel in paths:
        path = root / rel
        found = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
        for file in found:
            files[file.relative_to(root).as_posix()] = file.read_bytes()
    return files


def _write_remote_config(checkout: Path, job: Job) -> None:
    """Give the node's checkout the driver's remote (its section of ``.dvc/config`` and
    ``config.local`` merged) as the default remote, in ``.dvc/config.local``; the checkout
    has no ``.git`` (Ray's working_dir leaves it out), so DVC runs without git there."""
    import configobj

    name = job.remote or "origin"
    config = configobj.ConfigObj(str(checkout / ".dvc" / "config.local"))
    config["core"] = {**config.get("core", {}), "remote": name, "no_scm": "true"}
    config[f'remote "{name}"'] = {k: str(v) for k, v in job.remote_config.items()}
    config.write()


__all__ = ["Job", "Outcome", "execute", "read_files", "run_stage"]
