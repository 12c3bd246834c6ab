"""Is a scenario solvable? A search over simple manoeuvres with the environment itself.

A learning agent that fails a scenario may have met one that nobody can fly: an intruder that
appears too close, too fast, on the wrong side. :func:`find_manoeuvre` answers this for one
scenario by trying, in order of how little they deviate, the manoeuvres a controller would try
first: head for the target for ``start`` decisions, turn the same way (+30 or -30 degrees) for
``turns`` decisions, hold that heading for ``hold`` decisions, then head for the target. The
first one that reaches the target without any loss of separation is returned.

This is a lower bound on what is solvable (a scenario that needs two manoeuvres, say, is
reported unsolved), which is enough to say that a success rate short of 100% is not the
scenarios' fault.
"""

from __future__ import annotations

from collections.abc import Iterator

from cdr.sim.env import Action, ConflictEnv
from cdr.sim.scenarios import Scenario


def manoeuvres(max_start: int, max_turns: int, max_hold: int) -> Iterator[tuple[Action, ...]]:
    """Yield the searched action prefixes, flying straight to the target first."""
    yield ()
    for start in range(max_start):
        for turn in (Action.LEFT, Action.RIGHT):
            for turns in range(1, max_turns + 1):
                for hold in range(max_hold + 1):
                    yield (Action.DIRECT,) * start + (turn,) * turns + (Action.KEEP,) * hold


def flies_clear(env: ConflictEnv, scenario: Scenario, prefix: tuple[Action, ...]) -> bool:
    """Return whether ``prefix`` then "head for the target" succeeds with no loss of separation."""
    env.reset(options={"scenario": scenario})
    step = 0
    while True:
        action = prefix[step] if step < len(prefix) else Action.DIRECT
        step += 1
        _, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            m = info["episode_metrics"]
            return bool(m["success"]) and m["los_intruders"] == 0


def find_manoeuvre(
    env: ConflictEnv,
    scenario: Scenario,
    max_start: int = 10,
    max_turns: int = 5,
    max_hold: int = 4,
) -> tuple[Action, ...] | None:
    """Return the first action prefix that flies ``scenario`` clear, or None if none does."""
    for prefix in manoeuvres(max_start, max_turns, max_hold):
        if flies_clear(env, scenario, prefix):
            return prefix
    return None


__all__ = ["find_manoeuvre", "flies_clear", "manoeuvres"]
