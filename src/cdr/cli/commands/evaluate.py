"""``cdr evaluate``: a policy flown over test scenarios."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.cli.common import ParamsOption, fail, load


def evaluate(
    policy: Annotated[
        str,
        typer.Option(
            help="cnn, mlp (need --model), direct, mvp, mvp_turn, planner, mvp_erratum, "
            "mvp_turn_erratum."
        ),
    ],
    scenarios: Annotated[
        Path | None, typer.Option(help="A stored scenario set (Parquet); or use --all-tests.")
    ] = None,
    out: Annotated[
        Path | None, typer.Option(help="Summary JSON (rates with 95% bootstrap CIs).")
    ] = None,
    model: Annotated[Path | None, typer.Option(help="Trained model zip (cnn, mlp).")] = None,
    episodes_csv: Annotated[
        Path | None, typer.Option(help="Also write one row per episode here (CSV).")
    ] = None,
    all_tests: Annotated[
        Path | None,
        typer.Option(
            help="Evaluate on every test set of params' generate.intruders and "
            "generate.test_only_intruders; write DIR/test_<k>.json."
        ),
    ] = None,
    episodes_dir: Annotated[
        Path | None, typer.Option(help="With --all-tests: also write DIR/test_<k>.csv episodes.")
    ] = None,
    trajectory: Annotated[
        Path | None,
        typer.Option(help="Also write the showcase episode that the figures draw (JSON) here."),
    ] = None,
    trajectories_dir: Annotated[
        Path | None,
        typer.Option(help="With --all-tests: also write each set's showcase to DIR/test_<k>.json."),
    ] = None,
    traffic: Annotated[
        str | None,
        typer.Option(
            help="With --all-tests: the test sets of this traffic kind of params' traffic "
            "(manoeuvring, adsb, radar) instead of the straight ones."
        ),
    ] = None,
    params: ParamsOption = Path("params.yaml"),
) -> None:
    """Fly a policy deterministically over the scenarios of a set; write its metrics.

    Every scenario of the set, or its first ``evaluate.test_scenarios`` where params set that
    (the output says how many of how many).
    """
    from cdr.learn.evaluation import evaluate_policy, evaluation_jobs
    from cdr.sim.scenarios import ScenarioFileError, count_scenarios

    p = load(params)
    try:
        jobs = evaluation_jobs(
            p,
            scenarios,
            out,
            episodes_csv,
            trajectory,
            all_tests,
            episodes_dir,
            trajectories_dir,
            traffic,
        )
    except ValueError as err:
        fail(str(err))
    for job in jobs:
        try:
            total = count_scenarios(job.scenarios)
            s = evaluate_policy(
                policy,
                job.scenarios,
                job.out,
                p,
                model,
                job.episodes_csv,
                limit=p.evaluate.test_scenarios,
                trajectory_out=job.trajectory,
            )
        except (ScenarioFileError, ValueError, FileNotFoundError) as err:
            fail(str(err))
        flown = f"{s['n_episodes']} of the set's {total} scenarios"
        typer.echo(
            f"{policy} on {job.scenarios} ({flown}): "
            f"success {s['success_rate']:.3f} [{s['success_rate_ci_low']:.3f}, "
            f"{s['success_rate_ci_high']:.3f}], CRR {s['crr']:.3f} [{s['crr_ci_low']:.3f}, "
            f"{s['crr_ci_high']:.3f}], collisions {s['collision_rate']:.3f} -> {job.out}"
        )
