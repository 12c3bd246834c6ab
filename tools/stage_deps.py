"""Write each stage's code deps as exactly the modules its command imports, in every dvc.yaml.

The import closure of a stage's ``cdr`` command is derived by ``tests/test_dvc_stages.py`` (the
test that fails when a stage misses a module it imports); this script writes that closure into
the stage's ``deps``, in place of the ``src/cdr`` entries there, keeping every other dep (data,
models, params files) and the files' comments (ruamel.yaml's round trip). A package whose
every module is in the closure is written as its folder (``src/cdr/agents``), as before.

A dep that is dropped makes the stage stale in DVC's eyes (its deps changed) without changing
what it computes: record it with the golden protocol (``make golden``), or rerun it.

Usage: ``python tools/stage_deps.py`` (prints what it changed; ``--check`` only reports).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ruamel.yaml import YAML

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import test_dvc_stages as deps  # noqa: E402


def src_deps(files: set[Path]) -> list[str]:
    """Return ``files`` (repository paths) as deps: a package's folder where all of it is in."""
    out: set[str] = set()
    for file in files:
        folder = file.parent
        package = set(folder.rglob("*.py"))
        if folder != deps.SRC / deps.PACKAGE and package <= files:
            out.add(folder.relative_to(ROOT).as_posix())
        else:
            out.add(file.relative_to(ROOT).as_posix())
    return sorted(out)


def _code(dep: object) -> bool:
    """Return whether ``dep`` names package code (a module or a package folder), not data."""
    if not isinstance(dep, str) or "src/cdr" not in dep:
        return False
    return dep.endswith(".py") or not Path(dep).suffix


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="report, do not write")
    args = parser.parse_args()
    yaml = YAML()
    yaml.preserve_quotes = True
    yaml.width = 100
    yaml.indent(mapping=2, sequence=4, offset=2)
    changed = 0
    for pipeline in deps.pipelines():
        data = yaml.load(pipeline.read_text())
        folder = pipeline.parent
        for name, stage in data["stages"].items():
            body = stage.get("do", stage)
            command = deps.cdr_command(body["cmd"])
            wanted = src_deps(deps.command_closure(command))
            rel = [os.path.relpath(ROOT / w, folder).replace(os.sep, "/") for w in wanted]
            old = list(body.get("deps", []))
            keep = [d for d in old if not _code(d)]
            new = [*keep, *rel]
            if [str(d) for d in old] != [str(d) for d in new]:
                changed += 1
                dropped = sorted(set(map(str, old)) - set(new))
                added = sorted(set(new) - set(map(str, old)))
                print(f"{pipeline.relative_to(ROOT)}:{name}: -{dropped} +{added}")
                if not args.check:
                    body["deps"] = new
        if not args.check:
            with pipeline.open("w") as out:
                yaml.dump(data, out)
    print(f"{changed} stages {'would change' if args.check else 'changed'}")


if __name__ == "__main__":
    main()
