"""The ``cdr`` commands, one module each (the rule: :mod:`cdr.cli.app`)."""
