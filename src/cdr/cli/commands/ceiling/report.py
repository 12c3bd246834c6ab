"""``cdr ceiling report``: the ceiling ablation's report."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import echo_written, reported


def report(
    plan: Annotated[
        Path, typer.Option(help="The ceiling ablation's plan: arms, sets, rules, matrices.")
    ] = Path("studies/ceiling/plan.yaml"),
    out: Annotated[Path, typer.Option(help="The report (markdown).")] = Path(
        "reports/ceiling/README.md"
    ),
) -> None:
    """Write the ceiling ablation's report: its targets' cells per arm, judged by the plan."""
    from cdr.study.report.ceiling import write_report

    with reported():
        echo_written(write_report(plan, out))
