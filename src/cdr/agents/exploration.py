"""Epsilon-greedy schedules: the paper's per-episode decay and SB3's linear one.

The paper (section 3.2.1, Table 1) explores purely for a threshold number of episodes, then
multiplies epsilon by ``1 - decay`` every episode down to a floor:

    eps(e) = eps0                                                 for e <  threshold
    eps(e) = max(eps_min, eps0 * (1 - decay) ** (e - threshold))  for e >= threshold

with ``e`` the index of the episode being played (0 for the first). With Table 1's values
(eps0 = 0.9, eps_min = 0.05, decay = 0.0009), ``ln(0.05 / 0.9) / ln(0.9991) = 3210.1``, so
episode ``threshold + 3211`` is the first played at the floor. The paper's text sets
epsilon to 1 at the start while its Table 1 gives 0.9; the table's value is used.

SB3's alternative anneals linearly over training *progress* ``p``, the fraction of
``total_timesteps`` done (``1 - progress_remaining``), not over episodes:

    eps(p) = start + p * (end - start) / fraction   for p <= fraction
    eps(p) = end                                    for p >  fraction
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from stable_baselines3.common.utils import LinearSchedule

ExplorationKind = Literal["paper", "linear"]
EXPLORATION_KINDS: tuple[ExplorationKind, ...] = ("paper", "linear")


def paper_epsilon(episode: int, eps0: float, eps_min: float, decay: float, threshold: int) -> float:
    """Return the paper's epsilon for the 0-based ``episode``.

    ``eps0`` while ``episode < threshold``, then
    ``max(eps_min, eps0 * (1 - decay) ** (episode - threshold))``: the decay starts at the
    threshold episode itself with exponent 0, so episode ``threshold`` still plays at ``eps0``
    and episode ``threshold + 1`` at ``eps0 * (1 - decay)``.
    """
    if episode < threshold:
        return eps0
    return max(eps_min, eps0 * (1.0 - decay) ** (episode - threshold))


@dataclass(frozen=True)
class PaperEpsilonSchedule:
    """The paper's per-episode epsilon as a callable, ``schedule(episode) -> epsilon``.

    The formula is :func:`paper_epsilon`'s. Table 1 gives ``eps0 = 0.9``, ``eps_min = 0.05``
    and ``decay = 0.0009``; the paper does not give ``threshold`` (the number of
    pure-exploration episodes).
    """

    eps0: float
    eps_min: float
    decay: float
    threshold: int

    def __post_init__(self) -> None:
        if not 0.0 <= self.eps_min <= self.eps0 <= 1.0:
            raise ValueError(
                f"need 0 <= eps_min <= eps0 <= 1, got eps_min={self.eps_min}, eps0={self.eps0}"
            )
        if not 0.0 <= self.decay < 1.0:
            raise ValueError(f"decay must be in [0, 1), got {self.decay}")
        if self.threshold < 0:
            raise ValueError(f"threshold must be >= 0 episodes, got {self.threshold}")

    def __call__(self, episode: int) -> float:
        return paper_epsilon(episode, self.eps0, self.eps_min, self.decay, self.threshold)

    def episodes_to_floor(self) -> int:
        """Return the first episode that plays at ``eps_min`` (``threshold`` if eps0 = eps_min)."""
        if self.eps0 <= self.eps_min:
            return self.threshold
        if self.decay == 0.0:
            raise ValueError("with decay = 0 epsilon never reaches eps_min")
        ratio = math.log(self.eps_min / self.eps0) / math.log(1.0 - self.decay)
        return self.threshold + math.ceil(ratio)


def linear_schedule(start: float, end: float, fraction: float) -> LinearSchedule:
    """Return SB3's linear schedule of ``progress_remaining`` (1 at the start, 0 at the end).

    It goes from ``start`` to ``end`` over the first ``fraction`` of training, then stays at
    ``end``; it is the schedule SB3's DQN builds from ``exploration_initial_eps``,
    ``exploration_final_eps`` and ``exploration_fraction``. ``LinearSchedule`` is the class that
    replaced the deprecated ``get_linear_fn`` (same formula, picklable, no warning).
    """
    return LinearSchedule(start, end, fraction)
