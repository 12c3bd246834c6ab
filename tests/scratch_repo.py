"""A scratch copy of the repository for end-to-end pipeline tests (test_pipeline, test_studies).

Helpers, not fixtures: each test module builds its own module-scoped copy with them.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from collections.abc import Iterable, Mapping
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
#: What the pipelines' locks do not list but a run leaves in the repository: MLflow's and
#: Optuna's stores.
STORES = ("mlflow.db", "mlartifacts", "optuna.db")
#: Where a pipeline's lock can be: the default pipeline's, the ablation's, each study's.
LOCKS = ("dvc.lock", "*/dvc.lock", "*/*/dvc.lock")
#: libyaml's safe loader where PyYAML has it: the locks are megabytes, which the pure-Python
#: loader takes about 10 s to read on every scratch copy (libyaml: under 2 s).
LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def recorded(locks: Mapping[str, str]) -> list[str]:
    """Return the results of the committed study runs, given each pipeline's lock (its text by
    its path): the stores, each lock, and every output its stages recorded there (read from the
    locks, so that a new pipeline or stage needs no list kept by hand)."""
    found: list[str] = list(STORES)
    for lock, text in locks.items():
        found.append(lock)
        base = Path(lock).parent
        for entry in (yaml.load(text, Loader=LOADER) or {}).get("stages", {}).values():
            found += [os.path.normpath(base / out["path"]) for out in entry.get("outs", [])]
    return found


def generated(root: Path = ROOT) -> list[str]:
    """Return the results of the committed study runs in the tree at ``root``, which a scratch
    copy starts without (:func:`recorded`)."""
    locks = {str(p.relative_to(root)): p.read_text() for g in LOCKS for p in root.glob(g)}
    return recorded(locks)


def tracked_files() -> list[str]:
    """Return the repository's git-tracked files."""
    out = subprocess.run(
        ["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True, text=True
    ).stdout
    return [f for f in out.split("\0") if f]


def scratch_copy(repo: Path, extra: Iterable[str] = ()) -> Path:
    """Return ``repo``: the tracked files (and ``extra`` untracked ones), less the results,
    with the tiny profile as params.yaml, in a new git repository."""
    for name in [*tracked_files(), *extra]:
        src = ROOT / name
        if src.is_file():
            dest = repo / name
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest)
    for name in generated():
        target = repo / name
        if target.is_dir():
            shutil.rmtree(target)
        else:
            target.unlink(missing_ok=True)
    shutil.copy2(repo / "profiles" / "tiny.yaml", repo / "params.yaml")
    subprocess.run(["git", "init", "-q"], cwd=repo, check=True)
    return repo


def env(repo: Path) -> dict[str, str]:
    """Return the environment of a command in ``repo``: this venv, ``repo``'s MLflow store."""
    out = dict(os.environ)
    out["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{out.get('PATH', '')}"
    out["MLFLOW_TRACKING_URI"] = f"sqlite:///{repo / 'mlflow.db'}"
    out.pop("MLFLOW_EXPERIMENT_ID", None)
    return out


def dvc(repo: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """Return the finished ``dvc ARGS`` run in ``repo``."""
    exe = Path(sys.executable).parent / "dvc"
    return subprocess.run(
        [str(exe), *args], cwd=repo, env=env(repo), capture_output=True, text=True, timeout=1500
    )


def git(repo: Path, *args: str) -> None:
    """Run ``git ARGS`` in ``repo`` (a test identity for commits)."""
    subprocess.run(
        ["git", "-c", "user.name=test", "-c", "user.email=test@example.org", *args],
        cwd=repo,
        check=True,
        capture_output=True,
    )


def stages_run(output: str) -> set[str]:
    """Return the stages that a ``dvc repro`` output says it ran (or, with --dry, would)."""
    return set(re.findall(r"Running stage '([^']+)'", output))


def reproduced_once(base: Path, build) -> Path:
    """Return ``base/repo``, made by ``build(base/repo)`` once for the whole test run.

    ``base`` is a folder that every pytest-xdist worker of one run shares: the first worker to
    ask builds under a file lock while the others wait, and each later call returns the same
    folder (pytest-xdist's recipe for a session fixture run once). A failed build is recorded,
    so that a waiting worker fails with its message rather than building again.
    """
    from filelock import FileLock

    repo, outcome = base / "repo", base / "outcome.txt"
    base.mkdir(parents=True, exist_ok=True)
    with FileLock(str(base / "build.lock")):
        if not outcome.exists():
            try:
                build(repo)
            except BaseException as error:
                outcome.write_text(f"failed: {error}")
                raise
            outcome.write_text("built")
    status = outcome.read_text()
    assert status == "built", f"the shared tiny build at {repo} {status}"
    return repo


def copy_of(repo: Path, dest: Path) -> Path:
    """Return ``dest``: a copy of the scratch repository ``repo`` (its DVC cache, lock file,
    MLflow store and outputs), for a test module that changes what it reads."""
    shutil.copytree(repo, dest, symlinks=True)
    return dest
