"""``cdr vertical report``: the vertical study's report."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import echo_written, reported


def report(
    plan: Annotated[
        Path, typer.Option(help="The vertical study's plan: agents, action sets, rules, runs.")
    ] = Path("studies/vertical/plan.yaml"),
    out: Annotated[Path, typer.Option(help="The report (markdown).")] = Path(
        "reports/vertical/README.md"
    ),
) -> None:
    """Write the vertical study's report: what the altitude actions change, per agent and count."""
    from cdr.study.report.vertical import write_report

    with reported():
        echo_written(write_report(plan, out))
