"""``cdr ablation select``: the best combination of the improving departures."""

from __future__ import annotations

from pathlib import Path

import typer

from cdr.cli.commands.ablation import AblationOption, ParamsFileOption, configs
from cdr.cli.common import reported


def select(
    ablation: AblationOption = Path("ablation/params.yaml"),
    params: ParamsFileOption = None,
) -> None:
    """Combine the improving departures into the best preset (reports/ablation/best.yaml)."""
    from cdr.study.ablation import select_stage

    a, base = configs(ablation, params)
    with reported():
        best = select_stage(a, base)
    typer.echo(f"best: {best['about']}")
