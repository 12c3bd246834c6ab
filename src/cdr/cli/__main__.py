"""``python -m cdr.cli``: the ``cdr`` command."""

from cdr.cli import app

app()
