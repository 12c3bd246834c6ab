"""The ablation's generated report: ``reports/ablation/README.md``, ``summary.json``, a figure.

Everything here is read from the ablation's committed outputs (metrics, training curves, the
best preset, the best runs' test episodes); nothing needs a model file.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from cdr.common.atomic import write_text
from cdr.common.config import Params
from cdr.common.names import MODELS, run_label
from cdr.study import ablation as ab
from cdr.study.report import stability
from cdr.study.report.text import fmt, fmt_ci, markdown_table

_COLUMNS = (
    ("success_rate", "success"),
    ("crr", "CRR"),
    ("collision_rate", "collisions"),
    ("los_per_episode", "LoS / episode"),
    ("extra_path_pct", "extra path (%)"),
    ("heading_changes_per_episode", "heading changes"),
)


def _cells(row: dict[str, Any]) -> list[str]:
    digits = {"extra_path_pct": 1, "heading_changes_per_episode": 2}
    return [
        fmt_ci(row[k], row[f"{k}_ci_low"], row[f"{k}_ci_high"], digits.get(k, 3))
        for k, _ in _COLUMNS
    ]


def _seed_range(row: dict[str, Any]) -> str:
    if row["success_min"] is None:
        return "–"
    return f"{fmt(row['success_min'])}–{fmt(row['success_max'])}"


def _to_95(row: dict[str, Any]) -> str:
    per_seed = row["episodes_to_95_per_seed"]
    if per_seed is None:
        return "–"
    seeds = ", ".join("never" if v is None else str(v) for v in per_seed)
    mean = "never" if row["episodes_to_95"] is None else f"{row['episodes_to_95']:.0f}"
    return f"{mean} ({seeds})"


def _row(results: dict[str, list[dict[str, Any]]], name: str, k: int) -> dict[str, Any] | None:
    for r in results.get(name, []):
        if r["test_intruders"] == k:
            return r
    return None


def _to_rate(ablation: ab.AblationConfig) -> str:
    return f"episodes to {ablation.targets.rolling_rate:g}"


def single_table(ablation: ab.AblationConfig, results: dict[str, list[dict[str, Any]]]) -> str:
    """Return the table of the single departures (and baselines) at the ablation's count."""
    k = ablation.intruders
    header = ["config", "departure", *(c for _, c in _COLUMNS), "seed range", _to_rate(ablation)]
    rows = []
    for name, dep in ablation.configs.items():
        r = _row(results, name, k)
        if r is not None:
            rows.append([f"`{name}`", dep.about, *_cells(r), _seed_range(r), _to_95(r)])
    for policy in ablation.baselines:
        r = _row(results, policy, k)
        if r is not None:
            rows.append([f"`{policy}`", "baseline", *_cells(r), "–", "–"])
    return markdown_table(header, rows)


def best_table(ablation: ab.AblationConfig, results: dict[str, list[dict[str, Any]]]) -> str:
    """Return the table of ``best`` beside the baselines at every count it was tested on."""
    header = [
        "test intruders",
        "policy",
        *(c for _, c in _COLUMNS),
        "seed range",
        _to_rate(ablation),
    ]
    rows = []
    for r in results.get(ab.BEST, []):
        k = r["test_intruders"]
        trained = f" (trained on {r['train_intruders']})" if r["train_intruders"] != k else ""
        rows.append([str(k), f"`best`{trained}", *_cells(r), _seed_range(r), _to_95(r)])
        for policy in ablation.baselines:
            b = _row(results, policy, k)
            if b is not None:
                rows.append([str(k), f"`{policy}`", *_cells(b), "–", "–"])
    return markdown_table(header, rows)


def targets(
    results: dict[str, list[dict[str, Any]]], t: ab.Targets, counts: list[int]
) -> list[dict[str, Any]]:
    """Return the three targets of issue 12, each with ``met`` (None: not run) and numbers.

    ``counts`` are the best runs' training counts; the first target is judged on one intruder,
    the second on every other count.
    """
    ref_name = t.reference
    out: list[dict[str, Any]] = []
    one = _row(results, ab.BEST, 1)
    first = (
        f"1 intruder: success >= {t.success:g}, CRR >= {t.crr:g}, rolling success >= "
        f"{t.rolling_rate:g} from episode <= {t.episodes} on (seed means)"
    )
    if one is None:
        out.append({"target": first, "met": None, "why": "best has no 1-intruder run"})
    else:
        reach = one["episodes_to_95"]
        met = (
            one["success_rate"] >= t.success
            and one["crr"] >= t.crr
            and reach is not None
            and reach <= t.episodes
        )
        out.append(
            {
                "target": first,
                "met": bool(met),
                "why": f"success {fmt(one['success_rate'])}, CRR {fmt(one['crr'])}, episodes "
                f"to {t.rolling_rate:g}: {'never' if reach is None else f'{reach:.0f}'}",
            }
        )
    others = [k for k in counts if k != 1]
    details, oks = [], []
    for k in others:
        b, ref = _row(results, ab.BEST, k), _row(results, ref_name, k)
        if b is None or ref is None:
            details.append(f"{k}: not run")
            oks.append(None)
            continue
        oks.append(
            b["crr"] >= ref["crr"] and b["success_rate"] >= ref["success_rate"] - t.success_slack
        )
        details.append(
            f"{k}: success {fmt(b['success_rate'])} vs {fmt(ref['success_rate'])}, "
            f"CRR {fmt(b['crr'])} vs {fmt(ref['crr'])}"
        )
    out.append(
        {
            "target": f"{', '.join(map(str, others))} intruders: CRR >= {ref_name}'s, success "
            f">= {ref_name}'s - {t.success_slack:g}",
            "met": None if None in oks or not oks else all(oks),
            "why": "; ".join(details),
        }
    )
    better = []
    for r in results.get(ab.BEST, []):
        ref = _row(results, ref_name, r["test_intruders"])
        if ref is not None and r["success_rate"] > ref["success_rate"]:
            better.append(
                f"{r['test_intruders']} ({fmt(r['success_rate'])} vs {fmt(ref['success_rate'])})"
            )
    out.append(
        {
            "target": f"better than {ref_name} somewhere (success, at some test count)",
            "met": bool(better) if results.get(ab.BEST) else None,
            "why": ("at " + ", ".join(better)) if better else "at no tested count",
        }
    )
    return out


def failures_table(ablation: ab.AblationConfig, best_model: str) -> str:
    """Return how the best runs' failed test episodes failed, per test count."""
    folder = ab.episodes_dir(ablation)
    rows = []
    for n, seed, k in ab.evaluate_jobs(ablation, ab.BEST):
        path = folder / run_label(best_model, n, seed) / f"test_{k}.csv"
        if not path.is_file():
            continue
        df = pd.read_csv(path)
        df["test_intruders"] = k
        rows.append(df)
    if not rows:
        return "_No test episodes of the best runs yet._"
    episodes = pd.concat(rows, ignore_index=True)
    lines = []
    for k, g in episodes.groupby("test_intruders"):
        failed = g[~g["success"].astype(bool)]
        if failed.empty:
            lines.append([str(k), str(len(g)), "0", "–", "–", "–", "–", "–"])
            continue
        sep = failed["min_separation"].to_numpy(dtype=float)
        lines.append(
            [
                str(k),
                str(len(g)),
                str(len(failed)),
                str(int(failed["collision"].sum())),
                str(int((failed["los_events"] > 0).sum())),
                str(int(failed["timeout"].sum())),
                str(int(failed["out_of_bounds"].sum())),
                f"{np.median(sep):.1f} ({np.quantile(sep, 0.1):.1f}–{np.quantile(sep, 0.9):.1f})",
            ]
        )
    return markdown_table(
        [
            "test intruders",
            "episodes",
            "failed",
            "collision",
            "with a LoS",
            "time-out",
            "out of bounds",
            "min separation of failures, px: median (10–90%)",
        ],
        lines,
    )


def improvements(
    ablation: ab.AblationConfig, results: dict[str, list[dict[str, Any]]], tie_break: float
) -> dict[str, bool]:
    """Return, per departure, whether it beats its model's base: the selection's test
    (:func:`cdr.study.ablation.select_best`: seed-mean success + ``tie_break`` x CRR)."""
    out = {}
    for name, dep in ablation.configs.items():
        base_name = ablation.bases[dep.model]
        if name == base_name or not results.get(name) or not results.get(base_name):
            continue
        out[name] = ab.score(results[name][0], tie_break) > ab.score(
            results[base_name][0], tie_break
        )
    return out


def verdicts_of(
    ablation: ab.AblationConfig, results: dict[str, list[dict[str, Any]]], tie_break: float
) -> dict[tuple[str, str], Any]:
    """Return the report's verdicts by key: each target's ``met`` and each departure's
    improvement, for :mod:`cdr.study.report.stability`."""
    out: dict[tuple[str, str], Any] = {
        ("target", t["target"]): t["met"]
        for t in targets(results, ablation.targets, ablation.best.intruders)
    }
    out.update({("improves", n): v for n, v in improvements(ablation, results, tie_break).items()})
    return out


def fragile_verdicts(
    ablation: ab.AblationConfig, window: int, tie_break: float
) -> dict[tuple[str, str], dict[int, Any]]:
    """Return the verdicts that leaving out one of the ablation's seeds changes."""
    full = verdicts_of(ablation, ab.collect(ablation, window, with_best=True), tie_break)

    def without(seed: int) -> dict[tuple[str, str], Any]:
        fewer = ablation.model_copy(update={"seeds": [s for s in ablation.seeds if s != seed]})
        return verdicts_of(fewer, ab.collect(fewer, window, with_best=True), tie_break)

    if not stability.assessed(ablation.seeds):
        return {}
    return stability.flips(full, without, ablation.seeds)


def _improvement_text(
    ablation: ab.AblationConfig, fragile: dict[tuple[str, str], dict[int, Any]]
) -> str:
    if not stability.assessed(ablation.seeds):
        return "not assessed"
    names = [n for (kind, n) in fragile if kind == "improves"]
    if not names:
        return "every one holds without any one seed"
    return "**fragile** for " + ", ".join(
        f"`{n}` ({stability.changes_text(fragile[('improves', n)])})" for n in sorted(names)
    )


def render(
    ablation: ab.AblationConfig,
    base: Params,
    results: dict[str, list[dict[str, Any]]],
    best: ab.Departure | None,
    figure: str | None,
    fragile: dict[tuple[str, str], dict[int, Any]] | None = None,
) -> str:
    """Return the README's markdown; ``fragile`` is :func:`fragile_verdicts`."""
    budget = ", ".join(f"{m} {base.train.budget(m):,} steps" for m in MODELS)
    n_test = ablation.test_scenarios or base.generate.splits["test"].count
    parts = [
        "# Ablation: what a learned resolver needs in order to beat MVP",
        "",
        "Generated by `cdr ablation report` (stage `report` of `ablation/dvc.yaml`); do not "
        "edit. Each configuration departs from the study's agent (the "
        f"`{ablation.preset}` preset, the shaped reward, the paper's observation of its model) "
        f"in one way, and is trained with seeds {', '.join(map(str, ablation.seeds))} and "
        f"{ablation.intruders} intruder{'s' if ablation.intruders > 1 else ''} with "
        f"`{ablation.params}`'s per-run budget ({budget}), "
        f"then tested greedily (its best validation model) on {n_test:,} test scenarios. "
        "Rates are seed means; the interval is the 95% stratified bootstrap interval of that "
        "mean over seeds (rliable 1.2.0; Agarwal et al. 2021; with one seed, the run's own "
        "bootstrap interval over test episodes), and the seed range shows the spread "
        f'between seeds. "Episodes to {ablation.targets.rolling_rate:g}": the first training '
        "episode from which the rolling success rate (100 episodes) stays at or above "
        f"{ablation.targets.rolling_rate:g}, seed mean (per seed); "
        "never if a seed does not get there.",
        "",
        "## One departure at a time",
        "",
        single_table(ablation, results),
        "",
    ]
    if figure:
        parts += [f"![learning curves]({figure})", ""]
    if best is not None:
        parts += [
            "## The best combination",
            "",
            f"`best` = {best.about}. The selection (`cdr ablation select`) takes the model "
            "whose best single configuration scored highest (seed-mean test success + 0.001 "
            "CRR), and merges that model's departures that beat its base one by one, the "
            "larger gain first. It leaves out a departure that sets a key a larger gain set "
            "(a second observation mode), or that cannot work with those merged: random-shift "
            "augmentation, measured on the paper's north-up image, on an observation anchored "
            "at the ownship (the ego image, the diagram; `cdr.common.config.shift_conflict`). "
            "Its overrides "
            "of `params.yaml`, the `best` preset (`cdr train --preset best`), and why each "
            "departure was left out, are in [best.yaml](best.yaml).",
            "",
            best_table(ablation, results),
            "",
            "## The targets",
            "",
        ]
        verdicts = targets(results, ablation.targets, ablation.best.intruders)
        fragile = fragile or {}
        parts += [
            markdown_table(
                ["target", "met", "measured", "without any one seed"],
                [
                    [
                        t["target"],
                        "not run" if t["met"] is None else ("yes" if t["met"] else "no"),
                        t["why"],
                        stability.stability_text(("target", t["target"]), fragile, ablation.seeds),
                    ]
                    for t in verdicts
                ],
            ),
            "",
            stability.rule_text(ablation.seeds)
            + " Here: the targets above, and whether each departure beats its model's base "
            "(the selection's test: " + _improvement_text(ablation, fragile) + ").",
            "",
            "## How the best runs' test episodes failed",
            "",
            failures_table(ablation, best.model),
            "",
        ]
    else:
        parts += [
            "## The best combination",
            "",
            "_Not selected yet: the single departures are not all finished._",
            "",
        ]
    return "\n".join(parts)


def write_report(base: Params, ablation: ab.AblationConfig) -> list[Path]:
    """Write the ablation's README, summary.json and learning-curve figure; return the paths."""
    from cdr.study.plots import figure_ablation_curves

    out = Path(ablation.reports_dir)
    best = ab.read_best(ab.best_path(ablation))
    results = ab.collect(ablation, base.train.rolling_window, with_best=True)
    summary = ab.summary(ablation, results)
    summary["verdicts"] = targets(results, ablation.targets, ablation.best.intruders)
    summary["best"] = {"model": best.model, "about": best.about, "params": best.params}
    written = [out / "summary.json"]
    write_text(written[0], json.dumps(summary, indent=2, sort_keys=True) + "\n")
    curves = ab.training_curves(ablation, ablation.configs, base.train.rolling_window)
    fig = figure_ablation_curves(
        curves, ablation.targets.rolling_rate, out_path=out / "learning_curves.png"
    )
    if fig is not None:
        written.append(fig)
    readme = out / "README.md"
    fragile = fragile_verdicts(ablation, base.train.rolling_window, base.tune.tie_break_weight)
    text = render(ablation, base, results, best, fig.name if fig else None, fragile)
    write_text(readme, text + "\n")
    written.append(readme)
    return written
