"""``cdr vertical figures``: the vertical study's figures."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import echo_written, reported


def figures(
    plan: Annotated[
        Path, typer.Option(help="The vertical study's plan: agents, action sets, rules, runs.")
    ] = Path("studies/vertical/plan.yaml"),
    trajectories: Annotated[
        Path, typer.Option(help="The recorded test episodes (cdr evaluate --trajectory).")
    ] = Path("reports/vertical/trajectories"),
    out: Annotated[Path, typer.Option(help="The figures' folder.")] = Path(
        "reports/vertical/figures"
    ),
) -> None:
    """Draw the vertical study's trajectories with a side view, and its agents' GIFs."""
    from cdr.study.vertical_figures import write_figures

    with reported():
        echo_written(write_figures(plan, trajectories, out))
