"""Epsilon-greedy schedules: the paper's per-episode decay, two other readings of it, SB3's.

The paper (section 3.2.1, Table 1) explores purely for a threshold number of episodes, then
applies its "decay factor" 0.0009 down to a floor. It does not say to what, or how often. The
study's reading (``paper``) multiplies epsilon by ``1 - decay`` every episode:

    eps(e) = eps0                                                 for e <  threshold
    eps(e) = max(eps_min, eps0 * (1 - decay) ** (e - threshold))  for e >= threshold

with ``e`` the index of the episode being played (0 for the first). With Table 1's values
(eps0 = 0.9, eps_min = 0.05, decay = 0.0009), ``ln(0.05 / 0.9) / ln(0.9991) = 3210.1``, so
episode ``threshold + 3211`` is the first played at the floor. The paper's text sets
epsilon to 1 at the start while its Table 1 gives 0.9; the table's value is used.

The readings study (``studies/readings``) runs the two other readings of the same number:

* ``linear_episode``: epsilon falls by ``decay`` every episode,
  ``eps(e) = max(eps_min, eps0 - decay * (e - threshold))`` for ``e >= threshold``; with
  Table 1's values the floor comes ``ceil(0.85 / 0.0009) = 945`` episodes after the threshold.
* ``multiplicative_step``: epsilon is multiplied by ``1 - decay`` every environment step (every
  decision), ``eps(t) = max(eps_min, eps0 * (1 - decay) ** (t - learning_starts))`` for
  ``t >= learning_starts``, ``t`` the steps taken: the decay starts when learning does, as the
  paper says, and the floor comes 3,211 steps (about 150-200 episodes) later.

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

from cdr.common.names import EXPLORATION_KINDS, ExplorationKind

__all__ = [
    "DECAY_FORMS",
    "EXPLORATION_KINDS",
    "STEP_CLOCKS",
    "ExplorationKind",
    "PaperEpsilonSchedule",
    "linear_schedule",
    "paper_epsilon",
]

#: How each of the paper's readings applies its decay (``linear`` is SB3's, which has none).
DecayForm = Literal["multiplicative", "linear"]
DECAY_FORMS: dict[ExplorationKind, DecayForm] = {
    "paper": "multiplicative",
    "linear_episode": "linear",
    "multiplicative_step": "multiplicative",
}
#: The readings whose clock is the environment step rather than the episode.
STEP_CLOCKS: tuple[ExplorationKind, ...] = ("multiplicative_step",)


def paper_epsilon(
    episode: int,
    eps0: float,
    eps_min: float,
    decay: float,
    threshold: int,
    form: DecayForm = "multiplicative",
) -> float:
    """Return the paper's epsilon at the 0-based ``episode`` (or step: any clock).

    ``eps0`` while ``episode < threshold``, then, with ``k = episode - threshold``,
    ``max(eps_min, eps0 * (1 - decay) ** k)`` (``multiplicative``) or
    ``max(eps_min, eps0 - decay * k)`` (``linear``): the decay starts at the threshold itself
    with ``k = 0``, so episode ``threshold`` still plays at ``eps0`` and episode
    ``threshold + 1`` at ``eps0 * (1 - decay)`` (or ``eps0 - decay``).
    """
    if episode < threshold:
        return eps0
    k = episode - threshold
    if form == "linear":
        return max(eps_min, eps0 - decay * k)
    return max(eps_min, eps0 * (1.0 - decay) ** k)


@dataclass(frozen=True)
class PaperEpsilonSchedule:
    """The paper's epsilon as a callable, ``schedule(clock) -> epsilon``.

    The formula is :func:`paper_epsilon`'s, of the episode (or, for ``multiplicative_step``,
    of the step: the caller chooses the clock). Table 1 gives ``eps0 = 0.9``,
    ``eps_min = 0.05`` and ``decay = 0.0009``; the paper does not give ``threshold`` (the
    number of pure-exploration episodes) nor the form of the decay.
    """

    eps0: float
    eps_min: float
    decay: float
    threshold: int
    form: DecayForm = "multiplicative"

    def __post_init__(self) -> None:
        if not 0.0 <= self.eps_min <= self.eps0 <= 1.0:
            raise ValueError(
                f"need 0 <= eps_min <= eps0 <= 1, got eps_min={self.eps_min}, eps0={self.eps0}"
            )
        if not 0.0 <= self.decay < 1.0:
            raise ValueError(f"decay must be in [0, 1), got {self.decay}")
        if self.threshold < 0:
            raise ValueError(f"threshold must be >= 0, got {self.threshold}")
        if self.form not in ("multiplicative", "linear"):
            raise ValueError(f"form must be 'multiplicative' or 'linear', got {self.form!r}")

    def __call__(self, episode: int) -> float:
        return paper_epsilon(
            episode, self.eps0, self.eps_min, self.decay, self.threshold, self.form
        )

    def episodes_to_floor(self) -> int:
        """Return the first episode (or step) at ``eps_min`` (``threshold`` if eps0 = eps_min)."""
        if self.eps0 <= self.eps_min:
            return self.threshold
        if self.decay == 0.0:
            raise ValueError("with decay = 0 epsilon never reaches eps_min")
        if self.form == "linear":
            ratio = (self.eps0 - self.eps_min) / self.decay
        else:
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
