"""``cdr repro``: the stale stages, in parallel on Ray."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import fail


def repro(
    targets: Annotated[
        list[str] | None,
        typer.Argument(help="As dvc repro's: dvc.yaml files, stages (file:stage), a --glob."),
    ] = None,
    glob: Annotated[bool, typer.Option(help="Targets are stage name patterns.")] = False,
    single_item: Annotated[
        bool, typer.Option("--single-item", "-s", help="Only the targets, not their upstream.")
    ] = False,
    force: Annotated[bool, typer.Option("--force", "-f", help="Run even if up to date.")] = False,
    allow_missing: Annotated[
        bool, typer.Option(help="A stage whose only change is missing data is up to date.")
    ] = False,
    pull: Annotated[
        bool,
        typer.Option(
            help="Pull a stage's missing outputs from the remote instead of "
            "running it, where nothing else changed."
        ),
    ] = False,
    dry: Annotated[bool, typer.Option(help="Print what would run; run nothing.")] = False,
    address: Annotated[
        str | None,
        typer.Option(
            help="An existing Ray cluster (ray://host:10001 or host:6379); default: "
            "$RAY_ADDRESS, else Ray embedded on this machine with every core."
        ),
    ] = None,
    transfer: Annotated[
        str,
        typer.Option(
            help="shared: stages run in this repository (this machine, or nodes "
            "that mount it); remote: each node runs in a checkout of its own, data "
            "through the DVC remote."
        ),
    ] = "shared",
    remote: Annotated[
        str | None, typer.Option("--remote", "-r", help="The DVC remote; default: DVC's.")
    ] = None,
    push: Annotated[
        bool | None,
        typer.Option(
            help="Push each finished stage's outputs to the remote (default: where "
            "one is configured)."
        ),
    ] = None,
    retries: Annotated[
        int, typer.Option(min=0, help="Retries of a stage lost with its node or worker.")
    ] = 2,
    cpus: Annotated[
        int | None, typer.Option(min=1, help="CPUs of the embedded Ray (default: all).")
    ] = None,
) -> None:
    """Run the stale stages of dvc repro's targets in parallel on Ray, each recorded with DVC.

    Each stage's own command runs as a Ray task as soon as its upstream is done, with the CPUs
    its params give it (train.torch_threads) and its measured memory; DVC records it when it
    finishes, so that dvc status is clean afterwards. See docs/parallel.md.
    """
    import os
    from dataclasses import replace

    from cdr.pipeline.runner import Options, find_root
    from cdr.pipeline.runner import repro as run_repro
    from cdr.pipeline.stages import StageError

    if transfer not in {"shared", "remote"}:
        fail(f"--transfer must be shared or remote, got {transfer!r}")
    options = Options(
        targets=tuple(targets or ()),
        glob=glob,
        single_item=single_item,
        force=force,
        allow_missing=allow_missing,
        pull=pull,
        dry=dry,
        address=address,
        transfer=transfer,
        remote=remote,
        push=push,
        retries=retries,
        num_cpus=cpus,
    )
    try:
        root = find_root()
        # Targets are the user's paths; stage addresses, as DVC prints them, the root's.
        options = replace(
            options,
            targets=tuple(
                str(Path(t).resolve()) if Path(t).exists() else t for t in options.targets
            ),
        )
        os.chdir(root)
        code = run_repro(root, options, echo=typer.echo)
    except StageError as err:
        fail(str(err))
    raise typer.Exit(code=code)
