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
* ``stability``: every cell recomputed with each seed left out; one that changes is fragile.

A cell whose tests have not all finished (every seed) is "not run"; the rules not built yet
(the decision time, the failures by encounter class, the combined ``best``) say so. Like the
other reports it is deterministic: the same files give the same bytes.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path

import pandas as pd

from cdr.common.atomic import write_text
from cdr.common.config import load_params
from cdr.common.names import STATISTICS, SUMMARY
from cdr.outputs.aggregates import seed_aggregate
from cdr.outputs.results import load_test_metrics
from cdr.study.ceiling import (
    STRAIGHT,
    Plan,
    baseline_metrics_dir,
    load_plan,
    metrics_dir,
    run_dir,
)
from cdr.study.report.claims import compare_intervals, interval
from cdr.study.report.plans import rule_text, training_seconds
from cdr.study.report.text import fmt, fmt_duration, intruders, markdown_table, not_run, row_text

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
#: What a cell's state reads as in the tables.
MET, NOT_MET = "met", "not met"


def arm_tests(plan: Plan, metrics: Path) -> pd.DataFrame:
    """Return one row per finished test of an arm: ``arm, set, n, seed`` and every statistic
    of :data:`STATISTICS` with its interval (the run's own, over test episodes)."""
    frames = []
    sets = [STRAIGHT, *plan.test.kinds]
    for test_set in sets:
        for arm in plan.arms():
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
    for test_set in [STRAIGHT, *plan.test.kinds]:
        found = load_test_metrics(baseline_metrics_dir(metrics, test_set))
        if not found.empty:
            frames.append(found.assign(set=test_set).rename(columns={"n_intruders": "n"}))
    if not frames:
        return pd.DataFrame(columns=["policy", "set", "n"])
    table = pd.concat(frames, ignore_index=True)
    return table[table["policy"].isin(plan.baselines)]


def aggregate(plan: Plan, tests: pd.DataFrame, leave_out: int | None = None) -> pd.DataFrame:
    """Return one row per (arm, set, n): each statistic's seed mean with its 95% stratified
    bootstrap interval, ``n_seeds`` and ``complete`` (every seed of the plan, less
    ``leave_out``)."""
    seeds = [s for s in plan.seeds if s != leave_out]
    rows = []
    if not tests.empty:
        kept = tests[tests["seed"].isin(seeds)]
        for (arm, test_set, n), group in kept.groupby(["arm", "set", "n"], sort=False):
            row = {"arm": arm, "set": test_set, "n": int(n), "n_seeds": len(group)}
            row["complete"] = sorted(int(s) for s in group["seed"]) == seeds
            row["n_episodes"] = group["n_episodes"].mean()
            for stat in STATISTICS:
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


def fragile_cells(
    plan: Plan, tests: pd.DataFrame, baselines: pd.DataFrame, arm: str, full: Mapping
) -> set[tuple[str, int]]:
    """Return the cells of ``full`` (straight and traffic, met or not) that any one left-out
    seed changes (plan.yaml's ``stability``)."""
    fragile = set()
    if len(plan.seeds) < 2:
        return fragile
    for seed in plan.seeds:
        arms = aggregate(plan, tests, leave_out=seed)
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
    plan: Plan, tests: pd.DataFrame, arms: pd.DataFrame, baselines: pd.DataFrame
) -> str:
    """Return the summary of the targets per arm, then each target's cells."""
    summary, straight, traffic = [], [], []
    rule = plan.rules.straight_target
    header = ["Arm", "Intruders", "Success", "CRR", "At least", "Safety", "Extra path %",
              f"{rule.path_factor:g} x planner's", "Path"]  # fmt: skip
    for arm in _built(plan):
        s_cells = straight_cells(plan, arms, baselines, arm)
        t_cells = traffic_cells(plan, arms, baselines, arm)
        fragile = fragile_cells(plan, tests, baselines, arm, {**s_cells, **t_cells})
        n_fragile = len(fragile)
        summary.append([f"`{arm}`", _count(s_cells), _count(t_cells), str(n_fragile)])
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
        "Cells met per arm (the plan's `straight_target` and `traffic_target`; "
        "`decision_time`'s one cell is not measured yet). A cell is fragile when leaving any "
        "one seed out changes it (`stability`).",
        "",
        markdown_table(
            [
                "Arm",
                f"Straight ({2 * len(rule.least)})",
                f"Traffic ({len(plan.test.kinds) * len(plan.rules.traffic_target.counts)})",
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


def improves_section(plan: Plan, arms: pd.DataFrame, weight: float) -> str:
    """Return the rule ``improves``'s table and the rule ``next_best``'s state."""
    base = score(plan, arms, "base", weight)
    rows, improving = [], []
    for arm in _built(plan)[1:]:
        mine = score(plan, arms, arm, weight)
        if mine is None or base is None:
            verdict = "not run"
        else:
            verdict = "**improves**" if mine > base else "does not improve"
            if mine > base:
                improving.append(arm)
        rows.append([f"`{arm}`", fmt(mine, 4), fmt(base, 4), verdict])
    unbuilt = [f"`{n}`" for n, a in plan.options.items() if not a.built]
    parts = [
        "## Which options improve on the base",
        "",
        _rule(plan, "improves"),
        "",
        markdown_table(["Option", "Score", "Base's score", "Verdict"], rows),
        "",
        _rule(plan, "next_best"),
        "",
        "Improving so far: " + (", ".join(f"`{a}`" for a in improving) or "none") + ". "
        "The combined `best` is not run yet: it waits for the options not built ("
        + ", ".join(unbuilt)
        + ").",
    ]
    return "\n".join(parts)


def not_built_section(plan: Plan) -> str:
    """Return the rules whose measurements are not built yet, each with its text."""
    return "\n".join(
        [
            "## Not measured yet",
            "",
            "### Decision time",
            "",
            _rule(plan, "decision_time"),
            "",
            not_run("needs the `cdr bench` measurement of the policies and the planner"),
            "",
            "### Failures by encounter class",
            "",
            _rule(plan, "failures"),
            "",
            "The failures table (collision, LoS, timeout and out of bounds with their intervals)"
            " is in the results below. "
            + not_run(
                "the breakdown by encounter class needs each scenario's class at its first "
                "detection; the per-episode tables it reads are in studies/ceiling/episodes"
            ),
        ]
    )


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
    for test_set in [STRAIGHT, *plan.test.kinds]:
        counts = plan.test.straight if test_set == STRAIGHT else plan.test.kind_intruders
        for n in counts:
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
           weight: float) -> str:  # fmt: skip
    """Return the report's markdown."""
    arms = aggregate(plan, tests)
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
    ]
    sections = [
        "\n".join(head),
        targets_section(plan, tests, arms, baselines),
        improves_section(plan, arms, weight),
        not_built_section(plan),
        results_section(plan, arms, baselines),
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
    text = render(plan, tests, baselines, plan_path.parent / "runs", weight)
    write_text(out, text)
    return [out]
