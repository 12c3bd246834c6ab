"""``cdr ablation evaluate``: every run of one configuration on its test sets."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.commands.ablation import AblationOption, ParamsFileOption, configs
from cdr.cli.common import echo_written, reported


def evaluate(
    config: Annotated[str, typer.Option(help="A configuration of the ablation, or best.")],
    ablation: AblationOption = Path("ablation/params.yaml"),
    params: ParamsFileOption = None,
) -> None:
    """Test every run of one configuration on its test sets."""
    from cdr.study.ablation import evaluate_stage

    a, base = configs(ablation, params)
    with reported():
        echo_written(evaluate_stage(base, a, config))
