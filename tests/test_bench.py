"""Tests of cdr.bench's decision-time benchmark (what it times and counts; not its speed)."""

from __future__ import annotations

import numpy as np
import pytest

from cdr.bench import bench_decisions, cpu_model
from cdr.common.config import EnvConfig, ScenarioConfig, WorldConfig
from cdr.sim.baselines import DirectPolicy
from cdr.sim.env import Action, ConflictEnv, action_index
from cdr.sim.scenarios import generate_scenarios

ENV = EnvConfig()
SET = generate_scenarios(4, 2, 3, ScenarioConfig(), WorldConfig())


class _Network:
    """A stand-in for an SB3 model: ``predict`` answers DIRECT, and counts its calls."""

    def __init__(self) -> None:
        self.calls = 0

    def predict(self, obs, deterministic: bool = False):
        assert deterministic
        self.calls += 1
        return np.array(action_index(ENV.actions, Action.DIRECT)), None


def _direct_decisions() -> int:
    env = ConflictEnv(SET.n_intruders, "positions", config=ENV, scenarios=SET)
    total = 0
    for i in range(len(SET)):
        env.reset(options={"scenario": SET[i]})
        done = False
        while not done:
            _, _, terminated, truncated, _ = env.step(action_index(ENV.actions, Action.DIRECT))
            done, total = terminated or truncated, total + 1
    return total


def test_every_decision_of_every_episode_is_timed_once():
    flown = _direct_decisions()
    geometric = bench_decisions(DirectPolicy(), "direct", SET, "positions", ENV, episodes=10)
    network = _Network()
    learned = bench_decisions(network, "net", SET, "ssd", ENV, episodes=10)
    # Ten asked for, four in the set: each flown to its end, one time per decision.
    assert geometric.decisions == learned.decisions == network.calls == flown
    assert geometric.episodes == learned.episodes == 4
    assert learned.learned and not geometric.learned
    assert geometric.n_intruders == 2 and geometric.network_ms is None
    assert geometric.observation_ms is None
    assert learned.network_ms is not None and learned.observation_ms is not None
    for r in (geometric, learned):
        assert 0 < r.median_ms <= r.p90_ms
    # A learned decision is the sum of its two non-negative parts: its median is at least
    # each part's (a swapped or dropped timer breaks this).
    assert learned.median_ms >= max(learned.network_ms, learned.observation_ms)


def test_a_benchmark_of_no_episode_is_refused():
    with pytest.raises(ValueError, match="episodes must be >= 1"):
        bench_decisions(DirectPolicy(), "direct", SET, "positions", ENV, episodes=0)


def test_the_cpu_model_is_lscpus_model_name(monkeypatch):
    import subprocess

    class Done:
        stdout = "Architecture:   x86_64\n  Model name:     Test CPU 9000\nThread(s): 2\n"

    monkeypatch.setattr("shutil.which", lambda name: "/usr/bin/lscpu")
    monkeypatch.setattr(subprocess, "run", lambda *a, **k: Done())
    assert cpu_model() == "Test CPU 9000"
