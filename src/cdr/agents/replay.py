"""Replay buffers on SB3's: proportional prioritized experience replay (Schaul et al., ICLR 2016),
and a teacher's demonstrations kept beside the agent's transitions (DQfD, Hester et al., AAAI
2018; :class:`DemonstrationReplayBuffer`, at the end).

Transition ``i`` is drawn with probability ``P(i) = p_i^alpha / sum_k p_k^alpha`` over the stored
transitions, where its priority ``p_i = |delta_i| + epsilon`` is its last absolute TD error, and
the sample carries the importance-sampling weight ``w_i = (N * P(i))^(-beta) / max_j w_j`` that
corrects the bias of the non-uniform draw (Schaul et al., section 3.4). A new transition gets
the largest priority seen so far, so that every transition is replayed at least once soon.

Why our own buffer and not a library (checked against the wheels of each):

- ``sb3-extra-buffers`` 0.5.0 subclasses SB3's buffers, but only for compression, recording and
  vectorized rollouts: it has no prioritized buffer.
- ``cpprb`` 11.0.0's ``PrioritizedReplayBuffer`` keeps its own storage (a dict of arrays), so
  beside SB3's ``ReplayBuffer``, which DQN builds and checkpoints, it would hold a second copy of
  every transition (the 50,000 image transitions of ``params.yaml`` are 2.8 GB); it draws from its
  own C++ generator, so a checkpoint that saves numpy's global state would not resume the same
  draws; and it does not implement SB3's ``sample``/``_get_samples`` interface.
- ``torchrl`` 0.15.0's ``PrioritizedReplayBuffer`` is also its own storage (``TensorStorage``)
  with its own ``tensordict`` data model and torch's generator; it does not implement SB3's
  interface either, and it adds ``tensordict`` and ``hoptorch`` for one sum tree.

So :class:`PrioritizedReplayBuffer` subclasses SB3's ``NStepReplayBuffer``: the storage, ``add``,
the n-step returns and their ``discounts`` stay SB3's, and only the choice of the sampled
indices changes. Sampling is a cumulative sum and a vectorized ``searchsorted`` over the stored
priorities, O(N) per batch: at N = 50,000 a whole ``sample(64)`` took 0.6 ms on one CPU core
(0.25 ms of it the priorities), small beside a gradient step, so no sum tree is needed. The
draw uses numpy's global generator (``np.random.random``), as SB3's ``ReplayBuffer.sample`` uses
``np.random.randint``.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import NStepReplayBuffer
from stable_baselines3.common.vec_env import VecNormalize


class PrioritizedReplayBufferSamples(NamedTuple):
    """A batch of SB3's ``ReplayBufferSamples`` fields plus the prioritized-replay extras.

    ``weights`` are the ``(batch, 1)`` float32 importance-sampling weights, divided by their
    maximum over the whole buffer so that they lie in ``(0, 1]``; ``indices`` are the ``(batch,)``
    int64 buffer positions to hand back to :meth:`PrioritizedReplayBuffer.update_priorities`.
    """

    observations: th.Tensor
    actions: th.Tensor
    next_observations: th.Tensor
    dones: th.Tensor
    rewards: th.Tensor
    discounts: th.Tensor | None
    weights: th.Tensor
    indices: np.ndarray


class SingleEnvNStepReplayBuffer(NStepReplayBuffer):
    """SB3's n-step replay buffer for one environment, the base of this module's buffers.

    Each of them keeps something per stored transition (a priority) or beside the stored
    transitions (a teacher's), which SB3 stores ``n_envs`` to a position: so ``n_envs`` must be
    1, and ``optimize_memory_usage`` off (``NStepReplayBuffer`` refuses it too). Both are refused
    by name, with the subclass's. The parameters are SB3's: ``buffer_size``, the spaces, the
    ``device``, ``handle_timeout_termination`` (time-limit truncations are not terminal), and
    the n-step return's ``n_steps`` and ``gamma`` (the algorithm's).
    """

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        n_steps: int = 1,
        gamma: float = 0.99,
    ) -> None:
        name = type(self).__name__
        if n_envs != 1:
            raise ValueError(f"n_envs must be 1 for {name}, got {n_envs}")
        if optimize_memory_usage:
            raise ValueError(f"optimize_memory_usage must be False for {name}, got True")
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device=device,
            n_envs=n_envs,
            optimize_memory_usage=optimize_memory_usage,
            handle_timeout_termination=handle_timeout_termination,
            n_steps=n_steps,
            gamma=gamma,
        )


class PrioritizedReplayBuffer(SingleEnvNStepReplayBuffer):
    """SB3's n-step replay buffer that samples in proportion to ``priority ** alpha``.

    The storage parameters (``buffer_size``, the spaces, ``device``, ``n_steps``, ``gamma``,
    ...) are :class:`SingleEnvNStepReplayBuffer`'s, passed by keyword after the spaces as SB3
    passes them (``n_envs`` 1 only: a priority belongs to one stored transition).

    :param alpha: how much prioritization is used, 0 being uniform; 0.6 is Schaul et al.'s
        value for the proportional variant (Table 3 of the paper).
    :param beta: importance-sampling exponent, 1 correcting the bias fully; Schaul et al.
        start it at 0.4 and anneal it linearly to 1. It is a plain attribute for the algorithm
        to set during training.
    :param epsilon: added to ``|td_error|`` so that no transition has priority 0.
    """

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        alpha: float = 0.6,
        beta: float = 0.4,
        epsilon: float = 1e-6,
        **storage: Any,
    ) -> None:
        if not alpha >= 0:
            raise ValueError(f"alpha must be >= 0, got {alpha}")
        if not 0 <= beta <= 1:
            raise ValueError(f"beta must be in [0, 1], got {beta}")
        if not epsilon > 0:
            raise ValueError(f"epsilon must be > 0, got {epsilon}")
        super().__init__(buffer_size, observation_space, action_space, **storage)
        self.alpha = alpha
        self.beta = beta
        self.epsilon = epsilon
        self.priorities = np.zeros(self.buffer_size, dtype=np.float64)
        self.max_priority = 1.0

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        """Store a transition as SB3 does, with the largest priority seen so far."""
        self.priorities[self.pos] = self.max_priority
        super().add(obs, next_obs, action, reward, done, infos)

    def reset(self) -> None:
        """Empty the buffer and forget the priorities."""
        super().reset()
        self.priorities[:] = 0.0
        self.max_priority = 1.0

    def probabilities(self) -> np.ndarray:
        """Return ``P(i)`` of each stored transition, in buffer order (``size()`` of them)."""
        scaled = self.priorities[: self.size()] ** self.alpha
        return scaled / scaled.sum()

    def weights(self, indices: np.ndarray) -> np.ndarray:
        """Return the max-normalized importance-sampling weights of the transitions at ``indices``.

        ``w_i / max_j w_j = (N P(i))^-beta / (N P_min)^-beta = (P(i) / P_min)^-beta``: the max is
        over the whole buffer, as in Schaul et al., and ``N`` cancels.
        """
        probabilities = self.probabilities()
        return (probabilities[indices] / probabilities.min()) ** (-self.beta)

    def sample(
        self, batch_size: int, env: VecNormalize | None = None
    ) -> PrioritizedReplayBufferSamples:
        """Draw ``batch_size`` transitions with probability ``P(i)``, with replacement.

        Like SB3's uniform ``sample``, it draws from positions ``[0, pos)`` until the buffer is
        full and from all positions after; the n-step returns are SB3's ``_get_samples``.
        """
        size = self.size()
        if size == 0:
            raise ValueError("cannot sample from an empty PrioritizedReplayBuffer")
        cumulative = np.cumsum(self.priorities[:size] ** self.alpha)
        # The global generator, as SB3 samples: a checkpoint of numpy's state resumes the draws.
        draws = np.random.random(batch_size) * cumulative[-1]  # noqa: NPY002
        # side="right": transition i owns [cumulative[i-1], cumulative[i]); the clip guards the
        # draw that rounding puts at the total itself.
        batch_inds = np.minimum(np.searchsorted(cumulative, draws, side="right"), size - 1)
        batch_inds = batch_inds.astype(np.int64)
        weights = self.weights(batch_inds)
        samples = self._get_samples(batch_inds, env=env)
        return PrioritizedReplayBufferSamples(
            *samples,
            weights=self.to_torch(weights.astype(np.float32).reshape(-1, 1)),
            indices=batch_inds,
        )

    def update_priorities(self, indices: np.ndarray, td_errors: np.ndarray | th.Tensor) -> None:
        """Set the priority of the transitions at ``indices`` to ``|td_error| + epsilon``.

        :param indices: buffer positions, as returned in the samples' ``indices``.
        :param td_errors: one TD error per index (any shape with that many elements).
        """
        if isinstance(td_errors, th.Tensor):
            td_errors = td_errors.detach().cpu().numpy()
        errors = np.asarray(td_errors, dtype=np.float64).reshape(-1)
        positions = np.asarray(indices, dtype=np.int64).reshape(-1)
        if errors.shape != positions.shape:
            raise ValueError(
                f"td_errors must have one value per index: got {errors.size} td_errors "
                f"for {positions.size} indices"
            )
        if not np.all(np.isfinite(errors)):
            raise ValueError(f"td_errors must be finite, got {errors[~np.isfinite(errors)]}")
        size = self.size()
        if positions.size and (positions.min() < 0 or positions.max() >= size):
            raise ValueError(
                f"indices must be stored positions in [0, {size}), got "
                f"min {positions.min()} and max {positions.max()}"
            )
        new_priorities = np.abs(errors) + self.epsilon
        self.priorities[positions] = new_priorities
        if new_priorities.size:
            self.max_priority = max(self.max_priority, float(new_priorities.max()))


class DemonstrationSamples(NamedTuple):
    """A batch of SB3's ``ReplayBufferSamples`` fields plus ``is_demo``: ``(batch, 1)`` float32,
    1 for a teacher's demonstration and 0 for one of the agent's own transitions."""

    observations: th.Tensor
    actions: th.Tensor
    next_observations: th.Tensor
    dones: th.Tensor
    rewards: th.Tensor
    discounts: th.Tensor | None
    is_demo: th.Tensor


class DemonstrationReplayBuffer(SingleEnvNStepReplayBuffer):
    """SB3's n-step replay buffer with a teacher's demonstrations kept beside it for good (DQfD).

    The demonstrations (:meth:`add_demonstrations`, the teacher's episodes in full, in order)
    go to a store of their own, an SB3 n-step buffer of exactly their size, so that they are
    never overwritten and their n-step returns stop at their own episodes' ends; the agent's
    transitions go to this buffer as in SB3. A batch draws uniformly, with replacement, over
    the union (as Hester et al. keep the demonstrations in the replay buffer; without their
    prioritized replay and its demonstration bonus: a decision of this module), and marks the
    demonstrations (:class:`DemonstrationSamples`) for the large-margin loss
    (:func:`cdr.agents.dqn.large_margin_loss`). The loss's ``margin`` and ``weight`` are kept
    here, so that a DQN without demonstrations has no attribute more. With
    ``demonstrations_only`` set, batches are drawn from the demonstrations alone (DQfD's
    pre-training). Draws use numpy's global generator, as SB3's ``sample`` does.

    :param margin: the large-margin loss's margin between the teacher's action and another.
    :param weight: the weight of the large-margin loss beside the TD loss.
    The storage parameters are :class:`SingleEnvNStepReplayBuffer`'s (``n_envs`` 1 only).
    """

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        margin: float = 0.8,
        weight: float = 1.0,
        **storage: Any,
    ) -> None:
        if not margin > 0:
            raise ValueError(f"margin must be > 0, got {margin}")
        if not weight >= 0:
            raise ValueError(f"weight must be >= 0, got {weight}")
        super().__init__(buffer_size, observation_space, action_space, **storage)
        self.margin = margin
        self.weight = weight
        self.demonstrations: NStepReplayBuffer | None = None
        self.demonstrations_only = False

    def add_demonstrations(
        self,
        observations: np.ndarray,
        next_observations: np.ndarray,
        actions: np.ndarray,
        rewards: np.ndarray,
        terminated: np.ndarray,
        truncated: np.ndarray,
    ) -> None:
        """Keep a teacher's transitions, one row each and in episode order, for the whole run.

        The last transition must end an episode (terminated or truncated), so that no n-step
        return runs past the store's end. A second call replaces the first's."""
        n = len(actions)
        columns = (observations, next_observations, rewards, terminated, truncated)
        if n == 0 or any(len(c) != n for c in columns):
            raise ValueError(
                f"demonstrations need one row per transition in every array, got {n} actions "
                f"and {[len(c) for c in columns]} rows"
            )
        if not (terminated[-1] or truncated[-1]):
            raise ValueError("the last demonstration must end its episode")
        store = NStepReplayBuffer(
            n,
            self.observation_space,
            self.action_space,
            device=self.device,
            n_envs=1,
            handle_timeout_termination=self.handle_timeout_termination,
            n_steps=self.n_steps,
            gamma=self.gamma,
        )
        for i in range(n):
            store.add(
                observations[i : i + 1],
                next_observations[i : i + 1],
                np.asarray(actions[i : i + 1]).reshape(1, -1),
                np.asarray(rewards[i : i + 1], dtype=np.float32),
                np.asarray([bool(terminated[i] or truncated[i])]),
                [{"TimeLimit.truncated": bool(truncated[i] and not terminated[i])}],
            )
        self.demonstrations = store

    def demonstration_count(self) -> int:
        """Return how many demonstrations are kept (0 before :meth:`add_demonstrations`)."""
        return 0 if self.demonstrations is None else self.demonstrations.size()

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> DemonstrationSamples:
        """Draw ``batch_size`` transitions uniformly over the agent's and the demonstrations
        (the demonstrations alone with ``demonstrations_only``), the agent's first."""
        own = 0 if self.demonstrations_only else self.size()
        total = own + self.demonstration_count()
        if total == 0:
            raise ValueError("cannot sample from an empty DemonstrationReplayBuffer")
        draws = np.random.randint(0, total, size=batch_size)  # noqa: NPY002
        demo = draws >= own
        parts, flags = [], []
        if (~demo).any():
            parts.append(self._get_samples(draws[~demo], env=env))
            flags.append(np.zeros(int((~demo).sum()), dtype=np.float32))
        if demo.any():
            assert self.demonstrations is not None
            parts.append(self.demonstrations._get_samples(draws[demo] - own, env=env))
            flags.append(np.ones(int(demo.sum()), dtype=np.float32))
        columns = zip(*parts, strict=True)
        fields = [th.cat(list(c)) if c[0] is not None else None for c in columns]
        is_demo = self.to_torch(np.concatenate(flags).reshape(-1, 1))
        return DemonstrationSamples(*fields, is_demo=is_demo)
