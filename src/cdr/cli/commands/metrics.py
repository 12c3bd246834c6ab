"""``cdr metrics``: every policy's committed results, as a table."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import fail


def metrics(
    metrics_dir: Annotated[
        Path,
        typer.Option(
            help="Test-set summaries: reports/metrics (the default study), reports/paper/metrics "
            "(the paper-budget study), reports/paper_best/metrics, ..."
        ),
    ] = Path("reports/metrics"),
) -> None:
    """Print every policy's results on its own test sets: seed means with 95% intervals.

    The table of the report (reports/README.md), read from the committed test summaries: no
    model, no data, nothing run. `dvc metrics show` prints every file's every number instead.
    """
    from cdr.outputs.results import load_test_metrics
    from cdr.study.report.render import results_table

    if not metrics_dir.is_dir():
        fail(f"{metrics_dir}: no such folder of test summaries (cdr evaluate --all-tests DIR)")
    typer.echo(f"{metrics_dir}\n\n{results_table(load_test_metrics(metrics_dir))}")
