"""The ceiling ablation's failures by encounter class (issue 25, part 3; the plan's ``failures``
rule, ``studies/ceiling/plan.yaml``): each test's failures counted per class, and gathered.

Each scenario's class is :mod:`cdr.study.encounter_classes`' (the rule's reading is there);
this module reads the classes it wrote and the test episodes, and needs no environment.

Three steps, three kinds of stage (``studies/ceiling/dvc.yaml``), every output in git:

* ``encounters`` (:func:`cdr.study.encounter_classes.write_encounters`): each scenario's class
  with its angles, one table per set, ``reports/ceiling/encounters/<set>/test_<n>.csv``.
* ``counts`` (:func:`write_counts`), one stage per test or baseline: its test episodes
  (``studies/ceiling/episodes``: one table per run or baseline, set and count, in DVC's cache)
  counted per class: episodes, failures (not a success), and the failures by kind (collision,
  out of bounds, timeout; an episode without a collision that lost separation and still
  reached the target is a success, so LoS is not a failure kind), to
  ``reports/ceiling/counts/<set>/<arm>/<run>/test_<n>.json`` (:func:`counts_path`).
* ``failures`` (:func:`write_failures`): the counts of every test of the plan gathered in one
  file, ``reports/ceiling/failures.json``, which the report reads.

The episode tables stay in the cache of the machine that ran the tests; the counts are a few
hundred bytes each, in git, so the failures file can be rebuilt on any machine (it reads no
table and replays nothing). A run or baseline whose counts are absent is left out (not run
yet); a table whose scenario ids are not its set's is refused by name, and so is a counts file
whose episodes per class are not its set's classes (counted on other classes).
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd

from cdr.common.atomic import write_text
from cdr.sim.encounters import ENCOUNTER_CLASSES
from cdr.study.ceiling import BASELINES_GROUP, STRAIGHT, Plan, load_plan

#: The class of a scenario without a nominal conflict.
NO_CONFLICT = "no conflict"
#: The class of a nominal conflict that the direct replay never detects.
UNDETECTED = "not detected"
#: Every class a scenario can have, in the report's order.
CLASSES = (*ENCOUNTER_CLASSES, NO_CONFLICT, UNDETECTED)
#: The columns of a set's classes table.
CLASS_COLUMNS = ("scenario_id", "intruder", "decision", "dpsi_deg", "beta_deg", "encounter")
#: The failure kinds counted per class, as the episode tables name them.
FAILURE_KINDS = ("collision", "out_of_bounds", "timeout")
#: The episode tables' columns this module reads.
_EPISODE_COLUMNS = ("scenario_id", "success", *FAILURE_KINDS)


def class_counts(classes: pd.DataFrame) -> dict[str, int]:
    """Return how many scenarios each class holds (every class, zeros included)."""
    counts = classes["encounter"].value_counts()
    return {c: int(counts.get(c, 0)) for c in CLASSES}


def failure_counts(classes: pd.DataFrame, episodes: pd.DataFrame, source: str) -> dict:
    """Return, per class, the episodes, the failures and the failures by kind of one policy's
    test table ``episodes`` (``source`` names it in errors) on the set classed by ``classes``."""
    missing = [c for c in _EPISODE_COLUMNS if c not in episodes.columns]
    if missing:
        raise ValueError(f"{source}: an episode table without the column(s) {missing}")
    for column in _EPISODE_COLUMNS[1:]:
        if episodes[column].dtype != bool:
            raise ValueError(
                f"{source}: its column {column!r} is not true/false throughout (a blank or "
                "another value): a damaged episode table"
            )
    ids = np.sort(episodes["scenario_id"].to_numpy())
    if ids.shape != classes["scenario_id"].shape or (ids != classes["scenario_id"]).any():
        raise ValueError(
            f"{source}: its scenario ids are not its test set's (0..{len(classes) - 1}, each "
            f"once; it has {len(ids)} rows): a table of another set, or cut short"
        )
    table = episodes.merge(classes[["scenario_id", "encounter"]], on="scenario_id")
    out = {}
    for c in CLASSES:
        rows = table[table["encounter"] == c]
        failed = ~rows["success"].astype(bool)
        out[c] = {
            "episodes": len(rows),
            "failures": int(failed.sum()),
            **{k: int(rows[k].astype(bool).sum()) for k in FAILURE_KINDS},
        }
    return out


def _policy_names(plan: Plan, test_set: str, n: int) -> Iterator[str]:
    """Yield the name of every run test and baseline of ``(test_set, n)``: a run as
    ``<arm>/cnn_<k>_s<seed>``, a baseline as ``baselines/<policy>``, in the plan's order."""
    for t in plan.tests.values():
        if t.set == test_set and t.n == n:
            yield f"{t.option}/{t.run_label()}"
    for policy in plan.baselines:
        yield f"{BASELINES_GROUP}/{policy}"


def plan_sets(plan: Plan) -> list[tuple[str, int]]:
    """Return every (set, count) of the plan: the straight counts, then each kind's."""
    pairs = [(STRAIGHT, n) for n in plan.test.straight]
    return pairs + [(k, n) for k in plan.test.kinds for n in plan.test.kind_intruders]


def classes_path(out: Path, test_set: str, n: int) -> Path:
    """Return where a set's classes table goes: ``<out folder>/encounters/<set>/test_<n>.csv``."""
    return out.parent / "encounters" / test_set / f"test_{n}.csv"


def read_classes(path: Path) -> pd.DataFrame:
    """Return the classes table at ``path`` (``cdr ceiling encounters``): only an empty cell
    (a scenario without angles) is read as missing; every other cell keeps its text, even one
    that pandas would take for a missing value by default (``NA``, ``null``)."""
    return pd.read_csv(path, keep_default_na=False, na_values=[""])


def counts_path(out: Path, test_set: str, name: str, n: int) -> Path:
    """Return where a policy's counts on a set go, beside the failures file ``out``:
    ``<out folder>/counts/<set>/<name>/test_<n>.json`` (``name`` as :func:`_policy_names`)."""
    return out.parent / "counts" / test_set / name / f"test_{n}.json"


def _episode_tables(episodes: Path) -> list[Path]:
    """Return the test tables ``test_<n>.csv`` that ``episodes`` names: itself, or a folder's."""
    if episodes.is_dir():
        tables = sorted(episodes.glob("test_*.csv"), key=lambda p: _table_count(p))
        if not tables:
            raise ValueError(f"{episodes}: a folder without a test table (test_<n>.csv)")
        return tables
    if not episodes.exists():
        raise ValueError(f"{episodes}: no such episode table (is the test run, or pulled?)")
    _table_count(episodes)
    return [episodes]


def _table_count(table: Path) -> int:
    """Return the intruder count that a test table's name ``test_<n>.csv`` gives."""
    stem = table.stem.removeprefix("test_")
    if table.suffix != ".csv" or not table.stem.startswith("test_") or not stem.isdigit():
        raise ValueError(f"{table}: not a test table's name (test_<n>.csv)")
    return int(stem)


def write_counts(episodes: list[str | Path], encounters: str | Path, out: str | Path) -> list[Path]:
    """Count each test table of ``episodes`` (files ``test_<n>.csv``, or folders of them) per
    class of its set's classes ``<encounters>/test_<n>.csv`` (:func:`failure_counts`), and
    write each to ``<out>/test_<n>.json``; return the paths written (none before all are
    counted)."""
    encounters, out = Path(encounters), Path(out)
    tables = [t for e in episodes for t in _episode_tables(Path(e))]
    texts: dict[Path, str] = {}
    for table in tables:
        n = _table_count(table)
        classes_file = encounters / f"test_{n}.csv"
        if not classes_file.exists():
            raise ValueError(
                f"{classes_file}: no classes for {table} (run `cdr ceiling encounters`)"
            )
        counts = failure_counts(read_classes(classes_file), pd.read_csv(table), str(table))
        texts[out / f"test_{n}.json"] = json.dumps(counts, indent=1) + "\n"
    for path, text in texts.items():
        write_text(path, text)
    return list(texts)


def write_failures(plan_path: str | Path, out: str | Path) -> list[Path]:
    """Gather the counts of every test and baseline of the plan at ``plan_path`` that has them
    (:func:`counts_path`, beside ``out``) with each set's class sizes (:func:`classes_path`)
    into ``out`` (JSON); return the paths written. ValueError names a counts file that is not
    one, or whose episodes per class are not its set's classes."""
    plan_path, out = Path(plan_path), Path(out)
    plan = load_plan(plan_path)
    result: dict[str, dict[str, dict]] = {}
    for test_set, n in plan_sets(plan):
        classes_file = classes_path(out, test_set, n)
        if not classes_file.exists():
            raise ValueError(f"{classes_file}: absent (run `cdr ceiling encounters`)")
        classes = class_counts(read_classes(classes_file))
        policies = {}
        for name in _policy_names(plan, test_set, n):
            path = counts_path(out, test_set, name, n)
            if path.exists():
                policies[name] = _load_counts(path, classes)
        result.setdefault(test_set, {})[str(n)] = {"classes": classes, "policies": policies}
    write_text(out, json.dumps({"sets": result}, indent=1, sort_keys=False) + "\n")
    return [out]


def _load_counts(path: Path, classes: dict[str, int]) -> dict:
    """Return one counts file of :func:`write_counts`, checked against its set's class sizes."""
    try:
        counts = json.loads(path.read_text(encoding="utf-8"))
        _check_counts(classes, {path.parent.name: counts})
    except (json.JSONDecodeError, KeyError, TypeError, AttributeError, ValueError) as err:
        raise ValueError(f"{path}: not a counts file of `cdr ceiling counts` ({err})") from err
    episodes = {c: int(counts[c]["episodes"]) for c in CLASSES}
    if episodes != classes:
        raise ValueError(
            f"{path}: its episodes per class {episodes} are not its set's classes {classes} "
            "(counted on other classes: rerun its counts stage)"
        )
    return counts


def load_failures(path: str | Path) -> dict[str, dict[str, dict]]:
    """Return the counts :func:`write_failures` wrote (``{set: {count: {...}}}``), or an empty
    mapping where the file is absent (not run yet); ValueError naming a file that is not one
    (a class or count missing, more failures than episodes)."""
    path = Path(path)
    if not path.exists():
        return {}
    try:
        sets_ = json.loads(path.read_text(encoding="utf-8"))["sets"]
        for by_count in sets_.values():
            for entry in by_count.values():
                _check_counts(entry["classes"], entry["policies"])
    except (json.JSONDecodeError, KeyError, TypeError, AttributeError) as err:
        raise ValueError(
            f"{path}: not a failures file of `cdr ceiling failures` ({err!r})"
        ) from err
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from err
    return sets_


def _check_counts(classes: dict, policies: dict) -> None:
    """Raise ValueError unless every class is counted, in every policy with every kind, and no
    count exceeds its episodes."""
    if set(classes) != set(CLASSES):
        raise ValueError(f"the classes {sorted(classes)} are not {sorted(CLASSES)}")
    for name, table in policies.items():
        if set(table) != set(CLASSES):
            raise ValueError(f"{name}: the classes {sorted(table)} are not {sorted(CLASSES)}")
        for c, counts in table.items():
            episodes = int(counts["episodes"])
            kinds = [int(counts[k]) for k in ("failures", *FAILURE_KINDS)]
            if min([*kinds, episodes]) < 0 or max(kinds) > episodes:
                raise ValueError(f"{name}, {c}: counts {counts} beyond its {episodes} episodes")


__all__ = [
    "CLASSES",
    "CLASS_COLUMNS",
    "FAILURE_KINDS",
    "NO_CONFLICT",
    "UNDETECTED",
    "class_counts",
    "classes_path",
    "counts_path",
    "failure_counts",
    "load_failures",
    "plan_sets",
    "write_counts",
    "write_failures",
]
