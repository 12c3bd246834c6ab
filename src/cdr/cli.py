"""The ``cdr`` command line: one command per DVC stage, each parsing arguments and calling one
function of the package."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdr.common.config import ConfigError, load_params

app = typer.Typer(
    help="Reproducibility study of CNN-DQN airborne conflict resolution.",
    no_args_is_help=True,
    pretty_exceptions_show_locals=False,
)
bench_app = typer.Typer(help="Speed benchmarks (numbers for the README; not tests).")
app.add_typer(bench_app, name="bench")
ablation_app = typer.Typer(
    help="The ablation of ablation/dvc.yaml: one departure at a time, then the best combination."
)
app.add_typer(ablation_app, name="ablation")
readings_app = typer.Typer(
    help="The readings study of studies/readings: the paper's claims under each reading of "
    "what it leaves open."
)
app.add_typer(readings_app, name="readings")
vertical_app = typer.Typer(
    help="The vertical study of studies/vertical: what altitude-corrective actions add."
)
app.add_typer(vertical_app, name="vertical")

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
    traffic: Annotated[
        bool,
        typer.Option(
            "--traffic",
            help="Write the test sets of params' traffic kinds instead (cdr.sim.traffic).",
        ),
    ] = False,
) -> None:
    """Generate scenario datasets as Parquet: one set (--out), or all train/val/test sets; in a
    3-D world (params' env.vertical) 3-D sets (docs/vertical.md); with --traffic the traffic
    kinds' test sets (issue 25)."""
    import numpy as np

    from cdr.sim.scenarios import dataset_path, generate_set, nominal_encounters, split_seed
    from cdr.sim.scenarios_3d import generate_set_3d, nominal_conflicts_3d

    p = _params(params)
    world, gen = p.env.world, p.scenarios
    if traffic:
        if any(v is not None for v in (intruders, count, seed, out)):
            _fail("--traffic writes every set of params' traffic: it takes no --out/--intruders")
        _generate_traffic(p)
        return
    if out is not None:
        if intruders is None or count is None or seed is None:
            _fail("--out needs --intruders, --count and --seed")
        jobs = [(out, count, intruders, seed)]
    else:
        if any(v is not None for v in (intruders, count, seed)):
            _fail("--intruders/--count/--seed describe one set: give --out too")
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
            _fail(str(err))
        typer.echo(
            f"{written}: {k} scenarios, {n} intruder(s), seed {s}, "
            f"{conflicts.sum(axis=1).mean():.2f} nominal conflicts per scenario"
            + ("" if vertical is None else " (3-D)")
        )


@app.command()
def train(
    model: Annotated[
        str,
        typer.Option(
            help="cnn (the paper's CNN-DQN) or mlp (its MLP-DQN); what each reads is params' "
            "train.observations (the paper's: images for cnn, positions for mlp)."
        ),
    ],
    intruders: Annotated[int, typer.Option(min=1, help="Intruders per scenario.")],
    seed: Annotated[int, typer.Option(min=0, help="Seeds Python, numpy, torch and the env.")] = 0,
    preset: Annotated[
        str | None,
        typer.Option(
            help="paper (Table 1), tuned (needs the tune stage) or best (the ablation's "
            "combination, train.best_preset); default: params' train.preset."
        ),
    ] = None,
    episodes: Annotated[
        int | None,
        typer.Option(
            min=1,
            help="Train for this many episodes (instead of steps); default: params' "
            "train.episodes, when set.",
        ),
    ] = None,
    timesteps: Annotated[
        int | None,
        typer.Option(
            min=1,
            help="Train for this many steps; default: params' train.timesteps (when "
            "train.episodes is not set).",
        ),
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option(help="Run directory; default: <train.out_dir>/<model>_<intruders>_s<seed>."),
    ] = None,
    models_out: Annotated[
        Path | None,
        typer.Option(
            help="Where the model files go; default: --out when given, else "
            "<train.models_dir>/<model>_<intruders>_s<seed>."
        ),
    ] = None,
    resume: Annotated[
        bool,
        typer.Option(
            help="Continue the run in --out from its last checkpoint, as if it had not stopped."
        ),
    ] = False,
    params: ParamsOption = Path("params.yaml"),
) -> None:
    """Train one DQN (SB3) on the training scenarios, evaluating on the validation set."""
    from cdr.agents import MODELS, PRESETS
    from cdr.common.names import MODEL_BEST
    from cdr.learn.training import RunSpec, models_dir, run_dir
    from cdr.learn.training import train as train_run

    p = _params(params)
    if model not in MODELS:
        _fail(f"--model must be one of {MODELS}, got {model!r}")
    preset = preset or p.train.preset
    if preset not in PRESETS:
        _fail(f"--preset must be one of {PRESETS}, got {preset!r}")
    if episodes is not None and timesteps is not None:
        _fail("give --episodes or --timesteps, not both")
    spec = RunSpec(
        model=model,
        n_intruders=intruders,
        seed=seed,
        preset=preset,
        episodes=episodes,
        timesteps=timesteps,
        out=out or run_dir(p, model, intruders, seed),
        models_out=models_out or out or models_dir(p, model, intruders, seed),
    )
    try:
        result = train_run(spec, p, resume=resume)
    except (ConfigError, ValueError, FileNotFoundError) as err:
        _fail(str(err))
    nan = float("nan")
    f = result.final
    typer.echo(
        f"\n{spec.name}: {result.episodes} episodes, {result.timesteps} steps "
        f"in {result.seconds:.0f} s\n"
        f"  validation: success {f.get('success_rate', nan):.3f}, CRR {f.get('crr', nan):.3f}, "
        f"collisions {f.get('collision_rate', nan):.3f}\n"
        f"  best model: {spec.models / MODEL_BEST}  (MLflow run {result.run_id})"
    )


def _generate_traffic(p) -> None:
    """Write every traffic kind's test sets (params' traffic), each from the test split's seed."""
    from cdr.sim.scenarios import split_seed
    from cdr.sim.traffic import generate_traffic_set, traffic_set_path

    test = p.generate.splits["test"]
    for kind in p.traffic.kinds:
        for n in p.traffic.intruders:
            path = traffic_set_path(p.traffic.out_dir, kind, n)
            seed = split_seed(test.seed, n)
            try:
                written, s = generate_traffic_set(
                    test.count, n, seed, path, p.traffic.of_kind(kind), p.scenarios, p.env.world
                )
            except ValueError as err:
                _fail(str(err))
            moved = ((s.intruder_turn_deg != 0) | (s.intruder_speed_factor != 1)).mean()
            typer.echo(
                f"{written}: {test.count} scenarios, {n} intruder(s), seed {seed}, {kind}: "
                f"{moved:.1%} of the intruders manoeuvre"
            )


@app.command()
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

    p = _params(params)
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
        _fail(str(err))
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
            _fail(str(err))
        flown = f"{s['n_episodes']} of the set's {total} scenarios"
        typer.echo(
            f"{policy} on {job.scenarios} ({flown}): "
            f"success {s['success_rate']:.3f} [{s['success_rate_ci_low']:.3f}, "
            f"{s['success_rate_ci_high']:.3f}], CRR {s['crr']:.3f} [{s['crr_ci_low']:.3f}, "
            f"{s['crr_ci_high']:.3f}], collisions {s['collision_rate']:.3f} -> {job.out}"
        )


@app.command()
def tune(
    model: Annotated[str, typer.Option(help="cnn or mlp: one Optuna study per model.")],
    n_trials: Annotated[
        int | None, typer.Option(min=1, help="Trials to run now; default: tune.models.<model>.")
    ] = None,
    storage: Annotated[
        str | None,
        typer.Option(
            help="sqlite:///optuna.db (default), journal:FILE (several local processes) or a "
            "PostgreSQL URL (several machines, each running cdr tune on the same study)."
        ),
    ] = None,
    n_workers: Annotated[
        int | None, typer.Option(min=1, help="Local worker processes sharing the trials.")
    ] = None,
    study: Annotated[str | None, typer.Option(help="Study name; default cdr-<model>-<k>i.")] = None,
    fresh: Annotated[
        bool, typer.Option(help="Delete an existing study of that name first (the DVC stage).")
    ] = False,
    params: ParamsOption = Path("params.yaml"),
) -> None:
    """Tune the DQN's hyperparameters with Optuna; write the tuned preset."""
    from cdr.agents import MODELS
    from cdr.learn.tuning import tune as run_tune

    p = _params(params)
    if model not in MODELS:
        _fail(f"--model must be one of {MODELS}, got {model!r}")
    try:
        s = run_tune(p, model, n_trials, storage, n_workers, study, fresh=fresh)
    except (ValueError, RuntimeError, FileNotFoundError) as err:
        _fail(str(err))
    typer.echo(
        f"study {s['study']}: {s['n_trials']} trials ({s['n_enqueued']} enqueued, "
        f"{s['n_sampled']} sampled, {s['n_tpe']} of them by TPE; {s['n_complete']} complete, "
        f"{s['n_pruned']} pruned, {s['n_failed']} failed); best value {s['best_value']:.4f} "
        f"(trial {s['best_trial']}, {s['best_origin']}): {s['best_params']}"
    )


@app.command()
def figures(
    params: ParamsOption = Path("params.yaml"),
    metrics_dir: Annotated[Path, typer.Option(help="Test-set summaries.")] = Path(
        "reports/metrics"
    ),
    trajectories_dir: Annotated[
        Path, typer.Option(help="Episodes recorded by cdr evaluate --trajectories-dir.")
    ] = Path("reports/trajectories"),
    out_dir: Annotated[Path, typer.Option(help="Where the figures go.")] = Path("reports/figures"),
) -> None:
    """Draw the paper's figures 3-6 and this study's extra figures from the study's outputs."""
    from cdr.study.plots import make_figures

    p = _params(params)
    written = make_figures(
        p,
        Path(p.train.out_dir),
        metrics_dir,
        out_dir,
        p.train.seeds,
        trajectories_dir=trajectories_dir,
    )
    for path in written:
        typer.echo(f"wrote {path}")


@app.command()
def report(
    params: ParamsOption = Path("params.yaml"),
    metrics_dir: Annotated[Path, typer.Option(help="Test-set summaries.")] = Path(
        "reports/metrics"
    ),
    figures_dir: Annotated[Path, typer.Option(help="The figures.")] = Path("reports/figures"),
    out: Annotated[Path, typer.Option(help="The report.")] = Path("reports/README.md"),
) -> None:
    """Write reports/README.md: what was run, results with CIs, the paper's claims checked."""
    from cdr.study.report import build_report

    p = _params(params)
    path = build_report(
        p,
        runs_dir=Path(p.train.out_dir),
        metrics_dir=metrics_dir,
        figures_dir=figures_dir,
        tuned_path=Path(p.tune.best_params_dir),
        tune_dir=Path(p.tune.summary_dir),
        out=out,
        profile=p.profile,
    )
    typer.echo(f"wrote {path}")


@app.command()
def metrics(
    metrics_dir: Annotated[
        Path,
        typer.Option(
            help="Test-set summaries: reports/metrics (the default study), reports/paper/metrics "
            "(the paper-budget study), reports/paper_best/metrics, ..."
        ),
    ] = Path("reports/metrics"),
) -> None:
    """Print every policy's results on its own test sets: seed means with 95% intervals.

    The table of the report (reports/README.md), read from the committed test summaries: no
    model, no data, nothing run. `dvc metrics show` prints every file's every number instead.
    """
    from cdr.outputs.results import load_test_metrics
    from cdr.study.report.render import results_table

    if not metrics_dir.is_dir():
        _fail(f"{metrics_dir}: no such folder of test summaries (cdr evaluate --all-tests DIR)")
    typer.echo(f"{metrics_dir}\n\n{results_table(load_test_metrics(metrics_dir))}")


@app.command()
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

    p = _params(params)
    if p.env.vertical is not None:
        _fail("cdr feasible searches the 2-D world's manoeuvres only; params set env.vertical")
    try:
        s = load_scenarios(scenarios, p.env.world)
    except (OSError, ValueError) as err:
        _fail(str(err))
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


@app.command()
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
        _fail(f"--transfer must be shared or remote, got {transfer!r}")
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
        _fail(str(err))
    raise typer.Exit(code=code)


@bench_app.command("env")
def bench_env_command(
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

    p = _params(params)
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


@bench_app.command("train")
def bench_train_command(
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

    p = _params(params)
    layouts = {"channels_last": True, "default": False}
    for name in memory_formats or []:
        if name not in layouts:
            _fail(f"--memory-format must be one of {', '.join(layouts)}, got {name!r}")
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
                    _fail(str(err))
                typer.echo(
                    f"{m:<6} {r.preset:<6} {r.memory_format:<13} {r.timesteps:>7} "
                    f"{r.loop_steps_per_second:>8.0f} {r.run_steps_per_second:>8.0f} "
                    f"{r.bare_steps_per_second:>9.0f} {r.ratio:>10.2f} {r.run_ratio:>9.2f}"
                )


@bench_app.command("schedule")
def bench_schedule_command(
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
        _fail(str(err))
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


if __name__ == "__main__":
    app()


AblationOption = Annotated[Path, typer.Option("--ablation", help="The ablation's parameter file.")]


def _ablation(path: Path, params: Path | None):
    from cdr.study.ablation import check_configs, load_ablation

    try:
        ablation = load_ablation(path)
        base = load_params(params or Path(ablation.params))
        check_configs(base, ablation)
    except ConfigError as err:
        _fail(str(err))
    return ablation, base


@ablation_app.command("train")
def ablation_train(
    config: Annotated[str, typer.Option(help="A configuration of the ablation, or best.")],
    ablation: AblationOption = Path("ablation/params.yaml"),
    params: Annotated[
        Path | None, typer.Option(help="The study's params; default: the ablation's `params`.")
    ] = None,
) -> None:
    """Train every seed (and, for best, every intruder count) of one configuration."""
    from cdr.study.ablation import train_stage

    a, base = _ablation(ablation, params)
    try:
        train_stage(base, a, config)
    except (ConfigError, ValueError, FileNotFoundError) as err:
        _fail(str(err))


@ablation_app.command("evaluate")
def ablation_evaluate(
    config: Annotated[str, typer.Option(help="A configuration of the ablation, or best.")],
    ablation: AblationOption = Path("ablation/params.yaml"),
    params: Annotated[Path | None, typer.Option(help="The study's params.")] = None,
) -> None:
    """Test every run of one configuration on its test sets."""
    from cdr.study.ablation import evaluate_stage

    a, base = _ablation(ablation, params)
    try:
        for path in evaluate_stage(base, a, config):
            typer.echo(f"wrote {path}")
    except (ConfigError, ValueError, FileNotFoundError) as err:
        _fail(str(err))


@ablation_app.command("baselines")
def ablation_baselines(
    ablation: AblationOption = Path("ablation/params.yaml"),
    params: Annotated[Path | None, typer.Option(help="The study's params.")] = None,
) -> None:
    """Fly the ablation's baselines over every test set its runs are tested on."""
    from cdr.study.ablation import baselines_stage

    a, base = _ablation(ablation, params)
    try:
        for path in baselines_stage(base, a):
            typer.echo(f"wrote {path}")
    except (ConfigError, ValueError, FileNotFoundError) as err:
        _fail(str(err))


@ablation_app.command("select")
def ablation_select(
    ablation: AblationOption = Path("ablation/params.yaml"),
    params: Annotated[Path | None, typer.Option(help="The study's params.")] = None,
) -> None:
    """Combine the improving departures into the best preset (reports/ablation/best.yaml)."""
    from cdr.study.ablation import select_stage

    a, base = _ablation(ablation, params)
    try:
        best = select_stage(a, base)
    except (ConfigError, ValueError, FileNotFoundError) as err:
        _fail(str(err))
    typer.echo(f"best: {best['about']}")


@ablation_app.command("report")
def ablation_report(
    ablation: AblationOption = Path("ablation/params.yaml"),
    params: Annotated[Path | None, typer.Option(help="The study's params.")] = None,
) -> None:
    """Write reports/ablation/README.md, summary.json and the learning-curve figure."""
    from cdr.study.report.ablation import write_report

    a, base = _ablation(ablation, params)
    try:
        for path in write_report(base, a):
            typer.echo(f"wrote {path}")
    except (ConfigError, ValueError, FileNotFoundError) as err:
        _fail(str(err))


@readings_app.command("report")
def readings_report(
    plan: Annotated[
        Path, typer.Option(help="The readings study's plan: points, readings, rules, runs.")
    ] = Path("studies/readings/plan.yaml"),
    out: Annotated[Path, typer.Option(help="The report (markdown).")] = Path(
        "reports/readings/README.md"
    ),
) -> None:
    """Write the readings report: each reading's verdict on each of the paper's claims."""
    from cdr.study.report.readings import write_report

    try:
        for path in write_report(plan, out):
            typer.echo(f"wrote {path}")
    except (ConfigError, ValueError, FileNotFoundError) as err:
        _fail(str(err))


@vertical_app.command("report")
def vertical_report(
    plan: Annotated[
        Path, typer.Option(help="The vertical study's plan: agents, action sets, rules, runs.")
    ] = Path("studies/vertical/plan.yaml"),
    out: Annotated[Path, typer.Option(help="The report (markdown).")] = Path(
        "reports/vertical/README.md"
    ),
) -> None:
    """Write the vertical study's report: what the altitude actions change, per agent and count."""
    from cdr.study.report.vertical import write_report

    try:
        for path in write_report(plan, out):
            typer.echo(f"wrote {path}")
    except (ConfigError, ValueError, FileNotFoundError) as err:
        _fail(str(err))


@vertical_app.command("figures")
def vertical_figures(
    plan: Annotated[
        Path, typer.Option(help="The vertical study's plan: agents, action sets, rules, runs.")
    ] = Path("studies/vertical/plan.yaml"),
    trajectories: Annotated[
        Path, typer.Option(help="The recorded test episodes (cdr evaluate --trajectory).")
    ] = Path("reports/vertical/trajectories"),
    out: Annotated[Path, typer.Option(help="The figures' folder.")] = Path(
        "reports/vertical/figures"
    ),
) -> None:
    """Draw the vertical study's trajectories with a side view, and its agents' GIFs."""
    from cdr.study.vertical_figures import write_figures

    try:
        for path in write_figures(plan, trajectories, out):
            typer.echo(f"wrote {path}")
    except (ConfigError, ValueError, FileNotFoundError) as err:
        _fail(str(err))
