"""``cdr tune``: the Optuna study of the DQN's hyperparameters."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import ParamsOption, fail, load


def tune(
    model: Annotated[str, typer.Option(help="cnn or mlp: one Optuna study per model.")],
    n_trials: Annotated[
        int | None, typer.Option(min=1, help="Trials to run now; default: tune.models.<model>.")
    ] = None,
    storage: Annotated[
        str | None,
        typer.Option(
            help="sqlite:///optuna.db (default), journal:FILE (several local processes) or a "
            "PostgreSQL URL (several machines, each running cdr tune on the same study)."
        ),
    ] = None,
    n_workers: Annotated[
        int | None, typer.Option(min=1, help="Local worker processes sharing the trials.")
    ] = None,
    study: Annotated[str | None, typer.Option(help="Study name; default cdr-<model>-<k>i.")] = None,
    fresh: Annotated[
        bool, typer.Option(help="Delete an existing study of that name first (the DVC stage).")
    ] = False,
    params: ParamsOption = Path("params.yaml"),
) -> None:
    """Tune the DQN's hyperparameters with Optuna; write the tuned preset."""
    from cdr.agents import MODELS
    from cdr.learn.tuning import tune as run_tune

    p = load(params)
    if model not in MODELS:
        fail(f"--model must be one of {MODELS}, got {model!r}")
    try:
        s = run_tune(p, model, n_trials, storage, n_workers, study, fresh=fresh)
    except (ValueError, RuntimeError, FileNotFoundError) as err:
        fail(str(err))
    typer.echo(
        f"study {s['study']}: {s['n_trials']} trials ({s['n_enqueued']} enqueued, "
        f"{s['n_sampled']} sampled, {s['n_tpe']} of them by TPE; {s['n_complete']} complete, "
        f"{s['n_pruned']} pruned, {s['n_failed']} failed); best value {s['best_value']:.4f} "
        f"(trial {s['best_trial']}, {s['best_origin']}): {s['best_params']}"
    )
