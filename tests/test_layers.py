"""The package's layers hold: import-linter's contract (pyproject.toml) is kept, and it can fail.

The contract lists the steps of the data flow from the command line down to the shared names;
a module imports only the layers below its own. An upward arrow (the figures importing the
report, the results layer importing the evaluation) would make a figures or report stage
depend on code it does not run, so that an edit there stales results that cannot change.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LINT = Path(sys.executable).parent / "lint-imports"


def _lint(cwd: Path, src: Path) -> subprocess.CompletedProcess[str]:
    env = {"PYTHONPATH": str(src), "PATH": str(LINT.parent), "HOME": str(cwd)}
    return subprocess.run(
        [str(LINT), "--no-cache"], cwd=cwd, env=env, capture_output=True, text=True, timeout=300
    )


def test_the_layers_contract_is_kept():
    done = _lint(ROOT, ROOT / "src")
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert "2 kept, 0 broken" in done.stdout


def test_an_upward_import_breaks_the_contract(tmp_path: Path):
    # A copy of the package in which the results layer imports the figures (an upward arrow).
    shutil.copytree(ROOT / "src" / "cdr", tmp_path / "src" / "cdr")
    results = tmp_path / "src" / "cdr" / "outputs" / "results.py"
    results.write_text(
        results.read_text() + "\n\ndef _upward() -> None:\n    import cdr.study.plots\n"
    )
    shutil.copy2(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    done = _lint(tmp_path, tmp_path / "src")
    assert done.returncode == 1, done.stdout[-3000:]
    assert "BROKEN" in done.stdout and "cdr.outputs.results -> cdr.study.plots" in done.stdout


def test_every_module_is_in_a_layer():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    folders, modules = config["contracts"]
    package = ROOT / "src"

    def layered(contract: dict) -> set[str]:
        return {n.strip() for layer in contract["layers"] for n in layer.split("|")}

    def name(path: Path) -> str:
        parts = path.relative_to(package).with_suffix("").parts
        return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)

    # Every folder of cdr, and every module at the top (cli, bench), is in the folders' contract.
    top = {name(p) for p in (package / "cdr").glob("*.py")} | {
        name(p) for p in (package / "cdr").glob("*/__init__.py")
    }
    assert top - {"cdr"} == layered(folders)
    # Every module is in, or under, one layer of the modules' contract.
    named = layered(modules)
    for path in (package / "cdr").rglob("*.py"):
        module = name(path)
        if module in {"cdr", *layered(folders)} - named:
            continue  # a folder's __init__ (a docstring)
        assert any(module == n or module.startswith(n + ".") for n in named), module
