"""Rendering: the report's markdown sections from the loaded results and the decided claims."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from cdr.common.config import AgentConfig, Params
from cdr.common.names import MODELS, run_label
from cdr.outputs.aggregates import N_BOOT
from cdr.outputs.results import number, policy_order
from cdr.study.report.claims import (
    Claim,
    Claims,
    Comparison,
    compare_intervals,
    interval,
    lookup,
    own_test_results,
)
from cdr.study.report.stability import changes_text
from cdr.study.report.text import (
    NOT_RUN,
    fmt,
    fmt_ci,
    fmt_duration,
    fmt_param,
    intruders,
    ints,
    markdown_table,
    not_run,
    row_text,
)

#: Columns of the results table: statistic, header, decimals.
RESULT_COLUMNS = (
    ("success_rate", "Success rate", 3),
    ("crr", "CRR", 3),
    ("collision_rate", "Collision rate", 3),
    ("los_per_episode", "LoS / episode", 3),
    ("extra_path_pct", "Extra path %", 1),
    ("heading_changes_per_episode", "Heading changes / episode", 2),
)
#: Table 1 of the paper: the AgentConfig fields it gives, with their symbols, in its order.
TABLE1 = (
    ("learning_rate", "α, learning rate"),
    ("gamma", "γ, discount factor"),
    ("eps0", "ϵ0, initial ϵ"),
    ("eps_min", "ϵmin, minimum ϵ"),
    ("eps_decay", "ϵdecay, decay of ϵ"),
    ("adam_beta1", "β1, Adam's 1st moment decay"),
    ("adam_beta2", "β2, Adam's 2nd moment decay"),
)
#: Figures the plots stage draws, in report order, with what each shows.
FIGURES = (
    (
        "figure3_success_rate.png",
        "Rolling success rate during training, one curve per intruder count (paper Fig. 3).",
    ),
    ("figure4_crr.png", "Rolling CRR during training with one intruder (paper Fig. 4)."),
    (
        "figure4_crr_panels.png",
        "Rolling CRR during training for every intruder count (paper Fig. 4, extended to 1-4 "
        "intruders).",
    ),
    (
        "figure5_cnn_vs_mlp.png",
        "Rolling success rate of CNN-DQN and MLP-DQN during training, per intruder count "
        "(paper Fig. 5).",
    ),
    (
        "figure6_trajectories.png",
        "Trajectories flown by CNN-DQN and MLP-DQN with 2 and 3 intruders (paper Fig. 6).",
    ),
    (
        "test_success_crr.png",
        "Test-set success rate and CRR with 95% intervals, every policy and intruder count "
        "(beyond the paper, which reports training curves only).",
    ),
    (
        "generalization.png",
        "Test success rate of agents trained on k intruders and tested on k' (beyond the paper).",
    ),
    ("episode_cnn.gif", "One test episode flown by CNN-DQN, animated (beyond the paper)."),
    ("episode_mlp.gif", "One test episode flown by MLP-DQN, animated (beyond the paper)."),
)


# --------------------------------------------------------------------------------------------
# What was run
# --------------------------------------------------------------------------------------------


def _reward_text(params: Params) -> str:
    """Return the reward's settings in one line (the README explains each term)."""
    r, w = params.env.reward, params.env.world
    text = (
        f"proximity {r.proximity_weight:g} x (d_critical - d) / d_critical within "
        f"{w.d_critical_px:g} px (d: the {'smallest' if r.proximity_distance == 'min' else 'end'}"
        f" separation of the decision), collision {r.collision:g}, out of bounds "
        f"{r.out_of_bounds:g}, target +{r.target:g}, time -{r.time_penalty:g} per late decision"
    )
    if r.progress_weight:
        text += f", progress shaping {r.progress_weight:g} per decision flown (not in the paper)"
    if r.loss_of_separation:
        text += f", {r.loss_of_separation:g} per loss of separation (not in the paper)"
    return text


def _positions_text(params: Params) -> str:
    """Return what the MLP-DQN's positions observation holds."""
    if params.env.observation.positions_frame == "relative":
        return (
            "own x-y, then the target's and intruders' offsets from the ownship, over the last "
            f"{params.env.observation.n_frames} decisions (not the paper's absolute positions)"
        )
    return (
        "x-y positions of the ownship, target and intruders over the last "
        f"{params.env.observation.n_frames} decisions (the paper's, plus the target)"
    )


def _budget_text(cfg: Any) -> str:
    """Return the training budget per run: episodes when set, else steps; one or per model."""
    budget, unit = (
        (cfg.timesteps, "environment steps (decisions)")
        if cfg.episodes is None
        else (cfg.episodes, "episodes")
    )
    if isinstance(budget, dict):
        return ", ".join(f"{budget[m]:,} ({m})" for m in cfg.models) + f" {unit} per run"
    return f"{budget:,} {unit} per run"


def _range_text(values: pd.Series) -> str:
    if values.empty:
        return "n/a"
    low, high = int(values.min()), int(values.max())
    return f"{low:,}" if low == high else f"{low:,} to {high:,}"


def _test_scenarios(params: Params) -> str:
    split = params.generate.splits.get("test")
    limit = params.evaluate.test_scenarios
    if split is None:
        return "n/a"
    count = split.count if limit is None else min(limit, split.count)
    return f"{count:,} per intruder count (test split, seed {split.seed})"


def header_section(
    params: Params, summaries: pd.DataFrame, profile: str, prov: Mapping[str, str]
) -> str:
    """Return the title and the "What was run" section."""
    cfg = params.train
    lines = [
        "# Reproduction report: CNN-DQN for airborne conflict detection and resolution",
        "",
        "Generated by `cdr report` (`cdr.study.report.build_report`) from the pipeline's "
        "outputs. Every number in this file is read from a file the pipeline wrote; none is "
        "typed in by hand.",
        "",
        "## What was run",
        "",
    ]
    expected = {(m, k, s) for m in cfg.models for k in cfg.intruders for s in cfg.seeds}
    found = set(zip(summaries["model"], summaries["n_intruders"], summaries["seed"], strict=True))
    missing = sorted(expected - found)
    presets = sorted(set(summaries["preset"]) - {""})
    rows = [
        ("Profile", f"`{profile}`"),
        ("Models", ", ".join(cfg.models)),
        ("Intruder counts", ints(cfg.intruders)),
        ("Seeds", ints(cfg.seeds)),
        ("Training budget", _budget_text(cfg)),
        ("Agent preset", f"`{cfg.preset}`"),
        ("Reward", _reward_text(params)),
        ("MLP-DQN observation", _positions_text(params)),
        ("Rolling window", f"{cfg.rolling_window} episodes (training curves)"),
        ("Test scenarios", _test_scenarios(params)),
    ]
    if summaries.empty:
        rows.append(("Training runs", f"{NOT_RUN} (no summary.json found)"))
    else:
        episodes = summaries["episodes_trained"].dropna()
        steps = summaries["timesteps_trained"].dropna()
        rows += [
            ("Training runs finished", f"{len(summaries)} of {len(expected)} in the matrix"),
            ("Presets of the runs", ", ".join(f"`{p}`" for p in presets) or "n/a"),
            ("Episodes trained per run", _range_text(episodes)),
            ("Steps trained per run", _range_text(steps)),
            ("Total training time", fmt_duration(float(summaries["train_seconds"].sum()))),
        ]
    if missing:
        names = ", ".join(f"`{run_label(m, k, s)}`" for m, k, s in missing)
        rows.append(("Runs of the matrix not run", names))
    rows.append(("Git commit (code)", f"`{prov.get('git.commit', 'unknown')}`"))
    versions = sorted((k.removeprefix("version."), v) for k, v in prov.items() if k != "git.commit")
    rows.append(("Packages", ", ".join(f"{name} {v}" for name, v in versions) or "n/a"))
    lines.append(markdown_table(["", ""], [list(r) for r in rows]))
    return "\n".join(lines)


# --------------------------------------------------------------------------------------------
# Results on the test sets
# --------------------------------------------------------------------------------------------


def results_table(tests: pd.DataFrame) -> str:
    """Return the markdown table of every policy on its own test set (:func:`own_test_results`)."""
    own = own_test_results(tests)
    if own.empty:
        return not_run("no test metrics")
    header = ["Policy", "Intruders", "Seeds", "Test episodes", *(h for _, h, _ in RESULT_COLUMNS)]
    rows = []
    for _, r in own.iterrows():
        learned = r["policy"] in MODELS
        cells = [
            f"`{r['policy']}`",
            str(r["k"]),
            str(r["n_seeds"]) if learned else "–",
            fmt(r["n_episodes"], 0),
        ]
        for stat, _, digits in RESULT_COLUMNS:
            # With one seed the IQM is the value itself: shown only over two or more seeds.
            several = learned and r["n_seeds"] > 1
            spread, iqm = (r[f"{stat}_std"], r[f"{stat}_iqm"]) if several else (None, None)
            cells.append(
                fmt_ci(r[stat], r[f"{stat}_ci_low"], r[f"{stat}_ci_high"], digits, spread, iqm)
            )
        rows.append(cells)
    return markdown_table(header, rows)


def _own_runs(tests: pd.DataFrame) -> pd.DataFrame:
    """Return the learned runs on their own test sets, in report order."""
    own = tests[tests["policy"].isin(MODELS) & (tests["train_intruders"] == tests["n_intruders"])]
    order = own.assign(_order=[policy_order(p) for p in own["policy"]])
    order = order.sort_values(["_order", "train_intruders", "train_seed", "n_intruders", "label"])
    return order.drop(columns="_order")


def per_run_table(tests: pd.DataFrame) -> str:
    """Return success rate and CRR of each learned run on its own test set, with its interval."""
    learned = _own_runs(tests)
    if learned.empty:
        return not_run("no test metrics of trained runs")
    rows = [
        [
            f"`{r['label']}`",
            str(r["n_intruders"]),
            row_text(r, "success_rate"),
            row_text(r, "crr"),
        ]
        for _, r in learned.iterrows()
    ]
    return markdown_table(["Run", "Intruders", "Success rate", "CRR"], rows)


def results_section(tests: pd.DataFrame) -> str:
    """Return the "Results" section: the table on own test sets, then the runs one by one."""
    return "\n".join(
        [
            "## Results on the test sets",
            "",
            "Each policy on its own test set (a learned agent: the test set with as many intruders "
            "as it was trained on). Learned agents: mean over seeds ± standard deviation over "
            "seeds [95% stratified bootstrap interval of the mean over seeds], then the "
            "interquartile mean (IQM) over seeds (rliable 1.2.0; Agarwal et al. 2021); with one "
            "seed, the run's own interval. Baselines: value [95% bootstrap interval over test "
            "episodes]. The intervals over seeds draw a fixed "
            f"{N_BOOT:,} resamples (`cdr.outputs.aggregates.N_BOOT`); `evaluate.n_boot` sets "
            "those of each evaluation's own interval over its test episodes. Extra path % is "
            "over successful episodes; n/a: undefined on the data.",
            "",
            results_table(tests),
            "",
            "### Each trained run",
            "",
            per_run_table(tests),
        ]
    )


def compared(verdict: Comparison) -> str:
    """Return a verdict as the report's phrase: **better than**, **not distinguishable from**."""
    phrase = {"better": "better than", "worse": "worse than"}.get(
        verdict, "not distinguishable from"
    )
    return f"**{phrase}**"


#: The statistics an agent is judged on against a baseline, with their names in the report.
BASELINE_STATISTICS = (("success_rate", "success rate"), ("crr", "CRR"))


def baseline_comparisons(
    tests: pd.DataFrame, baselines: Sequence[str]
) -> dict[tuple[str, int, str, str], Comparison]:
    """Return ``{(agent, intruders, baseline, statistic): verdict}`` for every learned agent on
    its own test set against every baseline tested there, on :data:`BASELINE_STATISTICS`.

    Judged by :func:`compare_intervals` on the agent's 95% stratified bootstrap interval of the
    mean over seeds and the baseline's episode-bootstrap interval.
    """
    own = own_test_results(tests)
    out: dict[tuple[str, int, str, str], Comparison] = {}
    for _, agent in own[own["policy"].isin(MODELS)].iterrows():
        for baseline in baselines:
            ref = lookup(own, baseline, agent["k"])
            if ref is None:
                continue
            for stat, _ in BASELINE_STATISTICS:
                key = (str(agent["policy"]), int(agent["k"]), baseline, stat)
                out[key] = compare_intervals(interval(agent, stat), interval(ref, stat))
    return out


def baseline_verdicts(
    tests: pd.DataFrame,
    baselines: Sequence[str],
    fragile: Mapping[tuple[str, int, str, str], Mapping[int, Any]] | None = None,
) -> list[str]:
    """Return one sentence per (learned agent, intruders, baseline): success rate and CRR verdicts
    (:func:`baseline_comparisons`), each marked where ``fragile`` (:mod:`.stability`) says
    leaving out one seed changes it."""
    own = own_test_results(tests)
    verdicts = baseline_comparisons(tests, baselines)
    fragile = fragile or {}
    sentences = []
    for _, agent in own[own["policy"].isin(MODELS)].iterrows():
        for baseline in baselines:
            ref = lookup(own, baseline, agent["k"])
            if ref is None:
                continue
            parts = []
            for stat, name in BASELINE_STATISTICS:
                key = (str(agent["policy"]), int(agent["k"]), baseline, stat)
                mark = ""
                if fragile.get(key):
                    mark = f" (**fragile**: {changes_text(fragile[key])})"
                parts.append(
                    f"{compared(verdicts[key])} `{baseline}` on {name} "
                    f"({row_text(agent, stat)} vs {row_text(ref, stat)}){mark}"
                )
            sentences.append(
                f"With {intruders(agent['k'])}, `{agent['policy']}` is " + " and ".join(parts) + "."
            )
    return sentences


def verdicts_section(
    tests: pd.DataFrame,
    baselines: Sequence[str],
    fragile: Mapping[tuple[str, int, str, str], Mapping[int, Any]] | None = None,
    stability_rule: str = "",
) -> str:
    """Return the "Learned agents against the MVP baselines" section; ``fragile`` and
    ``stability_rule`` come from :mod:`cdr.study.report.stability`."""
    sentences = baseline_verdicts(tests, baselines, fragile)
    names = " or ".join(f"`{b}`" for b in baselines)
    body = (
        "\n".join(f"- {s}" for s in sentences)
        if sentences
        else not_run(f"needs test metrics of a learned agent and of {names}")
    )
    rule = (
        "Rule: **better** when the learned agent's 95% stratified bootstrap interval of the "
        "mean over seeds (rliable 1.2.0; Agarwal et al. 2021) lies entirely above the "
        "baseline's 95% bootstrap interval over test episodes, **worse** when entirely "
        "below, **not distinguishable** when they overlap."
    )
    if stability_rule and sentences:
        rule += " " + stability_rule
    return "\n".join(["## Learned agents against the MVP baselines", "", rule, "", body])


def generalization_table(tests: pd.DataFrame, model: str) -> str:
    """Return ``model``'s test success rate, trained on k (rows) and tested on k' (columns).

    Cells: mean over seeds ± standard deviation; the own test set (k = k') is in bold.
    """
    sub = tests[(tests["policy"] == model) & tests["train_intruders"].notna()]
    if sub.empty:
        return not_run(f"no test metrics of `{model}`")
    test_ks = sorted(int(k) for k in sub["n_intruders"].unique())
    rows = []
    for train_k, group in sub.groupby("train_intruders"):
        cells = [f"trained on {int(train_k)}"]
        for k in test_ks:
            values = group.loc[group["n_intruders"] == k, "success_rate"]
            if values.empty:
                cells.append("–")
                continue
            spread = values.std(ddof=1) if len(values) > 1 else None
            text = fmt_ci(values.mean(), None, None, spread=spread)
            cells.append(f"**{text}**" if k == int(train_k) else text)
        rows.append(cells)
    return markdown_table([f"`{model}`", *(f"tested on {k}" for k in test_ks)], rows)


def generalization_section(tests: pd.DataFrame) -> str:
    """Return the "Generalization" section: one train-k by test-k' matrix per learned model."""
    lines = [
        "## Generalization across intruder counts",
        "",
        "Test success rate (mean over seeds ± standard deviation) of agents trained with k "
        "intruders and tested with k'. The diagonal (bold) is the own test set.",
        "",
    ]
    for model in MODELS:
        lines += [generalization_table(tests, model), ""]
    return "\n".join(lines).rstrip()


# --------------------------------------------------------------------------------------------
# Hyperparameters and tuning
# --------------------------------------------------------------------------------------------


def hyperparameter_table(params: Params, tuned: Mapping[str, Mapping[str, Any]]) -> str:
    """Return Table 1 next to the ``paper`` preset of params.yaml and the tuned values.

    Rows: Table 1's parameters in its order, then the other searched ones, sorted. Table 1's
    column is :class:`cdr.common.config.AgentConfig`'s defaults, which are the paper's values.
    """
    table1 = AgentConfig()
    names = dict(TABLE1)
    searched = sorted({k for values in tuned.values() for k in values} - set(names))
    models = [m for m in MODELS if m in tuned]
    header = ["Parameter", "Table 1", "`paper` preset (params.yaml)"]
    header += [f"tuned `{m}`" for m in models]
    rows = []
    for field in [*names, *searched]:
        paper = getattr(table1, field) if field in names else None
        cells = [
            f"`{field}` ({names[field]})" if field in names else f"`{field}`",
            fmt_param(paper),
            fmt_param(getattr(params.agent, field, None)),
        ]
        cells += [fmt_param(tuned[m].get(field)) for m in models]
        rows.append(cells)
    return markdown_table(header, rows)


def tuning_table(summaries: Mapping[str, Mapping[str, Any]]) -> str:
    """Return one row per tuned model: where the trials came from, how they ended, the winner.

    ``Enqueued`` (Table 1 and the hand-picked starting points), ``Sampled`` (proposed by the
    sampler) and ``By TPE`` (those of TPE's model rather than its random start-up) are the
    summary's ``n_enqueued``, ``n_sampled`` and ``n_tpe``: n/a where a summary predates them.
    ``Best trial`` is the winning trial's number and, where recorded, its origin
    (``best_origin``).
    """
    if not summaries:
        return not_run("no tuning summaries")
    rows = []
    for model in sorted(summaries, key=policy_order):
        s = summaries[model]
        best = fmt(number(s.get("best_trial")), 0)
        if s.get("best_origin"):
            best += f" ({s['best_origin']})"
        rows.append(
            [
                f"`{model}`",
                fmt(number(s.get("n_trials")), 0),
                fmt(number(s.get("n_enqueued")), 0),
                fmt(number(s.get("n_sampled")), 0),
                fmt(number(s.get("n_tpe")), 0),
                fmt(number(s.get("n_complete")), 0),
                fmt(number(s.get("n_pruned")), 0),
                best,
                fmt(number(s.get("best_value")), 4),
                fmt(number(s.get("paper_preset_value")), 4),
                fmt(number(s.get("seconds")), 0),
            ]
        )
    header = [
        "Model",
        "Trials",
        "Enqueued",
        "Sampled",
        "By TPE",
        "Complete",
        "Pruned",
        "Best trial",
        "Best objective",
        "Table 1's objective",
        "Seconds",
    ]
    return markdown_table(header, rows)


def _adjusted_notes(tuning: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """Return a note per model whose Table 1 trial had values moved onto the model's choices."""
    notes = []
    for model in sorted(tuning, key=policy_order):
        adjusted = tuning[model].get("paper_preset_adjusted") or {}
        if adjusted:
            moved = ", ".join(f"`{k}` {was} -> {now}" for k, (was, now) in sorted(adjusted.items()))
            notes.append(
                f"`{model}`'s Table 1 trial ran with {moved}: the values outside Table 1 that "
                "are not among this model's search choices, which Optuna cannot run."
            )
    return ["", *notes] if notes else []


def hyperparameters_section(
    params: Params,
    tuned: Mapping[str, Mapping[str, Any]],
    tuning: Mapping[str, Mapping[str, Any]],
) -> str:
    """Return the "Hyperparameters" section: the values table and the tuning summary."""
    note = (
        "The tuned columns list only the parameters the search changed; the others keep the "
        "preset's values."
        if tuned
        else not_run("no tuned parameters")
    )
    return "\n".join(
        [
            "## Hyperparameters",
            "",
            f"Training used the `{params.train.preset}` preset. {note}",
            "",
            hyperparameter_table(params, tuned),
            "",
            "### Tuning",
            "",
            tuning_table(tuning),
            *_adjusted_notes(tuning),
        ]
    )


# --------------------------------------------------------------------------------------------
# Claims, figures, footer
# --------------------------------------------------------------------------------------------


def claims_section(
    decided: Sequence[Claim],
    params: Params,
    claims: Claims,
    stability: Sequence[str] | None = None,
    stability_rule: str = "",
) -> str:
    """Return the "The paper's claims" section: a summary table, then each claim in full.

    ``stability`` (one cell per claim, :func:`cdr.study.report.stability.stability_text`) adds
    a column saying whether each verdict holds with any one seed left out.
    """
    header = ["#", "Claim", "Verdict"]
    rows = [[str(i), c.statement, f"**{c.verdict}**"] for i, c in enumerate(decided, 1)]
    if stability is not None:
        header.append("Without any one seed")
        rows = [[*row, cell] for row, cell in zip(rows, stability, strict=True)]
    lines = [
        "## The paper's claims",
        "",
        f"The paper's training curves run to about {claims.training_episodes:,} episodes; this "
        f"study's budget is {_budget_text(params.train)} (see What was run). A rate "
        f"counts as converged to 100% at >= {claims.converged:.2f}."
        + (f" {stability_rule}" if stability is not None and stability_rule else ""),
        "",
        markdown_table(header, rows),
    ]
    for i, c in enumerate(decided, 1):
        lines += [
            "",
            f"### {i}. {c.title}: {c.verdict}" if c.title else f"### {i}. {c.verdict}",
            "",
            f"- Paper: {c.statement}",
            f"- Measured: {c.measured}",
            f"- Rule: {c.rule}",
        ]
        if stability is not None:
            lines.append(f"- Without any one seed: {stability[i - 1]}")
    return "\n".join(lines)


def figures_section(figures: Sequence[str], figures_dir: str | Path, report_dir: str | Path) -> str:
    """Return the "Figures" section: ``figures`` (names in ``figures_dir``) linked from the report.

    Known figures come in the order of :data:`FIGURES`, with their captions, then the others.
    """
    root = Path(figures_dir)
    known = dict(FIGURES)
    ordered = [n for n, _ in FIGURES if n in figures] + [n for n in figures if n not in known]
    lines = ["## Figures", ""]
    if not ordered:
        lines.append(not_run(f"no figures in `{root.as_posix()}`"))
    for name in ordered:
        link = Path(os.path.relpath(root / name, Path(report_dir))).as_posix()
        caption = known.get(name, "A figure this report has no caption for.")
        lines += [f"![{Path(name).stem}]({link})", "", f"_`{name}`: {caption}_", ""]
    return "\n".join(lines).rstrip()


def pipeline_of(runs_dir: str | Path) -> Path | None:
    """Return the DVC pipeline that makes ``runs_dir``: the nearest ``dvc.yaml`` above it.

    ``runs`` gives the top-level ``dvc.yaml``, ``studies/paper/runs/tuned`` the study's
    ``studies/paper/dvc.yaml``; ``None`` when no folder above holds one.
    """
    for folder in Path(runs_dir).parents:
        if (folder / "dvc.yaml").is_file():
            return folder / "dvc.yaml"
    return None


def footer_section(
    inputs: Mapping[str, str | Path], profile: str, pipeline: str | Path | None = None
) -> str:
    """Return the "How to regenerate" footer naming the report's inputs.

    ``pipeline`` is the ``dvc.yaml`` that built the report (:func:`pipeline_of`); the footer
    names the command for it. ``None`` or the top-level one: ``make repro``.
    """
    listed = "\n".join(f"- {what}: `{Path(p).as_posix()}`" for what, p in inputs.items())
    where = None if pipeline is None else Path(os.path.relpath(pipeline)).as_posix()
    if where in (None, "dvc.yaml"):
        how = (
            "`make repro` (sets up the environment, then runs `dvc repro`), or `dvc repro` in a "
            "ready environment."
        )
    else:
        how = (
            f"`make setup`, then `dvc repro {where}` (`make repro` runs the default pipeline, "
            "not this one; the top-level README says how to run this one in parts)."
        )
    return "\n".join(
        [
            "## How to regenerate",
            "",
            f"{how} This file is rebuilt from the parameters of profile `{profile}` and:",
            "",
            listed,
            "",
            "Every number in this file comes from the pipeline's outputs; none is written by hand.",
        ]
    )
