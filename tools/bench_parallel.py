"""Measure ``cdr repro`` against a sequential ``dvc repro`` on a part of the default pipeline.

In a scratch copy of the repository (the committed params, with ``train.torch_threads: 1`` in
both arms, since a stage's results depend on its threads), after ``dvc repro generate``:

1. **sequential:** ``dvc repro --force -s`` of each stage in turn (the MLP train and evaluate
   stages of 1 and 2 intruders), each timed;
2. **parallel:** ``cdr repro --force -s`` of the same four stages at once (Ray embedded, every
   core);
3. **threads:** ``train@mlp-1-0`` alone with ``train.torch_threads: 2``, against the two
   1-thread train stages that ran side by side in (2).

Prints a table of wall times (and the CPU model) for the README, whether the parallel run's
outputs equal the sequential run's (canonical form, as the golden protocol compares) and DVC's
status afterwards. Takes about 8 minutes on 2 cores.
Usage: ``python tools/bench_parallel.py [--keep DIR]``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from scratch_repo import env, tracked_files  # noqa: E402

from cdr.bench import cpu_model  # noqa: E402

BIN = Path(sys.executable).parent
STAGES = ["train@mlp-1-0", "evaluate@mlp-1-0", "train@mlp-2-0", "evaluate@mlp-2-0"]


def copy(repo: Path) -> Path:
    """Return a scratch copy of the committed repository, with its results, git-initialised."""
    for name in tracked_files():
        src = ROOT / name
        if src.is_file():
            dest = repo / name
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest)
    subprocess.run(["git", "init", "-q"], cwd=repo, check=True)
    return repo


def set_threads(repo: Path, threads: int) -> None:
    path = repo / "params.yaml"
    params = yaml.safe_load(path.read_text())
    params["train"]["torch_threads"] = threads
    path.write_text(yaml.safe_dump(params, sort_keys=False))


def timed(repo: Path, *cmd: str) -> float:
    started = time.perf_counter()
    done = subprocess.run(cmd, cwd=repo, env=env(repo), capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}")
    return time.perf_counter() - started


def train_seconds(repo: Path, run: str) -> float:
    return json.loads((repo / "runs" / run / "summary.json").read_text())["train_seconds"]


def stage_outputs(repo: Path) -> dict[str, bytes]:
    """Return the four stages' output files in the golden protocol's canonical form (without
    the fields that record wall time and run ids)."""
    sys.path.insert(0, str(ROOT / "tools"))
    import golden
    from dvc.repo import Repo

    outs: list[str] = []
    with Repo(str(repo)) as dvc_repo:
        for stage in dvc_repo.index.stages:
            if stage.name in STAGES and stage.dvcfile.path == str(repo / "dvc.yaml"):
                outs += [os.path.relpath(o.fs_path, repo) for o in stage.outs]
    return {rel: golden.canonical(path) for rel, path in golden.files(repo, outs).items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--keep", type=Path, help="work in this folder and keep it")
    args = parser.parse_args()
    work = args.keep or Path(tempfile.mkdtemp(prefix="bench-parallel-"))
    work.mkdir(parents=True, exist_ok=True)
    repo = copy(work / "repo")
    set_threads(repo, 1)
    print(f"CPU: {cpu_model()}, {os.cpu_count()} cores; work in {work}", flush=True)
    timed(repo, str(BIN / "dvc"), "repro", "generate")

    sequential = {}
    for stage in STAGES:
        sequential[stage] = timed(repo, str(BIN / "dvc"), "repro", "--force", "-s", stage)
        print(f"sequential {stage}: {sequential[stage]:.1f} s", flush=True)
    overheads = [
        sequential[f"train@mlp-{k}-0"] - train_seconds(repo, f"mlp_{k}_s0") for k in (1, 2)
    ]
    before = stage_outputs(repo)
    parallel = timed(repo, str(BIN / "cdr"), "repro", "--force", "-s", *STAGES)
    after = stage_outputs(repo)
    differ = sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k))
    status = subprocess.run(
        [str(BIN / "dvc"), "status", *STAGES],
        cwd=repo,
        env=env(repo),
        capture_output=True,
        text=True,
    ).stdout.strip()
    history = json.loads((repo / ".dvc" / "tmp" / "cdr-repro" / "history.json").read_text())
    print(f"parallel: {parallel:.1f} s", flush=True)

    set_threads(repo, 2)
    two_threads = timed(repo, str(BIN / "dvc"), "repro", "--force", "-s", "train@mlp-1-0")
    side_by_side = max(history[f"train@mlp-{k}-0"]["seconds"] for k in (1, 2))

    total = sum(sequential.values())
    print("\n| arm | wall |\n|---|---|")
    for stage, seconds in sequential.items():
        print(f"| `dvc repro -s {stage}` | {seconds:.0f} s |")
    print(f"| sequential total | {total:.0f} s |")
    print(f"| `cdr repro -s` of the four | {parallel:.0f} s ({total / parallel:.2f}x) |")
    for stage in STAGES:
        print(f"| ... {stage} in it | {history[stage]['seconds']:.0f} s |")
    print(f"| one train stage, 2 threads | {two_threads:.0f} s |")
    print(f"| two train stages, 1 thread each, side by side | {side_by_side:.0f} s |")
    print(f"\noutputs of the parallel run equal the sequential run's: {not differ} {differ}")
    print(f"dvc status of the four after cdr repro: {status}")
    print(
        f"\ntrain stage overhead beyond train_seconds: {', '.join(f'{o:.1f}' for o in overheads)} s"
    )
    if not args.keep:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
