"""``cdr bench schedule``: the simulated wall time of pipelines on N cores."""

from __future__ import annotations

from typing import Annotated

import typer

from cdr.cli.common import fail


def schedule(
    targets: Annotated[
        list[str] | None,
        typer.Argument(help="Pipelines (dvc.yaml files) or stages, as cdr repro's."),
    ] = None,
    cores: Annotated[
        list[int] | None, typer.Option("--cores", help="Core counts to simulate (repeatable).")
    ] = None,
) -> None:
    """Print the simulated wall time of pipelines under cdr repro's scheduler on N cores.

    Each stage's time is its last run here, else what its committed outputs record (a run's
    train_seconds, a tune's seconds), else its kind's measured cost; its CPUs are those its
    params reserve. The critical path is the chain that bounds the wall time from below.
    """
    from cdr.pipeline.resources import History, cpus
    from cdr.pipeline.runner import find_root
    from cdr.pipeline.schedule import SimStage, simulate
    from cdr.pipeline.stages import Project, StageError
    from cdr.pipeline.timing import stage_seconds

    try:
        root = find_root()
        with Project(root) as project:
            groups = {t: project.plan([t]) for t in (targets or ["dvc.yaml"])}
    except StageError as err:
        fail(str(err))
    history = History(root)
    for target, infos in groups.items():
        timed = {i.address: stage_seconds(root, i, history) for i in infos}
        stages = [
            SimStage(i.address, timed[i.address][0], cpus(i.cmd, i.params), i.upstream)
            for i in infos
        ]
        sources: dict[str, int] = {}
        for _, source in timed.values():
            sources[source] = sources.get(source, 0) + 1
        typer.echo(
            f"{target}: {len(stages)} stages; times from "
            + ", ".join(f"{n} {s}" for s, n in sorted(sources.items()))
        )
        sequential = sum(st.seconds for st in stages)
        typer.echo(f"one stage at a time (dvc repro): {_hours(sequential)}")
        typer.echo(f"{'cores':>6} {'wall':>9} {'speed-up':>9}  bound")
        for n in cores or [2, 8, 32, 128]:
            plan = simulate(stages, n)
            typer.echo(
                f"{n:>6} {_hours(plan.wall_seconds):>9} {sequential / plan.wall_seconds:>8.1f}x  "
                f"{plan.bound}"
            )
        plan = simulate(stages, 1)
        longest = max(plan.critical_path, key=lambda a: timed[a][0])
        typer.echo(
            f"critical path {_hours(plan.critical_seconds)}: "
            + " -> ".join(plan.critical_path)
            + f" (longest: {longest}, {_hours(timed[longest][0])})\n"
        )


def _hours(seconds: float) -> str:
    minutes = round(seconds / 60)
    return f"{minutes // 60}h{minutes % 60:02d}m"
