"""dvc.yaml's bookkeeping: every stage depends on every project module that its command imports.

A stage's import closure is derived from the code, not written down: the ``cdr`` subcommand in
the stage's ``cmd`` names a function of ``cdr.cli``; the closure is the ``cdr`` modules imported
by that function and by ``cli``'s module level, then, transitively, every ``cdr`` import found
anywhere in those modules (module level or inside a function, since any function may run), plus
the ``__init__.py`` of every package on the way (Python runs them on import). A file is covered
when a stage lists it, or a folder above it, in its ``deps``.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
PACKAGE = "cdr"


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
                # `from cdr.env import rendering` imports a submodule; `import x` of a name not.
                names = [base, *(f"{base}.{a.name}" for a in node.names)]
            else:
                continue
            found |= {n for n in names if n.split(".")[0] == PACKAGE and _module_file(n)}
    return found


def _with_parents(module: str) -> set[str]:
    parts = module.split(".")
    return {".".join(parts[: i + 1]) for i in range(len(parts))}


def closure(seed_modules: set[str], done: frozenset[str] = frozenset()) -> set[Path]:
    """Return the files of ``seed_modules`` and of everything they import, transitively.

    Modules in ``done`` count as included without their imports being followed.
    """
    done = set(done)
    todo = set().union(*(_with_parents(m) for m in seed_modules)) - done
    while todo:
        module = todo.pop()
        done.add(module)
        path = _module_file(module)
        tree = ast.parse(path.read_text())
        package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
        for found in _imported_modules([tree], f"{package}.__init__"):
            todo |= _with_parents(found) - done
    return {_module_file(m) for m in done}


def command_closure(subcommand: str) -> set[Path]:
    """Return the files that ``cdr SUBCOMMAND`` imports (cli itself included)."""
    cli = SRC / PACKAGE / "cli.py"
    tree = ast.parse(cli.read_text())
    top = [n for n in tree.body if isinstance(n, ast.Import | ast.ImportFrom)]
    functions = [
        n
        for n in tree.body
        if isinstance(n, ast.FunctionDef)
        and any(_command_name(d, n.name) == subcommand for d in n.decorator_list)
    ]
    assert len(functions) == 1, f"cdr {subcommand}: expected one command function in cli.py"
    # cli's other commands import what their own stages need: follow this command's only.
    return closure(_imported_modules([*top, *functions], "cdr.cli"), done={"cdr.cli"})


def _command_name(decorator: ast.expr, function: str) -> str | None:
    """Return the command name that a ``@app.command(...)`` decorator gives, else None."""
    if not (isinstance(decorator, ast.Call) and isinstance(decorator.func, ast.Attribute)):
        return None
    if decorator.func.attr != "command" or getattr(decorator.func.value, "id", None) != "app":
        return None
    if decorator.args and isinstance(decorator.args[0], ast.Constant):
        return decorator.args[0].value
    return function.replace("_", "-")


def _stages() -> dict[str, dict]:
    return yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]


def _dep_paths(stage: dict) -> list[str]:
    return [d if isinstance(d, str) else next(iter(d)) for d in stage.get("deps", [])]


def _covered(path: Path, deps: list[str]) -> bool:
    rel = path.relative_to(ROOT).as_posix()
    return any(rel == d.rstrip("/") or rel.startswith(d.rstrip("/") + "/") for d in deps)


@pytest.mark.parametrize("name", sorted(_stages()))
def test_stage_deps_cover_its_import_closure(name: str):
    stage = _stages()[name]
    body = stage.get("do", stage)
    match = re.match(r"\s*cdr\s+([a-z-]+)", body["cmd"])
    assert match, f"stage {name}: cmd does not start with a cdr subcommand: {body['cmd']!r}"
    missing = sorted(
        p.relative_to(ROOT).as_posix()
        for p in command_closure(match.group(1))
        if not _covered(p, _dep_paths(body))
    )
    assert not missing, f"dvc.yaml stage {name!r} imports but does not depend on {missing}"


def test_closure_follows_imports_inside_functions():
    # `cdr train` imports cdr.training inside its function; training imports the agents.
    files = {p.relative_to(SRC).as_posix() for p in command_closure("train")}
    assert {"cdr/cli.py", "cdr/__init__.py", "cdr/training.py", "cdr/agents/__init__.py"} <= files
    # ... and nothing of the figures: cdr generate does not import plotting.
    assert "cdr/plots.py" not in {
        p.relative_to(SRC).as_posix() for p in command_closure("generate")
    }


def test_a_missing_dep_is_found():
    files = command_closure("generate")
    geometry = SRC / "cdr" / "geometry.py"
    assert geometry in files
    assert not _covered(geometry, ["src/cdr/scenarios.py"])
    assert _covered(geometry, ["src/cdr"])
