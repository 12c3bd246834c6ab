"""The driver's view of DVC: which stages a ``dvc repro`` of the same targets would visit, in
what order, whether each is stale, the hash of its deps, and recording a finished stage.

Everything here goes through DVC's own Python API (the objects ``dvc repro`` uses), so that a
stage recorded here is what ``dvc repro`` would have written: ``dvc status`` is clean
afterwards and a plain ``dvc repro`` runs nothing. As in ``dvc repro``, the stages are loaded
once and a recorded stage is updated in place. Targets are made absolute before DVC sees them,
since DVC resolves a relative target against the process's working directory; stage addresses
(``train@mlp-1-0``, ``ablation/dvc.yaml:report``) are relative to the repository root, where
the driver runs.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cdr.pipeline.resources import command_params


class StageError(RuntimeError):
    """A stage cannot be planned, recorded, pushed or pulled; the message says which and why."""


@dataclass(frozen=True)
class StageInfo:
    """What the scheduler needs of one stage, read from its ``dvc.yaml`` and lock entry."""

    #: DVC's address of the stage, relative to the repository root (``train@mlp-1-0``,
    #: ``ablation/dvc.yaml:report``): what ``dvc repro`` and ``dvc status`` print.
    address: str
    #: The stage's name in its ``dvc.yaml`` (``train@mlp-1-0``).
    name: str
    #: The ``dvc.yaml`` holding it, relative to the repository root.
    dvcfile: str
    #: The stage's command, exactly as DVC runs it.
    cmd: str
    #: The folder the command runs in, relative to the repository root.
    wdir: str
    #: Addresses of the stages, among those planned, whose outputs it depends on.
    upstream: frozenset[str]
    #: Its outputs (paths relative to the repository root) kept in DVC's cache, and those kept
    #: in git (``cache: false``).
    cached_outs: tuple[str, ...]
    git_outs: tuple[str, ...]
    #: Its deps that are outputs of other stages and live in DVC's cache: what a node without
    #: the shared filesystem pulls before it runs the command.
    cached_deps: tuple[str, ...]
    #: Its deps kept in git that other stages write (``cache: false`` outputs upstream).
    git_deps: tuple[str, ...]
    #: The values of the params it declares (``{"train.torch_threads": 1, ...}``).
    params: dict[str, Any] = field(default_factory=dict)


def _rel(root: Path, path: str) -> str:
    return os.path.relpath(path, root)


def _params_values(dep: Any) -> dict[str, Any]:
    """Return the values of the keys a params dep declares (``{"train.torch_threads": 2}``)."""
    try:
        return dict(dep.read_params())
    except Exception as err:  # DVC raises its own errors for a missing or broken file
        raise StageError(f"{dep}: cannot read the stage's params ({err})") from err


def _hashes(stage: Any) -> dict[str, Any]:
    """Return the hash of each of ``stage``'s deps as they are now (a params dep: its values),
    keyed by the dep's path, without touching the hashes the stage holds from its lock entry."""
    out = {}
    for dep in stage.deps:
        try:
            info = dep.get_hash()
        except Exception as err:  # a dep that is missing or unreadable
            raise StageError(f"{stage.addressing}: cannot hash its dep {dep} ({err})") from err
        out[str(dep)] = None if info is None else json.loads(json.dumps(info.to_dict()))
    return out


class Project:
    """One DVC repository as ``dvc repro`` sees it during a run: its stages are loaded once,
    and a recorded stage is updated in place, as ``dvc repro`` updates the stages it ran, so
    that a downstream stage's status sees its upstream's new outputs."""

    def __init__(self, root: Path) -> None:
        from dvc.repo import Repo

        self.root = Path(root).resolve()
        try:
            self.repo = Repo(str(self.root))
        except Exception as err:
            raise StageError(f"{self.root}: not a DVC repository ({err})") from err
        self._stages: dict[str, Any] = {}

    def close(self) -> None:
        self.repo.close()

    def __enter__(self) -> Project:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- the plan ---------------------------------------------------------------------------
    def _targets(self, targets: Sequence[str]) -> list[str]:
        """Return ``dvc repro``'s targets made absolute where they name a path (DVC resolves a
        relative one against the process's working directory, not the repository)."""
        out = []
        for target in targets:
            path, sep, name = target.rpartition(":")
            if sep and path:
                out.append(f"{(self.root / path).resolve()}:{name}")
            elif (self.root / target).exists():
                out.append(str((self.root / target).resolve()))
            else:  # a stage of the root's dvc.yaml (or a glob of them)
                out.append(f"{self.root / 'dvc.yaml'}:{target}")
        return out

    def plan(
        self, targets: Sequence[str] = (), glob: bool = False, single_item: bool = False
    ) -> list[StageInfo]:
        """Return the stages a ``dvc repro`` of ``targets`` would visit, in its order (each
        after the stages it depends on), each with its upstream among them."""
        from dvc.repo.reproduce import collect_stages, get_active_graph, plan_repro

        try:
            chosen = collect_stages(
                self.repo, self._targets(list(targets) or ["dvc.yaml"]), glob=glob
            )
        except Exception as err:  # DVC's own errors name the bad target
            raise StageError(f"cannot collect the stages of {list(targets)}: {err}") from err
        graph = get_active_graph(self.repo.index.graph)
        # -s: only the targets, still each after those of them it depends on.
        steps = chosen if single_item else plan_repro(graph, chosen)
        steps = [s for s in steps if s.cmd]  # a data source (a .dvc file) runs nothing
        planned = {s.addressing for s in steps}
        produced = {
            _rel(self.root, o.fs_path): o.use_cache for s in self.repo.index.stages for o in s.outs
        }
        infos = []
        for stage in steps:
            self._stages[stage.addressing] = stage
            ups = {u.addressing for u in graph.successors(stage)}
            infos.append(self._info(stage, frozenset(ups & planned), produced))
        return infos

    def _info(self, stage: Any, upstream: frozenset[str], produced: dict[str, bool]) -> StageInfo:
        """Return ``stage`` as the scheduler sees it; ``produced`` maps every stage output of
        the repository (relative to the root) to whether DVC caches it."""
        from dvc.dependency.param import ParamsDependency

        cached_deps, git_deps = set(), set()
        params: dict[str, Any] = {}
        for dep in stage.deps:
            if isinstance(dep, ParamsDependency):
                params.update(_params_values(dep))
                continue
            rel = _rel(self.root, dep.fs_path)
            for out_path, cached in produced.items():
                # The dep is that output, lies inside it, or is a folder holding it.
                if (
                    rel == out_path
                    or rel.startswith(out_path + os.sep)
                    or out_path.startswith(rel + os.sep)
                ):
                    (cached_deps if cached else git_deps).add(out_path)
        cmd = stage.cmd if isinstance(stage.cmd, str) else " && ".join(stage.cmd)
        # What the command reads wins over DVC's flat view of several files' declared params.
        params.update(command_params(cmd, Path(stage.wdir)))
        outs = [(o.use_cache, _rel(self.root, o.fs_path)) for o in stage.outs]
        return StageInfo(
            address=stage.addressing,
            name=stage.name,
            dvcfile=_rel(self.root, stage.dvcfile.path),
            cmd=cmd,
            wdir=_rel(self.root, stage.wdir),
            upstream=upstream,
            cached_outs=tuple(p for c, p in outs if c),
            git_outs=tuple(p for c, p in outs if not c),
            cached_deps=tuple(sorted(cached_deps)),
            git_deps=tuple(sorted(git_deps)),
            params=params,
        )

    def lock_files(self) -> tuple[str, ...]:
        """Return the repository's lock files that exist (relative to the root): what a
        checkout without the shared filesystem needs to see the stages as recorded here."""
        locks = (getattr(s.dvcfile, "_lockfile", None) for s in self.repo.index.stages)
        paths = {lock.path for lock in locks if lock is not None}  # a .dvc file has none
        return tuple(sorted(_rel(self.root, p) for p in paths if os.path.exists(p)))

    def _stage(self, address: str) -> Any:
        try:
            return self._stages[address]
        except KeyError:
            raise StageError(f"stage {address!r} is not in the plan") from None

    # -- questions --------------------------------------------------------------------------
    def status(self, address: str, allow_missing: bool = False, force: bool = False) -> str:
        """Return ``"stale"``, ``"pull"`` (only its outputs are missing, so that a remote can
        restore them) or ``"up to date"``, by DVC's rules (``Stage.changed``, asked as
        ``dvc repro`` asks it, with the stage's upstream as it is now)."""
        if force:
            return "stale"
        stage = self._stage(address)
        graph = self.repo.index.graph
        ups = [self._stages.get(u.addressing, u) for u in graph.successors(stage)]
        with self.repo.lock:
            if not stage.changed(allow_missing, ups):
                return "up to date"
            if not stage.changed(True, ups):
                return "pull"
        return "stale"

    def dep_hashes(self, address: str) -> dict[str, Any]:
        """Return the hash of each of the stage's deps now: taken when it is dispatched."""
        with self.repo.lock:
            return _hashes(self._stage(address))

    def remove_outs(self, address: str) -> None:
        """Remove the stage's outputs, as ``dvc repro`` does before it runs the command
        (persistent outputs stay)."""
        with self.repo.lock:
            self._stage(address).remove_outs(ignore_remove=False, force=False)

    # -- recording --------------------------------------------------------------------------
    def record(self, address: str, dispatched: dict[str, Any]) -> None:
        """Record the finished stage as ``dvc repro`` does after running it: hash its deps
        and outputs, put the outputs in DVC's cache (and the run cache where DVC would), and
        write its lock entry. Refuses, recording nothing, where its deps differ from
        ``dispatched`` (their hashes when its command started) or an output is missing."""
        stage = self._stage(address)
        with self.repo.lock:
            now = _hashes(stage)
            moved = sorted(k for k in set(now) | set(dispatched) if now.get(k) != dispatched.get(k))
            if moved:
                raise StageError(
                    f"{address}: its deps changed while it ran ({', '.join(moved)}); "
                    "not recorded: run it again"
                )
            no_cache_outs = any(
                not o.use_cache for o in stage.outs if not (o.is_metric or o.is_plot)
            )
            try:
                stage.save(allow_missing=False, run_cache=not no_cache_outs)
            except Exception as err:  # DVC's error names the missing output
                raise StageError(f"{address}: cannot record its outputs ({err})") from err
            stage.commit(allow_missing=False)
            stage.dump(update_pipeline=False)

    def lock_entry(self, address: str) -> dict[str, Any]:
        """Return the stage's entry in its lock file, as DVC wrote it."""
        from dvc.utils.serialize import load_yaml

        stage = self._stage(address)
        path = stage.dvcfile._lockfile.path
        data = load_yaml(path, fs=self.repo.fs) if os.path.exists(path) else {}
        entry = (data or {}).get("stages", {}).get(stage.name)
        if entry is None:
            raise StageError(f"{address}: it has no lock entry")
        return json.loads(json.dumps(entry))

    def adopt(self, address: str, entry: dict[str, Any], remote: str | None) -> None:
        """Record a stage that ran in another checkout: write its lock entry (DVC's format, as
        that checkout's DVC wrote it), pull its cached outputs from ``remote``, and check that
        DVC then finds it up to date here (its deps equal to this checkout's, its outputs
        in place). Where it does not, the lock entry it replaced is put back."""
        from dvc.utils.serialize import modify_yaml

        stage = self._stage(address)
        lock_path = stage.dvcfile._lockfile.path
        with self.repo.lock:
            with modify_yaml(lock_path, fs=self.repo.fs) as data:
                if not data:
                    data.update({"schema": "2.0"})
                previous = data.setdefault("stages", {}).get(stage.name)
                data["stages"][stage.name] = entry
        fresh = self.repo.stage.collect(f"{self.root / stage.dvcfile.relpath}:{stage.name}")[0]
        try:
            if fresh.outs and any(o.use_cache for o in fresh.outs):
                self.pull(stage=address, remote=remote)
            with self.repo.lock:
                if fresh.changed():
                    raise StageError(
                        f"{address}: what the node recorded does not match this checkout "
                        "(deps or outputs differ); not recorded"
                    )
        except BaseException:
            with self.repo.lock, modify_yaml(lock_path, fs=self.repo.fs) as data:
                if previous is None:
                    data.setdefault("stages", {}).pop(stage.name, None)
                else:
                    data["stages"][stage.name] = previous
            raise
        self._stages[address] = fresh

    # -- the remote -------------------------------------------------------------------------
    def push(self, address: str, remote: str | None) -> int:
        """Push the stage's cached outputs to ``remote`` (DVC's default remote where None);
        return how many files went. DVC pushes only what the remote lacks, so a retry after an
        interrupted push sends the rest."""
        try:
            return self.repo.push(
                targets=[
                    f"{self.root / self._stage(address).dvcfile.relpath}:"
                    f"{self._stage(address).name}"
                ],
                remote=remote,
            )
        except Exception as err:
            raise StageError(f"{address}: dvc push failed ({err})") from err

    def pull(
        self, paths: Sequence[str] = (), stage: str | None = None, remote: str | None = None
    ) -> None:
        """Fetch outputs from ``remote`` (DVC's default where None) and check them out:
        ``paths`` (relative to the root) and the outputs of the stage at address ``stage``."""
        targets = [str(self.root / p) for p in paths]
        if stage is not None:
            found = self._stages.get(stage)
            name = found.name if found is not None else stage.rpartition(":")[2]
            dvcfile = (
                found.dvcfile.relpath
                if found is not None
                else (stage.rpartition(":")[0] or "dvc.yaml")
            )
            targets.append(f"{self.root / dvcfile}:{name}")
        if not targets:
            return
        try:
            self.repo.pull(targets=targets, remote=remote)
        except Exception as err:
            raise StageError(f"dvc pull failed ({err})") from err

    def has_remote(self, remote: str | None) -> bool:
        """Return whether ``remote`` (or, where None, a default remote) is configured."""
        config = self.repo.config
        if remote is not None:
            return remote in config.get("remote", {})
        return bool(config.get("core", {}).get("remote"))


__all__ = ["Project", "StageError", "StageInfo"]
