"""``cdr ceiling select``: the rule next_best's combination of the improving options."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import echo_written, reported


def select(
    plan: Annotated[
        Path, typer.Option(help="The ceiling ablation's plan: arms, sets, rules, matrices.")
    ] = Path("studies/ceiling/plan.yaml"),
    metrics: Annotated[
        Path, typer.Option(help="The test metrics (<set>/<arm>/cnn_<k>_s<seed>/test_<n>.json).")
    ] = Path("reports/ceiling/metrics"),
    out: Annotated[
        Path, typer.Option(help="The combined run's params file (YAML, extends ../params.yaml).")
    ] = Path("studies/ceiling/params/combined.yaml"),
) -> None:
    """Combine the options that improve on the base (the plan's rule next_best: the larger
    gain first, one left out that sets a key a larger gain set or that the params refuse) into
    the params of the plan's option `combined`, which must train and test as they say."""
    from cdr.study.report.ceiling import write_combined

    with reported():
        echo_written(write_combined(plan, metrics, out))
