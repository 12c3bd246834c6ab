"""The tiny profile shared by test_training.py and test_cli.py.

A params file whose stages run in seconds (50/10/20 scenarios, 600 training steps, 36 x 36
images), an MLflow store of its own for a whole test module, and the ``cdr`` command line run
in-process. Helpers, not fixtures: each test module builds its own module-scoped fixtures from
them, so the data is generated once per file.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import mlflow
import mlflow.tracking.fluent
import pytest
import yaml
from click.testing import Result
from typer.testing import CliRunner

from cdr.cli import app
from cdr.common.config import Params

#: Intruder counts of the tiny datasets.
INTRUDERS = (1, 2)
#: (count, seed) of each split.
SPLITS = {"train": (50, 1000), "val": (10, 2000), "test": (20, 3000)}
#: Training budget and cadences of the tiny profile, in environment steps.
TIMESTEPS = 600
EVAL_EVERY = 300
CHECKPOINT_EVERY = 200
#: Validation scenarios per periodic evaluation (all of the tiny val set).
EVAL_EPISODES = 10
#: The paper's schedule shrunk to fit ~20 episodes: 5 episodes at eps0, then x 0.95 each.
EPS0, EPS_MIN, EPS_DECAY, EPS_THRESHOLD = 0.9, 0.05, 0.05, 5
#: The smallest image the paper's CNN accepts (cdr.common.config.MIN_IMAGE_SIZE).
IMAGE_PX = 36

#: Environment variables that MLflow sets itself or that would change what a test sees.
_MLFLOW_ENV = ("MLFLOW_TRACKING_URI", "MLFLOW_EXPERIMENT_ID", "MLFLOW_RUN_ID")


def write_params(root: Path, name: str = "params.yaml", **overrides: dict[str, Any]) -> Path:
    """Return a tiny-profile params file written to ``root/name``.

    Data goes to ``root/data``, runs to ``root/runs``, the tuned preset is read from
    ``root/tuned``. ``overrides`` update whole sections, e.g. ``train={"timesteps": 1500}``.
    """
    data = Params().model_dump(mode="json")
    data["generate"].update(
        out_dir=str(root / "data"),
        intruders=list(INTRUDERS),
        test_only_intruders=[],
        splits={k: {"count": c, "seed": s} for k, (c, s) in SPLITS.items()},
    )
    data["env"]["observation"].update(image_height=IMAGE_PX, image_width=IMAGE_PX)
    data["agent"].update(
        learning_starts=100,
        buffer_size=2000,
        target_update_interval=100,
        eps0=EPS0,
        eps_min=EPS_MIN,
        eps_decay=EPS_DECAY,
        eps_threshold_episodes=EPS_THRESHOLD,
    )
    data["train"].update(
        preset="paper",
        timesteps=TIMESTEPS,
        eval_every_steps=EVAL_EVERY,
        eval_episodes=EVAL_EPISODES,
        eval_envs=2,
        eval_bootstrap=50,
        checkpoint_every_steps=CHECKPOINT_EVERY,
        out_dir=str(root / "runs"),
        models_dir=str(root / "models"),
        # One thread: pytest -n 2 runs two workers on two cores, and a BLAS that splits a
        # product over threads it may not get can round differently, run to run.
        torch_threads=1,
    )
    data["evaluate"].update(n_envs=4, n_boot=200)
    data["tune"]["best_params_dir"] = str(root / "tuned")
    for section, values in overrides.items():
        data[section].update(values)
    path = root / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@contextlib.contextmanager
def isolated_mlflow(root: Path) -> Iterator[str]:
    """Point MLflow at ``root/mlflow.db`` for the block; undo MLflow's global state afterwards.

    As in tests/test_tracking.py: every MLflow variable is set before it is removed, so that
    undoing the patch also removes a value MLflow exports itself (``set_tracking_uri`` writes
    ``MLFLOW_TRACKING_URI`` into ``os.environ``). Yields the tracking URI.
    """
    uri = f"sqlite:///{root / 'mlflow.db'}"
    with pytest.MonkeyPatch.context() as mp:
        for name in _MLFLOW_ENV:
            mp.setenv(name, "")
            mp.delenv(name)
        mp.setenv("MLFLOW_TRACKING_URI", uri)
        mp.setattr(mlflow.tracking.fluent, "_active_experiment_id", None)
        try:
            yield uri
        finally:
            while mlflow.active_run() is not None:
                mlflow.end_run()
            mlflow.set_tracking_uri(None)


def cdr(*args: str | Path) -> Result:
    """Return the result of ``cdr ARGS`` run in-process."""
    return CliRunner().invoke(app, [str(a) for a in args], prog_name="cdr")


def ok(result: Result) -> Result:
    """Return ``result`` after checking that the command succeeded (else show its output)."""
    assert result.exit_code == 0, f"exit {result.exit_code}\n{result.output}\n{result.exception!r}"
    return result


def tmp_files(folder: Path) -> list[Path]:
    """Return the temporary files (``*.tmp``) an interrupted atomic write would leave."""
    return sorted(folder.rglob("*.tmp")) if folder.exists() else []
