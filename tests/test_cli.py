"""Tests of the ``cdr`` command line (cdr.cli) on the tiny profile: help, generate, evaluate,
bench env. Training commands are tested in test_training.py."""

from __future__ import annotations

import ast
import json
import re
import shlex
import shutil
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mlflow
import numpy as np
import pandas as pd
import pytest
import typer
import yaml
from tiny_profile import INTRUDERS, SPLITS, cdr, isolated_mlflow, ok, tmp_files, write_params

from cdr.agents import build_model
from cdr.cli import app
from cdr.common.config import load_params
from cdr.sim.env import ConflictEnv
from cdr.sim.scenarios import dataset_path, load_scenarios

ROOT = Path(__file__).resolve().parents[1]
CLI = typer.main.get_command(app)


@dataclass(frozen=True)
class Tiny:
    """The module's tiny study: its folder, params file, and the output of ``cdr generate``."""

    root: Path
    params: Path
    generated: str


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Tiny]:
    """Return the tiny profile with every dataset generated and MLflow isolated."""
    root = tmp_path_factory.mktemp("cli")
    with isolated_mlflow(root):
        params = write_params(root)
        generated = ok(cdr("generate", "--params", params)).output
        yield Tiny(root, params, generated)


def _evaluate(tiny: Tiny, policy: str, scenarios: Path, name: str, *extra: str | Path):
    out = tiny.root / "eval" / f"{name}.json"
    episodes = tiny.root / "eval" / f"{name}.csv"
    result = cdr(
        "evaluate",
        "--policy",
        policy,
        "--scenarios",
        scenarios,
        "--out",
        out,
        "--episodes-csv",
        episodes,
        "--params",
        tiny.params,
        *extra,
    )
    return result, out, episodes


@pytest.fixture(scope="module")
def baselines(tiny: Tiny) -> dict[str, tuple[dict, pd.DataFrame]]:
    """Return the summary and episode rows of direct and mvp on the 1-intruder test set."""
    test_1 = dataset_path(tiny.root / "data", "test", 1)
    flown = {}
    for policy in ("direct", "mvp"):
        result, out, episodes = _evaluate(tiny, policy, test_1, policy)
        ok(result)
        flown[policy] = json.loads(out.read_text()), pd.read_csv(episodes)
    return flown


@pytest.fixture(scope="module")
def mlp_model(tiny: Tiny) -> Path:
    """Return an (untrained) MLP DQN saved as a model zip."""
    p = load_params(tiny.params)
    env = ConflictEnv(1, "positions", config=p.env)
    path = tiny.root / "models" / "mlp.zip"
    path.parent.mkdir(exist_ok=True)
    build_model("mlp", env, p.agent, seed=0).save(path)
    return path


# --------------------------------------------------------------------------------------------
# Help
# --------------------------------------------------------------------------------------------


def _stage_commands() -> list[tuple[str, list[str]]]:
    """Return every dvc.yaml stage's command, its ``${...}`` filled with a first matrix value."""
    pipeline = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    item = {"model": "cnn", "intruders": "1", "seed": "0", "kind": "radar", "policy": "mvp"}

    def fill(match: re.Match[str]) -> str:
        key = match.group(1)
        if key == "item":
            return "mlp"
        if key.startswith("item."):
            return item[key.removeprefix("item.")]
        value: Any = params
        for part in key.split("."):
            value = value[part]
        return str(value)

    return [
        (name, shlex.split(re.sub(r"\$\{([^}]+)\}", fill, stage.get("do", stage)["cmd"])))
        for name, stage in pipeline.items()
    ]


@pytest.mark.parametrize(("stage", "argv"), _stage_commands(), ids=lambda v: str(v)[:20])
def test_every_dvc_stage_command_parses(stage: str, argv: list[str]) -> None:
    # Each stage's cmd names a real subcommand and only options it has, with values of the
    # right type: click parses it exactly as `cdr` would, without running it. A renamed option
    # in cdr.cli.commands breaks the pipeline here, not an hour into `dvc repro`.
    assert argv[0] == "cdr", stage
    command = CLI.commands[argv[1]]
    ctx = command.make_context(argv[1], argv[2:], resilient_parsing=False)
    assert ctx.params["params"] == Path("params.yaml"), stage


def test_a_stage_command_with_an_unknown_option_is_refused() -> None:
    # typer vendors its own click: match the message, not click's class.
    with pytest.raises(Exception, match="No such option: --intruder"):
        CLI.commands["train"].make_context("train", ["--model", "mlp", "--intruder", "1"])


COMMANDS = ROOT / "src" / "cdr" / "cli" / "commands"
#: What a command module's module level may import: declarations only (see cdr.cli.app).
DECLARING = {"__future__", "pathlib", "typing", "typer", "cdr.cli.common"}


def _command_modules() -> list[Path]:
    return sorted(p for p in COMMANDS.rglob("*.py") if not p.name.startswith("_"))


def test_each_command_module_is_the_command_of_its_path() -> None:
    # The discovery rule: commands/<name>.py is `cdr <name>`, commands/<group>/<name>.py is
    # `cdr <group> <name>`, each run by the module's function of that name.
    found = set()
    for path in _command_modules():
        *group, name = path.relative_to(COMMANDS).with_suffix("").parts
        command = CLI
        for part in group:
            command = command.commands[part.replace("_", "-")]
        registered = command.commands[name.replace("_", "-")]
        assert registered.callback.__module__.endswith(f"commands.{'.'.join([*group, name])}")
        found.add(" ".join([*group, name]))
    assert {"generate", "train", "evaluate", "ablation train", "vertical report"} <= found
    # And nothing else is registered: every command of `cdr --help` has its module.
    listed = {
        f"{g} {c}" if hasattr(cmd, "commands") else g
        for g, cmd in CLI.commands.items()
        for c in (getattr(cmd, "commands", None) or [None])
    }
    assert listed == found


@pytest.mark.parametrize("path", _command_modules(), ids=lambda p: p.stem)
def test_a_command_module_only_declares_at_module_level(path: Path) -> None:
    # The app imports every command module when `cdr` starts, but a DVC stage depends only on
    # its own command's (tests/test_dvc_stages.py): sound only while the others' module level
    # imports nothing that computes, and runs no code but definitions.
    tree = ast.parse(path.read_text())
    for node in tree.body:
        if isinstance(node, ast.Import | ast.ImportFrom):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module]
            allowed = DECLARING | {"cdr.cli.commands." + path.parent.name}
            assert set(names) <= allowed, f"{path.name}: imports {names} at module level"
        else:
            assert isinstance(node, ast.FunctionDef | ast.Assign | ast.AnnAssign | ast.Expr), (
                f"{path.name}: runs {type(node).__name__} at module level"
            )
            if isinstance(node, ast.Expr):  # the docstring only
                assert isinstance(node.value, ast.Constant), f"{path.name}: a call at top level"


def test_the_module_entry_point_runs_every_command() -> None:
    # `python -m cdr.cli` is the same app as the `cdr` script (test_training runs it).
    result = subprocess.run(
        [sys.executable, "-m", "cdr.cli", "ablation", "--help"], capture_output=True, text=True
    )
    assert result.returncode == 0, result.stderr
    assert "select" in result.stdout


# --------------------------------------------------------------------------------------------
# generate
# --------------------------------------------------------------------------------------------


def test_generate_one_set_is_loadable_and_byte_reproducible(tiny: Tiny) -> None:
    out = tiny.root / "one" / "set.parquet"
    args = ["generate", "--intruders", "2", "--count", "30", "--seed", "5", "--out", out]

    result = ok(cdr(*args, "--params", tiny.params))
    first = out.read_bytes()
    ok(cdr(*args, "--params", tiny.params))

    s = load_scenarios(out)
    assert (len(s), s.n_intruders) == (30, 2)
    assert f"{out}: 30 scenarios, 2 intruder(s), seed 5" in result.output
    assert out.read_bytes() == first
    assert tmp_files(out.parent) == []


def test_solvable_counts_the_scenarios_a_simple_manoeuvre_flies_clear(tiny: Tiny) -> None:
    out = tiny.root / "check" / "set.parquet"
    ok(cdr("generate", "--intruders", "1", "--count", "12", "--seed", "3", "--out", out))

    result = ok(cdr("solvable", out, "--first", "10", "--params", tiny.params))

    assert f"{out}: 10 of 10 scenarios flown clear" in result.output
    missing = cdr("solvable", tiny.root / "nothing.parquet", "--params", tiny.params)
    assert missing.exit_code == 2
    assert "nothing.parquet" in missing.output


def test_generate_one_set_needs_a_seed(tiny: Tiny) -> None:
    out = tiny.root / "unseeded" / "set.parquet"

    result = cdr("generate", "--intruders", "2", "--count", "30", "--out", out)

    assert result.exit_code == 2
    assert "--out needs --intruders, --count and --seed" in result.output
    assert not out.exists()


def test_generate_all_sets_writes_every_split_and_intruder_count(tiny: Tiny) -> None:
    data = tiny.root / "data"
    expected = {f"{split}_{n}.parquet" for split in SPLITS for n in INTRUDERS}

    assert {p.name for p in data.iterdir()} == expected
    for split, (count, _) in SPLITS.items():
        for n in INTRUDERS:
            s = load_scenarios(dataset_path(data, split, n))
            assert (len(s), s.n_intruders) == (count, n)
            assert f"{dataset_path(data, split, n)}: {count} scenarios, {n} intruder(s)" in (
                tiny.generated
            )


# --------------------------------------------------------------------------------------------
# evaluate
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("policy", ["direct", "mvp"])
def test_evaluate_writes_rates_with_intervals_and_one_row_per_scenario(
    baselines: dict[str, tuple[dict, pd.DataFrame]], policy: str
) -> None:
    summary, episodes = baselines[policy]
    n = SPLITS["test"][0]

    assert summary["n_episodes"] == n
    assert summary["policy"] == policy
    assert summary["n_intruders"] == 1
    for rate in ("success_rate", "crr"):
        assert 0.0 <= summary[f"{rate}_ci_low"] <= summary[rate] <= summary[f"{rate}_ci_high"] <= 1
    assert len(episodes) == n
    assert summary["success_rate"] == pytest.approx(episodes["success"].mean())
    assert summary["crr"] == pytest.approx(
        episodes["resolved_conflicts"].sum() / episodes["nominal_conflicts"].sum()
    )


def test_evaluate_says_how_many_scenarios_of_the_set_it_flew(tiny: Tiny) -> None:
    # evaluate.test_scenarios cuts a set to its first scenarios: the output says so.
    data = yaml.safe_load(tiny.params.read_text())
    data["evaluate"]["test_scenarios"] = 5
    cut = tiny.root / "cut.yaml"
    cut.write_text(yaml.safe_dump(data))
    scenarios = dataset_path(tiny.root / "data", "test", 1)
    out = tiny.root / "eval" / "cut.json"
    result = ok(cdr("evaluate", "--policy", "direct", "--scenarios", scenarios, "--out", out,
                    "--params", cut))  # fmt: skip
    assert f"direct on {scenarios} (5 of the set's {SPLITS['test'][0]} scenarios)" in result.output
    assert json.loads(out.read_text())["n_episodes"] == 5


def test_a_missing_scenario_file_points_to_cdr_generate(tiny: Tiny) -> None:
    out = tiny.root / "eval" / "missing.json"
    result = cdr("evaluate", "--policy", "direct", "--scenarios", tiny.root / "none.parquet",
                 "--out", out, "--params", tiny.params)  # fmt: skip
    assert result.exit_code == 2
    assert "none.parquet: scenario file not found" in result.output
    assert "cdr generate" in result.output and "dvc repro dvc.yaml:generate" in result.output
    assert not out.exists()


def test_mvp_resolves_more_conflicts_than_flying_direct(
    baselines: dict[str, tuple[dict, pd.DataFrame]],
) -> None:
    direct, mvp = baselines["direct"][0], baselines["mvp"][0]

    # Every 1-intruder scenario holds one nominal conflict (min_conflicts = 1), 20 in all.
    assert direct["n_nominal_conflicts"] == mvp["n_nominal_conflicts"] == SPLITS["test"][0]
    assert mvp["crr"] > direct["crr"]
    assert mvp["success_rate"] > direct["success_rate"]


def test_evaluate_logs_a_finished_mlflow_run(
    tiny: Tiny, baselines: dict[str, tuple[dict, pd.DataFrame]]
) -> None:
    runs = mlflow.search_runs(
        experiment_names=["evaluate"], filter_string="tags.policy = 'mvp'", output_format="list"
    )

    assert len(runs) == 1
    run = runs[0]
    assert run.info.status == "FINISHED"
    assert run.data.metrics["success_rate"] == pytest.approx(baselines["mvp"][0]["success_rate"])
    assert run.data.params["evaluation.n_scenarios"] == str(SPLITS["test"][0])
    artifacts = {a.path for a in mlflow.MlflowClient().list_artifacts(run.info.run_id)}
    assert {"mvp.json", "mvp.csv"} <= artifacts


def test_evaluate_a_model_zip(tiny: Tiny, mlp_model: Path) -> None:
    test_2 = dataset_path(tiny.root / "data", "test", 2)

    result, out, episodes = _evaluate(tiny, "mlp", test_2, "mlp", "--model", mlp_model)

    ok(result)
    summary = json.loads(out.read_text())
    assert (summary["policy"], summary["n_intruders"]) == ("mlp", 2)
    assert summary["n_episodes"] == len(pd.read_csv(episodes)) == SPLITS["test"][0]
    assert summary["model"] == str(mlp_model)


@pytest.fixture(scope="module")
def corrupt_model(tiny: Tiny) -> Path:
    """Return a file of random bytes named like a model zip."""
    path = tiny.root / "models" / "corrupt.zip"
    path.parent.mkdir(exist_ok=True)
    path.write_bytes(np.random.default_rng(0).bytes(4096))
    return path


@pytest.mark.parametrize(
    ("case", "policy", "messages"),
    [
        ("no model", "mlp", ["policy 'mlp' needs --model"]),
        ("wrong kind", "cnn", ["mlp.zip", "is a model for mlp", "--policy cnn"]),
        ("corrupt", "mlp", ["corrupt.zip", "not a stable-baselines3 model file"]),
        ("no scenarios", "mvp", ["missing.parquet", "scenario file not found"]),
        ("unknown policy", "foo", ["unknown policy 'foo'", "'direct'", "'mvp'", "'cnn'", "'mlp'"]),
    ],
)
def test_evaluate_refuses_bad_inputs_and_writes_nothing(
    tiny: Tiny, mlp_model: Path, corrupt_model: Path, case: str, policy: str, messages: list[str]
) -> None:
    scenarios = dataset_path(tiny.root / "data", "test", 1)
    if case == "no scenarios":
        scenarios = tiny.root / "missing.parquet"
    model = {"wrong kind": mlp_model, "corrupt": corrupt_model}.get(case)
    extra = ["--model", model] if model else []
    name = f"refused_{case.replace(' ', '_')}"

    result, out, episodes = _evaluate(tiny, policy, scenarios, name, *extra)

    assert result.exit_code == 2
    for message in messages:
        assert message in result.output
    assert not out.exists()
    assert not episodes.exists()
    assert tmp_files(tiny.root / "eval") == []


def test_figures_draw_recorded_episodes_with_no_model_file(tiny: Tiny, mlp_model: Path) -> None:
    model = mlp_model.with_name("mlp_2_s0.zip")
    shutil.copy(mlp_model, model)
    trajectories = tiny.root / "trajectories"
    for label, policy, extra in (("mvp", "mvp", []), ("mlp_2_s0", "mlp", ["--model", model])):
        ok(
            cdr(
                "evaluate",
                "--policy",
                policy,
                *extra,
                "--all-tests",
                tiny.root / "metrics" / label,
                "--trajectories-dir",
                trajectories / label,
                "--params",
                tiny.params,
            )
        )
    model.unlink()  # the figures must not need it
    recorded = {
        label: json.loads((trajectories / label / "test_2.json").read_text())
        for label in ("mvp", "mlp_2_s0")
    }
    assert recorded["mvp"]["scenario_index"] == recorded["mlp_2_s0"]["scenario_index"]
    assert recorded["mlp_2_s0"]["policy"] == "mlp"

    outs = [tiny.root / "figures_a", tiny.root / "figures_b"]
    for out in outs:
        ok(
            cdr(
                "figures",
                "--params",
                tiny.params,
                "--metrics-dir",
                tiny.root / "metrics",
                "--trajectories-dir",
                trajectories,
                "--out-dir",
                out,
            )
        )

    a, b = ({p.name: p.read_bytes() for p in out.iterdir()} for out in outs)
    assert {"figure6_trajectories.png", "episode_mlp.gif", "test_success_crr.png"} <= set(a)
    assert "episode_cnn.gif" not in a  # no cnn episode recorded
    assert a == b


# --------------------------------------------------------------------------------------------
# bench env
# --------------------------------------------------------------------------------------------


def test_bench_env_refuses_a_missing_params_file(tmp_path: Path) -> None:
    result = cdr("bench", "env", "--steps", "10", "--params", tmp_path / "nope.yaml")
    assert result.exit_code != 0
    assert "params file not found" in result.output
    assert "nope.yaml" in result.output


def test_bench_env_prints_steps_per_second_of_every_observation(tiny: Tiny) -> None:
    result = ok(cdr("bench", "env", "--steps", "500", "--intruders", "1", "--params", tiny.params))

    lines = result.output.strip().splitlines()
    assert lines[0].split() == ["observation", "intruders", "steps/s", "episodes"]
    rows = [re.fullmatch(r"(\w+)\s+(\d+)\s+([\d,]+)\s+(\d+)", line.strip()) for line in lines[1:]]
    assert all(rows), lines
    assert [(m[1], int(m[2])) for m in rows] == [
        ("positions", 1),
        ("image", 1),
        ("ego_image", 1),
        ("ssd", 1),
        ("ego_positions", 1),
    ]
    for m in rows:
        assert int(m[3].replace(",", "")) > 0
        # 500 steps of flights that last at most a few dozen decisions: several episodes.
        assert 1 <= int(m[4]) < 500


# --------------------------------------------------------------------------------------------
# bench decision
# --------------------------------------------------------------------------------------------


def test_bench_decision_refuses_a_missing_model_by_name(tiny: Tiny) -> None:
    missing = tiny.root / "models" / "nope.zip"
    result = cdr("bench", "decision", "--model", missing, "--params", tiny.params)
    assert result.exit_code != 0
    assert "model file not found" in result.output and "nope.zip" in result.output


def test_bench_decision_times_the_model_and_the_planner_on_each_count(
    tiny: Tiny, mlp_model: Path
) -> None:
    out = tiny.root / "bench" / "decision.json"
    result = ok(
        cdr("bench", "decision", "--model", mlp_model, "--network", "mlp", "--intruders", "1",
            "--episodes", "2", "--baseline", "planner", "--baseline", "mvp", "--out", out,
            "--params", tiny.params)
    )  # fmt: skip
    assert "CPU: " in result.output and "planner" in result.output
    record = json.loads(out.read_text())
    assert record["observation"] == "positions" and record["episodes"] == 2
    rows = [(r["policy"], r["n_intruders"], r["learned"]) for r in record["results"]]
    assert rows == [("models", 1, True), ("planner", 1, False), ("mvp", 1, False)]
    for r in record["results"]:
        assert r["episodes"] == 2 and r["decisions"] > 0 and 0 < r["median_ms"] <= r["p90_ms"]
        assert (r["network_ms"] is not None) == r["learned"]


def test_bench_decision_refuses_an_unknown_network(tiny: Tiny, mlp_model: Path) -> None:
    result = cdr("bench", "decision", "--model", mlp_model, "--network", "rnn",
                 "--params", tiny.params)  # fmt: skip
    assert result.exit_code != 0 and "the network must be one of" in result.output


# --------------------------------------------------------------------------------------------
# bench train
# --------------------------------------------------------------------------------------------


def test_bench_train_defaults_to_the_study_preset_and_refuses_it_before_tuning(
    tiny: Tiny,
) -> None:
    # The study trains train.preset; this tiny study has not run its tune stage.
    params = write_params(tiny.root, "tuned.yaml", train={"preset": "tuned"})
    result = cdr("bench", "train", "--model", "mlp", "--timesteps", "50", "--params", params)
    assert result.exit_code != 0
    assert "the 'tuned' preset reads" in result.output
    assert "mlp.yaml" in result.output


def test_bench_train_refuses_an_unknown_preset(tiny: Tiny) -> None:
    result = cdr("bench", "train", "--model", "mlp", "--preset", "fancy", "--params", tiny.params)
    assert result.exit_code != 0
    assert "unknown agent preset 'fancy'" in result.output


def test_bench_train_prints_the_loop_beside_bare_sb3(tiny: Tiny) -> None:
    result = ok(
        cdr(
            "bench",
            "train",
            "--model",
            "mlp",
            "--preset",
            "paper",
            "--timesteps",
            "300",
            "--params",
            tiny.params,
        )
    )
    # The progress bar shares the output (stderr), so the table's lines are found by pattern.
    assert re.search(
        r"model\s+preset\s+format\s+steps\s+loop\s+run\s+bare SB3\s+loop/bare\s+run/bare",
        result.output,
    )
    # The tiny profile's train.channels_last (true): the CNN's layout, printed for the MLP too.
    rows = re.findall(
        r"mlp\s+paper\s+channels_last\s+300((?:\s+[\d.]+){5})\s*$", result.output, re.M
    )
    assert len(rows) == 1, result.output
    rates = rows[0].split()
    loop, run, bare, ratio, run_ratio = map(float, rates)
    assert min(loop, run, bare) > 0
    # The whole run includes the loop, so it is not faster; the ratios are the printed rates'.
    assert run <= loop
    assert ratio == pytest.approx(loop / bare, abs=0.01 + 1 / bare)
    assert run_ratio == pytest.approx(run / bare, abs=0.01 + 1 / bare)


def test_bench_train_measures_both_memory_formats_in_one_run(tiny: Tiny) -> None:
    args = ("bench", "train", "--model", "cnn", "--preset", "paper", "--timesteps", "200")
    both = ("--memory-format", "default", "--memory-format", "channels_last")
    result = ok(cdr(*args, *both, "--params", tiny.params))
    formats = re.findall(r"cnn\s+paper\s+(\S+)\s+200(?:\s+[\d.]+){5}\s*$", result.output, re.M)
    assert formats == ["default", "channels_last"], result.output
    refused = cdr(*args, "--memory-format", "nhwc", "--params", tiny.params)
    assert refused.exit_code != 0
    assert "--memory-format must be one of channels_last, default, got 'nhwc'" in refused.output


# --------------------------------------------------------------------------------------------
# metrics
# --------------------------------------------------------------------------------------------


def test_metrics_prints_the_reports_results_table_from_the_committed_summaries() -> None:
    root = Path(__file__).resolve().parents[1]
    metrics = root / "reports" / "paper" / "metrics"
    result = ok(cdr("metrics", "--metrics-dir", metrics))
    lines = result.output.splitlines()
    assert lines[0] == str(metrics)
    assert lines[2].startswith("| Policy | Intruders | Seeds | Test episodes | Success rate |")
    # One row per policy and own test set: 2 models x 4 counts + 4 baselines x 6 test sets.
    rows = [line for line in lines if line.startswith("| `")]
    assert len(rows) == 2 * 4 + 4 * 6
    assert rows[0].startswith("| `cnn` | 1 | 5 | 1000 |")


def test_metrics_refuses_a_missing_folder(tmp_path: Path) -> None:
    result = cdr("metrics", "--metrics-dir", tmp_path / "none")
    assert result.exit_code == 2
    assert "none: no such folder of test summaries" in result.output
