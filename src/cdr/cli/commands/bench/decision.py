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
        Path | None, typer.Option(help="Also write the measurements here (JSON), the CPU beside.")
    ] = None,
) -> None:
    """Print the median and 90th-percentile milliseconds per greedy decision of a model and of
    geometric policies, on the same test scenarios (params' generate.out_dir) at each count."""
    import dataclasses
    import json
    import os

    import torch

    from cdr.agents import load_model
    from cdr.bench import bench_decisions, cpu_model
    from cdr.common.atomic import write_text
    from cdr.common.config import PAPER_OBSERVATIONS
    from cdr.outputs.records import RunInfo
    from cdr.sim.baselines import make_baseline
    from cdr.sim.scenarios import dataset_path
    from cdr.sim.scenarios_3d import load_scenario_set

    p = load(params)
    with reported():
        trained = RunInfo.read(model.parent)
        # The network and observation the model was trained with (run.json); a bare zip: the
        # network asked for (the CNN by default) on the paper's observation for it.
        kind = network or (trained.model if trained else "cnn")
        if kind not in PAPER_OBSERVATIONS:
            raise ValueError(f"--network must be one of {sorted(PAPER_OBSERVATIONS)}, got {kind!r}")
        agent = load_model(model, kind)
        observation = (trained and trained.observation) or PAPER_OBSERVATIONS[kind]
        geometric = {b: make_baseline(b, p.env.world, p.env.vertical, p.env.actions)
                     for b in baselines or ["planner"]}  # fmt: skip
        torch.set_num_threads(torch_threads)
        machine = {"cpu": cpu_model(), "cores": os.cpu_count(),
                   "torch_threads": torch.get_num_threads()}  # fmt: skip
        typer.echo(f"CPU: {machine['cpu']}, {machine['cores']} cores; torch threads "
                   f"{machine['torch_threads']}; {episodes} scenarios per count")  # fmt: skip
        results = []
        typer.echo(f"{'policy':<18} {'intruders':>9} {'decisions':>9} {'median ms':>10} "
                   f"{'p90 ms':>8} {'network':>8} {'obs+step':>9}")  # fmt: skip
        for n in intruders or [1, 4, 8]:
            scenarios = load_scenario_set(dataset_path(p.generate.out_dir, "test", n), p.env)
            runs = [(observation, agent, model.parent.name)]
            runs += [("positions", policy, name) for name, policy in geometric.items()]
            for obs_mode, policy, name in runs:
                r = bench_decisions(policy, name, scenarios, obs_mode, p.env, episodes)
                results.append({"learned": policy is agent, **dataclasses.asdict(r)})
                parts = (
                    f"{r.network_ms:>8.3f} {r.observation_ms:>9.3f}"
                    if r.network_ms is not None
                    else f"{'–':>8} {'–':>9}"
                )
                typer.echo(f"{name:<18} {n:>9} {r.decisions:>9} {r.median_ms:>10.3f} "
                           f"{r.p90_ms:>8.3f} {parts}")  # fmt: skip
        if out is not None:
            record = {**machine, "model": str(model), "observation": observation,
                      "episodes": episodes, "results": results}  # fmt: skip
            write_text(out, json.dumps(record, indent=1) + "\n")
            typer.echo(f"wrote {out}")
