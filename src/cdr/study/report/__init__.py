"""``reports/README.md`` from the pipeline's outputs: what was run, the results, the paper's claims.

Every number in the report is read from a file: the pipeline's outputs, through
:mod:`cdr.outputs.results`, and the paper's claims, numbers and thresholds, from the claims file
``cdr/claims.yaml`` (:func:`load_claims`). Any input may be missing; that part of the report then
says "Not run". The package is split as the work is:

| Module                         | Does                                                         |
|--------------------------------|--------------------------------------------------------------|
| :mod:`cdr.outputs.results`     | loading: runs, training curves, test metrics, tuning, figures|
| :mod:`cdr.study.report.claims` | deciding: aggregation over seeds, comparisons, verdicts      |
| :mod:`cdr.study.report.render` | rendering: one markdown section per function                 |
| :mod:`cdr.study.report.stability` | each verdict with any one seed left out (fragile or not)  |
| :mod:`cdr.study.report.text`   | number and table formatting                                  |

The report is deterministic: rows are sorted, floats have fixed formats and nothing depends on
the clock, so two builds from the same files give the same bytes.
"""

from __future__ import annotations

from pathlib import Path

from cdr.common.atomic import write_text
from cdr.common.config import Params
from cdr.outputs import results
from cdr.study.report import stability
from cdr.study.report.claims import (
    Claim,
    Claims,
    Comparison,
    Verdict,
    compare_intervals,
    convergence_episode,
    decide,
    final_training_success,
    load_claims,
    own_test_results,
    paper_claims,
    seed_mean_curve,
)
from cdr.study.report.render import (
    baseline_comparisons,
    baseline_verdicts,
    claims_section,
    figures_section,
    footer_section,
    generalization_section,
    header_section,
    hyperparameters_section,
    per_run_table,
    pipeline_of,
    results_section,
    results_table,
    tuning_table,
    verdicts_section,
)
from cdr.study.report.text import fmt, fmt_ci

__all__ = [
    "Claim",
    "Claims",
    "Comparison",
    "Verdict",
    "baseline_comparisons",
    "baseline_verdicts",
    "build_report",
    "claims_section",
    "compare_intervals",
    "convergence_episode",
    "decide",
    "figures_section",
    "final_training_success",
    "fmt",
    "fmt_ci",
    "footer_section",
    "generalization_section",
    "header_section",
    "hyperparameters_section",
    "load_claims",
    "own_test_results",
    "paper_claims",
    "per_run_table",
    "pipeline_of",
    "provenance",
    "results_section",
    "results_table",
    "seed_mean_curve",
    "tuning_table",
    "verdicts_section",
]


#: What the results are the output of: the package, the parameters and the pipeline.
CODE_PATHS = ("src", "params.yaml", "dvc.yaml")


def provenance(root: str | Path | None = None) -> dict[str, str]:
    """Return the code's git commit (``git.commit``) and package versions (``version.<dist>``).

    The commit is the last one that changed :data:`CODE_PATHS`, not HEAD: committing the
    results that this code produced (dvc.lock, reports/) does not change it, so the report
    rebuilt from a clone of that commit is the committed one, byte for byte. Only fields that
    stay the same between two builds from the same checkout: no timestamps, and not
    ``git.dirty``, which writing the report itself can flip.
    """
    from cdr.learn.tracking import _git, run_tags

    where = Path.cwd() if root is None else Path(root)
    tags = run_tags(root=where)
    kept = {k: v for k, v in tags.items() if k == "git.commit" or k.startswith("version.")}
    top = _git(["rev-parse", "--show-toplevel"], where)
    code = _git(["log", "-1", "--format=%H", "--", *CODE_PATHS], Path(top)) if top else None
    if code:
        kept["git.commit"] = code
    return kept


def build_report(
    params: Params,
    runs_dir: Path,
    metrics_dir: Path,
    figures_dir: Path,
    tuned_path: Path,
    tune_dir: Path,
    out: Path,
    profile: str = "default",
    claims_path: Path | None = None,
) -> Path:
    """Write the study's report (``reports/README.md``) atomically from its inputs; return ``out``.

    ``claims_path`` is the claims file (default: the one shipped with ``cdr``). Any other input
    may be missing: its section then says "Not run".
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    window = params.train.rolling_window
    claims = load_claims(claims_path)
    summaries = results.load_run_summaries(runs_dir)
    curves = results.load_training_curves(runs_dir, window)
    tests = results.load_test_metrics(metrics_dir)
    tuned = results.load_tuned(tuned_path)
    tuning = results.load_tuning_summaries(tune_dir)
    decided = paper_claims(curves, tests, window, claims)
    seeds = stability.seeds_of(curves, tests)
    ids = [spec["id"] for spec in claims.claims]

    def claims_without(seed: int) -> dict[str, str]:
        c, t = stability.without_seed(curves, tests, seed)
        return {i: d.verdict for i, d in zip(ids, paper_claims(c, t, window, claims), strict=True)}

    claim_flips = stability.flips(
        {i: d.verdict for i, d in zip(ids, decided, strict=True)}, claims_without, seeds
    )
    baselines = claims.reference_baselines

    def baselines_without(seed: int) -> dict[tuple[str, int, str, str], str]:
        return baseline_comparisons(stability.without_seed(curves, tests, seed)[1], baselines)

    baseline_flips = stability.flips(
        baseline_comparisons(tests, baselines), baselines_without, seeds
    )
    rule = stability.rule_text(seeds)
    sections = [
        header_section(params, summaries, profile, provenance(out.parent)),
        results_section(tests),
        verdicts_section(tests, baselines, baseline_flips, rule),
        generalization_section(tests),
        hyperparameters_section(params, tuned, tuning),
        claims_section(
            decided,
            params,
            claims,
            [stability.stability_text(i, claim_flips, seeds) for i in ids],
            rule,
        ),
        figures_section(results.list_figures(figures_dir), figures_dir, out.parent),
        footer_section(
            {
                "Training runs": runs_dir,
                "Test metrics": metrics_dir,
                "Tuned parameters": tuned_path,
                "Tuning summaries": tune_dir,
                "Figures": figures_dir,
            },
            profile,
            pipeline_of(runs_dir),
        ),
    ]
    return write_text(out, "\n\n".join(sections) + "\n")
