"""``reports/ceiling/README.md``: the ceiling ablation's targets, judged (issue 25, part 3).

Everything is read from the plan (``studies/ceiling/plan.yaml``: the arms, the sets, the
baselines, the rules and the matrices; :mod:`cdr.study.ceiling`), the runs' summaries
(``<plan folder>/runs/<arm>/``) and the test metrics (``<report folder>/metrics/<set>/<arm>/``
and ``<report folder>/metrics/<set>/baselines/``). By the plan's test rule each (arm, set,
count) is tested by exactly one training count's runs, one per seed; they are aggregated over
seeds as every other report does (:func:`cdr.outputs.aggregates.seed_aggregate`: the mean with
its 95% stratified bootstrap interval, rliable), and a baseline keeps its episode-bootstrap
interval. The rules are the plan's, applied as written there:

* ``straight_target``: per straight count, a safety cell (the seed means of success and CRR at
  least the rule's ``least`` of the count) and a path cell (the seed mean of the extra path at
  most ``path_factor`` times the planner's on the same set);
* ``traffic_target``: per kind at the rule's ``counts``, met when the arm's interval lies
  entirely above the planner's on success and on CRR (the main report's interval rule);
* ``improves``: an option's seed-mean score (success + ``tune.tie_break_weight`` x CRR) on the
  straight sets, averaged over the rule's ``counts``, above the base's;
* ``stability``: every cell recomputed with each seed left out; one that changes is fragile;
* ``decision_time``: one cell per network from ``cdr bench decision``'s records (``<report
  folder>/decision_time/<observation>.json``, the stage ``decision_time``'s items, each named
  by the observation that feeds its network): the policy's median decision time at the rule's
  last count at most ``growth`` times its median at the first, and below the planner's at the
  last; an arm's cell is that of the observation its runs flew (their ``run.json``);
* ``failures``: the failure rate by encounter class of every policy on every set, from ``cdr
  ceiling failures``' counts (``<report folder>/failures.json``; :mod:`cdr.study.failures`),
  each with its 95% Wilson interval (scipy's ``binomtest``), and the side a policy is
  one-sided on.

A cell whose tests have not all finished (every seed) is "not run", as is a section whose
record is absent. The rule ``next_best``: the improving options combined
(:func:`select_next_best`, by :func:`cdr.study.plan.combine`, the ablation's combination) into
the params of the option ``combined`` (``cdr ceiling select``), whose cells the report sets
beside the base's.
Like the other reports it is deterministic: the same files give the same bytes (the decision
times are a record of the machine that measured them, read as they are).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import pandas as pd
import yaml
from scipy.stats import binomtest

from cdr.common.atomic import write_text
from cdr.common.config import (
    EXTENDS,
    load_params,
    merge,
    read_params_data,
    read_yaml,
)
from cdr.common.names import RUN_INFO, SUMMARY
from cdr.outputs.aggregates import CONFIDENCE, seed_aggregate
from cdr.outputs.results import load_test_metrics
from cdr.sim.encounters import ENCOUNTER_CLASSES
from cdr.study.ceiling import (
    BASE,
    BASELINES_GROUP,
    STRAIGHT,
    Arm,
    Plan,
    baseline_metrics_dir,
    load_plan,
    metrics_dir,
    run_dir,
)
from cdr.study.failures import CLASSES, load_failures, plan_sets
from cdr.study.plan import combine
from cdr.study.report.claims import compare_intervals, interval
from cdr.study.report.plans import rule_text, training_seconds
from cdr.study.report.text import (
    fmt,
    fmt_ci,
    fmt_duration,
    intruders,
    markdown_table,
    not_run,
    row_text,
)

#: The baseline every target is measured against.
PLANNER = "planner"
#: The results tables' columns, with their headings (the failures among them).
TABLE_COLUMNS = (
    ("success_rate", "Success"),
    ("crr", "CRR"),
    ("collision_rate", "Collision"),
    ("los_per_episode", "LoS / episode"),
    ("timeout_rate", "Timeout"),
    ("out_of_bounds_rate", "Out of bounds"),
    ("extra_path_pct", "Extra path %"),
)
#: The statistics the report shows (the tables' columns): the only ones it aggregates.
REPORTED = tuple(stat for stat, _ in TABLE_COLUMNS)
#: The statistics the target cells read: all that a left-out seed's aggregate needs.
CELL_STATISTICS = ("success_rate", "crr", "extra_path_pct")
#: The two sides of the failures rule's one-sidedness test.
CROSSING = ("crossing-left", "crossing-right")
#: What every measurement of a decision-time record holds.
#: (cdr.bench.DecisionBenchResult's fields, which a test holds them to).
DECISION_KEYS = ("policy", "n_intruders", "learned", "episodes", "decisions", "median_ms",
                 "p90_ms", "network_ms", "observation_ms")  # fmt: skip
#: What a decision-time record holds beside its measurements.
RECORD_KEYS = ("cpu", "cores", "torch_threads", "model", "observation", "episodes")
#: The option that the rule ``next_best`` trains: the improving options combined (its params
#: written by :func:`write_combined`); scored by the targets, not by ``improves``.
COMBINED = "combined"
#: What a cell's state reads as in the tables.
MET, NOT_MET = "met", "not met"


def _set_names(plan: Plan) -> list[str]:
    """Return the plan's test sets, in :func:`~cdr.study.failures.plan_sets`' order."""
    return list(dict.fromkeys(test_set for test_set, _ in plan_sets(plan)))


def arm_tests(
    plan: Plan,
    metrics: Path,
    arms: Iterable[str] | None = None,
    sets: Iterable[str] | None = None,
) -> pd.DataFrame:
    """Return one row per finished test of an arm: ``arm, set, n, seed`` and every statistic
    of :data:`cdr.common.names.STATISTICS` with its interval (the run's own, over test episodes);
    only ``arms``' tests on ``sets`` where they are given (only their files are read)."""
    frames = []
    arms = list(plan.arms() if arms is None else arms)
    for test_set in _set_names(plan) if sets is None else sets:
        for arm in arms:
            found = load_test_metrics(metrics_dir(metrics, test_set, arm))
            if not found.empty:
                frames.append(
                    found.assign(arm=arm, set=test_set).rename(
                        columns={"n_intruders": "n", "train_seed": "seed"}
                    )
                )
    if not frames:
        return pd.DataFrame(columns=["arm", "set", "n", "seed"])
    table = pd.concat(frames, ignore_index=True)
    planned = {(t.option, t.set, t.n, t.seed) for t in plan.tests.values()}
    keys = zip(table["arm"], table["set"], table["n"], table["seed"], strict=True)
    return table[[(a, s, int(n), int(seed)) in planned for a, s, n, seed in keys]]


def baseline_rows(plan: Plan, metrics: Path) -> pd.DataFrame:
    """Return one row per finished baseline test: ``policy, set, n`` and the statistics."""
    frames = []
    for test_set in _set_names(plan):
        found = load_test_metrics(baseline_metrics_dir(metrics, test_set))
        if not found.empty:
            frames.append(found.assign(set=test_set).rename(columns={"n_intruders": "n"}))
    if not frames:
        return pd.DataFrame(columns=["policy", "set", "n"])
    table = pd.concat(frames, ignore_index=True)
    return table[table["policy"].isin(plan.baselines)]


def aggregate(
    plan: Plan,
    tests: pd.DataFrame,
    leave_out: int | None = None,
    statistics: Iterable[str] = REPORTED,
) -> pd.DataFrame:
    """Return one row per (arm, set, n): each of ``statistics``' seed mean with its 95%
    stratified bootstrap interval, ``n_seeds`` and ``complete`` (every seed of the plan, less
    ``leave_out``). Each aggregate is seeded on its own, so a statistic's numbers do not depend
    on which others are asked for."""
    seeds = [s for s in plan.seeds if s != leave_out]
    rows = []
    if not tests.empty:
        kept = tests[tests["seed"].isin(seeds)]
        for (arm, test_set, n), group in kept.groupby(["arm", "set", "n"], sort=False):
            row = {"arm": arm, "set": test_set, "n": int(n), "n_seeds": len(group)}
            row["complete"] = sorted(int(s) for s in group["seed"]) == seeds
            row["n_episodes"] = group["n_episodes"].mean()
            for stat in statistics:
                first = group.iloc[0]
                own = (first[f"{stat}_ci_low"], first[f"{stat}_ci_high"])
                agg = seed_aggregate(group[stat].to_numpy(), own)
                row[stat], row[f"{stat}_ci_low"], row[f"{stat}_ci_high"] = (
                    agg.mean,
                    agg.mean_low,
                    agg.mean_high,
                )
            rows.append(row)
    return pd.DataFrame(rows, columns=None if rows else ["arm", "set", "n", "complete"])


def _row(table: pd.DataFrame, key: str, name: str, test_set: str, n: int) -> pd.Series | None:
    if table.empty:
        return None
    hit = table[(table[key] == name) & (table["set"] == test_set) & (table["n"] == n)]
    return None if hit.empty else hit.iloc[0]


def _arm(table: pd.DataFrame, arm: str, test_set: str, n: int) -> pd.Series | None:
    """Return an arm's aggregated row when every seed of it is there, else None."""
    row = _row(table, "arm", arm, test_set, n)
    return row if row is not None and row["complete"] else None


def straight_cells(
    plan: Plan, arms: pd.DataFrame, baselines: pd.DataFrame, arm: str
) -> dict[tuple[str, int], bool | None]:
    """Return ``{("safety" | "path", n): met}`` for each straight count (None: not run)."""
    cells: dict[tuple[str, int], bool | None] = {}
    factor = plan.rules.straight_target.path_factor
    for n in plan.test.straight:
        row = _arm(arms, arm, STRAIGHT, n)
        planner = _row(baselines, "policy", PLANNER, STRAIGHT, n)
        least = plan.rules.straight_target.least[n]
        cells[("safety", n)] = (
            None if row is None else bool(row["success_rate"] >= least and row["crr"] >= least)
        )
        cells[("path", n)] = (
            None
            if row is None or planner is None
            else bool(row["extra_path_pct"] <= factor * planner["extra_path_pct"])
        )
    return cells


def traffic_cells(
    plan: Plan, arms: pd.DataFrame, baselines: pd.DataFrame, arm: str
) -> dict[tuple[str, int], bool | None]:
    """Return ``{(kind, n): met}`` for each kind at the rule's counts (None: not run)."""
    cells: dict[tuple[str, int], bool | None] = {}
    for kind in plan.test.kinds:
        for n in plan.rules.traffic_target.counts:
            row = _arm(arms, arm, kind, n)
            planner = _row(baselines, "policy", PLANNER, kind, n)
            if row is None or planner is None:
                cells[(kind, n)] = None
                continue
            cells[(kind, n)] = all(
                compare_intervals(interval(row, s), interval(planner, s)) == "better"
                for s in ("success_rate", "crr")
            )
    return cells


def score(plan: Plan, arms: pd.DataFrame, arm: str, weight: float) -> float | None:
    """Return the rule ``improves``'s score of an arm (None until its straight 1-4 tests have
    every seed)."""
    rows = [_arm(arms, arm, STRAIGHT, n) for n in plan.rules.improves.counts]
    if any(r is None for r in rows):
        return None
    return sum(r["success_rate"] + weight * r["crr"] for r in rows) / len(rows)


def scored_options(plan: Plan) -> list[str]:
    """Return the built options the rule ``improves`` scores: every one but :data:`COMBINED`,
    which is the rule ``next_best``'s run, not a departure."""
    return [name for name in _built(plan)[1:] if name != COMBINED]


def option_scores(
    plan: Plan, arms: pd.DataFrame, weight: float
) -> tuple[float | None, dict[str, float | None]]:
    """Return the rule ``improves``'s scores: the base's, and each scored option's (None until
    its straight tests at the rule's counts have every seed), in the plan's order."""
    options = {name: score(plan, arms, name, weight) for name in scored_options(plan)}
    return score(plan, arms, BASE, weight), options


def improving(plan: Plan, arms: pd.DataFrame, weight: float) -> list[tuple[str, float]]:
    """Return ``(option, gain over the base's score)`` of each option that improves on the
    base (rule ``improves``), the larger gain first (ties in the plan's order); refused by
    name while the base or any option has not finished its scored tests."""
    base, scores = option_scores(plan, arms, weight)
    unfinished = [name for name, value in {BASE: base, **scores}.items() if value is None]
    if base is None or unfinished:
        raise ValueError(
            f"rule next_best: {unfinished} have not finished their straight tests at "
            f"{plan.rules.improves.counts} intruders (every seed), so which options improve is "
            "not known yet"
        )
    gains = [(name, value - base) for name, value in scores.items() if value > base]
    return sorted(gains, key=lambda g: -g[1])


def departure_overrides(params_dir: Path, option: str) -> dict[str, Any]:
    """Return what ``params/<option>.yaml`` changes: its keys but ``extends``, which must name
    the study's ``../params.yaml`` (so that every option departs from the same file)."""
    path = params_dir / "params" / f"{option}.yaml"
    data = read_yaml(path, f"option {option!r}'s params file")
    if data.pop(EXTENDS, None) != "../params.yaml":
        raise ValueError(f"{path}: an option's params must extend ../params.yaml, the study's")
    return data


#: The fields of an arm that say how it is trained and tested: every field of
#: :class:`cdr.study.ceiling.Arm` but ``built``.
ARM_FIELDS = tuple(field for field in Arm.model_fields if field != "built")


def combined_arm(plan: Plan, chosen: Iterable[str]) -> dict[str, Any]:
    """Return the arm fields the combination of ``chosen`` trains and tests with: the base's,
    with each field that a chosen option sets otherwise (a curriculum: its counts, its data,
    tests on every set); refused when two chosen options set one field apart."""
    out = {f: getattr(plan.base, f) for f in ARM_FIELDS}
    set_by: dict[str, str] = {}
    for name in chosen:
        option = plan.options[name]
        for field in ARM_FIELDS:
            value = getattr(option, field)
            if value == getattr(plan.base, field):
                continue
            if field in set_by and out[field] != value:
                raise ValueError(
                    f"rule next_best: {set_by[field]} and {name} set the arm's {field} apart "
                    f"({out[field]!r}, {value!r}); they cannot be trained as one run"
                )
            out[field], set_by[field] = value, name
    return out


def select_next_best(plan: Plan, plan_dir: Path, metrics: Path, weight: float) -> dict[str, Any]:
    """Return the rule ``next_best``'s combination: ``chosen``, ``skipped`` (with reasons),
    ``gains`` (each improving option's), ``params`` (the merged overrides, by
    :func:`cdr.study.plan.combine` over the study's params) and ``arm`` (its
    fields, :func:`combined_arm`), from the base's and the options' straight tests at the rule
    ``improves``' counts (only those files are read) and ``<plan_dir>/params/``."""
    scored = [BASE, *scored_options(plan)]
    tests = arm_tests(plan, metrics, arms=scored, sets=[STRAIGHT])
    arms = aggregate(plan, tests, statistics=("success_rate", "crr"))
    gains = improving(plan, arms, weight)
    study = read_params_data(plan_dir / "params.yaml")
    params, chosen, skipped = combine(
        ((name, departure_overrides(plan_dir, name)) for name, _ in gains),
        lambda merged: merge(study, merged),
    )
    return {
        "chosen": chosen,
        "skipped": skipped,
        "gains": {name: round(gain, 6) for name, gain in gains},
        "params": params,
        "arm": combined_arm(plan, chosen),
    }


def check_combined(plan: Plan, selection: Mapping[str, Any]) -> None:
    """Refuse, naming what to change, a plan whose :data:`COMBINED` option does not train and
    test as ``selection`` says (its arm fields, ``built``, and its ``about`` ending in ``: ``
    and the chosen options joined by `` + ``), or a selection that chose nothing."""
    if COMBINED not in plan.options:
        raise ValueError(f"rule next_best: plan.yaml has no option {COMBINED!r} to train it")
    if not selection["chosen"]:
        raise ValueError(
            "rule next_best: no option improves on the base, so there is nothing to combine: "
            f"plan.yaml's option {COMBINED!r} must not be built"
        )
    option = plan.options[COMBINED]
    wrong = [
        f"{field}: {value!r} (it has {getattr(option, field)!r})"
        for field, value in selection["arm"].items()
        if getattr(option, field) != value
    ]
    if not option.built:
        wrong.append("built: true")
    names = " + ".join(selection["chosen"])
    if not option.about.endswith(f": {names}"):
        wrong.append(f"about: ending ': {names}'")
    if wrong:
        raise ValueError(
            f"rule next_best combines {selection['chosen']}: plan.yaml's option "
            f"{COMBINED!r} must have " + "; ".join(wrong)
        )


def write_combined(plan_path: str | Path, metrics: str | Path, out: str | Path) -> list[Path]:
    """Write the rule ``next_best``'s params (``studies/ceiling/params/combined.yaml``: the
    study's ``../params.yaml`` extended by the chosen options' overrides, merged) from the plan
    at ``plan_path`` and the test metrics under ``metrics`` (``reports/ceiling/metrics``);
    return ``[out]``. Refused, with nothing written, while a scored option has not finished,
    when the base's or a scored option's runs flew another observation than their params give
    (:func:`miscast_arms`), or when the plan's :data:`COMBINED` option does not match the
    selection (:func:`check_combined`)."""
    plan_path, out = Path(plan_path), Path(out)
    plan = load_plan(plan_path)
    weight = load_params(plan_path.parent / "params.yaml").tune.tie_break_weight
    scored = {BASE, *scored_options(plan)}
    flown = arm_observations(plan, plan_path.parent / "runs")
    miscast = miscast_arms(plan, plan_path.parent, {a: flown[a] for a in scored if a in flown})
    if miscast:
        raise ValueError(f"rule next_best: {_miscast_text(plan, miscast)}")
    selection = select_next_best(plan, plan_path.parent, Path(metrics), weight)
    check_combined(plan, selection)
    gains = ", ".join(f"{n} +{g:.4f}" for n, g in selection["gains"].items())
    skipped = "; ".join(f"{n}: {why}" for n, why in selection["skipped"].items()) or "none"
    header = (
        "# The rule next_best's combined run (studies/ceiling/plan.yaml, option `combined`):\n"
        "# written by `cdr ceiling select` from the options' tests. Generated; do not edit.\n"
        f"# Improving options, by gain in score over the base: {gains or 'none'}.\n"
        f"# Combined, the larger gain first: {' + '.join(selection['chosen']) or 'none'}. "
        f"Left out: {skipped}.\n"
    )
    body = yaml.safe_dump({EXTENDS: "../params.yaml", **selection["params"]}, sort_keys=False)
    write_text(out, header + body)
    return [out]


def fragile_cells(
    plan: Plan, tests: pd.DataFrame, baselines: pd.DataFrame, arm: str, full: Mapping
) -> set[tuple[str, int]]:
    """Return the cells of ``full`` (straight and traffic, met or not) that any one left-out
    seed changes (plan.yaml's ``stability``)."""
    fragile = set()
    if len(plan.seeds) < 2:
        return fragile
    # Only this arm's cells are recomputed, so only its tests are aggregated (each aggregate is
    # seeded per call: the other arms' rows never changed this arm's numbers).
    mine = tests[tests["arm"] == arm]
    for seed in plan.seeds:
        arms = aggregate(plan, mine, leave_out=seed, statistics=CELL_STATISTICS)
        again = {
            **straight_cells(plan, arms, baselines, arm),
            **traffic_cells(plan, arms, baselines, arm),
        }
        fragile |= {c for c, met in full.items() if met is not None and again.get(c) != met}
    return fragile


def _rule(plan: Plan, name: str) -> str:
    return rule_text(getattr(plan.rules, name))


def _cell(met: bool | None, fragile: bool) -> str:
    if met is None:
        return "not run"
    return (MET if met else NOT_MET) + (" (fragile)" if fragile else "")


def _count(cells: Mapping[tuple[str, int], bool | None]) -> str:
    judged = [m for m in cells.values() if m is not None]
    if not judged:
        return "not run"
    return f"{sum(judged)} of {len(cells)}" + (
        "" if len(judged) == len(cells) else f" ({len(cells) - len(judged)} not run)"
    )


def _built(plan: Plan) -> list[str]:
    return [name for name, arm in plan.arms().items() if arm.built]


def targets_section(
    plan: Plan,
    tests: pd.DataFrame,
    arms: pd.DataFrame,
    baselines: pd.DataFrame,
    decisions: Mapping[str, bool | None] | None = None,
    observations: Mapping[str, str | None] | None = None,
) -> str:
    """Return the summary of the targets per arm, then each target's cells; ``decisions`` are
    the decision-time cells by observation (:func:`decision_cell`), ``observations`` each
    arm's (:func:`arm_observations`; an arm absent or None has no decision-time cell yet)."""
    decisions, observations = decisions or {}, observations or {}
    summary, straight, traffic = [], [], []
    rule = plan.rules.straight_target
    header = ["Arm", "Intruders", "Success", "CRR", "At least", "Safety", "Extra path %",
              f"{rule.path_factor:g} x planner's", "Path"]  # fmt: skip
    for arm in _built(plan):
        s_cells = straight_cells(plan, arms, baselines, arm)
        t_cells = traffic_cells(plan, arms, baselines, arm)
        fragile = fragile_cells(plan, tests, baselines, arm, {**s_cells, **t_cells})
        n_fragile = len(fragile)
        observation = observations.get(arm)
        decision = _cell(decisions.get(observation) if observation else None, False)
        network = f" (`{observation}`)" if observation else ""
        summary.append(
            [f"`{arm}`", _count(s_cells), _count(t_cells), decision + network, str(n_fragile)]
        )
        for n in plan.test.straight:
            row = _arm(arms, arm, STRAIGHT, n)
            planner = _row(baselines, "policy", PLANNER, STRAIGHT, n)
            straight.append(
                [
                    f"`{arm}`",
                    str(n),
                    row_text(row, "success_rate") if row is not None else "",
                    row_text(row, "crr") if row is not None else "",
                    f"{rule.least[n]:.2f}",
                    _cell(s_cells[("safety", n)], ("safety", n) in fragile),
                    fmt(row["extra_path_pct"], 1) if row is not None else "",
                    "" if planner is None else fmt(rule.path_factor * planner["extra_path_pct"], 1),
                    _cell(s_cells[("path", n)], ("path", n) in fragile),
                ]
            )
        for (kind, n), met in t_cells.items():
            row = _arm(arms, arm, kind, n)
            planner = _row(baselines, "policy", PLANNER, kind, n)
            pair = [
                f"{row_text(row, s)} vs {row_text(planner, s)}"
                if row is not None and planner is not None
                else ""
                for s in ("success_rate", "crr")
            ]
            cell = _cell(met, (kind, n) in fragile)
            traffic.append([f"`{arm}`", f"`{kind}`", str(n), *pair, cell])
    parts = [
        "## The targets",
        "",
        "Cells met per arm (the plan's `straight_target` and `traffic_target`), and the "
        "`decision_time` cell of the network the arm flies, named by the observation that "
        "feeds it ([Decision time](#decision-time)). A cell is fragile when leaving any one "
        "seed out changes it (`stability`; it does not apply to the decision time, one run's "
        "timing).",
        "",
        markdown_table(
            [
                "Arm",
                f"Straight ({2 * len(rule.least)})",
                f"Traffic ({len(plan.test.kinds) * len(plan.rules.traffic_target.counts)})",
                "Decision time",
                "Fragile cells",
            ],
            summary,
        ),
        "",
        "### Straight, exactly seen traffic",
        "",
        _rule(plan, "straight_target"),
        "",
        markdown_table(header, straight),
        "",
        "### Manoeuvring and noisy traffic",
        "",
        _rule(plan, "traffic_target"),
        "",
        markdown_table(
            ["Arm", "Kind", "Intruders", "Success vs planner", "CRR vs planner", "Cell"], traffic
        ),
    ]
    return "\n".join(parts)


def improves_section(plan: Plan, arms: pd.DataFrame, baselines: pd.DataFrame, weight: float) -> str:
    """Return the rule ``improves``'s table and the rule ``next_best``'s state: which options
    combine, and whether the combined run meets more cells than the base."""
    base, scores = option_scores(plan, arms, weight)
    rows, improving_names = [], []
    for arm, mine in scores.items():
        if mine is None or base is None:
            verdict = "not run"
        else:
            verdict = "**improves**" if mine > base else "does not improve"
            if mine > base:
                improving_names.append(arm)
        rows.append([f"`{arm}`", fmt(mine, 4), fmt(base, 4), verdict])
    parts = [
        "## Which options improve on the base",
        "",
        _rule(plan, "improves"),
        "",
        markdown_table(["Option", "Score", "Base's score", "Verdict"], rows),
        "",
        _rule(plan, "next_best"),
        "",
        next_best_text(plan, arms, baselines, improving_names),
    ]
    return "\n".join(parts)


def _met(plan: Plan, arms: pd.DataFrame, baselines: pd.DataFrame, arm: str) -> list[bool | None]:
    """Return every straight and traffic cell of ``arm`` (None: not run)."""
    return [
        *straight_cells(plan, arms, baselines, arm).values(),
        *traffic_cells(plan, arms, baselines, arm).values(),
    ]


def next_best_text(
    plan: Plan, arms: pd.DataFrame, baselines: pd.DataFrame, improving_names: list[str]
) -> str:
    """Return the rule ``next_best``'s state in words: the options that improve, the combined
    run's cells against the base's (every cell but the decision time, which the combined run
    shares with the base while it flies the base's network), and the verdict."""
    listed = ", ".join(f"`{a}`" for a in improving_names) or "none"
    unbuilt = [f"`{n}`" for n, a in plan.options.items() if not a.built]
    waiting = (
        f" Options not built yet, which the combination cannot hold: {', '.join(unbuilt)}."
        if unbuilt
        else ""
    )
    option = plan.options.get(COMBINED)
    if option is None or not option.built:
        return f"Improving so far: {listed}. The combined run is not built yet.{waiting}"
    text = (
        f"Improving: {listed}. The combined run, `{COMBINED}`: {option.about} "
        f"(`studies/ceiling/params/{COMBINED}.yaml`, written by `cdr ceiling select`).{waiting}"
    )
    mine, theirs = _met(plan, arms, baselines, COMBINED), _met(plan, arms, baselines, BASE)
    if any(m is None for m in mine + theirs):
        return text + " Its cells are not all judged yet: no verdict."
    met, base_met = sum(bool(m) for m in mine), sum(bool(m) for m in theirs)
    verdict = (
        f"it meets {met} of {len(mine)} cells against the base's {base_met}, so it **replaces "
        f"`{plan.base.preset}`** as the best preset (`cdr train --preset {plan.base.preset} "
        f"--params studies/ceiling/params/{COMBINED}.yaml`)"
        if met > base_met
        else f"it meets {met} of {len(mine)} cells against the base's {base_met}, so it does "
        f"not replace `{plan.base.preset}`: no option meets more cells combined"
    )
    return f"{text} Verdict: {verdict}."


def load_decision_time(path: Path) -> dict | None:
    """Return ``cdr bench decision``'s record at ``path`` (None where absent: not run);
    ValueError naming a file that is not one."""
    if not path.exists():
        return None
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
        lacking = {k for r in record["results"] for k in DECISION_KEYS if k not in r}
        lacking |= {k for k in RECORD_KEYS if k not in record}
    except (json.JSONDecodeError, KeyError, TypeError) as err:
        raise ValueError(f"{path}: not a record of `cdr bench decision --out` ({err})") from err
    if lacking:
        raise ValueError(f"{path}: a decision-time record without {sorted(lacking)}")
    return record


def load_decision_times(folder: Path) -> dict[str, dict]:
    """Return the stage ``decision_time``'s records in ``folder`` (:func:`load_decision_time`),
    by the observation that feeds each timed network, which names its file
    (``<observation>.json``); ValueError naming a file whose record is of another observation.
    None are there before the stage has run."""
    records = {}
    for path in sorted(folder.glob("*.json")) if folder.is_dir() else []:
        record = load_decision_time(path)
        if record["observation"] != path.stem:
            raise ValueError(
                f"{path}: the record of a network on {record['observation']!r}, not on "
                f"{path.stem!r} as its name says"
            )
        records[path.stem] = record
    return records


def arm_observations(plan: Plan, runs: Path) -> dict[str, set[str]]:
    """Return the observations each built arm's runs flew, from their ``run.json`` (empty:
    none of its runs has finished; more than one: some were run before a change of what the
    arm flies, :func:`miscast_arms`)."""
    seen: dict[str, set[str]] = {arm: set() for arm in _built(plan)}
    for run in plan.runs.values():
        path = run_dir(runs, run) / RUN_INFO
        if path.is_file():
            try:
                seen[run.option].add(json.loads(path.read_text(encoding="utf-8"))["observation"])
            except (json.JSONDecodeError, KeyError, TypeError) as err:
                raise ValueError(f"{path}: not a run's record of its observation ({err})") from err
    return seen


def miscast_arms(
    plan: Plan, plan_dir: Path, flown: Mapping[str, set[str]]
) -> dict[str, tuple[str, str]]:
    """Return each arm some of whose runs flew another observation than its params give it:
    ``{arm: (what they flew, joined by ", ", given)}``.

    ``flown``: :func:`arm_observations`. What an arm is given is its ``params/<arm>.yaml`` as
    ``cdr train --preset <the base's preset>`` reads it (the ``best`` preset's merge,
    :func:`cdr.agents.presets.best_params`, its file read from the working directory, as
    ``cdr train`` reads it). Until session 31 that merge overwrote the ``attention`` option's
    ``ssd_set`` with the preset's ``ssd``, unseen for a whole sitting; such an arm's runs are
    not the arm's, and the report leaves them out, named, until they are rerun."""
    from cdr.agents.presets import best_params

    out: dict[str, tuple[str, str]] = {}
    for arm, observations in flown.items():
        if not observations:
            continue
        params = load_params(plan_dir / "params" / f"{arm}.yaml")
        if plan.base.preset == "best":
            params = best_params(params, params.train.best_preset, "cnn")
        given = params.train.observation_of("cnn")
        if observations != {given}:
            out[arm] = (", ".join(f"`{o}`" for o in sorted(observations)), given)
    return out


def _miscast_text(plan: Plan, miscast: Mapping[str, tuple[str, str]]) -> str:
    """Return the report's line on the arms :func:`miscast_arms` found."""
    arms = "; ".join(
        f"`{arm}` (its runs flew {flown}, but `params/{arm}.yaml` with the "
        f"`{plan.base.preset}` preset gives `{given}`)"
        for arm, (flown, given) in miscast.items()
    )
    return (
        f"**Left out until rerun, their runs not being the arm's:** {arms}. Their tests and "
        "failure counts are counted nowhere below; rerun their train stages (`dvc repro`)."
    )


def decision_cell(plan: Plan, record: Mapping | None) -> bool | None:
    """Return the decision-time cell: the policy's median at the rule's last count at most
    ``growth`` times its median at the first, and below the planner's at the last; None when
    a median is missing (not run)."""
    if record is None:
        return None
    rule = plan.rules.decision_time
    first, last = rule.counts[0], rule.counts[-1]

    def median(learned: bool, n: int, name: str | None = None) -> float | None:
        hits = [r["median_ms"] for r in record["results"] if r["learned"] == learned
                and r["n_intruders"] == n and (name is None or r["policy"] == name)]  # fmt: skip
        return hits[0] if len(hits) == 1 else None

    at_first, at_last = median(True, first), median(True, last)
    planner = median(False, last, PLANNER)
    if at_first is None or at_last is None or planner is None:
        return None
    return at_last <= rule.growth * at_first and at_last < planner


def decision_section(
    plan: Plan, records: Mapping[str, Mapping], observations: Mapping[str, str | None]
) -> str:
    """Return the decision-time rule, then per network (by observation: every one an arm flies
    or a record holds) its cell and its measurements."""
    parts = ["## Decision time", "", _rule(plan, "decision_time")]
    flown = {o for o in observations.values() if o is not None}
    for observation in sorted(flown | set(records)):
        flyers = _listing(a for a, o in observations.items() if o == observation) or "none yet"
        parts += ["", f"### `{observation}`", "", f"Arms that fly it: {flyers}.", ""]
        record = records.get(observation)
        if record is None:
            parts.append(not_run(f"the stage `decision_time@{observation}` has not run"))
            continue
        parts += [decision_text(plan, record), "", decision_table(record)]
    if not flown and not records:
        parts += ["", not_run("no run has finished and the stage `decision_time` has not run")]
    return "\n".join(parts)


def decision_text(plan: Plan, record: Mapping) -> str:
    """Return one network's decision-time cell and how it was measured."""
    return (
        f"Cell: **{_cell(decision_cell(plan, record), False)}**. Measured on {record['cpu']} "
        f"({record['cores']} cores, {record['torch_threads']} torch thread(s)), up to "
        f"{record['episodes']} test scenarios per count, each policy flying the same ones to the "
        f"end; the learned policy is `{record['model']}` on its `{record['observation']}` "
        "observation (every arm on this observation flies the same network, so one run's "
        "timing stands for all). Its decision is the network's forward pass plus the "
        "environment step that builds its next observation (the step's kinematics count "
        "against it); a geometric policy's is its `act` on the traffic picture. Absolute times "
        "are this machine's."
    )


def decision_table(record: Mapping) -> str:
    """Return one decision-time record's measurements, the learned policy first."""
    rows = [
        [
            f"`{r['policy']}`",
            str(r["n_intruders"]),
            str(r["episodes"]),
            f"{r['decisions']:,}",
            f"{r['median_ms']:.3f}",
            f"{r['p90_ms']:.3f}",
            "–" if r["network_ms"] is None else f"{r['network_ms']:.3f}",
            "–" if r["observation_ms"] is None else f"{r['observation_ms']:.3f}",
        ]
        for r in sorted(
            record["results"], key=lambda r: (not r["learned"], r["policy"], r["n_intruders"])
        )
    ]
    header = ["Policy", "Intruders", "Scenarios", "Decisions", "Median ms", "p90 ms",
              "Network ms", "Observation + step ms"]  # fmt: skip
    return markdown_table(header, rows)


def wilson(failures: int, episodes: int) -> tuple[float, float, float]:
    """Return the failure rate with its Wilson score interval at the reports' confidence
    (NaN for no episodes)."""
    if episodes == 0:
        return (float("nan"),) * 3
    ci = binomtest(failures, episodes).proportion_ci(confidence_level=CONFIDENCE, method="wilson")
    return failures / episodes, float(ci.low), float(ci.high)


def one_sided(counts: Mapping[str, Mapping[str, int]]) -> str | None:
    """Return the side (``left`` or ``right``) whose crossing failure rate's Wilson interval
    lies entirely above the other's, or None (the plan's failures rule)."""
    left, right = (wilson(counts[c]["failures"], counts[c]["episodes"]) for c in CROSSING)
    if left[1] > right[2]:
        return "left"
    if right[1] > left[2]:
        return "right"
    return None


def _policy_label(name: str) -> str:
    """Return a failures table's row label: ``base/cnn_4_s0`` as ```base` cnn_4_s0``, a
    baseline (``baselines/planner``) as ```planner```."""
    group, _, run = name.partition("/")
    return f"`{run}`" if group == BASELINES_GROUP else f"`{group}` {run}"


def failures_section(
    plan: Plan, failures: Mapping[str, Mapping[str, Mapping]], left_out: Iterable[str] = ()
) -> str:
    """Return the failure rates by encounter class of every policy on every set (the plan's
    failures rule), from ``cdr ceiling failures``' counts: one row per run (each seed's
    network is a policy of its own) and per baseline, in the plan's order; the runs of the
    arms ``left_out`` (:func:`miscast_arms`) are not shown."""
    left_out = set(left_out)
    parts = [
        "## Failures by encounter class",
        "",
        _rule(plan, "failures"),
        "",
        "How it is built ([cdr.study.encounter_classes]"
        "(../../src/cdr/study/encounter_classes.py), [cdr.study.failures]"
        "(../../src/cdr/study/failures.py)): the class is taken on a replay of the scenario "
        "flown `direct`. A nominal conflict that replay "
        "never detects (with noise, or a loss of separation that begins and ends between two "
        "decisions) is classed `not detected`, a case and a name added with the "
        "implementation, after the rule. Each cell is the failure rate (not a success) of the "
        f"episodes of that class with its {CONFIDENCE:.0%} Wilson interval; each run (one "
        "seed) is a row, and `One-sided` names the side whose crossing failures' interval "
        "lies entirely above the other side's. Each scenario's class and angles: "
        "[encounters/](encounters/); each test's counts: [counts/](counts/).",
    ]
    if not failures:
        return "\n".join([*parts, "", not_run("`cdr ceiling failures` has not run")])
    for test_set, n in plan_sets(plan):
        entry = failures.get(test_set, {}).get(str(n))
        title = f"### `{test_set}`, {intruders(n)}"
        if entry is None:
            parts += ["", title, "", not_run("this set has not been classed")]
            continue
        classes = [c for c in CLASSES if entry["classes"][c] or c in ENCOUNTER_CLASSES]
        header = ["Policy", *(f"{c} ({entry['classes'][c]})" for c in classes), "One-sided"]
        rows = [
            [
                _policy_label(name),
                *(fmt_ci(*wilson(table[c]["failures"], table[c]["episodes"])) for c in classes),
                one_sided(table) or "no",
            ]
            for name, table in entry["policies"].items()
            if name.partition("/")[0] not in left_out
        ]
        body = markdown_table(header, rows) if rows else not_run("no test of this set")
        parts += ["", title, "", body]
    return "\n".join(parts)


def results_section(plan: Plan, arms: pd.DataFrame, baselines: pd.DataFrame) -> str:
    """Return one table per set and count: every built arm (with the seeds finished), then
    every baseline."""
    parts = [
        "## Results",
        "",
        "Each arm: the mean over its seeds with the 95% stratified bootstrap interval (rliable);"
        " each baseline: its rate with the 95% bootstrap interval over the test episodes. Every"
        f" test flies all {plan.test.scenarios:,} scenarios of its set. An arm's row at a count"
        " it does not train on comes from the runs of its largest training count (dense: 8).",
    ]
    for test_set, n in plan_sets(plan):
        rows = []
        for arm in _built(plan):
            row = _row(arms, "arm", arm, test_set, n)
            if row is None:
                rows.append([f"`{arm}`", "not run"] + [""] * len(TABLE_COLUMNS))
                continue
            seeds = str(int(row["n_seeds"]))
            rows.append([f"`{arm}`", seeds, *(row_text(row, s) for s, _ in TABLE_COLUMNS)])
        for policy in plan.baselines:
            row = _row(baselines, "policy", policy, test_set, n)
            cells = (
                [row_text(row, s) for s, _ in TABLE_COLUMNS]
                if row is not None
                else ["not run"] + [""] * (len(TABLE_COLUMNS) - 1)
            )
            rows.append([f"`{policy}`", "–", *cells])
        header = ["Policy", "Seeds", *(name for _, name in TABLE_COLUMNS)]
        title = f"`{test_set}`, {intruders(n)}"
        parts += ["", f"### {title}", "", markdown_table(header, rows)]
    return "\n".join(parts)


def _listing(items: Iterable[str]) -> str:
    return ", ".join(f"`{i}`" for i in items)


def render(plan: Plan, tests: pd.DataFrame, baselines: pd.DataFrame, runs: Path,
           weight: float, failures: Mapping | None = None,
           decisions: Mapping[str, Mapping] | None = None) -> str:  # fmt: skip
    """Return the report's markdown; ``failures`` is :func:`cdr.study.failures.load_failures`'
    and ``decisions`` :func:`load_decision_times`' (none: not run)."""
    decisions = decisions or {}
    observations = arm_observations(plan, runs)
    miscast = miscast_arms(plan, runs.parent, observations)
    tests = tests[~tests["arm"].isin(list(miscast))]
    observations = {a: None if a in miscast else next(iter(o), None)
                    for a, o in observations.items()}  # fmt: skip
    arms = aggregate(plan, tests)
    cells = {o: decision_cell(plan, r) for o, r in decisions.items()}
    done, seconds = training_seconds(run_dir(runs, r) / SUMMARY for r in plan.runs.values())
    n_baseline_tests = (len(plan.straight_baselines) * len(plan.test.straight)) + len(
        plan.traffic_baselines
    ) * len(plan.test.kind_intruders)
    built = _built(plan)
    options = [
        f"- `{name}`{'' if spec.built else ' (not built yet)'}: {spec.about}."
        for name, spec in plan.options.items()
    ]
    head = [
        "# The ceiling ablation: a learned resolver as safe as the planner, and safer where "
        "traffic does not fly straight",
        "",
        "Generated by `cdr ceiling report` from `studies/ceiling/plan.yaml` and the finished "
        "runs (`cdr repro studies/ceiling/dvc.yaml`); do not edit. The plan, its rules and its "
        "arms: [docs/traffic.md](../../docs/traffic.md#the-ceiling-ablation-its-rules-fixed-"
        "first). The rules were committed before any run.",
        "",
        f"The base: the ablation's `{plan.base.preset}`; {plan.base.train}; {plan.base.test}. "
        "The options, one departure at a time:",
        "",
        *options,
        "",
        f"Arms with stages: {_listing(built)}. Runs finished: {done} of {len(plan.runs)} "
        f"(training time {fmt_duration(seconds)}, the runs' own, summed); tests: "
        f"{len(tests)} of {len(plan.tests)}; baseline tests: {len(baselines)} of "
        f"{n_baseline_tests}.",
        *(["", _miscast_text(plan, miscast)] if miscast else []),
    ]
    sections = [
        "\n".join(head),
        targets_section(plan, tests, arms, baselines, cells, observations),
        improves_section(plan, arms, baselines, weight),
        decision_section(plan, decisions, observations),
        results_section(plan, arms, baselines),
        failures_section(plan, failures or {}, left_out=miscast),
    ]
    return "\n\n".join(sections) + "\n"


def write_report(plan_path: str | Path, out: str | Path) -> list[Path]:
    """Write the ceiling ablation's report to ``out`` from the plan at ``plan_path``; return
    ``[out]``. The runs are read from ``<plan folder>/runs``, the test metrics from ``<out
    folder>/metrics``, the score's weight from ``<plan folder>/params.yaml``
    (``tune.tie_break_weight``)."""
    plan_path, out = Path(plan_path), Path(out)
    plan = load_plan(plan_path)
    weight = load_params(plan_path.parent / "params.yaml").tune.tie_break_weight
    metrics = out.parent / "metrics"
    tests, baselines = arm_tests(plan, metrics), baseline_rows(plan, metrics)
    failures = load_failures(out.parent / "failures.json")
    decisions = load_decision_times(out.parent / "decision_time")
    text = render(plan, tests, baselines, plan_path.parent / "runs", weight, failures, decisions)
    write_text(out, text)
    return [out]
