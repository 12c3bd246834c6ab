"""The golden protocol: prove that a code change keeps every output, then record it with DVC.

A source edit changes the hashes of the stages that import the edited module, so DVC calls
hours of committed results stale even when the edit (a move, a rename, one definition instead
of two) cannot change what they hold. DVC's way for such a change is ``dvc commit``: record the
new code hashes beside the outputs already recorded. This script earns that record instead of
assuming it. For each of two git revisions (the code before the change and after it) it runs,
in throwaway copies under ``.golden/`` (ignored by git), on this machine:

* the tiny profile's whole default pipeline (``profiles/tiny.yaml`` as params.yaml, a plain
  ``dvc repro`` of every stage: generate, tune, train, evaluate, baselines, figures, report);
* one real stage of each kind of every pipeline (the default, the ablation, the paper study
  and the readings study), with the committed params: ``generate``, the cheapest ``train`` (an
  MLP run) and its ``evaluate``, one ``baselines``, the ``figures`` and the ``report``
  (``select`` too in the ablation).

and compares the two revisions' outputs byte for byte, after removing only the fields that
record wall time, a memory address or a run id (``VOLATILE_KEYS``; in a model zip, the members'
timestamps and, in SB3's ``data`` member, ``start_time``, the episodes' wall ``t``, the
address-bearing reprs beside each stored class and the observation space's unused generator:
:func:`_sb3_data`). Both runs are made here: results of training differ across CPUs, so a
committed output made on another machine is never the reference.

``check BASE [HEAD]`` exits 1 and names every file that differs, with its stage. ``record BASE``
runs the check and records the stages that the change made stale with DVC's Python API (what
``Repo.commit(force=True, allow_missing=True)`` does, less the run cache, which cannot hash an
output this checkout's cache lacks; the recorded hashes of such outputs are kept), for every
kind of stage whose outputs were byte-identical. A change that alters any output must rerun
the affected stages instead: ``record`` reruns them itself where they are figures or report
stages (minutes, from git-tracked files), and refuses to record anything when another kind's
output differs (a train, an evaluate, ...). A measurement of the machine (the ceiling's
``decision_time``, ``MEASURED``) is never the same bytes twice: it is rerun, never recorded,
and where this checkout lacks what it measures (the model, in another machine's DVC cache) it is
left stale and named.

Usage::

    python tools/golden.py check 7a6942c          # HEAD against 7a6942c
    python tools/golden.py record 7a6942c         # the check, then dvc commit of stale stages
    python tools/golden.py record 7a6942c --code-only   # against HEAD's tree with 7a6942c's src/
    make golden BASE=7a6942c                      # the same as record
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import io
import json
import os
import shutil
import subprocess
import sys
import tarfile
import time
import zipfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

# The committed results that a tiny-profile copy starts without, so that its `dvc repro` runs
# every stage from scratch: the end-to-end tests' rule (what the locks record).
from scratch_repo import generated, recorded  # noqa: E402

#: Where each revision's golden outputs are kept (ignored by git), one folder per build key.
CACHE = ROOT / ".golden"
#: Fields that record wall time, a date or a run id: the only ones removed before comparing.
VOLATILE_KEYS = frozenset(
    {
        "mlflow_run_id",
        "run_id",
        "train_seconds",
        "wall_seconds",
        "seconds",
        "elapsed_s",
        "started",
        "finished",
        "created",
        "timestamp",
        "steps_per_second",
        "teacher_seconds",
        "clone_seconds",
        "pretrain_seconds",
    }
)
#: The real stages, per pipeline: one of each kind, the cheapest where there is a choice.
REAL_STAGES = {
    "dvc.yaml": [
        "generate",
        "generate_traffic",
        "train@mlp-1-0",
        "evaluate@mlp-1-0",
        "baselines@mvp_turn",
        "figures",
        "report",
    ],
    "ablation/dvc.yaml": ["train@mlp", "evaluate@mlp", "baselines", "select", "report"],
    "studies/paper/dvc.yaml": [
        "train@mlp-1-0",
        "evaluate@mlp-1-0",
        "baselines@paper-mvp_turn",
        "figures@tuned",
        "report@tuned",
    ],
    "studies/readings/dvc.yaml": ["train@base-mlp-1-s0", "evaluate@base-mlp-1-s0", "report"],
    # The 3-D world's code paths, which the tiny profile's 2-D pipeline does not run, and the
    # study's figures and report (they read its committed results).
    "studies/vertical/dvc.yaml": [
        "generate",
        "train@best-heading_altitude-1-s0",
        "evaluate@best-heading_altitude-1-s0",
        "baselines@mvp_both-heading_altitude",
        "figures",
        "report",
    ],
    # The ceiling ablation's own stage kinds (its train and test call the same commands as
    # the default pipeline's, with its params); its report reads the copy's tests.
    "studies/ceiling/dvc.yaml": [
        "train@base-1-s0",
        "test@base-1-s0-straight-1",
        "baselines@direct-straight",
        "encounters",
        "counts@base-1-s0-straight-1",
        "failures",
        "select",
        "report",
    ],
}
#: Kinds of stage that no real stage builds, each with a built kind whose ``cdr`` command it
#: calls (the same code on other params or data): a kind of the same pipeline, or
#: ``<pipeline>:<kind>``. The default pipeline needs none: the tiny profile's whole pipeline
#: builds every kind of it. Checked by tests/test_golden.py, with the kinds never run.
SAME_CODE_AS = {
    "ablation/dvc.yaml": {"train_best": "train", "evaluate_best": "evaluate"},
    "studies/paper/dvc.yaml": {
        "train_best": "train",
        "evaluate_best": "evaluate",
        "train_table1": "train",
        "evaluate_table1": "evaluate",
    },
    "studies/ceiling/dvc.yaml": {
        "baselines_traffic": "baselines",
        "counts_baselines": "counts",
        "counts_baselines_traffic": "counts",
        "generate_dense": "dvc.yaml:generate",
        "generate_curriculum": "dvc.yaml:generate",
    },
}
#: Kinds of stage whose output is a measurement of the machine (a timing), never the same
#: bytes twice: ``record`` reruns them when they are stale instead of recording them, and no
#: build proves them.
MEASURED = frozenset({"decision_time"})
#: Kinds of stage that read only git-tracked files and take minutes: where only their outputs
#: differ (a report's wording), ``record`` reruns them instead of refusing.
RERUNNABLE = frozenset({"figures", "report"})
#: What a stage's outputs can depend on: a build is keyed by their git hashes (:func:`build_key`).
INPUTS = (
    "src",
    "params.yaml",
    "profiles",
    "dvc.yaml",
    "ablation/dvc.yaml",
    "ablation/params.yaml",
    "studies/paper",
    "studies/readings",
    "studies/vertical",
    "studies/ceiling",
    ".dvc/config",
)
#: The files that say how a build is made: part of its key (:func:`build_key`).
PROCEDURE = (Path(__file__), ROOT / "tests" / "scratch_repo.py")
#: Work files of a run that are not stage outputs (ignored by DVC and git).
SKIP_PARTS = frozenset({"sb3", "checkpoint", "__pycache__"})


def log(message: str) -> None:
    print(f"[golden {time.strftime('%H:%M:%S')}] {message}", flush=True)


def git(*args: str, cwd: Path = ROOT) -> str:
    return subprocess.run(
        ["git", *args], cwd=cwd, check=True, capture_output=True, text=True
    ).stdout.strip()


def export(rev: str, dest: Path, paths: list[str] | tuple[str, ...] = ()) -> None:
    """Write the tree of ``rev`` (its tracked files; only those under ``paths``, if given) to
    ``dest``."""
    archive = subprocess.run(
        ["git", "archive", "--format=tar", rev, *(["--", *paths] if paths else [])],
        cwd=ROOT, check=True, capture_output=True,
    ).stdout  # fmt: skip
    dest.mkdir(parents=True, exist_ok=bool(paths))
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(dest, filter="data")


def environment(tree: Path) -> dict[str, str]:
    """Return the environment of a command that runs ``tree``'s code (not this checkout's).

    The venv's editable install puts this checkout's ``src`` on ``sys.path`` through a .pth
    file; PYTHONPATH comes before it, so ``cdr`` (the venv's script) imports ``tree/src``.
    """
    env = dict(os.environ)
    env["PYTHONPATH"] = str(tree / "src")
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env["MLFLOW_TRACKING_URI"] = f"sqlite:///{tree / 'mlflow.db'}"
    for name in ("MLFLOW_EXPERIMENT_ID", "MLFLOW_RUN_ID"):
        env.pop(name, None)
    return env


def run(cmd: list[str] | str, cwd: Path, tree: Path, logfile: Path) -> None:
    """Run ``cmd`` in ``cwd`` with ``tree``'s code; raise with the log's tail when it fails."""
    with logfile.open("a") as out:
        out.write(f"\n$ {cmd}\n")
        out.flush()
        done = subprocess.run(
            cmd, cwd=cwd, env=environment(tree), shell=isinstance(cmd, str), stdout=out,
            stderr=subprocess.STDOUT,
        )  # fmt: skip
    if done.returncode:
        tail = logfile.read_text()[-3000:]
        raise SystemExit(f"golden: {cmd!r} failed in {cwd} (exit {done.returncode}):\n{tail}")


def own_repo(tree: Path) -> None:
    """Make ``tree`` a git repository of its own, so that DVC reads its pipelines, not those
    of the checkout around ``.golden/`` (DVC takes the enclosing git root as the project's)."""
    if not (tree / ".git").exists():
        subprocess.run(["git", "init", "-q"], cwd=tree, check=True)


def stage_outputs(tree: Path, pipeline: str, name: str) -> tuple[str, list[str]]:
    """Return a stage's resolved ``cmd`` and its outputs (outs, metrics, plots), as paths
    relative to ``tree``, read through DVC's own API from ``tree``'s own pipeline files."""
    from dvc.repo import Repo

    own_repo(tree)
    with Repo(str(tree)) as repo:
        # A target is read relative to the working directory, not to the repository.
        (stage,) = repo.stage.collect(f"{tree / pipeline}:{name}")
        if Path(stage.wdir).resolve() != (tree / pipeline).parent.resolve():
            raise SystemExit(f"golden: DVC read {stage.wdir}, not {tree}: refusing to compare")
        outs = [os.path.relpath(o.fs_path, tree) for o in stage.outs]
        return stage.cmd, outs


@functools.cache
def results(sha: str) -> list[str]:
    """Return the recorded results at ``sha``: what its locks record
    (:func:`scratch_repo.recorded`: the stores, each lock, and every output of its stages)."""
    names = git("ls-tree", "-r", "--name-only", sha).splitlines()
    locks = [p for p in names if Path(p).name == "dvc.lock"]
    return recorded({p: git("show", f"{sha}:{p}") for p in locks})


def _under(path: str, folders: set[str]) -> bool:
    """Return whether ``path`` is one of ``folders`` or lies under one."""
    parts = path.split("/")
    return any("/".join(parts[:i]) in folders for i in range(1, len(parts) + 1))


def build_key(sha: str, results_of: str) -> str:
    """Return the name of a build: the git hashes of what the outputs can depend on at ``sha``
    (the code, the params and pipeline files, the profiles) and of the results its real stages
    read (those of ``results_of``), so that a commit that changes only docs or tests reuses the
    build of the commit before it.

    ``sha``'s own recorded results (a lock file, ``studies/paper/runs``: :func:`results`) are
    left out: a build replaces them with ``results_of``'s before it runs (:func:`build`). Of
    ``results_of``'s, the lock files are left out too (no stage reads one), so a commit that
    only records stages reuses the build of the code it records. The procedure in use
    (:data:`PROCEDURE`) is part of the key."""
    lines = git("ls-tree", "-r", sha, "--", *INPUTS).splitlines()
    own = set(results(sha))
    kept = [line for line in lines if not _under(line.split("\t", 1)[1], own)]
    # The results that the real stages read, as the build puts them there.
    read = {p for p in results(results_of) if Path(p).name != "dvc.lock"}
    kept += [
        line
        for line in git("ls-tree", "-r", results_of).splitlines()
        if _under(line.split("\t", 1)[1], read)
    ]
    # And the procedure that builds it (this file, the scratch copy's rules): a build made by
    # another procedure (one that ran other pipelines) is not comparable.
    kept += [hashlib.sha256(Path(f).read_bytes()).hexdigest() for f in PROCEDURE]
    return hashlib.sha256("\n".join(kept).encode()).hexdigest()[:20]


def _restore(sha: str, tree: Path, paths: list[str]) -> None:
    """Put ``paths`` (relative to ``tree``) back as ``sha`` holds them: delete what is there,
    then write the revision's tracked files under them (none, for an output git does not
    track), so that a step that was cut off starts again from what the export gave it."""
    for rel in paths:
        path = tree / rel
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink(missing_ok=True)
    listed = git("ls-tree", "-r", "--name-only", sha, "--", *paths).splitlines()
    if listed:
        export(sha, tree, listed)


class Steps:
    """What a build has done (``<build>/steps.json``), so that a build cut off (a sitting that
    ends, a kill) goes on from its last finished step when it is asked for again, instead of
    from nothing: the steps are the exports, the tiny profile's ``dvc repro`` (which DVC itself
    resumes: it reruns only the stages its lock lacks) and each real stage. A step is marked
    started before it runs and done after; one found started and not done is run again from
    the export's state of its outputs (:func:`_restore`). The seconds spent are summed over
    the sittings."""

    def __init__(self, folder: Path) -> None:
        self.path = folder / "steps.json"
        state = json.loads(self.path.read_text()) if self.path.exists() else {}
        self.done: list[str] = state.get("done", [])
        self.started: str | None = state.get("started")
        self.seconds: float = state.get("seconds", 0.0)
        self._since = time.monotonic()

    def _write(self) -> None:
        now = time.monotonic()
        self.seconds, self._since = self.seconds + now - self._since, now
        state = {"done": self.done, "started": self.started, "seconds": self.seconds}
        tmp = self.path.with_suffix(".tmp")
        tmp.write_text(json.dumps(state, indent=1))
        tmp.replace(self.path)

    def cut_off(self, step: str) -> bool:
        """Return whether ``step`` was started and not finished, by an earlier sitting."""
        return self.started == step

    def start(self, step: str) -> None:
        self.started = step
        self._write()

    def finish(self, step: str) -> None:
        self.done.append(step)
        self.started = None
        self._write()

    def total(self) -> float:
        """Return the seconds spent on the build, every sitting's summed."""
        self._write()
        return self.seconds


def build(rev: str, results_of: str) -> Path:
    """Return the folder of ``rev``'s golden outputs, building it where it is missing, and
    going on with a build that an earlier sitting left unfinished (:class:`Steps`).

    The real stages read the recorded results of ``results_of`` (the check's later revision),
    not ``rev``'s own: the two builds of a check then differ in their code, params and
    pipeline files only. Results rerun between the two revisions (an arm's tests, a timing)
    would otherwise make a stage that reads them (the ceiling's ``failures``, its ``report``)
    differ, or fail, whatever the code change did."""
    sha = git("rev-parse", "--verify", f"{rev}^{{commit}}")
    results_sha = git("rev-parse", "--verify", f"{results_of}^{{commit}}")
    folder = CACHE / build_key(sha, results_sha)
    if (folder / "done.json").exists():
        log(f"{rev} ({sha[:8]}): outputs already built in {folder}")
        return folder
    folder.mkdir(parents=True, exist_ok=True)
    steps = Steps(folder)
    if steps.done or steps.started:
        log(f"{rev}: going on with the build in {folder} after {', '.join(steps.done)}")
    logfile = folder / "log.txt"
    # The tiny profile's whole default pipeline, from scratch.
    tiny = folder / "tiny"
    if "tiny:export" not in steps.done:
        steps.start("tiny:export")
        if tiny.exists():
            shutil.rmtree(tiny)
        export(sha, tiny)
        for name in generated(tiny):
            path = tiny / name
            shutil.rmtree(path) if path.is_dir() else path.unlink(missing_ok=True)
        shutil.copy2(tiny / "profiles" / "tiny.yaml", tiny / "params.yaml")
        run(["git", "init", "-q"], tiny, tiny, logfile)
        steps.finish("tiny:export")
    if "tiny:repro" not in steps.done:
        steps.start("tiny:repro")
        log(f"{rev}: tiny profile, dvc repro (log: {logfile})")
        run([str(Path(sys.executable).parent / "dvc"), "repro"], tiny, tiny, logfile)
        steps.finish("tiny:repro")
    from dvc.repo import Repo

    outputs: dict[str, list[str]] = {"tiny": []}
    with Repo(str(tiny)) as repo:
        for stage in repo.index.stages:
            outputs["tiny"] += [os.path.relpath(o.fs_path, tiny) for o in stage.outs]
    # One real stage of each kind of every pipeline, with the committed params.
    real = folder / "real"
    if "real:export" not in steps.done:
        steps.start("real:export")
        if real.exists():
            shutil.rmtree(real)
        export(sha, real)
        # The results the real stages read: ``results_of``'s, in place of ``rev``'s own.
        _restore(results_sha, real, sorted(set(results(sha)) | set(results(results_sha))))
        own_repo(real)
        steps.finish("real:export")
    outputs["real"] = []
    for pipeline, stages in REAL_STAGES.items():
        for name in stages:
            step = f"real:{pipeline}:{name}"
            cmd, outs = stage_outputs(real, pipeline, name)
            if step not in steps.done:
                if steps.cut_off(step):
                    _restore(sha, real, outs)
                steps.start(step)
                log(f"{rev}: {pipeline}:{name}")
                run(cmd, (real / pipeline).parent, real, logfile)
                steps.finish(step)
            outputs["real"] += outs
    seconds = steps.total()
    (folder / "done.json").write_text(
        json.dumps({"rev": sha, "results_of": results_sha, "outputs": outputs, "seconds": seconds})
    )
    log(f"{rev}: built in {seconds:.0f} s")
    return folder


def _scrub(value: object) -> object:
    if isinstance(value, dict):
        return {k: _scrub(v) for k, v in value.items() if k not in VOLATILE_KEYS}
    if isinstance(value, list):
        return [_scrub(v) for v in value]
    return value


def canonical(path: Path) -> bytes:
    """Return the bytes of ``path`` that a behaviour-preserving change must keep.

    JSON and YAML files lose ``VOLATILE_KEYS`` (re-serialized with their key order kept); a
    zip (an SB3 model) is compared member by member, without the members' timestamps; every
    other file is compared as it is.
    """
    data = path.read_bytes()
    if path.suffix == ".json":
        return json.dumps(_scrub(json.loads(data)), indent=1).encode()
    if path.suffix in {".yaml", ".yml"}:
        import yaml

        return yaml.safe_dump(_scrub(yaml.safe_load(data)), sort_keys=False).encode()
    if path.suffix == ".zip":
        with zipfile.ZipFile(path) as archive:
            members = {n: archive.read(n) for n in sorted(archive.namelist())}
        if "data" in members and "policy.pth" in members:  # an SB3 model
            members["data"] = _sb3_data(members["data"])
        return b"".join(n.encode() + hashlib.sha256(m).digest() for n, m in members.items())
    return data


def _sb3_data(raw: bytes) -> bytes:
    """Return an SB3 model's ``data`` member without what records wall time or memory.

    SB3 writes, beside the model's real state: ``start_time`` (the wall clock when ``learn``
    started), each recent episode's ``t`` in ``ep_info_buffer`` (wall seconds since the Monitor
    started), for every class it stores (the policy's, the replay buffer's), reprs of its
    attributes that name memory addresses, and the observation space's random generator
    (seeded from OS entropy, never drawn from). Those four are removed; a class is kept as its
    ``:serialized:`` pickle, the observation space as its other attributes, and every other
    field as it is.
    """
    import base64

    import cloudpickle

    data = json.loads(raw)
    data.pop("start_time", None)
    for key, value in data.items():
        if isinstance(value, dict) and ":serialized:" in value:
            data[key] = {k: value[k] for k in (":type:", ":serialized:") if k in value}
    space = data.get("observation_space")
    if isinstance(space, dict) and ":serialized:" in space:
        # The observation space's own generator: seeded from OS entropy when something first
        # touches it, and never used to draw anything the run does (observations come from
        # the environment). Its bounds, shape and dtype are kept.
        box = cloudpickle.loads(base64.b64decode(space[":serialized:"]))
        data["observation_space"] = {
            k: base64.b64encode(cloudpickle.dumps(v)).decode()
            for k, v in sorted(vars(box).items())
            if k != "_np_random"
        }
    info = data.get("ep_info_buffer")
    if isinstance(info, dict) and ":serialized:" in info:
        episodes = cloudpickle.loads(base64.b64decode(info[":serialized:"]))
        data["ep_info_buffer"] = [{k: v for k, v in e.items() if k != "t"} for e in episodes]
    return json.dumps(data, sort_keys=True, default=repr).encode()


def files(root: Path, outputs: list[str]) -> dict[str, Path]:
    """Return every file under ``outputs`` (paths relative to ``root``), keyed by that path."""
    found: dict[str, Path] = {}
    for out in outputs:
        path = root / out
        candidates = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
        for file in candidates:
            rel = file.relative_to(root)
            if not SKIP_PARTS & set(rel.parts):
                found[rel.as_posix()] = file
    return found


def stage_files(build_dir: Path) -> dict[str, dict[str, str]]:
    """Return, per part (``tiny``, ``real``), each output file of a build -> the stage that
    wrote it (``dvc.yaml:report``, ``studies/paper/dvc.yaml:figures@tuned``)."""
    from dvc.repo import Repo

    owner: dict[str, dict[str, str]] = {"tiny": {}, "real": {}}
    tiny = build_dir / "tiny"
    own_repo(tiny)
    with Repo(str(tiny)) as repo:
        for stage in repo.index.stages:
            outs = [os.path.relpath(o.fs_path, tiny) for o in stage.outs]
            for name in files(tiny, outs):
                owner["tiny"][name] = f"dvc.yaml:{stage.name}"
    real = build_dir / "real"
    for pipeline, stages in REAL_STAGES.items():
        for stage in stages:
            _, outs = stage_outputs(real, pipeline, stage)
            for name in files(real, outs):
                owner["real"][name] = f"{pipeline}:{stage}"
    return owner


def kind(stage: str) -> str:
    """Return a stage's kind: its name without the pipeline and the matrix item (``report``)."""
    return stage.rsplit(":", 1)[-1].split("@")[0]


def of_new_kind(stage: str, before: dict[str, str]) -> bool:
    """Return whether ``stage`` (the owner of a file only the later build has) is of a kind
    of stage that the earlier build's files ``before`` (file -> owner) have none of: a stage
    the change added, which has no recorded result to renew (it is run, never recorded)."""
    return kind(stage) not in {kind(owner) for owner in before.values()}


def compare(before: Path, after: Path) -> tuple[int, int, list[tuple[str, str]]]:
    """Return (files compared, bytes compared, differences as (stage, what)) of two builds.

    The files are every output of the stages each build ran, listed from its own pipelines.
    The files of a kind of stage that only the later build has (:func:`of_new_kind`: the
    change added it) are listed, not counted as differences: no stage of that kind has a
    result on record that the change could have moved.
    """
    old_owner, new_owner = stage_files(before), stage_files(after)
    n_files = n_bytes = 0
    diffs: list[tuple[str, str]] = []
    for part in ("tiny", "real"):
        old, new = old_owner[part], new_owner[part]
        for name in sorted(old.keys() | new.keys()):
            stage = new.get(name) or old[name]
            if name not in old and of_new_kind(stage, old):
                log(f"new {part}/{name} (stage {stage}, a kind the change added)")
                continue
            if name not in old or name not in new:
                diffs.append((stage, f"{part}/{name}: only {'after' if name in new else 'before'}"))
                continue
            a, b = canonical(before / part / name), canonical(after / part / name)
            n_files += 1
            n_bytes += len(b)
            if a != b:
                diffs.append((stage, f"{part}/{name}: differs"))
    return n_files, n_bytes, diffs


def check(base: str, head: str) -> list[tuple[str, str]]:
    """Build both revisions (or reuse their builds), compare; return the differences."""
    before, after = build(base, head), build(head, head)
    n_files, n_bytes, diffs = compare(before, after)
    for stage, what in diffs:
        log(f"DIFFERS {what} (stage {stage})")
    verdict = "identical" if not diffs else f"{len(diffs)} differences"
    log(f"{base} vs {head}: {n_files} files, {n_bytes:,} bytes compared: {verdict}")
    report = {"base": git("rev-parse", base), "head": git("rev-parse", head),
              "files": n_files, "bytes": n_bytes, "differences": diffs}  # fmt: skip
    (CACHE / "last_check.json").write_text(json.dumps(report, indent=1))
    return diffs


def _commit(repo: Any, pipeline: str, names: list[str]) -> None:
    """``dvc commit --force`` of the stages ``names`` of ``pipeline`` that keeps what this
    checkout lacks.

    ``Repo.commit(force=True, allow_missing=True)`` is DVC's own form, but it also writes the
    stage to the run cache, which hashes every output and fails on one this checkout lacks (a
    model in another machine's cache). So the same steps without the run cache: save each
    stage (missing deps and outs keep their recorded hashes), commit it, and dump the lock
    entries. The pipeline file is read once: collecting one stage at a time re-reads (and
    re-templates) the whole file for each, about 4-11 s a stage on this machine against 0.15 s
    to save one.
    """
    wanted = {name.rsplit(":", 1)[-1] for name in names}
    with repo.lock:
        path = Path(repo.root_dir) / pipeline
        stages = [s for s in repo.stage.collect(str(path)) if s.name in wanted]
        missing = wanted - {s.name for s in stages}
        if missing:
            raise SystemExit(f"golden: {pipeline} has no stages {sorted(missing)}")
        if not stages:
            return
        for stage in stages:
            stage.save(allow_missing=True, run_cache=False)
            stage.commit(allow_missing=True)
        stages[0].dvcfile.dump_stages(stages, update_pipeline=False)


def _needs_record(changes: list[Any]) -> bool:
    """Return whether a stage's ``dvc status`` shows more than what this checkout lacks.

    Outputs "not in cache" and deps "deleted" (a model trained on another machine, data not
    pulled) are what a fresh clone always shows; a changed code dep, param or command is what
    a record renews.
    """
    for change in changes:
        if not isinstance(change, dict):
            return True
        for key, entries in change.items():
            if key == "changed outs":
                continue
            missing = isinstance(entries, dict) and all(
                v in ("deleted", "not in cache") for v in entries.values()
            )
            if not missing:
                return True
    return False


def stale(status: dict[str, list[Any]], locked: set[str]) -> list[str]:
    """Return the stages of a pipeline's ``dvc status`` that a record renews.

    Those whose status shows more than what this checkout lacks (:func:`_needs_record`) and
    that have a lock entry (``locked``: the lock file's names, without the pipeline file): a
    stage never run (a study's run not yet made) has nothing to record, and committing it
    would record outputs that do not exist.
    """
    return [
        name
        for name, changes in status.items()
        if name.rsplit(":", 1)[-1] in locked and _needs_record(changes)
    ]


def from_root(path: str | Path) -> str:
    """Return ``path`` (absolute, or from the working directory, as DVC's status and a lock's
    pipeline folder give it) as a path from the repository's root."""
    return Path(os.path.relpath(os.path.abspath(path), ROOT)).as_posix()


def explained(changes: list[Any], touched: set[str], pipeline: str) -> bool:
    """Return whether a stale stage's ``dvc status`` (``changes``) is all the change's doing.

    ``touched``: the paths that differ between the two revisions (``git diff --name-only``,
    from the repository's root). A record proves a change of code, and only for that code: a
    stage stale for anything else (a param, a plan or a params file edited, before the change
    or in it, for stages that no build runs) must not be recorded on the change's proof, or its
    old outputs would be recorded as the new params' results. So every dep that the status
    names must be code (under ``src/``) that the change touched (a file, or a folder holding
    one), or code that a touched pipeline file newly names (a dep ``new``: the stage's import
    closure written by ``tools/stage_deps.py``); a changed command needs a touched pipeline
    file. What this checkout merely lacks ("deleted", "not in cache") is no change.
    """

    def code(path: str) -> str | None:
        rel = from_root(path)
        return rel if rel.startswith("src/") else None

    def is_touched(rel: str) -> bool:
        return rel in touched or any(t.startswith(rel.rstrip("/") + "/") for t in touched)

    rewritten = pipeline in touched
    for change in changes:
        if not isinstance(change, dict):  # "changed command", "always changed"
            if change != "changed command" or not rewritten:
                return False
            continue
        for key, entries in change.items():
            if key == "changed outs":
                continue
            for path, state in entries.items():
                if state in ("deleted", "not in cache"):
                    continue
                rel = code(path) if isinstance(state, str) else None
                if rel is None or not (is_touched(rel) or (state == "new" and rewritten)):
                    return False
    return True


@functools.cache
def git_md5(sha: str, rel: str) -> str | None:
    """Return DVC's hash of ``rel`` (a file or a folder, from the repository's root) as the
    revision ``sha`` holds it: a file's md5, or a folder's ``.dir`` hash (the md5 of the JSON
    list of its files' md5 and relative paths, as DVC writes it); None where ``sha`` has no
    such path."""
    names = git("ls-tree", "-r", "--name-only", sha, "--", rel).splitlines()
    if not names:
        return None
    if names == [rel]:
        return hashlib.md5(_blob(sha, rel)).hexdigest()
    entries = [
        {"md5": hashlib.md5(_blob(sha, n)).hexdigest(), "relpath": n[len(rel) + 1 :]} for n in names
    ]
    entries.sort(key=lambda e: e["relpath"])
    return hashlib.md5(json.dumps(entries, sort_keys=True).encode()).hexdigest() + ".dir"


def _blob(sha: str, rel: str) -> bytes:
    return subprocess.run(
        ["git", "show", f"{sha}:{rel}"], cwd=ROOT, check=True, capture_output=True
    ).stdout


def made_on(entry: dict[str, Any], pipeline: str, base: str, paths: set[str]) -> bool:
    """Return whether a stage's lock ``entry`` records, for each code dep among ``paths``
    (from the repository's root: those its ``dvc status`` names changed), the hash that the
    revision ``base`` gives it: whether its outputs were made by ``base``'s code.

    A record renews a stage on the proof that ``base``'s code and HEAD's make the same
    outputs; outputs made by a third revision's code (a run made between the two, on code
    that a later commit changed again) are not covered by that proof, however the status
    reads. Session 33 met it: the ceiling's attention runs were made on the code of
    ``58c3665``, between ``74824c5`` and HEAD.
    """
    folder = (ROOT / pipeline).parent
    for dep in entry.get("deps", []):
        rel = from_root(folder / dep["path"])
        if rel in paths and rel.startswith("src/") and dep.get("md5") != git_md5(base, rel):
            return False
    return True


def _changed_paths(changes: list[Any]) -> set[str]:
    """Return the deps that a stage's ``dvc status`` names modified, from the repository's
    root."""
    return {
        from_root(path)
        for change in changes
        if isinstance(change, dict)
        for path, state in (change.get("changed deps") or {}).items()
        if state == "modified"
    }


def _lock(pipeline: str) -> dict[str, Any]:
    """Return the lock entries of ``pipeline`` by stage name (none where it has no lock)."""
    import yaml

    lock = (ROOT / pipeline).with_name("dvc.lock")
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    return yaml.load(lock.read_text(), Loader=loader)["stages"] if lock.exists() else {}


def _locked(pipeline: str) -> set[str]:
    """Return the names of the stages that ``pipeline``'s lock file records."""
    return set(_lock(pipeline))


def _lacks_deps(changes: list[Any]) -> bool:
    """Return whether a stage's ``dvc status`` shows a dep this checkout lacks (``deleted``)."""
    return any(
        isinstance(change, dict)
        and isinstance(change.get("changed deps"), dict)
        and "deleted" in change["changed deps"].values()
        for change in changes
    )


def _repro(name: str, why: str) -> None:
    """Rerun one stage (``dvc repro --single-item``); SystemExit naming it where it fails."""
    log(f"dvc repro --single-item {name} ({why})")
    # The stage commands call `cdr`: this environment's scripts first on PATH.
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    done = subprocess.run(
        [str(Path(sys.executable).parent / "dvc"), "repro", "--single-item", name],
        cwd=ROOT,
        env=env,
    )
    if done.returncode:
        raise SystemExit(f"golden: dvc repro {name} failed (exit {done.returncode})")


def plan(
    renewed: list[str], status: dict[str, list[Any]], changed: set[str]
) -> dict[str, list[str]]:
    """Sort the stale stages ``renewed`` of one pipeline (``status``: its ``dvc status``) by
    what :func:`record` does with each, ``changed`` being the kinds whose outputs differed:

    * ``commit``: recorded with ``dvc commit`` (its kind's outputs were byte-identical);
    * ``measure``: a measurement (:data:`MEASURED`), rerun first;
    * ``left``: a measurement whose deps this checkout lacks (the model it times, in another
      machine's DVC cache): it can be neither rerun nor recorded here, so it stays stale, named;
    * ``rerun``: its kind's outputs changed (only :data:`RERUNNABLE` kinds reach here).
    """
    timed = [n for n in renewed if kind(n) in MEASURED]
    left = [n for n in timed if _lacks_deps(status[n])]
    return {
        "commit": [n for n in renewed if kind(n) not in changed | MEASURED],
        "measure": [n for n in timed if n not in left],
        "left": left,
        "rerun": [n for n in renewed if kind(n) in changed and kind(n) not in MEASURED],
    }


def record(
    diffs: list[tuple[str, str]], touched: set[str], base: str
) -> tuple[list[str], list[str], list[str]]:
    """Record the stale stages of the pipelines of :data:`REAL_STAGES`; return (committed,
    rerun, left stale).

    Only the stages that the change made stale are renewed (:func:`explained`, ``touched``
    being the paths the two revisions differ in), and of those only the ones whose outputs
    ``base``'s code made (:func:`made_on`); one stale for another reason, or made by other
    code, is left stale and named.

    A stale stage whose kind had no differing output is recorded with ``dvc commit``:
    ``allow_missing`` keeps the recorded hash of an output this checkout's cache lacks (a model
    trained on another machine), so only the code and params hashes are renewed. A stage whose
    kind did differ is rerun (``dvc repro --single-item``), which only :data:`RERUNNABLE`
    kinds may be here: any other difference refuses the whole record before anything is done.
    A stale stage of a :data:`MEASURED` kind (a timing) is rerun too, first, since no build can
    prove it; one whose deps this checkout lacks (the model it times) is left stale and named,
    for a machine whose DVC cache holds them, and the report stages that read a rerun
    measurement are rerun after it (:func:`plan` sorts the stages).
    """
    from dvc.repo import Repo

    changed = {kind(stage) for stage, _ in diffs}
    refused = sorted(changed - RERUNNABLE)
    if refused:
        raise SystemExit(
            f"golden: outputs of {refused} stages differ: rerun them (dvc repro); nothing recorded"
        )
    committed, measured, rerun, left, plans, unproved = [], [], [], [], [], []
    with Repo(str(ROOT)) as repo:
        for pipeline in REAL_STAGES:
            status = repo.status(targets=[pipeline])
            renewed = stale(status, _locked(pipeline))
            other = [n for n in renewed if not explained(status[n], touched, pipeline)]
            for name in other:
                log(
                    f"left stale: {name}, stale for more than the change's code (its "
                    f"status: {status[name]}): rerun it (dvc repro), a record cannot prove it"
                )
            unproved += other
            renewed = [n for n in renewed if n not in other]
            lock = _lock(pipeline)
            foreign = [
                n
                for n in renewed
                if kind(n) not in MEASURED
                and not made_on(
                    lock[n.rsplit(":", 1)[-1]], pipeline, base, _changed_paths(status[n])
                )
            ]
            for name in foreign:
                log(
                    f"left stale: {name}, its outputs made by other code than {base[:8]}'s "
                    "(its lock's hashes): rerun it, or record it against that code's revision"
                )
            unproved += foreign
            renewed = [n for n in renewed if n not in foreign]
            sorted_ = plan(renewed, status, changed)
            measured += sorted_["measure"]
            rerun += sorted_["rerun"]
            left += sorted_["left"]
            plans.append((pipeline, sorted_["commit"]))
        for pipeline, names in plans:
            if names:
                log(f"dvc commit of {len(names)} stages of {pipeline}")
                _commit(repo, pipeline, names)
                committed += names
    for name in left:
        log(
            f"left stale: {name}, a measurement whose deps this checkout lacks (dvc status "
            "names them): rerun it on a machine whose DVC cache holds them"
        )
    for name in measured:
        _repro(name, "a measurement: rerun, never recorded")
    for name in rerun:
        _repro(name, "its kind's outputs changed")
    if measured:
        # A report that reads a measurement is stale again once the measurement is rerun.
        with Repo(str(ROOT)) as repo:
            for pipeline in REAL_STAGES:
                renewed = stale(repo.status(targets=[pipeline]), _locked(pipeline))
                again = [n for n in renewed if kind(n) in RERUNNABLE and n not in rerun]
                for name in again:
                    _repro(name, "it reads a measurement rerun above")
                rerun += again
    return committed, measured + rerun, left + unproved


def code_base(base: str, head: str) -> str:
    """Return a commit whose tree is ``head``'s with the code (``src/``) of ``base``, made with
    git's plumbing (a throwaway index; the working tree is not touched) and kept under
    ``refs/golden/``, so that a check against it compares the code alone.

    Between two commits of a study there are often more than code: a plan entry, a params
    file, a pipeline file, results. Their stages are stale for a reason a build cannot prove
    (:func:`explained` leaves them), and a base build on its own pipeline files can fail on
    HEAD's results (session 33: ``74824c5``'s plan named another combination than HEAD's
    results, and its ``select`` refused).
    """
    base_sha, head_sha = git("rev-parse", base), git("rev-parse", head)
    CACHE.mkdir(exist_ok=True)
    env = {**os.environ, "GIT_INDEX_FILE": str(CACHE / "code_base.index")}
    env.setdefault("GIT_AUTHOR_NAME", "golden")
    env.setdefault("GIT_AUTHOR_EMAIL", "golden@localhost")
    env.setdefault("GIT_COMMITTER_NAME", env["GIT_AUTHOR_NAME"])
    env.setdefault("GIT_COMMITTER_EMAIL", env["GIT_AUTHOR_EMAIL"])

    def plumb(*args: str) -> str:
        return subprocess.run(
            ["git", *args], cwd=ROOT, env=env, check=True, capture_output=True, text=True
        ).stdout.strip()

    plumb("read-tree", head_sha)
    plumb("rm", "-r", "-q", "--cached", "--ignore-unmatch", "src")
    plumb("read-tree", "--prefix=src/", f"{base_sha}:src")
    tree = plumb("write-tree")
    message = f"golden: the tree of {head_sha[:8]} with the code (src/) of {base_sha[:8]}"
    commit = plumb("commit-tree", tree, "-p", head_sha, "-m", message)
    plumb("update-ref", f"refs/golden/{base_sha[:8]}-{head_sha[:8]}", commit)
    (CACHE / "code_base.index").unlink(missing_ok=True)
    log(f"{message}: {commit[:8]} (refs/golden/{base_sha[:8]}-{head_sha[:8]})")
    return commit


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("action", choices=["build", "check", "record"])
    parser.add_argument("base", help="the revision before the change (build: the one to build)")
    parser.add_argument(
        "head", nargs="?", default="HEAD",
        help="the revision after (HEAD): both builds' real stages read its recorded results",
    )  # fmt: skip
    parser.add_argument(
        "--code-only", action="store_true",
        help="compare HEAD with HEAD's tree with BASE's src/ (code_base), not with BASE itself",
    )  # fmt: skip
    args = parser.parse_args()
    if args.code_only:
        args.base = code_base(args.base, args.head)
    if args.action == "build":
        build(args.base, args.head)
        return
    if git("status", "--porcelain", "--untracked-files=no") and args.head == "HEAD":
        log("note: uncommitted changes are not part of HEAD and are not checked")
    diffs = check(args.base, args.head)
    if args.action == "check":
        raise SystemExit(1 if diffs else 0)
    touched = set(git("diff", "--name-only", args.base, args.head).splitlines())
    committed, rerun, left = record(diffs, touched, git("rev-parse", args.base))
    log(
        f"recorded {len(committed)} stages with dvc commit, reran {len(rerun)}: {rerun}"
        + (f"; left stale (named above): {left}" if left else "")
    )


if __name__ == "__main__":
    main()
