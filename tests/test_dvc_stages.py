"""Every pipeline's bookkeeping: each stage depends on every project module its command imports.

The pipelines are every ``dvc.yaml`` in the repository (the root's, ``ablation/``'s, ...); a
stage's deps are paths relative to its ``dvc.yaml``'s folder. A stage's import closure is
derived from the code, not written down: the ``cdr`` command in the stage's ``cmd`` (after any
``cd ... &&``; ``cdr train`` or, for a command group, ``cdr ablation train``) is a module of
its own (``cdr.cli.commands.train``, ``cdr.cli.commands.ablation.train``: the rule by which
``cdr.cli.app`` finds them); the closure is that module and, transitively, every ``cdr`` import
found anywhere in the modules it reaches (module level or inside a function, since any function
may run), plus the ``__init__.py`` of every package on the way (Python runs them on import), so
the ``cli`` package and its app too. The other commands' modules, which the app imports by
``importlib`` when it starts, only declare (``tests/test_cli.py`` checks that their module level
imports nothing that computes), so no stage depends on another stage's command. A file is
covered when a stage lists it, or a folder above it, in its ``deps``. The transitive closure is
grimp's import graph (the library under import-linter).

And the other way: a stage lists no module it does not import, so that an edit to a training
callback does not make the figures or the report stale (``tools/stage_deps.py`` writes the
deps from the same closure).
"""

from __future__ import annotations

import functools
import os
import re
from pathlib import Path

import grimp
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
PACKAGE = "cdr"
COMMANDS = "cdr.cli.commands"


def _module_file(module: str) -> Path | None:
    """Return the file of ``module`` (a package's ``__init__.py``), or None if not a module."""
    base = SRC.joinpath(*module.split("."))
    if (base / "__init__.py").is_file():
        return base / "__init__.py"
    if base.with_suffix(".py").is_file():
        return base.with_suffix(".py")
    return None


def _with_parents(module: str) -> set[str]:
    parts = module.split(".")
    return {".".join(parts[: i + 1]) for i in range(len(parts))}


@functools.cache
def _graph() -> grimp.ImportGraph:
    """Return the import graph of the package (grimp: every import, in a function or not)."""
    return grimp.build_graph(PACKAGE)


def closure(seed_modules: set[str]) -> set[Path]:
    """Return the files of ``seed_modules`` and of everything they import, transitively.

    The transitive part is grimp's (``find_upstream_modules``: the modules a module depends
    on, imports inside functions included). Importing a module runs every package's
    ``__init__.py`` on the way, so each package reached is followed too, until none is new.
    """
    graph = _graph()
    modules: set[str] = set()
    todo = set().union(*(_with_parents(m) for m in seed_modules))
    while todo:
        module = todo.pop()
        modules.add(module)
        reached = {module, *graph.find_upstream_modules(module)}
        todo |= set().union(*(_with_parents(m) for m in reached)) - modules
    return {_module_file(m) for m in modules}


def command_module(command: str) -> str:
    """Return the module of ``cdr COMMAND`` (``ablation train`` -> ``cdr.cli.commands.ablation
    .train``): the rule by which :mod:`cdr.cli.app` registers them."""
    return ".".join([COMMANDS, *command.replace("-", "_").split()])


def command_closure(command: str) -> set[Path]:
    """Return the files that ``cdr COMMAND`` (e.g. ``train``, ``ablation train``) imports: its
    module's, with the ``cli`` package and the app that finds it (``cdr.cli.app``)."""
    module = command_module(command)
    assert _module_file(module), f"cdr {command}: no command module {module}"
    return closure({module})


def _groups() -> set[str]:
    """Return the command groups: the subpackages of ``cdr.cli.commands``."""
    folder = SRC.joinpath(*COMMANDS.split("."))
    return {d.name.replace("_", "-") for d in folder.iterdir() if (d / "__init__.py").is_file()}


def cdr_command(cmd: str) -> str | None:
    """Return the ``cdr`` command that a stage's ``cmd`` runs (``ablation train``), else None.

    The command may follow a ``cd DIR &&`` (or ``;``); its second word counts only when the
    first is a command group (``cdr ablation train``, not ``cdr report reports/``).
    """
    match = re.search(r"(?:^|&&|;)\s*cdr\s+([a-z][a-z-]*)(?:\s+([a-z][a-z-]*))?", cmd)
    if not match:
        return None
    group, name = match.groups()
    return f"{group} {name}" if group in _groups() and name else group


def pipelines() -> list[Path]:
    """Return every ``dvc.yaml`` of the repository, outside hidden folders (.venv, .dvc, ...)."""
    found = []
    for folder, subfolders, files in os.walk(ROOT):
        subfolders[:] = sorted(d for d in subfolders if not d.startswith("."))
        if "dvc.yaml" in files:
            found.append(Path(folder) / "dvc.yaml")
    return sorted(found)


def _stages(pipeline: Path) -> dict[str, dict]:
    return yaml.safe_load(pipeline.read_text())["stages"]


def _pipeline_stages() -> list[tuple[str, str]]:
    return [
        (p.relative_to(ROOT).as_posix(), name) for p in pipelines() for name in sorted(_stages(p))
    ]


def _dep_paths(stage: dict, folder: Path) -> list[str]:
    """Return a stage's deps as paths relative to the repository root (they are written
    relative to the folder of their dvc.yaml)."""
    deps = [d if isinstance(d, str) else next(iter(d)) for d in stage.get("deps", [])]
    return [Path(os.path.relpath(os.path.normpath(folder / d), ROOT)).as_posix() for d in deps]


def _covered(path: Path, deps: list[str]) -> bool:
    rel = path.relative_to(ROOT).as_posix()
    return any(rel == d.rstrip("/") or rel.startswith(d.rstrip("/") + "/") for d in deps)


@pytest.mark.parametrize(("pipeline", "name"), _pipeline_stages())
def test_stage_deps_cover_its_import_closure(pipeline: str, name: str):
    stage = _stages(ROOT / pipeline)[name]
    body = stage.get("do", stage)  # foreach stages keep cmd and deps under `do`
    command = cdr_command(body["cmd"])
    assert command, f"{pipeline} stage {name}: cmd runs no cdr command: {body['cmd']!r}"
    deps = _dep_paths(body, (ROOT / pipeline).parent)
    missing = sorted(
        p.relative_to(ROOT).as_posix() for p in command_closure(command) if not _covered(p, deps)
    )
    assert not missing, f"{pipeline} stage {name!r} imports but does not depend on {missing}"


@pytest.mark.parametrize(("pipeline", "name"), _pipeline_stages())
def test_stage_deps_name_no_module_it_does_not_import(pipeline: str, name: str):
    stage = _stages(ROOT / pipeline)[name]
    body = stage.get("do", stage)
    files = command_closure(cdr_command(body["cmd"]))
    code = [d for d in _dep_paths(body, (ROOT / pipeline).parent) if d.startswith("src/")]
    extra = [
        d
        for d in code
        if (d.endswith(".py") or not Path(d).suffix) and not any(_covered(f, [d]) for f in files)
    ]
    assert not extra, f"{pipeline} stage {name!r} depends on {extra} but imports none of it"
    # A folder dep is whole: each of its modules is imported (else it lists the files).
    for d in code:
        if (ROOT / d).is_dir():
            modules = set((ROOT / d).rglob("*.py"))
            assert modules <= files, f"{pipeline} {name!r}: {d} holds modules it does not import"


def test_every_pipeline_is_checked():
    assert {"dvc.yaml", "ablation/dvc.yaml"} <= {
        p.relative_to(ROOT).as_posix() for p in pipelines()
    }


def test_cdr_command_is_read_after_a_cd_and_through_a_sub_app():
    assert cdr_command("cd .. && cdr ablation train --config ${key}") == "ablation train"
    assert cdr_command("cd ../.. && cdr bench env --steps 10") == "bench env"
    assert cdr_command("cdr train --model ${item.model} --seed 0") == "train"
    # A positional argument after a root command is not a sub-app's command.
    assert cdr_command("cdr report reports") == "report"
    assert cdr_command("python -m pytest") is None


def test_deps_are_resolved_from_their_pipeline_folder():
    geometry = SRC / "cdr" / "sim" / "geometry.py"
    assert _dep_paths({"deps": ["../src/cdr"]}, ROOT / "ablation") == ["src/cdr"]
    assert _covered(geometry, _dep_paths({"deps": ["../../src/cdr/sim/geometry.py"]}, ROOT / "a/b"))
    # The same path read from the root points outside the package.
    assert not _covered(geometry, _dep_paths({"deps": ["../src/cdr"]}, ROOT))


def test_closure_follows_imports_inside_functions():
    # `cdr train` imports cdr.learn.training inside its function; training imports the agents.
    files = {p.relative_to(SRC).as_posix() for p in command_closure("train")}
    assert {
        "cdr/cli/__init__.py",
        "cdr/cli/app.py",
        "cdr/cli/common.py",
        "cdr/cli/commands/train.py",
        "cdr/__init__.py",
        "cdr/learn/training.py",
        "cdr/agents/__init__.py",
    } <= files
    # ... and nothing of the figures: cdr generate does not import plotting.
    assert "cdr/study/plots.py" not in {
        p.relative_to(SRC).as_posix() for p in command_closure("generate")
    }


def test_a_sub_app_command_has_its_own_closure():
    train = {p.relative_to(SRC).as_posix() for p in command_closure("ablation train")}
    report = {p.relative_to(SRC).as_posix() for p in command_closure("ablation report")}
    assert {
        "cdr/cli/commands/ablation/__init__.py",
        "cdr/cli/commands/ablation/train.py",
        "cdr/study/ablation.py",
        "cdr/learn/training.py",
    } <= train
    # ... and no other command's module: a new command stales no stage.
    assert {f for f in train if f.startswith("cdr/cli/commands/")} == {
        "cdr/cli/commands/__init__.py",
        "cdr/cli/commands/ablation/__init__.py",
        "cdr/cli/commands/ablation/train.py",
    }
    # Training an ablation configuration imports no report code; the ablation's report does.
    assert not {f for f in train if f.startswith("cdr/study/report/")}
    assert {
        "cdr/study/report/__init__.py",
        "cdr/study/report/ablation.py",
        "cdr/study/plots.py",
    } <= report


def test_a_missing_dep_is_found():
    files = command_closure("generate")
    geometry = SRC / "cdr" / "sim" / "geometry.py"
    assert geometry in files
    assert not _covered(geometry, ["src/cdr/sim/scenarios.py"])
    assert _covered(geometry, ["src/cdr"])
