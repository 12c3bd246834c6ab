"""``cdr ceiling failures``: the ceiling ablation's failures by encounter class, gathered."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import echo_written, reported


def failures(
    plan: Annotated[
        Path, typer.Option(help="The ceiling ablation's plan: arms, sets, rules, matrices.")
    ] = Path("studies/ceiling/plan.yaml"),
    out: Annotated[
        Path,
        typer.Option(help="The failures file (JSON); read from encounters/ and counts/ beside it."),
    ] = Path("reports/ceiling/failures.json"),
) -> None:
    """Gather every finished test's failures by encounter class (`cdr ceiling counts`) with
    each set's classes (`cdr ceiling encounters`) into one file (the plan's failures rule)."""
    from cdr.study.failures import write_failures

    with reported():
        echo_written(write_failures(plan, out))
