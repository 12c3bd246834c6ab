"""The reward an agent learns from, when a learning option makes it differ from the env's.

Two learning options of :class:`cdr.common.config.AgentConfig` change what the agent learns, not
what
the environment reports: the episode metrics, the returns in ``episodes.csv`` and every test
number stay the environment's own reward and outcomes. They are one Gymnasium wrapper, put
around the training environment only (outside SB3's ``Monitor``, whose episode return is the
environment's):

- ``action_change_penalty`` (<= 0, in the environment's reward units): added at each decision
  whose action differs from the previous decision's, so that turning left, then right, then
  left costs what it is worth; the first decision of an episode has no previous one.
- ``reward_scale`` (0 < scale <= 1): the sum is then multiplied by it. The DQN's Huber loss is
  quadratic within +-1 of the target and linear outside; this study's terminal rewards are
  +-10, so at scale 1 their TD errors sit in the linear zone, where the loss's gradient no
  longer grows with the error. 0.1 brings them to +-1.
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym


class LearnedReward(gym.Wrapper):
    """Return ``scale * (reward + penalty * [action != previous action])`` as the reward.

    :param env: the training environment (normally ``Monitor(ReplayableReset(ConflictEnv))``).
    :param scale: ``AgentConfig.reward_scale``, in (0, 1].
    :param action_change_penalty: ``AgentConfig.action_change_penalty``, <= 0.

    The environment's own reward is kept in ``info["env_reward"]``.
    """

    def __init__(self, env: gym.Env, scale: float = 1.0, action_change_penalty: float = 0.0):
        if not 0.0 < scale <= 1.0:
            raise ValueError(f"reward_scale must be in (0, 1], got {scale!r}")
        if action_change_penalty > 0.0:
            raise ValueError(
                f"action_change_penalty must be <= 0 (it is added to the reward), "
                f"got {action_change_penalty!r}"
            )
        super().__init__(env)
        self.scale = float(scale)
        self.action_change_penalty = float(action_change_penalty)
        self._previous: int | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        self._previous = None
        return super().reset(seed=seed, options=options)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        a = int(action)
        changed = self._previous is not None and a != self._previous
        self._previous = a
        info = {**info, "env_reward": float(reward)}
        learned = float(reward) + (self.action_change_penalty if changed else 0.0)
        return obs, self.scale * learned, terminated, truncated, info


def learned_reward_wrapper(env: gym.Env, scale: float, action_change_penalty: float) -> gym.Env:
    """Return ``env`` wrapped in :class:`LearnedReward`, or ``env`` itself when both are off."""
    if scale == 1.0 and action_change_penalty == 0.0:
        return env
    return LearnedReward(env, scale, action_change_penalty)
