"""``cdr ablation train``: every run of one configuration."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.commands.ablation import AblationOption, ParamsFileOption, configs
from cdr.cli.common import reported


def train(
    config: Annotated[str, typer.Option(help="A configuration of the ablation, or best.")],
    ablation: AblationOption = Path("ablation/params.yaml"),
    params: ParamsFileOption = None,
) -> None:
    """Train every seed (and, for best, every intruder count) of one configuration."""
    from cdr.study.ablation import train_stage

    a, base = configs(ablation, params)
    with reported():
        train_stage(base, a, config)
