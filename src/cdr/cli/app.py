"""The root ``cdr`` app: every module of :mod:`cdr.cli.commands`, registered by discovery.

A module ``commands/<name>.py`` holds the command ``cdr <name>`` as its function ``<name>``
(``-`` in a command's name is ``_`` in its module's); a subpackage ``commands/<group>/`` is the
command group ``cdr <group>``, with its docstring's first paragraph as the group's help and its
modules as the group's commands. Modules whose names start with ``_`` are not commands.

The command modules are imported with :mod:`importlib`, so that the import graph (and with it
each DVC stage's deps, ``tools/stage_deps.py``) follows the one command that a stage runs. Their
module level only declares (imports of typer and :mod:`cdr.cli.common`, the options' types);
what a command computes it imports inside its function (``tests/test_cli.py`` checks both).
"""

from __future__ import annotations

import importlib
import pkgutil
from types import ModuleType

import typer

from cdr.cli import commands

HELP = "Reproducibility study of CNN-DQN airborne conflict resolution."


def _help(module: ModuleType) -> str:
    """Return the first paragraph of a group's docstring, on one line."""
    return " ".join((module.__doc__ or "").strip().split("\n\n")[0].split())


def register(parent: typer.Typer, package: ModuleType) -> None:
    """Add each command module of ``package`` to ``parent``, and each subpackage as a group."""
    for info in pkgutil.iter_modules(package.__path__):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{package.__name__}.{info.name}")
        name = info.name.replace("_", "-")
        if info.ispkg:
            group = typer.Typer(help=_help(module), no_args_is_help=True)
            register(group, module)
            parent.add_typer(group, name=name)
            continue
        function = getattr(module, info.name, None)
        if not callable(function):
            raise TypeError(f"{module.__name__}: a command module defines {info.name}()")
        parent.command(name)(function)


def build() -> typer.Typer:
    """Return the ``cdr`` app with every command of :mod:`cdr.cli.commands`."""
    root = typer.Typer(help=HELP, no_args_is_help=True, pretty_exceptions_show_locals=False)
    register(root, commands)
    return root


app = build()
