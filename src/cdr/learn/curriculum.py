"""A curriculum over intruder counts (``train.curriculum``; the ceiling ablation's option).

A run with ``train.curriculum: [1, 2, 3, 4, 6, 8]`` spends its step budget in six equal parts,
the first on the 1-intruder training split, the last on the 8-intruder one. The part of a step
``t`` of a budget ``B`` over ``K`` counts is ``floor(t K / B)`` (:func:`part_starts`: part
``k`` starts at step ``ceil(k B / K)``). An episode is never cut: the environment moves on to
the next part's set at the first episode start at or after that part's first step, so a part
can run a few decisions past its end (one episode at most).

The switch happens inside the environment (:class:`IntruderCurriculum`, a Gymnasium wrapper
around :class:`cdr.sim.env.ConflictEnv`), which counts the steps it has flown. Nothing is drawn
for the switch: the episode's scenario is drawn as always, from the environment's generator,
out of the current part's set. A resumed run (``--resume``) starts the wrapper at the
checkpoint's step count, so the part of every episode is the one the run had without a stop.

The run is named, validated and tested as a run of its last count (the validation split of
that count picks its best model): the curriculum changes what it trains on, not what it is
judged on; with ``train.pretrain`` too, the teacher flies that count's split. A count that
the observation cannot show (the positions modes beyond their
``observation.max_intruders`` slots) is refused when the run starts, before its folder is
touched, not when its part comes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym

from cdr.sim.env import ConflictEnv


def part_starts(budget_steps: int, parts: int) -> list[int]:
    """Return the first step of each of ``parts`` equal parts of ``budget_steps``: part ``k``
    starts at ``ceil(k budget / parts)`` (``[0, 2000, 4000, ...]`` for 12,000 in six)."""
    if parts < 1 or budget_steps < parts:
        raise ValueError(
            f"a curriculum of {parts} parts needs at least as many steps, got {budget_steps}"
        )
    return [math.ceil(k * budget_steps / parts) for k in range(parts)]


@dataclass(frozen=True)
class Part:
    """One part of a curriculum: its intruder count, its first step and its training set."""

    intruders: int
    first_step: int
    scenarios: Any

    def describe(self) -> dict[str, int]:
        """Return what a run's summary records of the part."""
        return {"intruders": self.intruders, "first_step": self.first_step}


class IntruderCurriculum(gym.Wrapper):
    """Fly each part's training set from the first episode start at or after its first step.

    :param env: the training environment (its ``unwrapped`` a :class:`ConflictEnv`).
    :param parts: the parts in order, the first starting at step 0.
    :param steps_done: steps already flown (a resumed run's checkpoint step count).
    """

    def __init__(self, env: gym.Env, parts: Sequence[Part], steps_done: int = 0) -> None:
        super().__init__(env)
        if not parts or parts[0].first_step != 0:
            raise ValueError("a curriculum's first part must start at step 0")
        starts = [p.first_step for p in parts]
        if starts != sorted(starts):
            raise ValueError(f"a curriculum's parts must start in order, got {starts}")
        if not isinstance(env.unwrapped, ConflictEnv):
            raise TypeError(f"a curriculum needs a ConflictEnv, got {type(env.unwrapped)}")
        self.parts = list(parts)
        self.steps = int(steps_done)
        self.current: int | None = None
        for part in self.parts:  # refuse a set that cannot fly here now, not in the middle,
            env.unwrapped.check_scenarios(part.scenarios)  # the environment left as it was
        self._move_to(self.part_at(self.steps))

    def part_at(self, step: int) -> int:
        """Return the index of the part that an episode starting at ``step`` flies."""
        return max(i for i, p in enumerate(self.parts) if p.first_step <= step)

    def _move_to(self, index: int) -> None:
        self.env.unwrapped.use_scenarios(self.parts[index].scenarios)
        self.current = index

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        index = self.part_at(self.steps)
        if index != self.current:
            self._move_to(index)
        return super().reset(seed=seed, options=options)

    def step(self, action: Any) -> Any:
        self.steps += 1
        return super().step(action)


__all__ = ["IntruderCurriculum", "Part", "part_starts"]
