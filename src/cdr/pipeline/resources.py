"""What a stage reserves on a node, and the record of what stages took.

**CPUs** come from the stage's own params, never changed behind its lock (a stage's float
results depend on its thread counts): a train stage reserves ``train.torch_threads``, a tune
stage ``tune.n_workers x train.torch_threads``, any other stage one CPU (an evaluate or
baselines stage steps its vectorized envs in one process). The values are those of the
parameter file the command reads (its ``--params``, with what that file ``extends``:
:func:`command_params`), which DVC's flat view of the declared params cannot tell apart
when several declared files set the same key.

**Memory** is what the stage was measured to take the last time it ran here (its command's
peak resident memory, kept in :class:`History`), with a margin; a stage never measured
reserves its kind's default (a CNN train stage holds a replay buffer of several GB). Ray only
starts a stage on a node with that much memory unreserved; it does not cap what the stage uses.

The history lives in ``.dvc/tmp/cdr-repro/history.json`` (DVC's own scratch folder, never
committed): per stage, its last wall time, peak memory, node and result.
"""

from __future__ import annotations

import json
import shlex
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cdr.common.atomic import write_text

GIB = 1024**3
#: The memory a stage of each kind reserves before it has been measured: about what the
#: study's largest stage of the kind took on the 2-core machine (a CNN run's 50,000-frame
#: replay buffer of 4 x 84 x 84 observations, stored twice, is about 2.8 GB), rounded up.
DEFAULT_MEMORY = {"train": 4 * GIB, "tune": 4 * GIB}
DEFAULT_MEMORY_OTHER = 1 * GIB
#: The margin over a measured peak that a stage reserves.
MEMORY_MARGIN = 1.25
#: Where the history lives, relative to the repository root.
HISTORY_FILE = Path(".dvc") / "tmp" / "cdr-repro" / "history.json"


@dataclass(frozen=True)
class Reservation:
    """What a stage asks of a node."""

    cpus: float
    memory: int
    #: Whether ``memory`` is a measurement (or the kind's default).
    measured: bool


def command_words(cmd: str) -> list[str]:
    """Return the words of the last command of a stage's shell line (after any ``cd ... &&``
    or ``;``), quotes respected; none where the line does not parse."""
    lexer = shlex.shlex(cmd, posix=True, punctuation_chars=";&|")
    lexer.whitespace_split = True
    try:
        tokens = list(lexer)
    except ValueError:
        return []
    cuts = [i for i, t in enumerate(tokens) if t in {"&&", ";", "||", "|", "&"}]
    return tokens[cuts[-1] + 1 :] if cuts else tokens


def command_params_file(cmd: str, wdir: Path) -> Path | None:
    """Return the parameter file a ``cdr`` command reads: its ``--params`` (default
    ``params.yaml``), resolved against ``wdir`` and any ``cd`` before the command; None for a
    command that is not ``cdr``'s or a line that does not parse."""
    lexer = shlex.shlex(cmd, posix=True, punctuation_chars=";&|")
    lexer.whitespace_split = True
    try:
        tokens = list(lexer)
    except ValueError:
        return None
    cwd, segment, words = Path(wdir), [], []
    for token in [*tokens, ";"]:
        if token not in {"&&", ";", "||", "|", "&"}:
            segment.append(token)
            continue
        if len(segment) == 2 and segment[0] == "cd":
            cwd = cwd / segment[1]
        elif segment:
            words = segment
        segment = []
    if not words or Path(words[0]).name != "cdr":
        return None
    path = "params.yaml"
    for i, word in enumerate(words):
        if word == "--params" and i + 1 < len(words):
            path = words[i + 1]
        elif word.startswith("--params="):
            path = word.split("=", 1)[1]
    return (cwd / path).resolve()


def command_params(cmd: str, wdir: Path) -> dict[str, Any]:
    """Return the thread settings a ``cdr`` command runs with (``{"train.torch_threads": 1,
    "tune.n_workers": 2}``), from the file :func:`command_params_file` finds, ``extends``
    followed; empty when there is none or it does not validate (the declared params then
    decide)."""
    from cdr.common.config import ConfigError, load_params

    path = command_params_file(cmd, wdir)
    if path is None or not path.is_file():
        return {}
    try:
        params = load_params(path)
    except (ConfigError, OSError):
        return {}
    return {
        "train.torch_threads": params.train.torch_threads,
        "tune.n_workers": params.tune.n_workers,
    }


def command_kind(cmd: str) -> str:
    """Return the ``cdr`` command a stage runs (``train``, ``ablation train``), or its first
    word for any other command; a leading ``cd ... &&`` is skipped."""
    words = command_words(cmd)
    if not words:
        return ""
    if Path(words[0]).name != "cdr":
        return Path(words[0]).name
    subcommands = [w for w in words[1:] if not w.startswith("-")][:2]
    if subcommands[:1] == ["ablation"] and len(subcommands) > 1:
        return f"ablation {subcommands[1]}"
    return subcommands[0] if subcommands else "cdr"


def _param(params: dict[str, Any], key: str) -> Any:
    """Return ``key`` (``train.torch_threads``) from a stage's declared params, which DVC gives
    flat where the stage declares the key itself and nested where it declares a section."""
    if key in params:
        return params[key]
    for declared, value in params.items():
        if key.startswith(declared + "."):
            node: Any = value
            for part in key[len(declared) + 1 :].split("."):
                if not isinstance(node, dict) or part not in node:
                    return None
                node = node[part]
            return node
    return None


def cpus(cmd: str, params: dict[str, Any]) -> float:
    """Return the CPUs a stage reserves (see the module docstring)."""
    kind = command_kind(cmd).split()[-1]
    threads = _param(params, "train.torch_threads")
    threads = int(threads) if isinstance(threads, int) and threads > 0 else 1
    if kind == "train":
        return float(threads)
    if kind == "tune":
        workers = _param(params, "tune.n_workers")
        return float(threads * (int(workers) if isinstance(workers, int) and workers > 0 else 1))
    return 1.0


class History:
    """The last run of each stage on this checkout: wall seconds, peak memory, node, result."""

    def __init__(self, root: Path) -> None:
        self.path = Path(root) / HISTORY_FILE
        self.entries: dict[str, dict[str, Any]] = {}
        if self.path.exists():
            try:
                self.entries = json.loads(self.path.read_text())
            except json.JSONDecodeError:  # a scratch file: start it again rather than fail
                self.entries = {}

    def add(self, address: str, seconds: float, peak_rss: int, node: str, result: str) -> None:
        self.entries[address] = {
            "seconds": round(seconds, 2),
            "peak_rss": int(peak_rss),
            "node": node,
            "result": result,
            "finished": time.strftime("%Y-%m-%dT%H:%M:%S"),
        }
        self.path.parent.mkdir(parents=True, exist_ok=True)
        write_text(self.path, json.dumps(self.entries, indent=1, sort_keys=True))

    def seconds(self, address: str) -> float | None:
        """Return the stage's last recorded wall time, if it finished here before."""
        entry = self.entries.get(address)
        return None if entry is None or entry.get("result") != "done" else entry["seconds"]

    def peak_rss(self, address: str) -> int | None:
        entry = self.entries.get(address)
        return None if entry is None or not entry.get("peak_rss") else int(entry["peak_rss"])


def reservation(cmd: str, params: dict[str, Any], measured_rss: int | None) -> Reservation:
    """Return what a stage reserves: its CPUs, and its measured memory with a margin (its
    kind's default where it was never measured)."""
    if measured_rss:
        return Reservation(cpus(cmd, params), int(measured_rss * MEMORY_MARGIN), True)
    kind = command_kind(cmd).split()[-1]
    return Reservation(cpus(cmd, params), DEFAULT_MEMORY.get(kind, DEFAULT_MEMORY_OTHER), False)


__all__ = ["History", "Reservation", "command_kind", "cpus", "reservation"]
