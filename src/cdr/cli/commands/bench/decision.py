"""``cdr bench decision``: the wall time of one decision, learned policy against the planner."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import ParamsOption, load, reported


def decision(
    model: Annotated[
        Path,
        typer.Option(
            help="A trained CNN or MLP model zip (its run.json beside it gives the observation)."
        ),
    ],
    params: ParamsOption = Path("params.yaml"),
    network: Annotated[
        str | None,
        typer.Option(help="cnn or mlp; default: the run.json beside the model, else cnn."),
    ] = None,
    intruders: Annotated[
        list[int] | None, typer.Option("--intruders", help="Intruder counts (repeatable).")
    ] = None,
    baselines: Annotated[
        list[str] | None,
        typer.Option("--baseline", help="Geometric policies timed beside it (repeatable)."),
    ] = None,
    episodes: Annotated[
        int, typer.Option(min=1, help="Test scenarios flown per policy and count.")
    ] = 100,
    torch_threads: Annotated[int, typer.Option(min=1, help="torch threads.")] = 1,
    out: Annotated[
        Path | None, typer.Option(help="Also write the record here (JSON), the CPU beside.")
    ] = None,
) -> None:
    """Print the median and 90th-percentile milliseconds per greedy decision of a model and of
    geometric policies, on the same test scenarios (params' generate.out_dir) at each count."""
    import json

    import torch

    from cdr.bench import decision_record
    from cdr.common.atomic import write_text

    p = load(params)
    torch.set_num_threads(torch_threads)
    with reported():
        record = decision_record(
            model, p, intruders or [1, 4, 8], baselines or ["planner"], episodes, network
        )
    typer.echo(f"CPU: {record['cpu']}, {record['cores']} cores; torch threads "
               f"{record['torch_threads']}; {episodes} scenarios per count")  # fmt: skip
    typer.echo(f"{'policy':<18} {'intruders':>9} {'episodes':>8} {'decisions':>9} "
               f"{'median ms':>10} {'p90 ms':>8} {'network':>8} {'obs+step':>9}")  # fmt: skip
    for r in record["results"]:
        parts = (
            f"{r['network_ms']:>8.3f} {r['observation_ms']:>9.3f}"
            if r["learned"]
            else f"{'–':>8} {'–':>9}"
        )
        typer.echo(
            f"{r['policy']:<18} {r['n_intruders']:>9} {r['episodes']:>8} {r['decisions']:>9} "
            f"{r['median_ms']:>10.3f} {r['p90_ms']:>8.3f} {parts}"
        )
    if out is not None:
        write_text(out, json.dumps(record, indent=1) + "\n")
        typer.echo(f"wrote {out}")
