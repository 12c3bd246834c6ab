"""Every pipeline's bookkeeping: each stage depends on every project module its command imports.

The pipelines are every ``dvc.yaml`` in the repository (the root's, ``ablation/``'s, ...); a
stage's deps are paths relative to its ``dvc.yaml``'s folder. A stage's import closure is
derived from the code, not written down: the ``cdr`` command in the stage's ``cmd`` (after any
``cd ... &&``; ``cdr train`` or, for a Typer sub-app, ``cdr ablation train``) names a function
of ``cdr.cli``; the closure is the ``cdr`` modules imported by that function, by the module-level
functions of ``cli`` that it calls (its helpers, transitively) and by ``cli``'s module level,
then, transitively, every ``cdr`` import found anywhere in those modules (module level or inside
a function, since any function may run), plus the ``__init__.py`` of every package on the way
(Python runs them on import). A file is covered when a stage lists it, or a folder above it, in
its ``deps``. The transitive closure is grimp's import graph (the library under import-linter);
only the reading of which ``cli`` function a command runs is this file's own.

And the other way: a stage lists no module it does not import, so that an edit to a training
callback does not make the figures or the report stale (``tools/stage_deps.py`` writes the
deps from the same closure).
"""

from __future__ import annotations

import ast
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
CLI = SRC / PACKAGE / "cli.py"


def _module_file(module: str) -> Path | None:
    """Return the file of ``module`` (a package's ``__init__.py``), or None if not a module."""
    base = SRC.joinpath(*module.split("."))
    if (base / "__init__.py").is_file():
        return base / "__init__.py"
    if base.with_suffix(".py").is_file():
        return base.with_suffix(".py")
    return None


def _imported_modules(nodes: list[ast.AST], current: str) -> set[str]:
    """Return the ``cdr`` modules imported anywhere inside ``nodes``."""
    found: set[str] = set()
    for tree in nodes:
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:  # relative import: resolve against the current package
                    parts = current.split(".")[: -node.level]
                    base = ".".join([*parts, node.module] if node.module else parts)
                else:
                    base = node.module or ""
                # `from cdr.sim.env import rendering` imports a submodule; `import x` of a name not.
                names = [base, *(f"{base}.{a.name}" for a in node.names)]
            else:
                continue
            found |= {n for n in names if n.split(".")[0] == PACKAGE and _module_file(n)}
    return found


def _with_parents(module: str) -> set[str]:
    parts = module.split(".")
    return {".".join(parts[: i + 1]) for i in range(len(parts))}


@functools.cache
def _graph() -> grimp.ImportGraph:
    """Return the import graph of the package (grimp: every import, in a function or not)."""
    return grimp.build_graph(PACKAGE)


def closure(seed_modules: set[str], done: frozenset[str] = frozenset()) -> set[Path]:
    """Return the files of ``seed_modules`` and of everything they import, transitively.

    The transitive part is grimp's (``find_upstream_modules``: the modules a module depends
    on, imports inside functions included). Modules in ``done`` count as included without
    their imports being followed; every package on the way adds its ``__init__.py``.
    """
    graph = _graph()
    modules = set(done)
    for module in set().union(*(_with_parents(m) for m in seed_modules)) - set(done):
        modules |= {module, *graph.find_upstream_modules(module)}
    modules = set().union(*(_with_parents(m) for m in modules))
    return {_module_file(m) for m in modules}


def _cli_apps(tree: ast.Module) -> dict[str, str | None]:
    """Return cli's Typer apps, variable name -> command group (None for the root ``app``)."""
    apps: dict[str, str | None] = {"app": None}
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr == "add_typer"
            and node.args
            and isinstance(node.args[0], ast.Name)
        ):
            name = next(k.value for k in node.keywords if k.arg == "name")
            apps[node.args[0].id] = name.value
    return apps


def _command_name(decorator: ast.expr, function: str, apps: dict[str, str | None]) -> str | None:
    """Return the command that an ``@<app>.command(...)`` decorator gives, e.g. ``ablation
    train``, else None."""
    if not (isinstance(decorator, ast.Call) and isinstance(decorator.func, ast.Attribute)):
        return None
    owner = getattr(decorator.func.value, "id", None)
    if decorator.func.attr != "command" or owner not in apps:
        return None
    if decorator.args and isinstance(decorator.args[0], ast.Constant):
        name = decorator.args[0].value
    else:
        name = function.replace("_", "-")
    group = apps[owner]
    return f"{group} {name}" if group else name


def _called_helpers(function: ast.FunctionDef, helpers: dict[str, ast.FunctionDef]) -> list:
    """Return the module-level functions of cli that ``function`` calls, transitively."""
    found: dict[str, ast.FunctionDef] = {}
    todo = [function]
    while todo:
        for node in ast.walk(todo.pop()):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
                helper = helpers.get(node.func.id)
                if helper is not None and helper.name not in found:
                    found[helper.name] = helper
                    todo.append(helper)
    return list(found.values())


def command_closure(command: str) -> set[Path]:
    """Return the files that ``cdr COMMAND`` (e.g. ``train``, ``ablation train``) imports, cli
    itself included."""
    tree = ast.parse(CLI.read_text())
    apps = _cli_apps(tree)
    top = [n for n in tree.body if isinstance(n, ast.Import | ast.ImportFrom)]
    defined = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    functions = [
        n
        for n in defined.values()
        if any(_command_name(d, n.name, apps) == command for d in n.decorator_list)
    ]
    assert len(functions) == 1, f"cdr {command}: expected one command function in cli.py"
    helpers = _called_helpers(functions[0], defined)
    # cli's other commands import what their own stages need: follow this command's only.
    return closure(_imported_modules([*top, *functions, *helpers], "cdr.cli"), done={"cdr.cli"})


def cdr_command(cmd: str) -> str | None:
    """Return the ``cdr`` command that a stage's ``cmd`` runs (``ablation train``), else None.

    The command may follow a ``cd DIR &&`` (or ``;``); its second word counts only when the
    first is a Typer sub-app of cli (``cdr ablation train``, not ``cdr report reports/``).
    """
    match = re.search(r"(?:^|&&|;)\s*cdr\s+([a-z][a-z-]*)(?:\s+([a-z][a-z-]*))?", cmd)
    if not match:
        return None
    group, name = match.groups()
    groups = set(_cli_apps(ast.parse(CLI.read_text())).values())
    return f"{group} {name}" if group in groups and name else group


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
        "cdr/cli.py",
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
    assert {"cdr/cli.py", "cdr/study/ablation.py", "cdr/learn/training.py"} <= train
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
