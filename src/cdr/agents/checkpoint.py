"""The training checkpoint behind ``cdr train --resume``: what it holds, how it is written and
how a run continues from it exactly, as if it had never stopped.

A checkpoint is taken only at an episode boundary, between two of SB3's rollouts (see
:class:`cdr.agents.callbacks.Checkpointer`). There SB3's whole state is either in the model's
zip (parameters, optimizer, ``num_timesteps``, ``_episode_num``, ``_n_calls``, the exploration
rate and progress, ``_last_obs``) or in its replay buffer; what remains is the random number
generators and the environment, which the previous step has just reset to the next episode's
first observation. The environment is not pickled: :class:`ReplayableReset` remembers the state
of its ``np_random`` before each reset, and restoring sets it back and resets again, which
draws the same scenario and gives the same first observation (checked against ``_last_obs``).

On disk, ``<run>/checkpoint/`` holds::

    state.json           the Checkpoint below: counters, evaluation state, the MLflow run id
    step_<n>/model.zip   SB3's model, with ``_last_obs``
    step_<n>/replay_buffer.pkl
    step_<n>/rng.pkl     the generators: Python, numpy, torch, the action space, the env's reset
    step_<n>/model_best.zip  the best model so far (absent before the first evaluation)

``state.json`` is the commit point: it is replaced atomically after its snapshot folder is
complete, so a run killed while writing resumes from the previous complete checkpoint.
"""

from __future__ import annotations

import json
import pickle
import random
import shutil
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from cdr.agents.dqn import Agent, algorithm_of
from cdr.common.atomic import atomic_path, write_text
from cdr.common.names import MODEL_BEST

#: The file naming the committed snapshot; its presence is what ``--resume`` looks for.
STATE_FILE = "state.json"
#: File names inside a snapshot folder; the best model so far keeps its run-folder name.
MODEL_FILE, BUFFER_FILE, RNG_FILE = ("model.zip", "replay_buffer.pkl", "rng.pkl")
BEST_MODEL = MODEL_BEST


class ReplayableReset(gym.Wrapper):
    """Remembers the state of the environment's ``np_random`` before each unseeded reset.

    The conflict environment draws its scenario from ``np_random`` at reset, so setting the
    generator back to :attr:`reset_rng_state` and resetting again replays the same episode start.
    """

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.reset_rng_state: dict[str, Any] | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        # A seeded reset is replayed by its seed, not by a generator state.
        self.reset_rng_state = None if seed is not None else self._rng_state()
        return super().reset(seed=seed, options=options)

    def _rng_state(self) -> dict[str, Any]:
        return self.unwrapped.np_random.bit_generator.state

    def rewind(self, rng_state: dict[str, Any]) -> None:
        """Set the generator to ``rng_state``: the next unseeded reset replays that reset."""
        self.unwrapped.np_random.bit_generator.state = rng_state


@dataclass(frozen=True)
class RngStates:
    """Every random number generator that a DQN run draws from after its start."""

    python: Any  # random.getstate(): unused by SB3's DQN, saved so that nothing else can drift
    numpy: Any  # the global generator: epsilon-greedy coin flips, replay buffer sampling
    torch: torch.Tensor
    action_space: dict[str, Any]  # the random actions of exploration
    env_reset: dict[str, Any]  # the env's np_random before the reset that started this episode

    @classmethod
    def capture(cls, model: Agent) -> RngStates:
        """Return the generators' states now (at an episode boundary)."""
        env = _training_env(model)
        if env.reset_rng_state is None:
            raise RuntimeError("checkpoint taken outside an episode boundary (no unseeded reset)")
        return cls(
            python=random.getstate(),
            numpy=np.random.get_state(),  # noqa: NPY002 (SB3 draws from it)
            torch=torch.get_rng_state(),
            action_space=model.action_space.np_random.bit_generator.state,
            env_reset=env.reset_rng_state,
        )

    def restore(self, model: Agent) -> None:
        """Put the generators back and replay the episode start in the model's environment."""
        random.setstate(self.python)
        np.random.set_state(self.numpy)  # noqa: NPY002
        torch.set_rng_state(self.torch)
        model.action_space.np_random.bit_generator.state = self.action_space
        env = model.get_env().envs[0]  # the outermost wrapper: Monitor must see the reset too
        _find_wrapper(env).rewind(self.env_reset)
        obs, _ = env.reset()
        if model._last_obs is None or not np.array_equal(model._last_obs[0], obs):
            raise ValueError(
                "checkpoint: resetting the environment from its saved generator state gave "
                "another first observation than the saved run's (did the scenarios change?)"
            )


@dataclass(frozen=True)
class Checkpoint:
    """What ``cdr train --resume`` continues from: counters, evaluation state, the MLflow run.

    :param snapshot: folder (in the checkpoint folder) with the model, buffer and generators.
    :param num_timesteps: SB3's step count at the checkpoint.
    :param episodes: rows of ``episodes.csv`` at the checkpoint (the rest is cut on resume).
    :param evaluations: rows of ``evaluations.csv`` at the checkpoint.
    :param best_score: the best validation (success rate, CRR) so far, None before the first.
    :param eval_next: the step of the next periodic evaluation.
    :param mlflow_run_id: the run that the resumed training keeps logging to.
    """

    snapshot: str
    num_timesteps: int
    episodes: int
    evaluations: int
    best_score: tuple[float, float] | None
    eval_next: int
    mlflow_run_id: str

    @classmethod
    def read(cls, folder: Path) -> Checkpoint | None:
        """Return the committed checkpoint in ``folder``, or None when there is none."""
        path = folder / STATE_FILE
        if not path.exists():
            return None
        try:
            data = json.loads(path.read_text())
            best = data["best_score"]
            return cls(**{**data, "best_score": tuple(best) if best is not None else None})
        except (json.JSONDecodeError, TypeError, KeyError) as err:
            raise ValueError(f"{path}: corrupt or outdated checkpoint state ({err})") from None

    @classmethod
    def save(
        cls,
        folder: Path,
        model: Agent,
        best_model: Path | None,
        save_buffer: bool = True,
        **counters: Any,
    ) -> Checkpoint:
        """Write a checkpoint of ``model`` and its environment now, commit it; return it.

        Older snapshots are removed once this one is committed.

        :param best_model: the best model file so far, copied into the snapshot (if it exists).
        :param counters: the remaining fields (``episodes``, ``evaluations``, ...).
        """
        rng = RngStates.capture(model)
        step = int(model.num_timesteps)
        snapshot = folder / f"step_{step}"
        # Not committed until state.json names it: a leftover of a killed run is overwritten.
        shutil.rmtree(snapshot, ignore_errors=True)
        snapshot.mkdir(parents=True)
        model.save(snapshot / MODEL_FILE)
        if save_buffer:
            model.save_replay_buffer(snapshot / BUFFER_FILE)
        (snapshot / RNG_FILE).write_bytes(pickle.dumps(rng))
        if best_model is not None and best_model.exists():
            shutil.copyfile(best_model, snapshot / BEST_MODEL)
        ckpt = cls(snapshot=snapshot.name, num_timesteps=step, **counters)
        write_text(folder / STATE_FILE, json.dumps(asdict(ckpt), indent=2, sort_keys=True))
        for old in folder.glob("step_*"):
            if old != snapshot:
                shutil.rmtree(old, ignore_errors=True)
        return ckpt

    def restore(self, folder: Path, env: gym.Env, best_model: Path, device: str = "cpu") -> Agent:
        """Return the model of this checkpoint on ``env``, every generator as it was saved.

        ``env`` is a fresh training environment with a :class:`ReplayableReset` in its wrapper
        chain. ``best_model`` is set back to the checkpoint's best model (removed if it had none),
        not one of the stopped run's later evaluations.
        """
        snapshot = folder / self.snapshot
        # force_reset=False keeps the saved _last_obs, which the replayed reset must reproduce.
        model = algorithm_of(snapshot / MODEL_FILE).load(
            snapshot / MODEL_FILE, env=env, device=device, force_reset=False
        )
        if (snapshot / BUFFER_FILE).exists():
            model.load_replay_buffer(snapshot / BUFFER_FILE)
        # Loading reseeded the generators from the run's seed (SB3's _setup_model): undo that.
        rng: RngStates = pickle.loads((snapshot / RNG_FILE).read_bytes())
        rng.restore(model)
        if (snapshot / BEST_MODEL).exists():
            with atomic_path(best_model) as tmp:
                shutil.copyfile(snapshot / BEST_MODEL, tmp)
        else:
            best_model.unlink(missing_ok=True)
        return model


def _training_env(model: Agent) -> ReplayableReset:
    vec_env = model.get_env()
    if vec_env is None or vec_env.num_envs != 1:
        raise ValueError("a checkpoint needs the model's one training environment (n_envs = 1)")
    return _find_wrapper(vec_env.envs[0])


def _find_wrapper(env: gym.Env) -> ReplayableReset:
    while not isinstance(env, ReplayableReset):
        if not isinstance(env, gym.Wrapper):
            raise TypeError("the training environment has no ReplayableReset wrapper")
        env = env.env
    return env
