"""How long each stage of a pipeline takes, from what is recorded, for ``cdr bench schedule``.

A stage's time is, in order of preference:

1. **measured here:** its last wall time in ``cdr repro``'s history (a stage run here);
2. **recorded by the run:** the seconds its committed outputs record, which travel with git:
   a train stage's ``summary.json`` (``train_seconds``, the learning loop) plus the stage's
   fixed cost (:data:`TRAIN_OVERHEAD_S`), a tune stage's summary (``seconds``);
3. **the kind's measured cost:** :data:`KIND_SECONDS`, from the paper study's stage wall times
   on the 2-core machine (``docs/paper-study.md``, "Measured cost").

Each time comes with its source, which the table prints.
"""

from __future__ import annotations

import fnmatch
import json
from pathlib import Path

from cdr.pipeline.resources import History, command_kind
from cdr.pipeline.stages import StageInfo

#: A train stage's wall time beyond the training loop its summary records: the start-up
#: (imports, data, environments), the final evaluations and the writing of the model. Measured
#: on the 2-core AMD EPYC (``tools/bench_parallel.py``): the MLP stages of 40,000 steps
#: (``train@mlp-1-0``, ``train@mlp-2-0``) took 11.8 s and 11.2 s more than their
#: ``train_seconds``.
TRAIN_OVERHEAD_S = 11.5
#: Seconds per stage by kind where no run recorded its time: the paper study's measured costs
#: on the 2-core machine (docs/paper-study.md): an evaluate stage 16-75 s (MLP to CNN), the
#: baselines 12-114 s per group (direct to the planner), figures and report 10-23 s each.
KIND_SECONDS = {
    "generate": 15.0,
    "evaluate": 45.0,
    "baselines": 60.0,
    "figures": 20.0,
    "report": 15.0,
    "select": 10.0,
}
KIND_SECONDS_OTHER = 30.0


def _json(path: Path) -> dict | None:
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return data if isinstance(data, dict) else None


def _files(root: Path, outs: tuple[str, ...], name: str) -> list[Path]:
    """Return the files matching the pattern ``name`` among ``outs`` (files or folders)."""
    found = []
    for out in outs:
        path = root / out
        if path.is_file() and fnmatch.fnmatch(path.name, name):
            found.append(path)
        elif path.is_dir():
            found += sorted(path.rglob(name))
    return found


def _summary_paths(root: Path, info: StageInfo) -> list[Path]:
    """Return the run summaries a train stage writes: among its outputs, or beside them."""
    found = _files(root, info.git_outs, "summary.json")
    if not found:  # a train stage keeps summary.json beside its declared outputs
        folders = {(root / o).parent for o in info.git_outs}
        found = [f / "summary.json" for f in sorted(folders) if (f / "summary.json").exists()]
    return found


def stage_seconds(root: Path, info: StageInfo, history: History) -> tuple[float, str]:
    """Return the stage's expected wall seconds and where the number comes from."""
    measured = history.seconds(info.address)
    if measured is not None:
        return measured, "measured here"
    kind = command_kind(info.cmd).split()[-1]
    if kind == "train":
        seconds = [
            d["train_seconds"]
            for p in _summary_paths(root, info)
            if (d := _json(p)) and isinstance(d.get("train_seconds"), int | float)
        ]
        if seconds:
            return sum(seconds) + TRAIN_OVERHEAD_S * len(seconds), "run summary"
    if kind == "tune":
        seconds = [
            d["seconds"]
            for p in _files(root, info.git_outs, "*.json")
            if (d := _json(p)) and isinstance(d.get("seconds"), int | float)
        ]
        if seconds:
            return float(sum(seconds)), "tune summary"
    return KIND_SECONDS.get(kind, KIND_SECONDS_OTHER), "kind's cost"


__all__ = ["KIND_SECONDS", "TRAIN_OVERHEAD_S", "stage_seconds"]
