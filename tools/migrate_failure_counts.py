"""Once (session 27): split the ceiling's committed failures file into the per-test counts.

Until this change, ``cdr ceiling failures`` read every test's episode table and wrote one file,
``reports/ceiling/failures.json``. The tables are DVC-cached outputs, and those of the arms run
before session 26 (``base``, ``dense``, ``manoeuvring``, ``radar`` and the four baselines) are
only in the cache of the machine that ran them, so the stage could not be rerun anywhere else
(nor the new arms' counts added). Now each test has a ``counts`` stage that writes its own counts
to git, and ``failures`` only gathers them (:mod:`cdr.study.failures`).

A ``counts`` stage whose table this checkout lacks cannot run here. Its counts are in the
committed failures file, which the committed code made from those very tables (its lock entry
holds the hash of the episodes folder it read). This script splits that file, a copy of its
entries and no new number, into the counts files of those stages. It records each such stage in
``dvc.lock`` with the hash that its test recorded for the table, as ``dvc commit`` records a
stage whose outputs are made (DVC's Python API, as ``tools/golden.py`` records, without the run
cache, which cannot hash a table that is not here). It refuses, writing nothing, unless:

* the classes tables (``reports/ceiling/encounters``, rerun by the ``encounters`` stage first)
  are byte for byte those of the commit whose failures file it splits (the counts were made on
  them), and
* every stage it records has its entry in that file (a test that was never counted must run).

A stage whose table is here is left for ``dvc repro`` to run. After it, ``dvc repro`` of the
``failures`` stage gathers every test's counts; the file it writes must hold every entry of the
old file unchanged, and ``--check`` compares the two (exit 1 naming each entry that differs).

Usage::

    python tools/migrate_failure_counts.py --source 8ea31fe     # split and record
    python tools/migrate_failure_counts.py --source 8ea31fe --check
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PIPELINE = "studies/ceiling/dvc.yaml"
FAILURES = "reports/ceiling/failures.json"
ENCOUNTERS = "reports/ceiling/encounters"
COUNTS = "reports/ceiling/counts/"
KINDS = ("counts", "counts_baselines", "counts_baselines_traffic")


def _git(*args: str) -> str:
    return subprocess.run(
        ["git", *args], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout


def _old_failures(source: str) -> dict:
    return json.loads(_git("show", f"{source}:{FAILURES}"))["sets"]


def _check_classes(source: str) -> None:
    """Exit unless every classes table here is byte for byte the one at ``source``."""
    names = _git("ls-tree", "-r", "--name-only", source, ENCOUNTERS).split()
    if not names:
        sys.exit(f"{source} has no {ENCOUNTERS}: not a commit of the ceiling's failures")
    for name in names:
        here = ROOT / name
        if not here.exists() or here.read_bytes() != _git("show", f"{source}:{name}").encode():
            sys.exit(f"{name}: not the classes that {source}'s failures were counted on")


def _entry(old: dict, out: str) -> tuple[Path, dict] | None:
    """Return the counts file ``out`` (``COUNTS<set>/<name>/test_<n>.json``) as its path and
    its entry in the old failures file, or None where the file has none."""
    test_set, *name, table = out.removeprefix(COUNTS).split("/")
    n = table.removeprefix("test_").removesuffix(".json")
    entry = old.get(test_set, {}).get(n, {}).get("policies", {}).get("/".join(name))
    return (ROOT / out, entry) if entry is not None else None


def _split(repo, old: dict) -> tuple[list, dict[Path, str]]:
    """Return the counts stages whose tables are absent and the counts files they get, with
    each stage's table dep given the hash that its test recorded; exit where one has no entry."""
    stages = [s for s in repo.index.stages if s.name.split("@")[0] in KINDS
              and s.path_in_repo == PIPELINE]  # fmt: skip
    produced = {out.fs_path: out for s in repo.index.stages for out in s.outs}
    chosen, texts, missing = [], {}, []
    for stage in stages:
        table = stage.deps[0]
        if table.exists:
            continue  # this machine has the table: `dvc repro` counts it
        source = produced.get(table.fs_path)
        if source is None or not source.hash_info:
            sys.exit(f"{stage.addressing}: its table {table} has no recorded hash")
        table.hash_info, table.meta = source.hash_info, source.meta
        out = stage.outs[0]
        rel = Path(out.fs_path).relative_to(ROOT).as_posix()
        counted = _old_counts(old, rel) if source.hash_info.isdir else [_entry(old, rel)]
        if not counted or None in counted:
            missing.append(stage.addressing)
            continue
        texts.update({path: json.dumps(entry, indent=1) + "\n" for path, entry in counted})
        chosen.append(stage)
    if missing:
        sys.exit("no counts in the old failures file for: " + ", ".join(missing))
    return chosen, texts


def _old_counts(old: dict, folder: str) -> list[tuple[Path, dict] | None]:
    """Return a baseline's counts files under ``folder`` (``COUNTS<set>/baselines/<policy>``):
    one per count of its set in the old file."""
    test_set = folder.removeprefix(COUNTS).split("/")[0]
    return [_entry(old, f"{folder}/test_{n}.json") for n in old.get(test_set, {})]


def migrate(source: str) -> None:
    from dvc.repo import Repo

    _check_classes(source)
    old = _old_failures(source)
    repo = Repo(str(ROOT))
    with repo.lock:
        stages, texts = _split(repo, old)
        for path, text in texts.items():
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
        for stage in stages:
            stage.save(allow_missing=True, run_cache=False)
            stage.commit(allow_missing=True)
        if stages:
            stages[0].dvcfile.dump_stages(stages, update_pipeline=False)
    print(f"split {len(texts)} counts files of {source}:{FAILURES}; recorded {len(stages)} stages")


def check(source: str) -> None:
    old, new = _old_failures(source), json.loads((ROOT / FAILURES).read_text())["sets"]
    differ = []
    for test_set, by_count in old.items():
        for n, entry in by_count.items():
            now = new.get(test_set, {}).get(n, {})
            if now.get("classes") != entry["classes"]:
                differ.append(f"{test_set} {n}: classes")
            for name, counts in entry["policies"].items():
                if now.get("policies", {}).get(name) != counts:
                    differ.append(f"{test_set} {n}: {name}")
    if differ:
        sys.exit("differ from the old failures file: " + ", ".join(differ))
    n_old = sum(len(e["policies"]) for b in old.values() for e in b.values())
    n_new = sum(len(e["policies"]) for b in new.values() for e in b.values())
    print(f"all {n_old} entries of {source}:{FAILURES} unchanged; {n_new - n_old} added")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--source", required=True, help="the commit whose failures file to split")
    parser.add_argument("--check", action="store_true", help="compare the gathered file only")
    args = parser.parse_args()
    (check if args.check else migrate)(args.source)


if __name__ == "__main__":
    main()
