"""``cdr ablation report``: the ablation's report."""

from __future__ import annotations

from pathlib import Path

from cdr.cli.commands.ablation import AblationOption, ParamsFileOption, configs
from cdr.cli.common import echo_written, reported


def report(
    ablation: AblationOption = Path("ablation/params.yaml"),
    params: ParamsFileOption = None,
) -> None:
    """Write reports/ablation/README.md, summary.json and the learning-curve figure."""
    from cdr.study.report.ablation import write_report

    a, base = configs(ablation, params)
    with reported():
        echo_written(write_report(base, a))
