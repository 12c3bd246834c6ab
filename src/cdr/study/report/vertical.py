"""``reports/vertical/README.md``: what altitude-corrective actions add (issue 24, part 4).

Everything is read from the plan (``studies/vertical/plan.yaml``: the agents, the action sets,
the baselines, the rules, the matrices; :mod:`cdr.study.vertical`), the runs' summaries
(``<plan folder>/runs/<agent>/<action set>/``) and the test metrics (``<report
folder>/metrics/<agent>/<action set>/`` and ``<report folder>/metrics/baselines/<action
set>/``). Each agent's runs are aggregated over seeds as every other report does
(:func:`cdr.outputs.aggregates.own_test_results`: the 95% stratified bootstrap interval of the
mean over seeds), a baseline keeps its episode-bootstrap interval, and the plan's rules are
applied with the main report's interval comparison
(:func:`cdr.study.report.claims.compare_intervals`). A run not finished shows as not run; a
verdict that needs it says so. Like the other reports it is deterministic: the same files give
the same bytes.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import pandas as pd

from cdr.common.atomic import write_text
from cdr.common.names import STATISTICS, STATISTICS_3D, SUMMARY
from cdr.outputs.aggregates import own_test_results
from cdr.outputs.results import list_figures, load_test_metrics
from cdr.study.report.claims import Comparison, compare_intervals, interval
from cdr.study.report.plans import rule_text, training_seconds
from cdr.study.report.render import compared
from cdr.study.report.text import fmt_duration, intruders, markdown_table, not_run, row_text
from cdr.study.vertical import (
    Plan,
    baseline_metrics_dir,
    load_plan,
    metrics_dir,
    run_dir,
)

#: Every statistic a 3-D evaluation writes: the judged ones and the described ones among them.
ALL_STATISTICS = (*STATISTICS, *STATISTICS_3D)
#: The columns of the results tables, with their headings.
TABLE_COLUMNS = (
    ("success_rate", "Success"),
    ("crr", "CRR"),
    ("los_per_episode", "LoS / episode"),
    ("extra_path_pct", "Extra path %"),
    ("vertical_changes_per_episode", "Level changes / episode"),
    ("off_level_rate", "Off level at the end"),
)
#: Each rule's heading.
RULE_TITLES = {
    "adds": "What the altitude actions change",
    "answer": "The answer",
    "against_rules": "Against the geometric rules",
    "use": "How the altitude is used",
}
#: The answer's three outcomes (plan.yaml's rule ``answer``).
ADD, COST, MIXED = "add", "cost", "not consistent"


def results(plan: Plan, metrics: Path) -> pd.DataFrame:
    """Return one row per (policy, action set, intruder count) of every finished test.

    ``policy`` is the agent's name (``best``, ``cnn``) or the baseline's; ``learned`` says
    which; every statistic of :data:`ALL_STATISTICS` with its interval (:func:`own_test_results`:
    an agent's over seeds, a baseline's over episodes), and ``n_seeds``.
    """
    frames = []
    for actions in plan.action_sets:
        for agent in plan.agents:
            tests = load_test_metrics(metrics_dir(metrics, agent, actions), ALL_STATISTICS)
            own = own_test_results(tests, statistics=ALL_STATISTICS)
            frames.append(own.assign(policy=agent, actions=actions, learned=True))
        tests = load_test_metrics(baseline_metrics_dir(metrics, actions), ALL_STATISTICS)
        own = own_test_results(tests, statistics=ALL_STATISTICS)
        frames.append(own.assign(actions=actions, learned=False))
    frames = [f for f in frames if not f.empty]
    if not frames:
        return pd.DataFrame(columns=["policy", "actions", "k", "learned", "n_seeds"])
    return pd.concat(frames, ignore_index=True)


def _row(table: pd.DataFrame, policy: str, actions: str, k: int) -> pd.Series | None:
    hit = table[(table["policy"] == policy) & (table["actions"] == actions) & (table["k"] == k)]
    return None if hit.empty else hit.iloc[0]


def _complete(plan: Plan, row: pd.Series | None) -> bool:
    """Return whether ``row`` is there with all its seeds (a baseline's: there)."""
    return row is not None and (not row["learned"] or row["n_seeds"] == len(plan.seeds))


def adds(plan: Plan, table: pd.DataFrame) -> dict[tuple[str, str, int, str], Comparison]:
    """Return ``{(policy, action set, k, statistic): verdict}``: each action set other than the
    reference against the reference, for every policy flown with both at ``k`` with all its
    seeds (plan.yaml's rule ``adds``)."""
    out: dict[tuple[str, str, int, str], Comparison] = {}
    for policy in dict.fromkeys(table["policy"]):
        for actions in plan.others():
            for k in plan.intruders:
                other = _row(table, policy, actions, k)
                ref = _row(table, policy, plan.reference, k)
                if not (_complete(plan, other) and _complete(plan, ref)):
                    continue
                for stat, spec in plan.statistics.items():
                    out[(policy, actions, k, stat)] = compare_intervals(
                        interval(other, stat), interval(ref, stat), not spec.lower
                    )
    return out


def answer(plan: Plan, verdicts: Mapping[tuple[str, str, int, str], Comparison], agent: str,
           actions: str) -> str | None:  # fmt: skip
    """Return the rule ``answer``'s outcome for ``agent`` with ``actions`` (:data:`ADD`,
    :data:`COST`, :data:`MIXED`), or None until every intruder count has its verdicts."""
    per_count = []
    for k in plan.intruders:
        found = [verdicts.get((agent, actions, k, s)) for s in ("success_rate", "crr")]
        if None in found:
            return None
        per_count.append(found)
    better = sum("better" in found for found in per_count)
    worse = sum("worse" in found for found in per_count)
    if better >= 2 and worse == 0:
        return ADD
    if worse >= 2 and better == 0:
        return COST
    return MIXED


def _policies(plan: Plan) -> list[tuple[str, str]]:
    """Return the (policy, action set) pairs of the plan, agents first, in the plan's order."""
    pairs = [(agent, actions) for agent in plan.agents for actions in plan.action_sets]
    pairs += [(b, a) for b, spec in plan.baselines.items() for a in spec.actions]
    return pairs


def results_section(plan: Plan, table: pd.DataFrame) -> str:
    """Return one table per intruder count: every policy with each of its action sets."""
    sizes = sorted({int(n) for n in table.get("n_episodes", pd.Series(dtype=float)).dropna()})
    tested = " or ".join(f"{n:,}" for n in sizes) if sizes else "all the"
    parts = [
        "## Results",
        "",
        "Each agent: the mean over its seeds with the 95% stratified bootstrap interval (rliable)"
        "; each baseline: its rate with the 95% bootstrap interval over the test episodes. "
        f"Every run is tested on the {tested} 3-D scenarios of its own intruder count's test set.",
    ]
    for k in plan.intruders:
        rows = []
        for policy, actions in _policies(plan):
            row = _row(table, policy, actions, k)
            if row is None:
                rows.append([f"`{policy}`", f"`{actions}`", "not run"] + [""] * len(TABLE_COLUMNS))
                continue
            seeds = str(int(row["n_seeds"])) if row["learned"] else "–"
            cells = [row_text(row, stat) for stat, _ in TABLE_COLUMNS]
            rows.append([f"`{policy}`", f"`{actions}`", seeds, *cells])
        header = ["Policy", "Actions", "Seeds", *(name for _, name in TABLE_COLUMNS)]
        parts += ["", f"### {intruders(k).capitalize()}", "", markdown_table(header, rows)]
    return "\n".join(parts)


def _rule(plan: Plan, name: str) -> str:
    return rule_text(plan.rules[name])


def adds_section(plan: Plan, table: pd.DataFrame, verdicts: Mapping) -> str:
    """Return the rule ``adds``'s table: each policy flown with both action sets, per count."""
    parts = [f"## {RULE_TITLES['adds']}", "", _rule(plan, "adds"), ""]
    rows = []
    for policy in dict.fromkeys(p for p, _ in _policies(plan)):
        for actions in plan.others():
            for k in plan.intruders:
                found = [verdicts.get((policy, actions, k, s)) for s in plan.statistics]
                if all(v is None for v in found):
                    continue
                rows.append([f"`{policy}`", f"`{actions}`", str(k), *(f"**{v}**" for v in found)])
    header = ["Policy", "Against `" + plan.reference + "`", "Intruders",
              *(s.name for s in plan.statistics.values())]  # fmt: skip
    missing = "needs a policy's tests with both action sets, all seeds, at one count at least"
    parts.append(markdown_table(header, rows) if rows else not_run(missing))
    return "\n".join(parts)


def answer_section(plan: Plan, verdicts: Mapping) -> str:
    """Return the rule ``answer``'s outcome for each agent."""
    parts = [f"## {RULE_TITLES['answer']}", "", _rule(plan, "answer"), ""]
    for agent in plan.agents:
        for actions in plan.others():
            outcome = answer(plan, verdicts, agent, actions)
            text = (
                f"altitude-corrective actions **{outcome}**"
                if outcome
                else "not yet: needs every intruder count's runs with both action sets"
            )
            parts.append(f"- `{agent}` with `{actions}`: {text}.")
    return "\n".join(parts)


def against_rules_section(plan: Plan, table: pd.DataFrame) -> str:
    """Return the rule ``against_rules``'s sentences: each agent against the baselines flown
    with its action set, on success rate and CRR."""
    parts = [f"## {RULE_TITLES['against_rules']}", "", _rule(plan, "against_rules"), ""]
    sentences = []
    for agent in plan.agents:
        for actions in plan.action_sets:
            for k in plan.intruders:
                mine = _row(table, agent, actions, k)
                if not _complete(plan, mine):
                    continue
                said = []
                for rival in plan.rivals[actions]:
                    ref = _row(table, rival, actions, k)
                    if ref is None:
                        continue
                    for stat in ("success_rate", "crr"):
                        verdict = compare_intervals(interval(mine, stat), interval(ref, stat))
                        said.append(
                            f"{compared(verdict)} `{rival}` on {plan.statistics[stat].name} "
                            f"({row_text(mine, stat)} vs {row_text(ref, stat)})"
                        )
                if said:
                    sentences.append(
                        f"`{agent}` with `{actions}`, {intruders(k)}: " + "; ".join(said) + "."
                    )
    parts += [f"- {s}" for s in sentences] or [not_run("needs an agent's tests, all seeds")]
    return "\n".join(parts)


def use_section(plan: Plan, table: pd.DataFrame) -> str:
    """Return the rule ``use``'s table: the described statistics of every policy flown with an
    action set that can climb or descend."""
    parts = [f"## {RULE_TITLES['use']}", "", _rule(plan, "use"), ""]
    rows = []
    for policy, actions in _policies(plan):
        for k in plan.intruders:
            row = _row(table, policy, actions, k)
            if row is not None and actions in plan.others():
                rows.append([f"`{policy}`", f"`{actions}`", str(k),
                             *(row_text(row, s) for s in plan.described)])  # fmt: skip
    header = ["Policy", "Actions", "Intruders", *plan.described]
    parts.append(markdown_table(header, rows) if rows else not_run("needs a test with altitude"))
    return "\n".join(parts)


def figures_section(figures: Path, report_dir: Path) -> str:
    """Return the "Figures" section: the figures of ``cdr vertical figures`` in ``figures``,
    linked from the report, each with its caption."""
    lines = ["## Figures", ""]
    names = list_figures(figures)
    if not names:
        lines.append(not_run(f"no figures in `{figures.as_posix()}` (cdr vertical figures)"))
    for name in names:
        stem = Path(name).stem
        parts = stem.split("_")
        if stem.startswith("trajectories_"):
            caption = (
                f"the showcase scenario of the {intruders(int(parts[-1]))} test set as each agent"
                " flew it with each action set and as the rivals flew it with altitude: the top "
                "view beside the side view (altitude over time, the band of the vertical minimum"
                " around the ownship shaded, its cruise level dashed)"
            )
        else:
            caption = f"`{parts[1]}` with `{'_'.join(parts[2:-1])}`, {intruders(int(parts[-1]))}"
            caption += ": the top view above the side view, one frame a decision"
        link = Path(os.path.relpath(figures / name, report_dir)).as_posix()
        lines += [f"![{stem}]({link})", "", f"_`{name}`: {caption}._", ""]
    return "\n".join(lines).rstrip()


def render(plan: Plan, table: pd.DataFrame, runs: Path, figures: str = "") -> str:
    """Return the report's markdown; ``figures`` its figures section (:func:`figures_section`)."""
    verdicts = adds(plan, table)
    done, seconds = training_seconds(run_dir(runs, r) / SUMMARY for r in plan.runs.values())
    flown = table[~table["learned"].astype(bool)] if not table.empty else table
    agents = [f"- `{name}`: {spec.about}." for name, spec in plan.agents.items()]
    sets = [f"- `{name}`: {about}." for name, about in plan.action_sets.items()]
    head = [
        "# The vertical study: what altitude-corrective actions add",
        "",
        "Generated by `cdr vertical report` from `studies/vertical/plan.yaml` and the finished "
        "runs (`dvc repro studies/vertical/dvc.yaml`); do not edit. The world, its scale and "
        "its rules: [docs/vertical.md](../../docs/vertical.md).",
        "",
        "The paper's future work: \"the current two-dimensional approach could be extended to "
        'the three dimensions in order to account for altitude-corrective actions". The agents:',
        "",
        *agents,
        "",
        "The action sets, flown in the same 3-D world, on the same traffic, with the same "
        "observation:",
        "",
        *sets,
        "",
        f"Runs finished: {done} of {len(plan.runs)} (training time "
        f"{fmt_duration(seconds)}, the runs' own, summed); baseline tests: "
        f"{len(flown)} of {len(plan.baseline_runs) * len(plan.intruders)}.",
    ]
    sections = [
        "\n".join(head),
        answer_section(plan, verdicts),
        adds_section(plan, table, verdicts),
        against_rules_section(plan, table),
        use_section(plan, table),
        results_section(plan, table),
        *([figures] if figures else []),
    ]
    return "\n\n".join(sections) + "\n"


def write_report(plan_path: str | Path, out: str | Path) -> list[Path]:
    """Write the vertical study's report to ``out`` from the plan at ``plan_path``; return
    ``[out]``. The runs are read from ``<plan folder>/runs``, the test metrics from ``<out
    folder>/metrics``, the figures from ``<out folder>/figures``."""
    plan_path, out = Path(plan_path), Path(out)
    plan = load_plan(plan_path)
    table = results(plan, out.parent / "metrics")
    figures = figures_section(out.parent / "figures", out.parent)
    write_text(out, render(plan, table, plan_path.parent / "runs", figures))
    return [out]
