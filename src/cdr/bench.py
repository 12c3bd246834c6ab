"""Benchmarks: environment and training throughput (``cdr bench ...``). Not timed tests."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from cdr.config import EnvConfig, ScenarioConfig
from cdr.env import ConflictEnv
from cdr.scenarios import generate_scenarios

#: Scenarios pre-generated per benchmark, so that resets replay stored traffic like training does.
_BENCH_SCENARIOS = 256


@dataclass(frozen=True)
class EnvBenchResult:
    """Throughput of one (observation mode, intruder count) configuration."""

    observation: str
    n_intruders: int
    steps: int
    episodes: int
    seconds: float

    @property
    def steps_per_second(self) -> float:
        """Return environment steps (decisions) per second, resets included."""
        return self.steps / self.seconds


def bench_env(
    observation: str,
    n_intruders: int,
    steps: int = 20_000,
    seed: int = 0,
    env_config: EnvConfig | None = None,
    generator: ScenarioConfig | None = None,
) -> EnvBenchResult:
    """Return the single-process throughput of ``ConflictEnv`` under random actions.

    Actions are drawn up front (mostly action 3, as a trained agent flies, with random turns),
    so the loop measures the environment, resets included, not the random number generator.
    """
    cfg = env_config or EnvConfig()
    gen = generator or ScenarioConfig()
    scenarios = generate_scenarios(_BENCH_SCENARIOS, n_intruders, seed, gen, cfg.world)
    env = ConflictEnv(n_intruders, observation, config=cfg, generator=gen, scenarios=scenarios)
    rng = np.random.default_rng(seed)
    actions = np.where(rng.random(steps) < 0.7, 3, rng.integers(0, 3, steps)).tolist()
    env.reset(seed=seed)
    episodes = 0
    start = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            episodes += 1
            env.reset()
    seconds = time.perf_counter() - start
    return EnvBenchResult(observation, n_intruders, steps, episodes, seconds)
