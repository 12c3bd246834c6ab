"""``cdr solvable``: how many scenarios a simple manoeuvre solves."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import ParamsOption, fail, load


def solvable(
    scenarios: Annotated[Path, typer.Argument(help="A stored scenario set (Parquet).")],
    first: Annotated[
        int | None, typer.Option(min=1, help="Check the first n scenarios only.")
    ] = None,
    params: ParamsOption = Path("params.yaml"),
) -> None:
    """Count the scenarios that a simple manoeuvre flies without any loss of separation."""
    from tqdm.auto import tqdm

    from cdr.sim.env import ConflictEnv
    from cdr.sim.feasibility import find_manoeuvre
    from cdr.sim.scenarios import load_scenarios

    p = load(params)
    if p.env.vertical is not None:
        fail("cdr solvable searches the 2-D world's manoeuvres only; params set env.vertical")
    try:
        s = load_scenarios(scenarios, p.env.world)
    except (OSError, ValueError) as err:
        fail(str(err))
    if first is not None:
        s = s.head(min(first, len(s)))
    env = ConflictEnv(s.n_intruders, "positions", config=p.env, scenarios=s)
    unsolved = [
        i for i in tqdm(range(len(s)), unit="scenario") if find_manoeuvre(env, s[i]) is None
    ]
    typer.echo(
        f"{scenarios}: {len(s) - len(unsolved)} of {len(s)} scenarios flown clear by a simple "
        f"manoeuvre; unsolved: {unsolved[:20] or 'none'}{' ...' if len(unsolved) > 20 else ''}"
    )
