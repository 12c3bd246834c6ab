"""The generated scenarios can be flown clear: a success rate short of 100% is the agent's."""

from __future__ import annotations

import numpy as np
import pytest

from cdr.config import EnvConfig, ScenarioConfig
from cdr.env import ConflictEnv
from cdr.feasibility import find_manoeuvre, flies_clear, manoeuvres
from cdr.scenarios import Scenario, generate_scenarios

#: The ownship flies east from (100, 300) at 2.5 px/step to a target 400 px away.
OWN, TARGET = (100.0, 300.0, 0.0, 2.5), (500.0, 300.0)
#: (x, y, heading, speed, spawn): out of the canvas at once, and head-on from 600 px ahead.
FAR_AWAY = (790.0, 590.0, 45.0, 2.5, 0)
HEAD_ON = (700.0, 300.0, 180.0, 2.5, 0)


def scenario(intruder) -> Scenario:
    return Scenario(
        own_x=OWN[0],
        own_y=OWN[1],
        own_heading_deg=OWN[2],
        own_speed=OWN[3],
        target_x=TARGET[0],
        target_y=TARGET[1],
        intruder_x=np.array([intruder[0]]),
        intruder_y=np.array([intruder[1]]),
        intruder_heading_deg=np.array([intruder[2]]),
        intruder_speed=np.array([intruder[3]]),
        intruder_spawn=np.array([intruder[4]], dtype=np.int64),
    )


def test_manoeuvres_start_with_the_direct_flight_and_are_distinct():
    found = list(manoeuvres(max_start=2, max_turns=2, max_hold=1))
    assert found[0] == ()
    assert len(found) == 1 + 2 * 2 * 2 * 2
    assert len(set(found)) == len(found)
    assert (3, 1, 1, 0) in found


def test_a_free_route_needs_no_manoeuvre_and_a_head_on_one_does():
    env = ConflictEnv(1)
    assert find_manoeuvre(env, scenario(FAR_AWAY)) == ()
    head_on = scenario(HEAD_ON)
    assert not flies_clear(env, head_on, ())
    found = find_manoeuvre(env, head_on)
    # One turn direction, held, then back to the target.
    assert found and len(set(found) & {1, 2}) == 1
    assert flies_clear(env, head_on, found)


@pytest.mark.parametrize("n_intruders", [1, 2])
def test_generated_scenarios_can_all_be_flown_clear(n_intruders):
    cfg, gen = EnvConfig(), ScenarioConfig()
    scenarios = generate_scenarios(60, n_intruders, 7, gen, cfg.world)
    env = ConflictEnv(n_intruders, "positions", config=cfg, scenarios=scenarios)
    unsolved = [i for i in range(len(scenarios)) if find_manoeuvre(env, scenarios[i]) is None]
    assert unsolved == []
