"""``cdr train``: one DQN run."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import ParamsOption, fail, load, reported


def train(
    model: Annotated[
        str,
        typer.Option(
            help="cnn (the paper's CNN-DQN) or mlp (its MLP-DQN); what each reads is params' "
            "train.observations (the paper's: images for cnn, positions for mlp)."
        ),
    ],
    intruders: Annotated[int, typer.Option(min=1, help="Intruders per scenario.")],
    seed: Annotated[int, typer.Option(min=0, help="Seeds Python, numpy, torch and the env.")] = 0,
    preset: Annotated[
        str | None,
        typer.Option(
            help="paper (Table 1), tuned (needs the tune stage) or best (the ablation's "
            "combination, train.best_preset); default: params' train.preset."
        ),
    ] = None,
    episodes: Annotated[
        int | None,
        typer.Option(
            min=1,
            help="Train for this many episodes (instead of steps); default: params' "
            "train.episodes, when set.",
        ),
    ] = None,
    timesteps: Annotated[
        int | None,
        typer.Option(
            min=1,
            help="Train for this many steps; default: params' train.timesteps (when "
            "train.episodes is not set).",
        ),
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option(help="Run directory; default: <train.out_dir>/<model>_<intruders>_s<seed>."),
    ] = None,
    models_out: Annotated[
        Path | None,
        typer.Option(
            help="Where the model files go; default: --out when given, else "
            "<train.models_dir>/<model>_<intruders>_s<seed>."
        ),
    ] = None,
    resume: Annotated[
        bool,
        typer.Option(
            help="Continue the run in --out from its last checkpoint, as if it had not stopped."
        ),
    ] = False,
    params: ParamsOption = Path("params.yaml"),
) -> None:
    """Train one DQN (SB3) on the training scenarios, evaluating on the validation set."""
    from cdr.agents import MODELS, PRESETS
    from cdr.common.names import MODEL_BEST
    from cdr.learn.training import RunSpec, models_dir, run_dir
    from cdr.learn.training import train as train_run

    p = load(params)
    if model not in MODELS:
        fail(f"--model must be one of {MODELS}, got {model!r}")
    preset = preset or p.train.preset
    if preset not in PRESETS:
        fail(f"--preset must be one of {PRESETS}, got {preset!r}")
    if episodes is not None and timesteps is not None:
        fail("give --episodes or --timesteps, not both")
    spec = RunSpec(
        model=model,
        n_intruders=intruders,
        seed=seed,
        preset=preset,
        episodes=episodes,
        timesteps=timesteps,
        out=out or run_dir(p, model, intruders, seed),
        models_out=models_out or out or models_dir(p, model, intruders, seed),
    )
    with reported():
        result = train_run(spec, p, resume=resume)
    nan = float("nan")
    f = result.final
    typer.echo(
        f"\n{spec.name}: {result.episodes} episodes, {result.timesteps} steps "
        f"in {result.seconds:.0f} s\n"
        f"  validation: success {f.get('success_rate', nan):.3f}, CRR {f.get('crr', nan):.3f}, "
        f"collisions {f.get('collision_rate', nan):.3f}\n"
        f"  best model: {spec.models / MODEL_BEST}  (MLflow run {result.run_id})"
    )
