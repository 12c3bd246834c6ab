"""``cdr bench env``: environment steps per second."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import ParamsOption, load


def env(
    params: ParamsOption = Path("params.yaml"),
    steps: Annotated[int, typer.Option(min=1, help="Steps per configuration.")] = 20_000,
    intruders: Annotated[
        list[int] | None, typer.Option("--intruders", help="Intruder counts (repeatable).")
    ] = None,
    vertical: Annotated[
        bool,
        typer.Option(
            "--vertical",
            help="Each mode with a 3-D form in the 2-D world and in the 3-D one (heading_altitude"
            " actions), measured in turn, with the ratio.",
        ),
    ] = False,
) -> None:
    """Print environment steps per second, single process, per observation mode and count."""
    from cdr.bench import BENCH_OBSERVATIONS, bench_env, bench_env_worlds
    from cdr.sim.env.conflict_env import OBSERVATIONS_3D

    p = load(params)
    counts = intruders or [1, 2, 4, 8]
    if vertical:
        typer.echo(f"{'observation':<13} {'intruders':>9} {'2-D steps/s':>12} "
                   f"{'3-D steps/s':>12} {'3-D/2-D':>8}")  # fmt: skip
        for mode in OBSERVATIONS_3D:
            for n in counts:
                two, three = bench_env_worlds(mode, n, steps, p.env, p.scenarios, p.scenarios_3d)
                typer.echo(
                    f"{mode:<13} {n:>9} {two.steps_per_second:>12,.0f} "
                    f"{three.steps_per_second:>12,.0f} "
                    f"{three.steps_per_second / two.steps_per_second:>8.2f}"
                )
        return
    typer.echo(f"{'observation':<13} {'intruders':>9} {'steps/s':>10} {'episodes':>9}")
    for mode in BENCH_OBSERVATIONS:
        for n in counts:
            r = bench_env(mode, n, steps=steps, env_config=p.env, generator=p.scenarios,
                          vertical_generator=p.scenarios_3d)  # fmt: skip
            typer.echo(f"{mode:<13} {n:>9} {r.steps_per_second:>10,.0f} {r.episodes:>9}")
