"""Tests for the receding-horizon planner on hand-made encounters, flown in the environment."""

from __future__ import annotations

import pytest
from test_baselines import traffic
from test_env import FAR_AWAY, HEAD_ON, scenario

from cdr.common.config import EnvConfig, ScenarioConfig, WorldConfig
from cdr.learn.evaluation import run_episodes
from cdr.sim.baselines import BASELINES, PlannerPolicy, candidate_plans, make_baseline
from cdr.sim.env import Action, ConflictEnv
from cdr.sim.scenarios import generate_scenarios

WORLD = WorldConfig()  # 8-step decisions, R = 40 px


def fly(policy, s, config: EnvConfig | None = None) -> dict:
    """Fly scenario ``s`` with ``policy`` to the end; return the episode metrics."""
    env = ConflictEnv(s.n_intruders, "positions", config=config)
    env.reset(options={"scenario": s})
    while True:
        _, _, terminated, truncated, info = env.step(policy.act(env.traffic()))
        if terminated or truncated:
            return info["episode_metrics"]


def test_candidate_plans_start_with_the_direct_flight_and_are_distinct():
    plans = list(candidate_plans(max_start=1, max_turns=2, max_hold=1))
    assert plans[0] == ()
    assert len(set(plans)) == len(plans)
    # 2 x 2 x 2 turns without a lead, 2 leads x 8 with one; then 1 hold: 1 + 8 + 16 + 1.
    assert len(plans) == 26
    assert (Action.KEEP, Action.RIGHT, Action.RIGHT) in plans
    assert (Action.KEEP,) in plans
    assert len(list(candidate_plans())) == 255


def test_a_clear_route_heads_for_the_target():
    # The only intruder is in the far corner flying away: nothing predicted within 600 px.
    choice = PlannerPolicy(WORLD).plan(traffic([(790.0, 590.0, 2.0, 2.0)], heading=20.0))
    assert choice.plan == ()
    assert choice.action is Action.DIRECT
    assert choice.clear
    # 300 px to the target's 15 px radius at 2 px/step: 142.5 steps.
    assert choice.time_to_target == pytest.approx(142.5)


def test_a_head_on_intruder_is_avoided_with_a_turn():
    # Intruder 200 px ahead, head-on: the direct route closes to 0 px at t = 50; the chosen
    # plan turns one way and keeps more than 1.05 R = 42 px, at the cost of a longer flight.
    choice = PlannerPolicy(WORLD).plan(traffic([(600.0, 300.0, -2.0, 0.0)]))
    assert len({Action.LEFT, Action.RIGHT} & set(choice.plan)) == 1
    assert choice.clear and choice.min_separation >= 42.0
    assert choice.time_to_target > 142.5


def test_an_unspawned_intruder_is_not_seen():
    # The same head-on intruder, not yet active: the planner cannot know it and flies direct.
    head_on = traffic([(600.0, 300.0, -2.0, 0.0)], active=[False])
    assert PlannerPolicy(WORLD).act(head_on) is Action.DIRECT


def test_the_planner_keeps_separation_where_direct_loses_it():
    # HEAD_ON closes at 5 px/step from 600 px: flying direct meets it at t = 120.
    s = scenario(intruders=(HEAD_ON,))
    direct = fly(make_baseline("direct", WORLD), s)
    planned = fly(make_baseline("planner", WORLD), s)
    assert direct["los_intruders"] == 1 and not direct["success"]
    assert planned["success"] and planned["los_intruders"] == 0
    assert planned["min_separation"] >= WORLD.separation_px
    assert planned["heading_changes"] >= 2  # away and back
    assert planned["extra_path_pct"] > 0


def test_a_free_route_is_flown_straight():
    m = fly(make_baseline("planner", WORLD), scenario(intruders=(FAR_AWAY,)))
    assert m["success"] and m["heading_changes"] == 0
    assert m["extra_path_pct"] == pytest.approx(0.0, abs=1e-6)


def test_an_intruder_that_spawns_later_is_met_only_once_it_is_there():
    # HEAD_ON spawned at step 40 is unseen for the first five 8-step decisions
    # (t = 0 to 32): the planner flies direct, then turns once the intruder has appeared 500 px
    # ahead, and still keeps separation.
    s = scenario(intruders=((700.0, 300.0, 180.0, 2.5, 40),))
    env = ConflictEnv(1, "positions")
    env.reset(options={"scenario": s})
    planner = PlannerPolicy(WORLD)
    actions = []
    while True:
        actions.append(planner.act(env.traffic()))
        _, _, terminated, truncated, info = env.step(actions[-1])
        if terminated or truncated:
            break
    assert actions[:5] == [Action.DIRECT] * 5
    assert {Action.LEFT, Action.RIGHT} & set(actions[5:])
    assert info["episode_metrics"]["success"]
    assert info["episode_metrics"]["los_intruders"] == 0


def test_the_planner_flies_generated_four_intruder_traffic_clear():
    cfg = EnvConfig()
    scenarios = generate_scenarios(40, 4, 7, ScenarioConfig(), cfg.world)
    episodes = run_episodes(make_baseline("planner", cfg.world), scenarios, "positions", cfg)
    direct = run_episodes(make_baseline("direct", cfg.world), scenarios, "positions", cfg)
    assert direct["los_intruders"].sum() > 40  # every scenario has a conflict
    assert episodes["success"].all()
    assert episodes["los_intruders"].sum() <= 1


def test_planner_is_a_baseline_and_refuses_bad_settings():
    assert "planner" in BASELINES
    assert isinstance(make_baseline("planner", WORLD), PlannerPolicy)
    with pytest.raises(ValueError, match="margin_factor"):
        PlannerPolicy(WORLD, margin_factor=0.5)
    with pytest.raises(ValueError, match="max_turns"):
        PlannerPolicy(WORLD, max_turns=-1)
