"""What every ``cdr`` command shares: the params option, loading params, and failing clearly."""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, NoReturn

import typer

from cdr.common.config import ConfigError, Params, load_params

ParamsOption = Annotated[
    Path, typer.Option("--params", help="The study's parameter file (validated before use).")
]

#: The errors that a command reports as a message (the input that is wrong), not a traceback.
INPUT_ERRORS: tuple[type[Exception], ...] = (ConfigError, ValueError, FileNotFoundError)


def fail(message: str) -> NoReturn:
    """Print ``error: message`` to stderr and exit with status 2 (a usage error)."""
    typer.secho(f"error: {message}", fg=typer.colors.RED, err=True)
    raise typer.Exit(code=2)


def load(path: Path) -> Params:
    """Return the validated params of ``path``, or fail with what is wrong in it."""
    try:
        return load_params(path)
    except ConfigError as err:
        fail(str(err))


@contextmanager
def reported(*errors: type[Exception]) -> Iterator[None]:
    """Turn the errors of bad input raised inside (default: :data:`INPUT_ERRORS`) into
    :func:`fail`'s message."""
    caught = errors or INPUT_ERRORS
    try:
        yield
    except caught as err:
        fail(str(err))


def echo_written(paths: Iterable[Path]) -> None:
    """Print ``wrote PATH`` for each file a command writes, as it writes it (call it inside
    :func:`reported`, with the call that computes ``paths``, so that its errors are caught)."""
    for path in paths:
        typer.echo(f"wrote {path}")
