"""``cdr generate``: the scenario datasets."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import ParamsOption, fail, load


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
    traffic: Annotated[
        bool,
        typer.Option(
            "--traffic",
            help="Write the test sets of params' traffic kinds instead (cdr.sim.traffic).",
        ),
    ] = False,
    cooperative: Annotated[
        bool,
        typer.Option(
            "--cooperative",
            help="Write the test sets of the traffic kind cooperative instead, in params' "
            "traffic.cooperative_out_dir (cdr.sim.traffic).",
        ),
    ] = False,
) -> None:
    """Generate scenario datasets as Parquet: one set (--out), or all train/val/test sets.

    In a 3-D world (params' env.vertical) the sets are 3-D (docs/vertical.md); with --traffic,
    the traffic kinds' test sets are written instead, and with --cooperative the cooperative
    kind's, in a folder of their own (docs/traffic.md).
    """
    import numpy as np

    from cdr.sim.scenarios import dataset_path, generate_set, nominal_encounters, split_seed
    from cdr.sim.scenarios_3d import generate_set_3d, nominal_conflicts_3d

    p = load(params)
    world, gen = p.env.world, p.scenarios
    if traffic and cooperative:
        fail("--traffic and --cooperative write different sets: give one of them")
    if traffic or cooperative:
        flag, sets = (
            ("--traffic", "every traffic kind's sets of params")
            if traffic
            else ("--cooperative", "the cooperative kind's sets of params")
        )
        if any(v is not None for v in (intruders, count, seed, out)):
            fail(f"{flag} writes {sets}: it takes no --out/--intruders/--count/--seed")
        _generate_traffic(p, ["cooperative"] if cooperative else p.traffic.kinds)
        return
    if out is not None:
        if intruders is None or count is None or seed is None:
            fail("--out needs --intruders, --count and --seed")
        jobs = [(out, count, intruders, seed)]
    else:
        if any(v is not None for v in (intruders, count, seed)):
            fail("--intruders/--count/--seed describe one set: give --out too")
        splits = p.generate.splits
        jobs = [
            (
                dataset_path(p.generate.out_dir, split, n),
                splits[split].count,
                n,
                split_seed(splits[split].seed, n),
            )
            for split, n in p.generate.datasets()
        ]
    vertical = p.env.vertical
    for path, k, n, s in jobs:
        try:
            if vertical is None:
                written, scenarios = generate_set(k, n, s, path, gen, world)
                conflicts = nominal_encounters(scenarios, world).conflict
            else:
                written, scenarios = generate_set_3d(
                    k, n, s, path, gen, p.scenarios_3d, world, vertical
                )
                conflicts = np.isfinite(nominal_conflicts_3d(scenarios, world, vertical))
        except ValueError as err:
            fail(str(err))
        typer.echo(
            f"{written}: {k} scenarios, {n} intruder(s), seed {s}, "
            f"{conflicts.sum(axis=1).mean():.2f} nominal conflicts per scenario"
            + ("" if vertical is None else " (3-D)")
        )


def _generate_traffic(p, kinds: list[str]) -> None:
    """Write the test sets of the traffic ``kinds`` (params' traffic), each from the test
    split's seed, in each kind's folder."""
    from cdr.sim.scenarios import split_seed
    from cdr.sim.traffic import generate_traffic_set, traffic_set_path

    test = p.generate.splits["test"]
    for kind in kinds:
        for n in p.traffic.intruders:
            path = traffic_set_path(p.traffic.out_dir_of(kind), kind, n)
            seed = split_seed(test.seed, n)
            try:
                written, s = generate_traffic_set(
                    test.count, n, seed, path, p.traffic.of_kind(kind), p.scenarios, p.env.world
                )
            except ValueError as err:
                fail(str(err))
            moved = ((s.intruder_turn_deg != 0) | (s.intruder_speed_factor != 1)).mean()
            what = (
                "every intruder resolves with MVP"
                if kind == "cooperative"
                else f"{moved:.1%} of the intruders manoeuvre"
            )
            typer.echo(
                f"{written}: {test.count} scenarios, {n} intruder(s), seed {seed}, {kind}: {what}"
            )
