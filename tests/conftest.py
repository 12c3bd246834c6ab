"""Shared fixtures: the default world, a small generated dataset and that dataset on disk."""

from __future__ import annotations

from pathlib import Path

import pytest

from cdr.config import WorldConfig
from cdr.scenarios import ScenarioSet, generate_scenarios, write_scenarios


@pytest.fixture(scope="session")
def world() -> WorldConfig:
    """Return the paper's world: 800 x 600 px, R = 40 px, 8 steps per decision."""
    return WorldConfig()


@pytest.fixture(scope="session")
def small_set() -> ScenarioSet:
    """Return 40 generated scenarios with 3 intruders each (seed 7)."""
    return generate_scenarios(40, 3, seed=7)


@pytest.fixture
def scenario_file(tmp_path: Path, small_set: ScenarioSet) -> Path:
    """Return a fresh Parquet file holding ``small_set``."""
    return write_scenarios(small_set, tmp_path / "scenarios.parquet", info={"seed": 7})
