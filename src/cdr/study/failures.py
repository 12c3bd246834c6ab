"""The ceiling ablation's failures by encounter class (issue 25, part 3; the plan's ``failures``
rule, ``studies/ceiling/plan.yaml``).

The plan's rule, committed before any run: an episode's class is its scenario's, the class
(:mod:`cdr.sim.encounters`) of the intruder of its first nominal conflict, taken at that
conflict's first detection, so that every policy is classed on the same episodes. Here that is
built as follows.

* **The first nominal conflict**: the intruder whose nominal loss of separation (the ownship
  flying its nominal route) comes first, as the environment counts nominal conflicts
  (:func:`nominal_los_steps`; a manoeuvring intruder's on its manoeuvred track). A scenario
  without one is classed :data:`NO_CONFLICT`.
* **Its first detection**: the scenario is replayed with ``direct`` (the nominal route) in the
  environment, and at each decision MVP's straight-line detector
  (:meth:`cdr.sim.baselines.MVPPolicy.conflicts`, ``env.world.lookahead_steps`` ahead, on the
  ownship's current heading) is applied to that intruder *as the ownship sees it*
  (:meth:`cdr.sim.env.ConflictEnv.traffic`: with the noisy kinds' noise, with a manoeuvring
  intruder's current velocity). The class is taken from the relative track and bearing of
  what is seen at the first decision that detects it.
* A conflict that this replay never detects is classed :data:`UNDETECTED`: where the ownship
  sees noise, or where a loss of separation begins and ends between two decisions unpredicted
  at the first (after an intruder's manoeuvre, or of an intruder spawned since). This case and
  its name were added with the implementation, after the rule.

Every policy's test episodes (``studies/ceiling/episodes``: one table per run or baseline, set
and count, DVC's cache) are then counted per class: episodes, failures (not a success), and the
failures by kind (collision, out of bounds, timeout; an episode without a collision that lost
separation and still reached the target is a success, so LoS is not a failure kind). The counts
go to git (``reports/ceiling/failures.json``) and each scenario's class with its angles to
``reports/ceiling/encounters/<set>/test_<n>.csv``, so that the report (and a reader) needs
neither the cache nor a replay. A run or baseline whose table is absent is left out (not run
yet); a table whose scenario ids are not its set's is refused by name.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from cdr.common.atomic import write_text
from cdr.common.config import EnvConfig, WorldConfig, load_params
from cdr.sim.baselines import MVPPolicy
from cdr.sim.encounters import ENCOUNTER_CLASSES, classify_encounters, relative_angles
from cdr.sim.env import Action, ConflictEnv, action_index
from cdr.sim.scenarios import ScenarioSet
from cdr.sim.scenarios_3d import load_scenario_set
from cdr.sim.traffic import TrafficSet, nominal_los
from cdr.study.ceiling import BASELINES_GROUP, STRAIGHT, Plan, load_plan, scenario_path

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


def nominal_los_steps(scenarios: ScenarioSet | TrafficSet, world: WorldConfig) -> NDArray:
    """Return the step of each intruder's nominal loss of separation (``N x M``, ``inf`` for
    none), as :class:`cdr.sim.env.ConflictEnv` counts nominal conflicts
    (:func:`cdr.sim.traffic.nominal_los`: on the straight tracks, or for a traffic kind's
    scenario whose intruders manoeuvre, on the manoeuvred ones)."""
    rows = [nominal_los(scenarios[i], world)[0] for i in range(len(scenarios))]
    return np.stack(rows) if rows else np.empty((0, scenarios.n_intruders))


def first_detections(scenarios: ScenarioSet | TrafficSet, env: EnvConfig) -> pd.DataFrame:
    """Return each scenario's class (:data:`CLASS_COLUMNS`, one row per scenario in order): the
    intruder of its first nominal conflict, the decision of that conflict's first detection on
    the direct replay, the relative track and bearing seen then (degrees), and the class."""
    if env.vertical is not None:
        raise ValueError("the encounter classes are 2-D: env.vertical must be unset")
    world = env.world
    t_los = nominal_los_steps(scenarios, world)
    direct = action_index(env.actions, Action.DIRECT)
    sim = ConflictEnv(
        n_intruders=scenarios.n_intruders,
        observation="positions",
        config=env,
        scenarios=scenarios,
    )
    rows = []
    try:
        for i in range(len(scenarios)):
            row = {"scenario_id": i, "intruder": -1, "decision": -1,
                   "dpsi_deg": np.nan, "beta_deg": np.nan}  # fmt: skip
            if not np.isfinite(t_los[i]).any():
                rows.append({**row, "encounter": NO_CONFLICT})
                continue
            j = int(np.argmin(t_los[i]))
            rows.append({**row, "intruder": j, **_detect(sim, scenarios[i], j, direct, world)})
    finally:
        sim.close()
    return pd.DataFrame(rows, columns=list(CLASS_COLUMNS))


def _detect(sim: ConflictEnv, scenario, j: int, direct: int, world: WorldConfig) -> dict:
    """Fly ``scenario`` direct until intruder ``j`` is detected; return its detection's fields.

    The detector is MVP's own (:meth:`cdr.sim.baselines.MVPPolicy.conflicts` on the current
    heading), so that a class names what MVP would have seen at the same decision."""
    detector = MVPPolicy(world)
    sim.reset(options={"scenario": scenario})
    decision = 0
    while True:
        t = sim.traffic()
        if t.intruder_active[j]:
            seen = int(np.count_nonzero(t.intruder_active[:j]))  # j's column among the active
            if detector.conflicts(t, [t.own_heading_deg])[0, seen]:
                dx, dy = t.intruder_x[j] - t.own_x, t.intruder_y[j] - t.own_y
                track = np.degrees(np.arctan2(t.intruder_vy[j], t.intruder_vx[j]))
                dpsi, beta = relative_angles(dx, dy, t.own_heading_deg, track)
                return {
                    "decision": decision,
                    "dpsi_deg": float(dpsi),
                    "beta_deg": float(beta),
                    "encounter": str(classify_encounters(dx, dy, t.own_heading_deg, track)),
                }
        _, _, terminated, truncated, _ = sim.step(direct)
        decision += 1
        if terminated or truncated:
            return {"encounter": UNDETECTED}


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


def _policy_tables(plan: Plan, episodes: Path, test_set: str, n: int) -> Iterator[tuple[str, Path]]:
    """Yield ``(name, table)`` for every run test and baseline of ``(test_set, n)``: a run as
    ``<arm>/cnn_<k>_s<seed>``, a baseline as ``baselines/<policy>``, in the plan's order."""
    for t in plan.tests.values():
        if t.set == test_set and t.n == n:
            name = f"{t.option}/{t.run_label()}"
            yield name, episodes / test_set / name / f"test_{n}.csv"
    for policy in plan.baselines:
        name = f"{BASELINES_GROUP}/{policy}"
        yield name, episodes / test_set / name / f"test_{n}.csv"


def plan_sets(plan: Plan) -> list[tuple[str, int]]:
    """Return every (set, count) of the plan: the straight counts, then each kind's."""
    pairs = [(STRAIGHT, n) for n in plan.test.straight]
    return pairs + [(k, n) for k in plan.test.kinds for n in plan.test.kind_intruders]


def classes_path(out: Path, test_set: str, n: int) -> Path:
    """Return where a set's classes table goes: ``<out folder>/encounters/<set>/test_<n>.csv``."""
    return out.parent / "encounters" / test_set / f"test_{n}.csv"


def write_failures(plan_path: str | Path, out: str | Path, root: str | Path = ".") -> list[Path]:
    """Class every test set of the plan at ``plan_path`` and count every finished test's
    failures by class; write the counts to ``out`` (JSON) and the classes beside it
    (:func:`classes_path`); return the paths written. The sets are read under ``root`` (the
    repository), the world from ``<plan folder>/params.yaml``, the episode tables from
    ``<plan folder>/episodes``."""
    from tqdm import tqdm

    plan_path, out, root = Path(plan_path), Path(out), Path(root)
    plan = load_plan(plan_path)
    env = load_params(plan_path.parent / "params.yaml").env
    episodes = plan_path.parent / "episodes"
    result: dict[str, dict[str, dict]] = {}
    texts: dict[Path, str] = {}
    for test_set, n in tqdm(plan_sets(plan), desc="encounter classes", unit="set"):
        scenarios = load_scenario_set(root / scenario_path(test_set, n), env)
        classes = first_detections(scenarios, env)
        texts[classes_path(out, test_set, n)] = classes.to_csv(index=False, float_format="%.6g")
        policies = {
            name: failure_counts(classes, pd.read_csv(table), str(table))
            for name, table in _policy_tables(plan, episodes, test_set, n)
            if table.exists()
        }
        result.setdefault(test_set, {})[str(n)] = {
            "classes": class_counts(classes),
            "policies": policies,
        }
    texts[out] = json.dumps({"sets": result}, indent=1, sort_keys=False) + "\n"
    for path, text in texts.items():  # every table computed before the first is written
        write_text(path, text)
    return list(texts)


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
    "failure_counts",
    "first_detections",
    "load_failures",
    "nominal_los_steps",
    "plan_sets",
    "write_failures",
]
