"""``cdr ceiling counts``: one test's failures counted per encounter class."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import echo_written, reported


def counts(
    episodes: Annotated[
        list[Path],
        typer.Argument(help="Test episode tables test_<n>.csv, or folders of them."),
    ],
    encounters: Annotated[
        Path,
        typer.Option(help="The set's classes folder (`cdr ceiling encounters`): test_<n>.csv."),
    ],
    out: Annotated[Path, typer.Option(help="The folder of the counts, test_<n>.json.")],
) -> None:
    """Count each test table's episodes, failures and failures by kind per encounter class of
    its set (the plan's failures rule), to a JSON file per table."""
    from cdr.study.failures import write_counts

    with reported():
        echo_written(write_counts(episodes, encounters, out))
