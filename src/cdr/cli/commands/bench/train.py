"""``cdr bench train``: training steps per second."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import ParamsOption, fail, load


def train(
    params: ParamsOption = Path("params.yaml"),
    timesteps: Annotated[
        int | None, typer.Option(min=1, help="Steps per measurement; default: train.timesteps.")
    ] = None,
    models: Annotated[
        list[str] | None, typer.Option("--model", help="cnn and/or mlp (repeatable).")
    ] = None,
    preset: Annotated[
        str | None,
        typer.Option(
            help="paper (Table 1), tuned (the tune stage's values) or best (the ablation's "
            "combination); default: train.preset, what the study trains."
        ),
    ] = None,
    repeats: Annotated[
        int, typer.Option(min=1, help="Measure each this many times, in turn; print medians.")
    ] = 1,
    memory_formats: Annotated[
        list[str] | None,
        typer.Option(
            "--memory-format",
            help="channels_last and/or default: the CNN's convolution layout, measured in turn "
            "in this one run (repeatable); default: params' train.channels_last.",
        ),
    ] = None,
) -> None:
    """Print training steps/s of `cdr train` next to bare SB3 DQN on a trivial env."""
    import tempfile

    from cdr.bench import bench_train

    p = load(params)
    layouts = {"channels_last": True, "default": False}
    for name in memory_formats or []:
        if name not in layouts:
            fail(f"--memory-format must be one of {', '.join(layouts)}, got {name!r}")
    variants = [
        p.model_copy(update={"train": p.train.model_copy(update={"channels_last": layouts[f]})})
        for f in memory_formats or []
    ] or [p]
    typer.echo(
        f"{'model':<6} {'preset':<6} {'format':<13} {'steps':>7} {'loop':>8} {'run':>8} "
        f"{'bare SB3':>9} {'loop/bare':>10} {'run/bare':>9}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        for m in models or ["mlp", "cnn"]:
            for variant in variants:
                try:
                    r = bench_train(
                        m, timesteps or p.train.budget(m), variant, tmp, preset, repeats
                    )
                except (ValueError, FileNotFoundError) as err:
                    fail(str(err))
                typer.echo(
                    f"{m:<6} {r.preset:<6} {r.memory_format:<13} {r.timesteps:>7} "
                    f"{r.loop_steps_per_second:>8.0f} {r.run_steps_per_second:>8.0f} "
                    f"{r.bare_steps_per_second:>9.0f} {r.ratio:>10.2f} {r.run_ratio:>9.2f}"
                )
