"""``cdr ablation baselines``: the ablation's baselines on its test sets."""

from __future__ import annotations

from pathlib import Path

from cdr.cli.commands.ablation import AblationOption, ParamsFileOption, configs
from cdr.cli.common import echo_written, reported


def baselines(
    ablation: AblationOption = Path("ablation/params.yaml"),
    params: ParamsFileOption = None,
) -> None:
    """Fly the ablation's baselines over every test set its runs are tested on."""
    from cdr.study.ablation import baselines_stage

    a, base = configs(ablation, params)
    with reported():
        echo_written(baselines_stage(base, a))
