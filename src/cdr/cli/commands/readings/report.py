"""``cdr readings report``: the readings report."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import echo_written, reported


def report(
    plan: Annotated[
        Path, typer.Option(help="The readings study's plan: points, readings, rules, runs.")
    ] = Path("studies/readings/plan.yaml"),
    out: Annotated[Path, typer.Option(help="The report (markdown).")] = Path(
        "reports/readings/README.md"
    ),
) -> None:
    """Write the readings report: each reading's verdict on each of the paper's claims."""
    from cdr.study.report.readings import write_report

    with reported():
        echo_written(write_report(plan, out))
