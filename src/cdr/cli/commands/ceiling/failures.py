"""``cdr ceiling failures``: the ceiling ablation's failures by encounter class."""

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
        Path, typer.Option(help="The counts (JSON); the classes go to encounters/ beside it.")
    ] = Path("reports/ceiling/failures.json"),
) -> None:
    """Class every test scenario by its first conflict's geometry at detection, and count each
    finished test's failures by class (the plan's failures rule)."""
    from cdr.study.failures import write_failures

    with reported():
        echo_written(write_failures(plan, out))
