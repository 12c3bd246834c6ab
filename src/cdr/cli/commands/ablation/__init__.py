"""The ablation of ablation/dvc.yaml: one departure at a time, then the best combination."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import fail

AblationOption = Annotated[Path, typer.Option("--ablation", help="The ablation's parameter file.")]
ParamsFileOption = Annotated[
    Path | None, typer.Option(help="The study's params; default: the ablation's `params`.")
]


def configs(path: Path, params: Path | None):
    """Return the ablation of ``path`` and its base params (``params``, else the ablation's
    own), checked against each other; fail with what is wrong."""
    from cdr.common.config import ConfigError, load_params
    from cdr.study.ablation import check_configs, load_ablation

    try:
        ablation = load_ablation(path)
        base = load_params(params or Path(ablation.params))
        check_configs(base, ablation)
    except ConfigError as err:
        fail(str(err))
    return ablation, base
