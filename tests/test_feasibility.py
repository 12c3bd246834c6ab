"""The generated scenarios can be flown clear: a success rate short of 100% is the agent's."""

from __future__ import annotations

import pytest
from test_env import FAR_AWAY, HEAD_ON, scenario

from cdr.common.config import EnvConfig, ScenarioConfig
from cdr.sim.env import Action, ConflictEnv
from cdr.sim.feasibility import find_manoeuvre, flies_clear, manoeuvres
from cdr.sim.scenarios import generate_scenarios


def test_manoeuvres_start_with_the_direct_flight_and_are_distinct():
    found = list(manoeuvres(max_start=2, max_turns=2, max_hold=1))
    assert found[0] == ()
    assert len(found) == 1 + 2 * 2 * 2 * 2
    assert len(set(found)) == len(found)
    assert (Action.DIRECT, Action.LEFT, Action.LEFT, Action.KEEP) in found


def test_a_free_route_needs_no_manoeuvre_and_a_head_on_one_does():
    env = ConflictEnv(1)
    assert find_manoeuvre(env, scenario(intruders=(FAR_AWAY,))) == ()
    head_on = scenario(intruders=(HEAD_ON,))
    assert not flies_clear(env, head_on, ())
    found = find_manoeuvre(env, head_on)
    # One turn direction, held, then back to the target.
    assert found and len(set(found) & {Action.LEFT, Action.RIGHT}) == 1
    assert flies_clear(env, head_on, found)


@pytest.mark.parametrize("n_intruders", [1, 2])
def test_generated_scenarios_can_all_be_flown_clear(n_intruders):
    cfg, gen = EnvConfig(), ScenarioConfig()
    scenarios = generate_scenarios(60, n_intruders, 7, gen, cfg.world)
    env = ConflictEnv(n_intruders, "positions", config=cfg, scenarios=scenarios)
    unsolved = [i for i in range(len(scenarios)) if find_manoeuvre(env, scenarios[i]) is None]
    assert unsolved == []
