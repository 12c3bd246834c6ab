"""``cdr report``: the default study's report."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import ParamsOption, load


def report(
    params: ParamsOption = Path("params.yaml"),
    metrics_dir: Annotated[Path, typer.Option(help="Test-set summaries.")] = Path(
        "reports/metrics"
    ),
    figures_dir: Annotated[Path, typer.Option(help="The figures.")] = Path("reports/figures"),
    out: Annotated[Path, typer.Option(help="The report.")] = Path("reports/README.md"),
) -> None:
    """Write reports/README.md: what was run, results with CIs, the paper's claims checked."""
    from cdr.study.report import build_report

    p = load(params)
    path = build_report(
        p,
        runs_dir=Path(p.train.out_dir),
        metrics_dir=metrics_dir,
        figures_dir=figures_dir,
        tuned_path=Path(p.tune.best_params_dir),
        tune_dir=Path(p.tune.summary_dir),
        out=out,
        profile=p.profile,
    )
    typer.echo(f"wrote {path}")
