"""The ``cdr`` command line: one command per DVC stage, each parsing arguments and calling one
function of the package.

Each command is a module of its own under :mod:`cdr.cli.commands` (``commands/train.py`` is
``cdr train``; a subpackage is a command group: ``commands/ablation/train.py`` is ``cdr ablation
train``), found by :func:`cdr.cli.app.build` when the command line starts. So a DVC stage
depends on its own command's module, not on every command's: a new command stales no stage.
"""

from cdr.cli.app import app

__all__ = ["app"]
