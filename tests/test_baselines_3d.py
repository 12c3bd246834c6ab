"""Tests of the geometric baselines in the 3-D world (issue 24, part 3): MVP detects in 3-D
and resolves horizontally, vertically or both; the planner refuses the 3-D world until it
searches it."""

from __future__ import annotations

import pytest
from test_env_3d import VERTICAL
from test_scenarios_3d import CRUISE, one_3d

from cdr.common.config import EnvConfig, VerticalConfig, WorldConfig
from cdr.sim.baselines import MVPPolicy, PlannerPolicy, make_baseline
from cdr.sim.env import Action, ConflictEnv, action_index


def _episode(name: str, scenario) -> dict:
    """Fly ``name`` on ``scenario`` in the heading_altitude world; return its metrics."""
    env = ConflictEnv(1, "ego_positions", config=VERTICAL)
    policy = make_baseline(name, WorldConfig(), VERTICAL.vertical, VERTICAL.actions)
    env.reset(seed=0, options={"scenario": scenario})
    while True:
        a = action_index(VERTICAL.actions, policy.act(env.traffic()))
        _, _, terminated, truncated, info = env.step(a)
        if terminated or truncated:
            return info["episode_metrics"]


def _first_action(name: str, scenario) -> Action:
    env = ConflictEnv(1, "ego_positions", config=VERTICAL)
    env.reset(seed=0, options={"scenario": scenario})
    return make_baseline(name, WorldConfig(), VERTICAL.vertical, VERTICAL.actions).act(
        env.traffic()
    )


def _first_manoeuvre(name: str, scenario) -> tuple[int, Action]:
    """Return the first decision at which ``name`` does something other than KEEP, and what."""
    env = ConflictEnv(1, "ego_positions", config=VERTICAL)
    policy = make_baseline(name, WorldConfig(), VERTICAL.vertical, VERTICAL.actions)
    env.reset(seed=0, options={"scenario": scenario})
    for k in range(100):
        a = policy.act(env.traffic())
        if a != Action.KEEP:
            return k, a
        env.step(action_index(VERTICAL.actions, a))
    raise AssertionError("no manoeuvre")


def test_vertical_mvp_climbs_away_from_a_level_head_on_intruder():
    # The gap closes from 600 px at 5 px/step: a 3-D conflict at t = 112, inside the 120-step
    # look-ahead. MVP wants 1,050 ft over the time to the loss: KEEP while that rate is below a
    # third of the climb rate (27.8 ft/step), which it passes at decision 10 (t = 80: 1,050 /
    # 32 = 32.8 ft/step; at t = 72, 1,050 / 40 = 26.3). At the same level it moves up (this
    # study's choice for level flight), from one 500 ft above down (over 1,050 - 500 ft, later).
    assert _first_manoeuvre("mvp_vertical", one_3d(CRUISE)[0]) == (10, Action.CLIMB)
    k, away = _first_manoeuvre("mvp_vertical", one_3d(CRUISE + 500.0)[0])
    assert away == Action.DESCEND and k > 10
    # 1,000 ft above: separated, no conflict; DIRECT, the route.
    assert _first_action("mvp_vertical", one_3d(CRUISE + 1000.0)[0]) == Action.DIRECT


def test_vertical_mvp_resolves_a_head_on_conflict_and_returns_to_its_level():
    m = _episode("mvp_vertical", one_3d(CRUISE)[0])
    assert m["success"] and m["los_events"] == 0 and not m["reached_off_level"]
    assert m["vertical_changes"] >= 2 and m["heading_changes"] == 0
    assert m["altitude_deviation_ft"] == 0.0


def test_mvp_both_resolves_a_head_on_conflict():
    m = _episode("mvp_both", one_3d(CRUISE)[0])
    assert m["success"] and m["los_events"] == 0


def test_horizontal_mvp_in_3d_ignores_an_intruder_outside_the_band():
    # 2,000 ft above, head-on: no 3-D conflict, so MVP flies its route, where the 2-D MVP
    # would turn.
    assert _first_action("mvp", one_3d(CRUISE + 2000.0)[0]) == Action.DIRECT
    assert _first_action("mvp", one_3d(CRUISE)[0]) in (Action.LEFT, Action.RIGHT, Action.KEEP)
    m = _episode("mvp", one_3d(CRUISE + 2000.0)[0])
    assert m["success"] and m["heading_changes"] == 0 and m["vertical_changes"] == 0


def test_a_vertical_baseline_needs_a_3d_world():
    with pytest.raises(ValueError, match="needs a 3-D world and an altitude action set"):
        make_baseline("mvp_vertical", WorldConfig())
    with pytest.raises(ValueError, match=r"got env\.actions 'heading'"):
        make_baseline("mvp_both", WorldConfig(), VerticalConfig(), "heading")
    with pytest.raises(ValueError, match="needs a 3-D world"):
        MVPPolicy(WorldConfig(), resolve="both")
    with pytest.raises(ValueError, match="resolve must be one of"):
        MVPPolicy(WorldConfig(), vertical_world=VerticalConfig(), resolve="up")


def test_mvp_without_its_vertical_world_refuses_3d_traffic():
    env = ConflictEnv(1, "ego_positions", config=VERTICAL)
    env.reset(seed=0, options={"scenario": one_3d(CRUISE)[0]})
    with pytest.raises(ValueError, match="no vertical_world"):
        MVPPolicy(WorldConfig()).act(env.traffic())


def test_the_planner_without_its_vertical_world_refuses_3d_traffic():
    env = ConflictEnv(1, "ego_positions", config=VERTICAL)
    env.reset(seed=0, options={"scenario": one_3d(CRUISE)[0]})
    with pytest.raises(ValueError, match="3-D traffic picture but no vertical_world"):
        PlannerPolicy(WorldConfig()).act(env.traffic())
    with pytest.raises(ValueError, match="need a 3-D world"):
        PlannerPolicy(WorldConfig(), vertical_actions=True)


def test_the_planner_climbs_over_a_head_on_conflict_and_returns():
    # Heading plans would turn (extra path); a level up, held, and back keeps the route: the
    # planner reaches the target as soon as the nominal flight, at t = 154, at the cruise level.
    m = _episode("planner", one_3d(CRUISE)[0])
    assert m["success"] and m["los_events"] == 0 and m["heading_changes"] == 0
    assert m["vertical_changes"] == 2 and m["flight_time"] == pytest.approx(154.0)


def test_the_planner_with_the_2d_actions_in_3d_ignores_an_intruder_outside_the_band():
    env = ConflictEnv(1, "ego_positions", config=EnvConfig(vertical=VerticalConfig()))
    planner = make_baseline("planner", WorldConfig(), VerticalConfig(), "heading")
    env.reset(seed=0, options={"scenario": one_3d(CRUISE + 1000.0)[0]})
    assert planner.plan(env.traffic()).plan == ()  # straight on: it is one level up
    env.reset(seed=0, options={"scenario": one_3d(CRUISE)[0]})
    chosen = planner.plan(env.traffic()).plan  # at the same level: a turn, not a climb
    assert {Action.LEFT, Action.RIGHT} & set(chosen) and Action.CLIMB not in chosen


def test_an_action_outside_the_set_is_refused_by_name():
    with pytest.raises(ValueError, match="CLIMB is not in the 'heading' action set"):
        action_index("heading", Action.CLIMB)
    assert action_index("heading_altitude", Action.DESCEND) == 5
    assert [action_index("heading", a) for a in list(Action)[:4]] == [0, 1, 2, 3]
