"""The ``cdr`` command line: one command per DVC stage, each parsing arguments and calling one
function of the package."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.config import ConfigError, load_params

app = typer.Typer(
    help="Reproducibility study of CNN-DQN airborne conflict resolution.",
    no_args_is_help=True,
    pretty_exceptions_show_locals=False,
)
bench_app = typer.Typer(help="Speed benchmarks (numbers for the README; not tests).")
app.add_typer(bench_app, name="bench")

ParamsOption = Annotated[
    Path, typer.Option("--params", help="The study's parameter file (validated before use).")
]


def _fail(message: str) -> None:
    typer.secho(f"error: {message}", fg=typer.colors.RED, err=True)
    raise typer.Exit(code=2)


def _params(path: Path):
    try:
        return load_params(path)
    except ConfigError as err:
        _fail(str(err))


@app.command()
def generate(
    params: ParamsOption = Path("params.yaml"),
    intruders: Annotated[
        int | None, typer.Option(help="Intruders per scenario (one set; needs --out).")
    ] = None,
    count: Annotated[int | None, typer.Option(help="Number of scenarios (one set).")] = None,
    seed: Annotated[int | None, typer.Option(help="Seed of the set (one set).")] = None,
    out: Annotated[
        Path | None,
        typer.Option(help="Write one set here. Without it, write every set of params' generate."),
    ] = None,
) -> None:
    """Generate scenario datasets as Parquet: one set (--out), or all train/val/test sets."""
    from cdr.scenarios import dataset_path, generate_set, nominal_encounters, split_seed

    p = _params(params)
    world, gen = p.env.world, p.scenarios
    if out is not None:
        if intruders is None or count is None or seed is None:
            _fail("--out needs --intruders, --count and --seed")
        jobs = [(out, count, intruders, seed)]
    else:
        if any(v is not None for v in (intruders, count, seed)):
            _fail("--intruders/--count/--seed describe one set: give --out too")
        jobs = [
            (dataset_path(p.generate.out_dir, split, n), spec.count, n, split_seed(spec.seed, n))
            for split, spec in p.generate.splits.items()
            for n in p.generate.intruders
        ]
    for path, k, n, s in jobs:
        try:
            written, scenarios = generate_set(k, n, s, path, gen, world)
        except ValueError as err:
            _fail(str(err))
        enc = nominal_encounters(scenarios, world)
        typer.echo(
            f"{written}: {k} scenarios, {n} intruder(s), seed {s}, "
            f"{enc.conflict.sum(axis=1).mean():.2f} nominal conflicts per scenario"
        )


@bench_app.command("env")
def bench_env_command(
    params: ParamsOption = Path("params.yaml"),
    steps: Annotated[int, typer.Option(min=1, help="Steps per configuration.")] = 20_000,
    intruders: Annotated[
        list[int] | None, typer.Option("--intruders", help="Intruder counts (repeatable).")
    ] = None,
) -> None:
    """Print environment steps per second, single process, per observation mode and count."""
    from cdr.bench import bench_env

    p = _params(params) if params.exists() else None
    env_cfg = p.env if p else None
    gen = p.scenarios if p else None
    typer.echo(f"{'observation':<12} {'intruders':>9} {'steps/s':>10} {'episodes':>9}")
    for mode in ("positions", "image"):
        for n in intruders or [1, 2, 4, 8]:
            r = bench_env(mode, n, steps=steps, env_config=env_cfg, generator=gen)
            typer.echo(f"{mode:<12} {n:>9} {r.steps_per_second:>10,.0f} {r.episodes:>9}")


if __name__ == "__main__":
    app()
