"""``cdr ceiling encounters``: each test scenario's encounter class."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import echo_written, reported


def encounters(
    plan: Annotated[
        Path, typer.Option(help="The ceiling ablation's plan: arms, sets, rules, matrices.")
    ] = Path("studies/ceiling/plan.yaml"),
    out: Annotated[
        Path, typer.Option(help="The folder of the classes tables, <set>/test_<n>.csv.")
    ] = Path("reports/ceiling/encounters"),
) -> None:
    """Class every test scenario of the plan by its first conflict's geometry at detection
    (the plan's failures rule), one table per set."""
    from cdr.study.encounter_classes import write_encounters

    with reported():
        echo_written(write_encounters(plan, out))
