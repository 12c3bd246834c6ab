"""SB3's DQN (and sb3-contrib's QR-DQN) with the paper's per-episode epsilon schedule.

The learning options of issue 12 that change the update live here too: Double DQN targets
and prioritized replay's importance weights (:meth:`EpisodicEpsilonDQN.train`). The target
and the loss are the pure functions :func:`td_targets` and :func:`weighted_huber`, so that
tests check them against a hand computation on a small batch.
"""

from __future__ import annotations

import pickle
import warnings
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
import torch.nn.functional as F
from sb3_contrib import QRDQN
from sb3_contrib.qrdqn.policies import QRDQNPolicy
from stable_baselines3 import DQN
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.preprocessing import is_image_space
from stable_baselines3.common.save_util import load_from_zip_file
from stable_baselines3.common.type_aliases import GymEnv
from stable_baselines3.dqn.policies import DQNPolicy

from cdr.agents.exploration import (
    DECAY_FORMS,
    EXPLORATION_KINDS,
    STEP_CLOCKS,
    ExplorationKind,
    PaperEpsilonSchedule,
)
from cdr.agents.replay import (
    DemonstrationReplayBuffer,
    DemonstrationSamples,
    PrioritizedReplayBuffer,
    PrioritizedReplayBufferSamples,
)
from cdr.sim.env.observations import SsdSetSpace


class EpisodicEpsilon:
    """Mixin: epsilon follows the paper's per-episode schedule, or SB3's linear one.

    Put it before an SB3 off-policy Q-learning class (``DQN``, sb3-contrib's ``QRDQN``), whose
    ``exploration_rate``, ``exploration_schedule``, ``_on_step`` and ``_sample_action`` it
    extends; everything but exploration stays the library's.

    :param exploration: ``"paper"``: epsilon is
        :class:`~cdr.agents.exploration.PaperEpsilonSchedule` of the number of finished
        episodes, from ``exploration_initial_eps`` (eps0) to ``exploration_final_eps``
        (eps_min); ``"linear_episode"`` and ``"multiplicative_step"``: the readings of the
        same decay in :mod:`cdr.agents.exploration` (the second's clock is the step, its
        threshold ``learning_starts``); ``"linear"``: SB3's own schedule of training progress,
        using ``exploration_fraction``.
    :param exploration_decay: the paper's per-episode decay factor (Table 1: 0.0009).
    :param exploration_threshold_episodes: episodes played at eps0 before the decay starts.

    The schedule's parameters are plain attributes, so ``save`` pickles them with the model and
    ``load`` rebuilds the schedule in ``_setup_model``; the episode count (``_episode_num``) is
    saved too. ``learn(reset_num_timesteps=True)``, SB3's default, resets that count to 0 and so
    restarts the schedule at eps0: continue a loaded run with ``reset_num_timesteps=False``.
    """

    # Set by the SB3 class the mixin is combined with.
    exploration_rate: float
    exploration_initial_eps: float
    exploration_final_eps: float
    _episode_num: int
    _current_progress_remaining: float

    def __init__(
        self,
        policy: Any,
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
        super().__init__(policy, env, **kwargs)  # type: ignore[call-arg]

    def _setup_model(self) -> None:
        with warnings.catch_warnings():
            # A loaded n-step model comes back with SB3's own NStepReplayBuffer and its saved
            # n_steps and gamma, which SB3 mistakes for a custom buffer that ignores n_steps;
            # the prioritized buffer is an NStepReplayBuffer that takes n_steps too.
            if self.replay_buffer_kwargs.get("n_steps") == self.n_steps:  # type: ignore[attr-defined]
                warnings.filterwarnings("ignore", message=r"`n_steps=\d+` is ignored")
            super()._setup_model()  # type: ignore[misc]
        if self.exploration in DECAY_FORMS:
            steps = self.exploration in STEP_CLOCKS
            self.episode_schedule = PaperEpsilonSchedule(
                eps0=self.exploration_initial_eps,
                eps_min=self.exploration_final_eps,
                decay=self.exploration_decay,
                threshold=(
                    self.learning_starts  # type: ignore[attr-defined]
                    if steps
                    else self.exploration_threshold_episodes
                ),
                form=DECAY_FORMS[self.exploration],
            )
        else:
            self.episode_schedule = None
        # SB3 starts at 0.0 until the first step; start where the schedule says instead, so
        # that a first action taken after warm-up is not greedy by accident.
        self.exploration_rate = self._scheduled_rate()

    def _scheduled_rate(self) -> float:
        if self.episode_schedule is None:
            return float(self.exploration_schedule(self._current_progress_remaining))  # type: ignore[attr-defined]
        if self.exploration in STEP_CLOCKS:
            return self.episode_schedule(self.num_timesteps)  # type: ignore[attr-defined]
        return self.episode_schedule(self._episode_num)

    def _on_step(self) -> None:
        """Update the target network (SB3), then set epsilon from the finished-episode count."""
        super()._on_step()  # type: ignore[misc]
        if self.episode_schedule is not None:
            self.exploration_rate = self._scheduled_rate()
            self.logger.record("rollout/exploration_rate", self.exploration_rate)  # type: ignore[attr-defined]

    def _sample_action(
        self, learning_starts: int, action_noise: ActionNoise | None = None, n_envs: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        # SB3 calls ``_on_step`` before it counts the episode that the step just ended, so the
        # rate set there lags one episode at every episode's first action; refresh it here,
        # where ``_episode_num`` is the index of the episode being played.
        if self.episode_schedule is not None:
            self.exploration_rate = self._scheduled_rate()
        return super()._sample_action(learning_starts, action_noise, n_envs)  # type: ignore[misc]

    def _excluded_save_params(self) -> list[str]:
        # Rebuilt from the saved parameters in ``_setup_model``.
        return [*super()._excluded_save_params(), "episode_schedule"]  # type: ignore[misc]


def td_targets(
    rewards: th.Tensor,
    dones: th.Tensor,
    discounts: th.Tensor | float,
    next_q_target: th.Tensor,
    next_q_online: th.Tensor | None = None,
) -> th.Tensor:
    """Return the TD targets ``r + (1 - done) * discount * Q_target(s', a')``, shape (B, 1).

    ``a'`` is the target network's greedy action (DQN, Mnih et al. 2015), or, when
    ``next_q_online`` is given, the online network's (Double DQN, van Hasselt et al. 2016,
    eq. 4), valued by the target network. ``discounts`` is gamma, or gamma**k per sample for
    n-step returns (SB3's NStepReplayBuffer).
    """
    if next_q_online is None:
        next_q = next_q_target.max(dim=1).values
    else:
        chosen = next_q_online.argmax(dim=1, keepdim=True)
        next_q = th.gather(next_q_target, dim=1, index=chosen).squeeze(1)
    return rewards + (1 - dones) * discounts * next_q.reshape(-1, 1)


def weighted_huber(
    current: th.Tensor, target: th.Tensor, weights: th.Tensor | None = None
) -> th.Tensor:
    """Return the mean Huber loss (SB3's ``smooth_l1_loss``), each sample times its weight.

    Without weights it is SB3 DQN's loss exactly; prioritized replay passes its importance
    weights (Schaul et al. 2016, Algorithm 1, line 12).
    """
    per_sample = F.smooth_l1_loss(current, target, reduction="none")
    if weights is not None:
        per_sample = per_sample * weights
    return per_sample.mean()


def large_margin_loss(
    q_values: th.Tensor, actions: th.Tensor, is_demo: th.Tensor, margin: float
) -> th.Tensor:
    """Return DQfD's supervised loss (Hester et al. 2018, eq. 2) averaged over the batch's
    demonstrations: ``max_a [Q(s, a) + l(a_E, a)] - Q(s, a_E)``, where ``l`` is ``margin`` for
    every action but the teacher's ``a_E`` and 0 for it; 0 for a batch without one.

    ``q_values`` is ``(batch, actions)``, ``actions`` and ``is_demo`` ``(batch, 1)``."""
    chosen = actions.long()
    margins = th.full_like(q_values, margin).scatter_(1, chosen, 0.0)
    per_sample = (q_values + margins).max(dim=1, keepdim=True).values
    per_sample = per_sample - th.gather(q_values, dim=1, index=chosen)
    demo = is_demo.reshape(-1) > 0
    if not demo.any():
        return q_values.new_zeros(())
    return per_sample[demo].mean()


class EpisodicEpsilonDQN(EpisodicEpsilon, DQN):
    """SB3's :class:`~stable_baselines3.DQN` with :class:`EpisodicEpsilon` and two options.

    Otherwise SB3's DQN: the TD target ``r + gamma * (1 - done) * max_a' Q_target(s', a')``,
    the Huber loss (``F.smooth_l1_loss``, the paper's "Hubber loss"), gradient-norm clipping
    and hard target updates every ``target_update_interval`` steps. :meth:`train` is SB3's,
    with its target and loss from :func:`td_targets` and :func:`weighted_huber`, and:

    :param double_q: Double DQN targets (off: SB3's).
    :param per_beta0: with a :class:`~cdr.agents.replay.PrioritizedReplayBuffer`
        (``replay_buffer_class``), the importance-sampling exponent at the start, annealed
        linearly to 1 over the run (Schaul et al. 2016); priorities are the absolute TD errors.

    With a :class:`~cdr.agents.replay.DemonstrationReplayBuffer` the loss adds, on the batch's
    demonstrations, the buffer's ``weight`` times :func:`large_margin_loss` at its ``margin``
    (DQfD, Hester et al. 2018).
    """

    def __init__(
        self,
        policy: str | type[DQNPolicy],
        env: GymEnv | str,
        *,
        double_q: bool = False,
        per_beta0: float = 0.4,
        **kwargs: Any,
    ) -> None:
        self.double_q = double_q
        self.per_beta0 = per_beta0
        super().__init__(policy, env, **kwargs)

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        """SB3's DQN update, with Double DQN targets and prioritized replay as options."""
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        prioritized = isinstance(self.replay_buffer, PrioritizedReplayBuffer)
        if prioritized:
            progress = 1.0 - self._current_progress_remaining
            self.replay_buffer.beta = self.per_beta0 + (1.0 - self.per_beta0) * progress
        losses = [self.gradient_step(batch_size, prioritized) for _ in range(gradient_steps)]
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", np.mean(losses))

    def gradient_step(self, batch_size: int, prioritized: bool = False) -> float:
        """Take one gradient step of :meth:`train` on a batch of ``batch_size``; return its loss
        (without the optimizer's learning-rate update, the step count or the logger, so that
        DQfD's pre-training on the demonstrations can call it before the first decision)."""
        data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
        discounts = data.discounts if data.discounts is not None else self.gamma
        with th.no_grad():
            target_q = td_targets(
                data.rewards,
                data.dones,
                discounts,
                self.q_net_target(data.next_observations),
                self.q_net(data.next_observations) if self.double_q else None,
            )
        q_values = self.q_net(data.observations)
        current_q = th.gather(q_values, dim=1, index=data.actions.long())
        weights = data.weights if isinstance(data, PrioritizedReplayBufferSamples) else None
        loss = weighted_huber(current_q, target_q, weights)
        if isinstance(data, DemonstrationSamples):
            buffer = self.replay_buffer
            assert isinstance(buffer, DemonstrationReplayBuffer)
            margin = large_margin_loss(q_values, data.actions, data.is_demo, buffer.margin)
            loss = loss + buffer.weight * margin
        self.policy.optimizer.zero_grad()
        loss.backward()
        th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
        self.policy.optimizer.step()
        if prioritized:
            td_errors = (current_q - target_q).detach().abs().flatten().cpu().numpy()
            self.replay_buffer.update_priorities(data.indices, td_errors)  # type: ignore[union-attr]
        return loss.item()


class EpisodicEpsilonQRDQN(EpisodicEpsilon, QRDQN):
    """sb3-contrib's :class:`~sb3_contrib.QRDQN` with :class:`EpisodicEpsilon`.

    QR-DQN (Dabney et al., AAAI 2018) learns ``n_quantiles`` quantiles of the return per action
    with the quantile Huber loss, and acts on their mean. Its update is sb3-contrib's, unchanged:
    it has no double targets, dueling head or importance weights, which
    :class:`cdr.common.config.AgentConfig` therefore refuses with it.
    """


#: The model classes, by ``AgentConfig.algorithm``.
ALGORITHMS: dict[str, type[EpisodicEpsilonDQN] | type[EpisodicEpsilonQRDQN]] = {
    "dqn": EpisodicEpsilonDQN,
    "qrdqn": EpisodicEpsilonQRDQN,
}
Agent = EpisodicEpsilonDQN | EpisodicEpsilonQRDQN


def algorithm_of(path: str | Path) -> type[EpisodicEpsilonDQN] | type[EpisodicEpsilonQRDQN]:
    """Return the class that saved the model zip at ``path`` (from its policy class)."""
    data, _, _ = load_from_zip_file(path, load_data=True, device="cpu")
    policy_class = (data or {}).get("policy_class")
    if isinstance(policy_class, type) and issubclass(policy_class, QRDQNPolicy):
        return EpisodicEpsilonQRDQN
    return EpisodicEpsilonDQN


def load_model(path: str | Path, model: str, device: str = "cpu") -> Agent:
    """Return the trained model stored at ``path``, checked to be a ``model`` (cnn or mlp) DQN.

    Raises ``FileNotFoundError`` for a missing file and ``ValueError`` naming the file for one
    that is not an SB3 model zip or holds the other kind of network.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"model file not found: {path}")
    try:
        loaded = algorithm_of(path).load(path, device=device)
    except (zipfile.BadZipFile, KeyError, ValueError, EOFError, pickle.UnpicklingError) as err:
        raise ValueError(f"{path}: not a stable-baselines3 model file ({err})") from None
    is_cnn = is_image_space(loaded.observation_space) or isinstance(
        loaded.observation_space, SsdSetSpace
    )
    if (model == "cnn") != is_cnn:
        kind = "cnn (image observation)" if is_cnn else "mlp (positions observation)"
        raise ValueError(f"{path}: is a model for {kind}, but --policy {model} was asked for")
    return loaded
