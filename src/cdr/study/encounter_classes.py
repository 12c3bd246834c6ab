"""Each test scenario's encounter class for the ceiling ablation's failures (issue 25, part 3;
the plan's ``failures`` rule, ``studies/ceiling/plan.yaml``; the counting is
:mod:`cdr.study.failures`').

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

The classes go to git, one table per set (``reports/ceiling/encounters/<set>/test_<n>.csv``,
:func:`write_encounters`), with each scenario's intruder, decision and angles, so that the
counts (and a reader) need no replay.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from cdr.common.atomic import write_text
from cdr.common.config import EnvConfig, WorldConfig, load_params
from cdr.sim.baselines import MVPPolicy
from cdr.sim.encounters import classify_encounters, relative_angles
from cdr.sim.env import Action, ConflictEnv, action_index
from cdr.sim.scenarios import ScenarioSet
from cdr.sim.scenarios_3d import load_scenario_set
from cdr.sim.traffic import TrafficSet, nominal_los
from cdr.study.ceiling import load_plan, scenario_path
from cdr.study.failures import CLASS_COLUMNS, NO_CONFLICT, UNDETECTED, plan_sets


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


def write_encounters(plan_path: str | Path, out: str | Path, root: str | Path = ".") -> list[Path]:
    """Class every test set of the plan at ``plan_path`` (:func:`first_detections`) and write
    each set's classes to ``<out>/<set>/test_<n>.csv``; return the paths written. The sets are
    read under ``root`` (the repository), the world from ``<plan folder>/params.yaml``."""
    from tqdm import tqdm

    plan_path, out, root = Path(plan_path), Path(out), Path(root)
    plan = load_plan(plan_path)
    env = load_params(plan_path.parent / "params.yaml").env
    texts: dict[Path, str] = {}
    for test_set, n in tqdm(plan_sets(plan), desc="encounter classes", unit="set"):
        classes = first_detections(load_scenario_set(root / scenario_path(test_set, n), env), env)
        texts[out / test_set / f"test_{n}.csv"] = classes.to_csv(index=False, float_format="%.6g")
    for path, text in texts.items():  # every set classed before the first is written
        write_text(path, text)
    return list(texts)


__all__ = ["first_detections", "nominal_los_steps", "write_encounters"]
