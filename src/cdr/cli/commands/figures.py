"""``cdr figures``: the default study's figures."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import ParamsOption, load


def figures(
    params: ParamsOption = Path("params.yaml"),
    metrics_dir: Annotated[Path, typer.Option(help="Test-set summaries.")] = Path(
        "reports/metrics"
    ),
    trajectories_dir: Annotated[
        Path, typer.Option(help="Episodes recorded by cdr evaluate --trajectories-dir.")
    ] = Path("reports/trajectories"),
    out_dir: Annotated[Path, typer.Option(help="Where the figures go.")] = Path("reports/figures"),
) -> None:
    """Draw the paper's figures 3-6 and this study's extra figures from the study's outputs."""
    from cdr.study.plots import make_figures

    p = load(params)
    written = make_figures(
        p,
        Path(p.train.out_dir),
        metrics_dir,
        out_dir,
        p.train.seeds,
        trajectories_dir=trajectories_dir,
    )
    for path in written:
        typer.echo(f"wrote {path}")
