"""SB3's DQN with the paper's per-episode epsilon schedule as an option."""

from __future__ import annotations

import pickle
import warnings
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3 import DQN
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.preprocessing import is_image_space
from stable_baselines3.common.type_aliases import GymEnv
from stable_baselines3.dqn.policies import DQNPolicy

from cdr.agents.exploration import EXPLORATION_KINDS, ExplorationKind, PaperEpsilonSchedule


class EpisodicEpsilonDQN(DQN):
    """DQN whose epsilon follows the paper's per-episode schedule, or SB3's linear one.

    Everything but exploration is SB3's :class:`~stable_baselines3.DQN`: the TD target
    ``r + gamma * (1 - done) * max_a' Q_target(s', a')``, the Huber loss
    (``F.smooth_l1_loss``, the paper's "Hubber loss"), gradient-norm clipping and hard target
    updates every ``target_update_interval`` steps.

    :param policy: SB3 policy alias (``"CnnPolicy"``, ``"MlpPolicy"``) or class.
    :param env: the environment to learn from.
    :param exploration: ``"paper"``: epsilon is
        :class:`~cdr.agents.exploration.PaperEpsilonSchedule` of the number of finished
        episodes, from ``exploration_initial_eps`` (eps0) to ``exploration_final_eps``
        (eps_min); ``"linear"``: SB3's own schedule of training progress, using
        ``exploration_fraction``.
    :param exploration_decay: the paper's per-episode decay factor (Table 1: 0.0009).
    :param exploration_threshold_episodes: episodes played at eps0 before the decay starts.
    :param kwargs: passed to :class:`~stable_baselines3.DQN`.

    The schedule's parameters are plain attributes, so ``save`` pickles them with the model and
    ``load`` rebuilds the schedule in ``_setup_model``; the episode count (``_episode_num``) is
    saved too. ``learn(reset_num_timesteps=True)``, SB3's default, resets that count to 0 and so
    restarts the schedule at eps0: continue a loaded run with ``reset_num_timesteps=False``.
    """

    def __init__(
        self,
        policy: str | type[DQNPolicy],
        env: GymEnv | str,
        *,
        exploration: ExplorationKind = "paper",
        exploration_decay: float = 0.0009,
        exploration_threshold_episodes: int = 0,
        **kwargs: Any,
    ) -> None:
        if exploration not in EXPLORATION_KINDS:
            raise ValueError(f"exploration must be one of {EXPLORATION_KINDS}, got {exploration!r}")
        self.exploration = exploration
        self.exploration_decay = exploration_decay
        self.exploration_threshold_episodes = exploration_threshold_episodes
        self.episode_schedule: PaperEpsilonSchedule | None = None
        super().__init__(policy, env, **kwargs)

    def _setup_model(self) -> None:
        with warnings.catch_warnings():
            # A loaded n-step model comes back with SB3's own NStepReplayBuffer and its saved
            # n_steps and gamma, which SB3 mistakes for a custom buffer that ignores n_steps.
            if self.replay_buffer_kwargs.get("n_steps") == self.n_steps:
                warnings.filterwarnings("ignore", message=r"`n_steps=\d+` is ignored")
            super()._setup_model()
        if self.exploration == "paper":
            self.episode_schedule = PaperEpsilonSchedule(
                eps0=self.exploration_initial_eps,
                eps_min=self.exploration_final_eps,
                decay=self.exploration_decay,
                threshold=self.exploration_threshold_episodes,
            )
        else:
            self.episode_schedule = None
        # SB3 starts at 0.0 until the first step; start where the schedule says instead, so
        # that a first action taken after warm-up is not greedy by accident.
        self.exploration_rate = self._scheduled_rate()

    def _scheduled_rate(self) -> float:
        if self.episode_schedule is None:
            return float(self.exploration_schedule(self._current_progress_remaining))
        return self.episode_schedule(self._episode_num)

    def _on_step(self) -> None:
        """Update the target network (SB3), then set epsilon from the finished-episode count."""
        super()._on_step()
        if self.episode_schedule is not None:
            self.exploration_rate = self._scheduled_rate()
            self.logger.record("rollout/exploration_rate", self.exploration_rate)

    def _sample_action(
        self, learning_starts: int, action_noise: ActionNoise | None = None, n_envs: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        # SB3 calls ``_on_step`` before it counts the episode that the step just ended, so the
        # rate set there lags one episode at every episode's first action; refresh it here,
        # where ``_episode_num`` is the index of the episode being played.
        if self.episode_schedule is not None:
            self.exploration_rate = self._scheduled_rate()
        return super()._sample_action(learning_starts, action_noise, n_envs)

    def _excluded_save_params(self) -> list[str]:
        # Rebuilt from the saved parameters in ``_setup_model``.
        return [*super()._excluded_save_params(), "episode_schedule"]


def load_model(path: str | Path, model: str, device: str = "cpu") -> EpisodicEpsilonDQN:
    """Return the trained model stored at ``path``, checked to be a ``model`` (cnn or mlp) DQN.

    Raises ``FileNotFoundError`` for a missing file and ``ValueError`` naming the file for one
    that is not an SB3 model zip or holds the other kind of network.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"model file not found: {path}")
    try:
        loaded = EpisodicEpsilonDQN.load(path, device=device)
    except (zipfile.BadZipFile, KeyError, ValueError, EOFError, pickle.UnpicklingError) as err:
        raise ValueError(f"{path}: not a stable-baselines3 model file ({err})") from None
    is_cnn = is_image_space(loaded.observation_space)
    if (model == "cnn") != is_cnn:
        kind = "cnn (image observation)" if is_cnn else "mlp (positions observation)"
        raise ValueError(f"{path}: is a model for {kind}, but --policy {model} was asked for")
    return loaded
