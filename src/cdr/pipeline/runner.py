"""``cdr repro``: the stale stages of a ``dvc repro`` run as Ray tasks, in parallel where the
DAG allows, each recorded with DVC as it finishes.

The driver (this module, in the ``cdr repro`` process) owns every DVC operation: it asks which
stages a ``dvc repro`` of the targets would visit, checks each stage's status once its
upstream is done (a stage may only become stale when its upstream ran), hashes the deps of a
stage it dispatches, and records a finished stage, serialized, refusing one whose deps moved
while it ran. Ray only runs commands (:mod:`cdr.pipeline.worker`); DVC's lock stays the record
of what ran, with what code and params.

Failures:

- a stage whose command fails is reported (command, exit status, the tail of its log); its
  dependents are skipped, every other stage goes on, and ``cdr repro`` exits 1;
- a stage lost with its node (or its Ray worker) is retried; a train stage resumes from its
  checkpoint where the files survived and the deps are those it was started with
  (``cdr train --resume``, exact), and starts again otherwise;
- Ctrl-C cancels the running stages, records nothing that did not finish, and exits 130; the
  next call continues with what is still stale.
"""

from __future__ import annotations

import json
import os
import re
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from cdr.pipeline import resources, schedule
from cdr.pipeline.stages import Project, StageError, StageInfo
from cdr.pipeline.worker import Job, Outcome, StartLog, read_files, run_stage

#: Ray's object store, capped: the tasks pass small things (a lock entry, a few files), and
#: the memory is the stages' (a CNN run holds a replay buffer of several GB).
OBJECT_STORE_BYTES = 256 * 1024**2
#: Memory kept back from Ray's schedulable total on the embedded node: the driver and Ray's
#: own processes.
DRIVER_RESERVE_BYTES = 2 * 1024**3
#: Environment variables a stage on a cluster node takes from the driver (its own PATH and
#: home stay the node's): thread counts, float modes, tracking and remote credentials.
FORWARDED_ENV = re.compile(
    r"^(OMP_|MKL_|OPENBLAS_|NUMEXPR_|PYTHONHASHSEED$|CUBLAS_|MLFLOW_|AWS_|CDR_|DVC_)"
)
#: Where each stage's log goes, relative to the repository root.
LOG_DIR = Path(".dvc") / "tmp" / "cdr-repro" / "logs"
#: The lock each stage's running attempt holds (see :class:`cdr.pipeline.worker.Job`).
LOCK_DIR = Path(".dvc") / "tmp" / "cdr-repro" / "locks"
#: Where the deps of a dispatched train stage are kept until it is recorded: a retry resumes
#: its checkpoint only when they still match.
RESUME_DIR = Path(".dvc") / "tmp" / "cdr-repro" / "resume"


@dataclass
class Record:
    """One stage's fate in this call."""

    info: StageInfo
    state: str = "pending"  # pending queued running done up to date pulled failed skipped refused
    node: str = ""
    seconds: float = 0.0
    attempts: int = 0
    detail: str = ""
    started: float = 0.0
    resumed: bool = False
    dispatched: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Options:
    """What ``cdr repro`` was asked (see its ``--help``)."""

    targets: tuple[str, ...] = ()
    glob: bool = False
    single_item: bool = False
    force: bool = False
    allow_missing: bool = False
    pull: bool = False
    dry: bool = False
    address: str | None = None
    transfer: str = "shared"
    remote: str | None = None
    push: bool | None = None  # None: push where a remote is configured
    retries: int = 2
    num_cpus: int | None = None


def _safe(address: str) -> str:
    return re.sub(r"[^\w.@-]+", "_", address)


def _run_dir(cmd: str) -> str | None:
    """Return a ``cdr train`` command's ``--out`` (where its checkpoint lives), else None."""
    if resources.command_kind(cmd).split()[-1] != "train":
        return None
    words = resources.command_words(cmd)
    for i, word in enumerate(words):
        if word == "--out" and i + 1 < len(words):
            return words[i + 1]
        if word.startswith("--out="):
            return word.split("=", 1)[1]
    return None


def _resumable(root: Path, info: StageInfo, dispatched: dict[str, Any]) -> Path | None:
    """Return the checkpoint state file a train stage may resume, where an earlier attempt
    was started with the deps it has now (else None)."""
    run_dir = _run_dir(info.cmd)
    marker = root / RESUME_DIR / f"{_safe(info.address)}.json"
    if run_dir is None or not marker.exists():
        return None
    from cdr.agents.checkpoint import STATE_FILE
    from cdr.learn.training import CHECKPOINT_DIR

    try:
        started_with = json.loads(marker.read_text())
    except json.JSONDecodeError:
        return None
    if started_with != dispatched:
        return None
    return root / info.wdir / run_dir / CHECKPOINT_DIR / STATE_FILE


def prepare_tracking(root: Path) -> None:
    """Create the MLflow store and the study's experiments before any stage starts: MLflow's
    SQLite store races on its migrations and on experiment creation when processes start
    together. A tracking server (``MLFLOW_TRACKING_URI=http://...``) needs nothing here."""
    from cdr.learn import evaluation, tracking, training, tuning

    uri = tracking.tracking_uri(root)
    if not uri.startswith("sqlite:"):
        return
    for name in (training.EXPERIMENT, evaluation.EXPERIMENT, tuning.EXPERIMENT):
        tracking.setup_experiment(name, root)


#: How often an embedded Ray instance is started before its startup timeout is an error. Ray
#: waits a fixed 30 s for the node to register with its GCS (``ray._private.node``); on a
#: loaded 2-core machine (a training run beside it, or the processes of a call just
#: interrupted still exiting) the first start can miss it.
EMBEDDED_STARTS = 3
#: Ray's message for that timeout.
STARTUP_TIMEOUT = "timed out during startup"


def _init_ray(options: Options, root: Path, echo: Callable[[str], None]) -> Any:
    import ray

    runtime_env: dict[str, Any] = {}
    if options.transfer == "remote":
        runtime_env["working_dir"] = str(root)
    address = options.address or os.environ.get("RAY_ADDRESS")
    if address:
        return ray.init(
            address=address,
            runtime_env=runtime_env or None,
            log_to_driver=False,
            logging_level="WARNING",
        )
    import psutil

    cpus = options.num_cpus or os.cpu_count() or 1
    memory = max(psutil.virtual_memory().total - OBJECT_STORE_BYTES - DRIVER_RESERVE_BYTES, 1024**3)
    embedded = {
        "address": "local",  # a new instance of our own, never a cluster found on the machine
        "num_cpus": cpus,
        "object_store_memory": OBJECT_STORE_BYTES,
        "_memory": memory,
        "include_dashboard": False,
        "log_to_driver": False,
        "logging_level": "WARNING",
        "runtime_env": runtime_env or None,
    }
    for start in range(1, EMBEDDED_STARTS):
        try:
            return ray.init(**embedded)
        except Exception as error:  # Ray raises a bare Exception for its startup timeout
            if STARTUP_TIMEOUT not in str(error):
                raise
            ray.shutdown()
            echo(
                f"Ray's local node did not start within Ray's 30 s (start {start} of "
                f"{EMBEDDED_STARTS}; is the machine loaded?): starting it again"
            )
    return ray.init(**embedded)


class Runner:
    """One ``cdr repro`` call: the plan, the Ray tasks, the records, the progress."""

    def __init__(self, root: Path, options: Options, echo: Callable[[str], None] = print):
        self.root = Path(root).resolve()
        self.options = options
        self.echo = echo
        self.project = Project(self.root)
        self.history = resources.History(self.root)
        self.records: dict[str, Record] = {}
        self.running: dict[Any, str] = {}  # Ray ref -> address
        self.interrupted = False
        self.t0 = time.monotonic()
        self.push = options.push
        self.env = dict(os.environ)
        # Stage commands call `cdr`: this environment's, where it is not on PATH already.
        scripts = str(Path(sys.executable).parent)
        if scripts not in self.env.get("PATH", "").split(os.pathsep):
            self.env["PATH"] = os.pathsep.join([scripts, self.env.get("PATH", "")])

    # -- the loop ---------------------------------------------------------------------------
    def run(self) -> int:
        """Run the call; return its exit status (0, 1 where a stage failed, 130 on Ctrl-C)."""
        infos = self.project.plan(self.options.targets, self.options.glob, self.options.single_item)
        self.records = {i.address: Record(i) for i in infos}
        if not infos:
            self.echo("No stages to run.")
            return 0
        if self.options.dry:
            return self._dry()
        if self.push is None:
            self.push = self.project.has_remote(self.options.remote)
        if self.options.transfer == "remote" and not self.project.has_remote(self.options.remote):
            raise StageError("--transfer remote needs a DVC remote: dvc remote add -d NAME URL")
        if any(
            resources.command_kind(i.cmd).split()[-1] in {"train", "tune", "evaluate"}
            for i in infos
        ):
            prepare_tracking(self.root)
        import ray

        _init_ray(self.options, self.root, self.echo)
        self.remote_task = ray.remote(run_stage)
        from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

        # On the driver's node, which lives as long as the call does.
        here = NodeAffinitySchedulingStrategy(ray.get_runtime_context().get_node_id(), soft=False)
        log = ray.remote(StartLog).options(num_cpus=0, scheduling_strategy=here, max_restarts=-1)
        self.started = log.remote()
        previous = signal.signal(signal.SIGINT, self._on_interrupt)
        try:
            self._loop()
        finally:
            signal.signal(signal.SIGINT, previous)
            if self.running:
                for ref in self.running:
                    ray.cancel(ref, force=True)
            ray.shutdown()
            self.project.close()
        self._table()
        if self.interrupted:
            self.echo("Interrupted: nothing that was running is recorded; run again to go on.")
            return 130
        return (
            1
            if any(r.state in {"failed", "refused", "skipped"} for r in self.records.values())
            else 0
        )

    def _on_interrupt(self, signum: int, frame: Any) -> None:
        self.interrupted = True

    def _loop(self) -> None:
        import ray

        while not self.interrupted:
            self._dispatch_ready()
            if not self.running:
                break
            ray.wait(list(self.running), num_returns=1, timeout=1.0)
            # The starts first, then every result ready by then: a task starts only once an
            # earlier one has given its CPUs back, so its stage is done before this one runs.
            started = self._started_since()
            refs = list(self.running)
            ready, _ = ray.wait(refs, num_returns=len(refs), timeout=0)
            for ref in ready:
                self._finish(ref, self.running.pop(ref))
            for address, attempt in started:
                record = self.records[address]
                if record.state == "queued" and record.attempts == attempt:
                    self._mark_running(record)

    def _started_since(self) -> list[tuple[str, int]]:
        """Return the ``(address, attempt)`` of the tasks started since the last call; none
        where the start log does not answer (it only feeds the progress lines)."""
        import ray

        try:
            return list(ray.get(self.started.drain.remote(), timeout=10))
        except Exception:
            return []

    def _mark_running(self, record: Record) -> None:
        record.state, record.started = "running", time.monotonic()
        self._progress(f"run {record.info.address}")

    def _upstream_states(self, record: Record) -> set[str]:
        return {self.records[u].state for u in record.info.upstream}

    def _priority(self) -> dict[str, float]:
        stages = [
            schedule.SimStage(a, self._expected(a) or 1.0, 1.0, r.info.upstream)
            for a, r in self.records.items()
        ]
        return schedule.priorities(stages)

    def _dispatch_ready(self) -> None:
        rank = self._priority()
        for address in sorted(self.records, key=lambda a: -rank[a]):
            if self.interrupted:
                return
            record = self.records[address]
            if record.state != "pending":
                continue
            ups = self._upstream_states(record)
            if ups & {"failed", "skipped", "refused"}:
                record.state, record.detail = "skipped", "an upstream stage failed"
                self.echo(f"  skip {address}: {record.detail}")
                continue
            if ups - {"done", "up to date", "pulled"}:
                continue  # an upstream stage is still to run
            status = self.project.status(address, self.options.allow_missing, self.options.force)
            if status == "up to date":
                record.state = "up to date"
                continue
            if status == "pull" and self.options.pull:
                try:
                    self.project.pull(stage=address, remote=self.options.remote)
                    record.state = "pulled"
                    self._progress(f"pulled {address}")
                    continue
                except StageError as err:
                    self.echo(f"  could not pull {address} ({err}); running it")
            self._submit(record)

    def _submit(self, record: Record, retry: bool = False) -> None:
        info = record.info
        if not retry:
            record.dispatched = self.project.dep_hashes(info.address)
        marker = self.root / RESUME_DIR / f"{_safe(info.address)}.json"
        # A train stage may resume its checkpoint when it was started with the deps it has
        # now (a retry, or a call that an interrupted one left); the worker resumes only if
        # the checkpoint is there once it holds the stage's lock.
        resumable = _resumable(self.root, info, record.dispatched)
        if not resumable and not retry and self.options.transfer == "shared":
            self.project.remove_outs(info.address)
        if _run_dir(info.cmd) is not None:
            marker.parent.mkdir(parents=True, exist_ok=True)
            marker.write_text(json.dumps(record.dispatched, sort_keys=True))
        need = resources.reservation(info.cmd, info.params, self.history.peak_rss(info.address))
        largest = self._largest_node_cpus()
        if need.cpus > largest:
            # Ray would wait for a node that never comes: reserve the largest node whole. The
            # command still runs with the threads its params give it.
            need = replace(need, cpus=float(largest))
        log = self.root / LOG_DIR / f"{_safe(info.address)}.log"
        if not retry:
            log.unlink(missing_ok=True)
        job = Job(
            address=info.address,
            cmd=info.cmd,
            wdir=info.wdir,
            root=str(self.root),
            env=self._stage_env(),
            node_env=self._on_cluster(),
            log=str(log),
            transfer=self.options.transfer,
            dvcfile=info.dvcfile,
            name=info.name,
            lock=str(self.root / LOCK_DIR / f"{_safe(info.address)}.lock"),
            resume_state=str(resumable or ""),
            started=self.started,
            attempt=record.attempts + 1,
        )
        if self.options.transfer == "remote":
            job = replace(job, **self._remote_payload(info))
        ref = self.remote_task.options(
            num_cpus=need.cpus, memory=need.memory, max_retries=0, name=info.address
        ).remote(job)
        self.running[ref] = info.address
        # Queued until its task says it started (_loop, _mark_running): Ray holds a task until
        # a node has the CPUs and memory it reserves.
        record.state, record.started = "queued", time.monotonic()
        record.attempts += 1
        what = "retry" if retry else "queue"
        self._progress(
            f"{what} {info.address} ({need.cpus:g} CPU, {need.memory / 1024**3:.1f} GiB"
            f"{' measured' if need.measured else ''})"
        )

    def _stage_env(self) -> dict[str, str]:
        """Return the command's environment: the driver's on this machine (where the Ray
        workers run beside it), and on a cluster the node's own with the driver's thread
        settings, tracking URI and credentials (see ``FORWARDED_ENV``)."""
        if not self._on_cluster():
            return dict(self.env)
        return {k: v for k, v in self.env.items() if FORWARDED_ENV.match(k)}

    def _on_cluster(self) -> bool:
        return bool(self.options.address or os.environ.get("RAY_ADDRESS"))

    def _remote_payload(self, info: StageInfo) -> dict[str, Any]:
        files = read_files(self.root, (*self.project.lock_files(), *info.git_deps))
        remote = self.options.remote or self.project.repo.config["core"].get("remote")
        config = dict(self.project.repo.config["remote"].get(remote, {}))
        return {
            "files": files,
            "pull": info.cached_deps,
            "remote": remote,
            "remote_config": config,
            "git_outs": info.git_outs,
        }

    def _finish(self, ref: Any, address: str) -> None:
        import ray

        record = self.records[address]
        if record.state == "queued":  # done before its start was seen
            self._mark_running(record)
        record.seconds = time.monotonic() - record.started
        try:
            outcome: Outcome = ray.get(ref)
        except ray.exceptions.TaskCancelledError:
            record.state, record.detail = "pending", "cancelled"
            return
        except ray.exceptions.RayTaskError as err:  # our own code raised on the node
            cause = err.cause if isinstance(err.cause, BaseException) else err
            self._fail(record, f"the task raised {type(cause).__name__}: {_first_line(cause)}")
            return
        except ray.exceptions.RayError as err:  # the node or its worker was lost
            why = f"{type(err).__name__}: {_first_line(err)}"
            if record.attempts <= self.options.retries and not self.interrupted:
                self.echo(f"  {address}: lost ({why}); retrying")
                self._submit(record, retry=True)
            else:
                self._fail(record, f"lost {record.attempts} times ({why})")
            return
        record.node, record.resumed = outcome.node, outcome.resumed
        if outcome.returncode != 0:
            detail = outcome.error or f"exit status {outcome.returncode}"
            self._fail(
                record,
                f"{detail}\n  command: {record.info.cmd}\n  log tail:\n{_indent(outcome.log_tail)}",
            )
            self.history.add(address, outcome.seconds, outcome.peak_rss, outcome.node, "failed")
            return
        try:
            self._record(record, outcome)
        except StageError as err:
            record.state, record.detail = "refused", str(err)
            self._progress(f"REFUSED {address}: {err}")
            return
        record.state, record.seconds = "done", outcome.seconds
        (self.root / RESUME_DIR / f"{_safe(address)}.json").unlink(missing_ok=True)
        self.history.add(address, outcome.seconds, outcome.peak_rss, outcome.node, "done")
        self._progress(
            f"done {address} in {_clock(outcome.seconds)} on {outcome.node}"
            f"{' (resumed)' if record.resumed else ''}"
        )

    def _record(self, record: Record, outcome: Outcome) -> None:
        """Record the finished stage (serialized here, in the driver), then push it."""
        address = record.info.address
        if self.options.transfer == "remote":
            for rel, data in outcome.files.items():
                target = self.root / rel
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_bytes(data)
            self.project.adopt(address, outcome.lock_entry or {}, self.options.remote)
            return  # the node pushed it
        self.project.record(address, record.dispatched)
        if self.push:
            self.project.push(address, self.options.remote)

    def _fail(self, record: Record, detail: str) -> None:
        record.state, record.detail = "failed", detail
        self._progress(f"FAILED {record.info.address}: {detail}")

    # -- output -----------------------------------------------------------------------------
    def _expected(self, address: str) -> float | None:
        return self.history.seconds(address)

    def _eta(self) -> str:
        """Return the estimate of the time left: the list schedule of what is left, on this
        cluster's CPUs, with each stage's recorded time (a running one: what is left of it)."""
        left = [r for r in self.records.values() if r.state in {"pending", "queued", "running"}]
        known = [r for r in left if self._expected(r.info.address) is not None]
        if not left:
            return ""
        now = time.monotonic()
        stages = []
        for r in known:
            seconds = self._expected(r.info.address) or 0.0
            if r.state == "running":
                seconds = max(seconds - (now - r.started), 0.0)
            stages.append(
                schedule.SimStage(
                    r.info.address,
                    seconds,
                    resources.cpus(r.info.cmd, r.info.params),
                    r.info.upstream,
                )
            )
        unknown = len(left) - len(known)
        more = f"{unknown} never timed here" if unknown else ""
        if not stages:
            return f", {more}"
        eta = schedule.simulate(stages, self._cluster_cpus()).wall_seconds
        return f", ~{_clock(eta)} left" + (f" + {more}" if more else "")

    def _largest_node_cpus(self) -> int:
        import ray

        sizes = [n.get("Resources", {}).get("CPU", 0) for n in ray.nodes() if n.get("Alive")]
        return max(int(max(sizes, default=1)), 1)

    def _cluster_cpus(self) -> int:
        import ray

        try:
            return max(int(ray.cluster_resources().get("CPU", 1)), 1)
        except Exception:
            return 1

    def _progress(self, event: str) -> None:
        counts: dict[str, int] = {}
        for r in self.records.values():
            counts[r.state] = counts.get(r.state, 0) + 1
        finished = sum(counts.get(s, 0) for s in ("done", "up to date", "pulled"))
        line = (
            f"[{_clock(time.monotonic() - self.t0)}] {event}\n"
            f"    {finished}/{len(self.records)} done, {counts.get('running', 0)} running, "
            f"{counts.get('queued', 0)} queued, {counts.get('pending', 0)} left"
            + (f", {counts['failed']} failed" if counts.get("failed") else "")
            + self._eta()
        )
        self.echo(line)

    def _table(self) -> None:
        rows = [r for r in self.records.values() if r.state != "up to date"]
        if not rows:
            self.echo("Data and pipelines are up to date.")
            return
        width = max(len(r.info.address) for r in rows)
        self.echo(f"\n{'stage':<{width}}  {'node':<18}  {'wall':>8}  result")
        for r in rows:
            result = r.state + (" (resumed)" if r.resumed else "")
            if r.attempts > 1:
                result += f" after {r.attempts} attempts"
            self.echo(
                f"{r.info.address:<{width}}  {r.node or '-':<18}  "
                f"{_clock(r.seconds) if r.seconds else '-':>8}  {result}"
            )
        fresh = sum(r.state == "up to date" for r in self.records.values())
        self.echo(f"({fresh} stages up to date; elapsed {_clock(time.monotonic() - self.t0)})")

    def _dry(self) -> int:
        for address, record in self.records.items():
            if record.info.upstream:
                status = "after its upstream"
            else:
                status = self.project.status(
                    address, self.options.allow_missing, self.options.force
                )
            self.echo(f"{address}: {status}")
        self.project.close()
        return 0


def _first_line(err: BaseException, limit: int = 200) -> str:
    """Return the first line of an error's message, cut at ``limit`` characters (Ray's carry
    whole log dumps)."""
    text = str(err).strip().splitlines()
    line = text[0] if text else type(err).__name__
    return line if len(line) <= limit else line[: limit - 3] + "..."


def _indent(text: str) -> str:
    return "\n".join(f"    | {line}" for line in text.splitlines())


def _clock(seconds: float) -> str:
    seconds = round(seconds)
    h, rem = divmod(seconds, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


def repro(root: Path, options: Options, echo: Callable[[str], None] = print) -> int:
    """Run ``cdr repro`` in the DVC repository ``root``; return its exit status."""
    return Runner(root, options, echo).run()


def find_root(start: Path | None = None) -> Path:
    """Return the DVC repository holding ``start`` (the working directory)."""
    from dvc.repo import Repo

    try:
        return Path(Repo.find_root(str(start or Path.cwd())))
    except Exception as err:
        raise StageError(f"{start or Path.cwd()}: not inside a DVC repository ({err})") from err


__all__ = ["Options", "Runner", "find_root", "prepare_tracking", "repro"]
