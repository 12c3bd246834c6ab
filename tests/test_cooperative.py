"""Tests of the traffic kind ``cooperative`` (cdr.sim.traffic.CooperativeTraffic): intruders that
resolve with MVP too, flown exactly by ConflictEnv, and their sets (issue 25, part 1)."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pyarrow.parquet as pq
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st
from test_env import HEAD_ON, scenario
from test_env_traffic import _brute_min_separation, _fly

from cdr.common.config import CooperativeConfig, TrafficConfig, TrafficSetsConfig, WorldConfig
from cdr.sim import geometry, mvp
from cdr.sim.baselines import MVPPolicy, make_baseline
from cdr.sim.env import TURN_DEG, Action, Traffic
from cdr.sim.env.conflict_env import ConflictEnv
from cdr.sim.mvp import choose_heading
from cdr.sim.traffic import (
    CooperativeTraffic,
    TrafficFields,
    TrafficScenario,
    generate_traffic,
    load_traffic_set,
    write_traffic_set,
)

WORLD = WorldConfig()
SETS = TrafficSetsConfig()
COOPERATIVE = SETS.of_kind("cooperative")


def as_cooperative(s, config: TrafficConfig = COOPERATIVE) -> TrafficScenario:
    """Return the 2-D scenario ``s`` in the kind cooperative (no manoeuvre fields)."""
    m = s.n_intruders
    return TrafficScenario(s, TrafficFields(np.zeros(m), np.zeros(m), np.ones(m), 0), config)


def _until_end(env, policy=None):
    """Fly the episode already reset to its end (KEEP, or a baseline); return its metrics."""
    while True:
        action = Action.KEEP if policy is None else policy.act(env.traffic())
        _, _, term, trunc, info = env.step(int(action))
        if term or trunc:
            return info["episode_metrics"]


def test_the_kind_needs_its_rule_and_no_other_kind_takes_one():
    assert COOPERATIVE.cooperative == CooperativeConfig()
    assert COOPERATIVE.noise is None
    with pytest.raises(ValueError, match="traffic kind 'cooperative' resolves: give"):
        TrafficConfig(kind="cooperative")
    with pytest.raises(ValueError, match="'manoeuvring' does not resolve"):
        TrafficConfig(kind="manoeuvring", cooperative=CooperativeConfig())
    with pytest.raises(ValueError, match="greater than or equal to 1"):
        CooperativeConfig(margin_factor=0.9)
    assert SETS.set_kinds == ("manoeuvring", "adsb", "radar", "cooperative")
    assert SETS.out_dir_of("cooperative") == "data/scenarios_cooperative"
    assert SETS.out_dir_of("radar") == "data/scenarios_traffic"
    with pytest.raises(ValueError, match="does not resolve: CooperativeTraffic flies"):
        CooperativeTraffic(scenario(), SETS.of_kind("radar"), WORLD, TURN_DEG)


def test_a_head_on_intruder_resolves_and_returns_to_its_route():
    s = scenario(intruders=(HEAD_ON,))
    env = ConflictEnv(n_intruders=1, observation="positions")
    env.reset(options={"scenario": s})
    straight = _until_end(env)
    env.reset(options={"scenario": as_cooperative(s)})
    route_end = env._cooperative.route_end[0]
    cooperative = _until_end(env)
    # The ownship keeps its heading in both: straight, the head-on intruder flies into it.
    assert straight["min_separation"] < WORLD.separation_px
    assert cooperative["min_separation"] > WORLD.separation_px
    assert cooperative["los_events"] == 0 and cooperative["success"]
    legs = env._legs.legs[0]
    assert len(legs) >= 3  # a turn away, then back toward its route
    assert env._cooperative.heading_changes == len(legs) - 1
    # Its last leg heads for its route's end: the point where its straight track left.
    assert route_end == pytest.approx((0.0, 300.0))
    last = legs[-1]
    heading = math.atan2(last.vy, last.vx)
    x, y = last.x0 + last.vx * last.start, last.y0 + last.vy * last.start
    assert math.atan2(route_end[1] - y, route_end[0] - x) == pytest.approx(heading)
    assert all(math.hypot(leg.vx, leg.vy) == pytest.approx(HEAD_ON[3]) for leg in legs)


def test_an_intruder_never_in_conflict_flies_the_straight_episode_bit_for_bit():
    # Along the canvas's top edge, on the canvas for 316 steps: the ownship's wiggles below keep
    # its heading within 30 degrees of east, never within 130 px of the intruder's line.
    far = (10.0, 580.0, 0.0, 2.5, 0)
    s = scenario(intruders=(far,))
    env = ConflictEnv(n_intruders=1, observation="positions")
    actions = [0, 1, 0, 2, 3] * 20
    a, ma, _ = _fly(env, s, actions)
    b, mb, pictures = _fly(env, as_cooperative(s), actions)
    assert len(env._legs.legs[0]) == 1
    assert sum(bool(p.intruder_active[0]) for p in pictures) > 10  # it decided, and kept going
    assert ma == mb
    for (oa, ra), (ob, rb) in zip(a, b, strict=True):
        np.testing.assert_array_equal(oa, ob)
        assert ra == rb


@pytest.mark.parametrize("turn_in_conflict", [True, False])
def test_every_intruder_decides_as_mvp_would_in_its_place(turn_in_conflict):
    config = TrafficSetsConfig(cooperative={"turn_in_conflict": turn_in_conflict})
    ts = generate_traffic(12, 3, 9, config.of_kind("cooperative"))
    policy = MVPPolicy(WORLD, turn_in_conflict=turn_in_conflict)
    env = ConflictEnv(n_intruders=3, observation="positions")
    # The ownship turns too, so that the velocity it flew and the one it chooses differ: the
    # intruders must see the one it flew.
    actions = [Action.LEFT, Action.DIRECT, Action.RIGHT, Action.KEEP, Action.DIRECT]
    checked = turns = distinguished = 0
    for i in range(len(ts)):
        env.reset(options={"scenario": ts[i]})
        for k in range(10_000):
            picture, t0 = env.traffic(), env._t
            own_v = (env._speed * math.cos(env._heading), env._speed * math.sin(env._heading))
            wanted = {}
            for j in np.flatnonzero(picture.intruder_active):
                others = np.flatnonzero(picture.intruder_active)
                others = others[others != j]
                heading = math.degrees(math.atan2(picture.intruder_vy[j], picture.intruder_vx[j]))
                end = env._cooperative.route_end[j]
                in_place = Traffic(
                    own_x=float(picture.intruder_x[j]),
                    own_y=float(picture.intruder_y[j]),
                    own_heading_deg=heading,
                    own_speed=float(ts[i].horizontal.intruder_speed[j]),
                    target_x=end[0],
                    target_y=end[1],
                    intruder_x=np.r_[picture.own_x, picture.intruder_x[others]],
                    intruder_y=np.r_[picture.own_y, picture.intruder_y[others]],
                    intruder_vx=np.r_[own_v[0], picture.intruder_vx[others]],
                    intruder_vy=np.r_[own_v[1], picture.intruder_vy[others]],
                    intruder_active=np.ones(len(others) + 1, dtype=bool),
                )
                action = policy.act(in_place)
                bearing = math.degrees(math.atan2(end[1] - in_place.own_y, end[0] - in_place.own_x))
                wanted[j] = {
                    Action.KEEP: heading,
                    Action.LEFT: heading + TURN_DEG,
                    Action.RIGHT: heading - TURN_DEG,
                    Action.DIRECT: bearing,
                }[action]
                turns += action in (Action.LEFT, Action.RIGHT)
            _, _, term, trunc, _ = env.step(int(actions[k % len(actions)]))
            chosen = (env._speed * math.cos(env._heading), env._speed * math.sin(env._heading))
            distinguished += bool(wanted) and not np.allclose(own_v, chosen)
            vx, vy = env._legs.velocities(t0)  # the legs flown from this decision
            for j, heading in wanted.items():
                got = math.degrees(math.atan2(vy[j], vx[j]))
                assert abs((got - heading + 180.0) % 360.0 - 180.0) < 1e-6
                checked += 1
            if term or trunc:
                break
    assert checked > 100 and turns > 0 and distinguished > 10


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31), policy=st.integers(0, 2**31))
def test_min_separation_on_cooperative_tracks_is_exact_against_a_sampler(seed, policy):
    scenario_ = generate_traffic(1, 3, seed, COOPERATIVE)[0]
    env = ConflictEnv(n_intruders=3, observation="positions")
    rng = np.random.default_rng(policy)
    _, metrics, _ = _fly(env, scenario_, rng.integers(0, 4, 200).tolist())
    sampled = _brute_min_separation(env, env._legs)  # the tracks as the intruders flew them
    exact = metrics["min_separation"]
    if math.isfinite(sampled):
        # exact is the true minimum: never above a sample, and close to the fine sampling
        # (relative speed at most 7 px/step over a 0.4-step sampling interval)
        assert exact <= sampled + 1e-9
        assert exact >= sampled - 7.0 * 0.4
    if metrics["collision"]:
        assert exact == pytest.approx(WORLD.collision_radius_px, abs=1e-9)


def test_a_replay_flies_the_same_episode():
    ts = generate_traffic(6, 4, 11, COOPERATIVE)
    env = ConflictEnv(n_intruders=4, observation="ego_positions")
    actions = [0, 1, 2, 3] * 30
    for i in range(len(ts)):
        a, ma, _ = _fly(env, ts[i], actions)
        b, mb, _ = _fly(env, ts[i], actions)
        assert ma == mb
        for (oa, ra), (ob, rb) in zip(a, b, strict=True):
            np.testing.assert_array_equal(oa, ob)
            assert ra == rb


def test_cooperative_intruders_resolve_what_direct_flies_into():
    # Measured on these 30 scenarios at 4 intruders (seed 3): direct succeeds in none of the
    # straight episodes and in all 30 cooperative ones. Asserted with a wide margin.
    ts = generate_traffic(30, 4, 3, COOPERATIVE)
    env = ConflictEnv(n_intruders=4, observation="positions")
    direct = make_baseline("direct", WORLD)
    success = {"straight": 0, "cooperative": 0}
    for i in range(len(ts)):
        for kind, given_ in (("straight", ts.horizontal[i]), ("cooperative", ts[i])):
            env.reset(options={"scenario": given_})
            success[kind] += _until_end(env, direct)["success"]
    assert success["cooperative"] >= success["straight"] + 10


def test_a_cooperative_set_round_trips_and_other_kinds_store_no_rule(tmp_path):
    ts = generate_traffic(10, 2, 5, SETS.of_kind("cooperative"))
    assert not (ts.intruder_turn_deg != 0).any() and (ts.intruder_speed_factor == 1).all()
    back = load_traffic_set(write_traffic_set(ts, tmp_path / "cooperative" / "test_2.parquet"))
    assert back.config == COOPERATIVE
    assert back[0].config.cooperative == CooperativeConfig()
    radar = write_traffic_set(generate_traffic(3, 1, 5, SETS.of_kind("radar")), tmp_path / "r.pq")
    stored = json.loads(pq.read_schema(radar).metadata[b"cdr.traffic"])["config"]
    # The sets written before the kind existed keep their bytes: no key of its own in them.
    assert "cooperative" not in stored and "noise" in stored
    assert load_traffic_set(radar).config == SETS.of_kind("radar")


@pytest.mark.parametrize("n", [1, 4, 8])
@pytest.mark.parametrize("observation", ["image", "ssd", "ego_positions"])
def test_the_gymnasium_checker_passes_with_cooperative_intruders(n, observation):
    env = ConflictEnv(
        n_intruders=n, observation=observation, scenarios=generate_traffic(6, n, 2, COOPERATIVE)
    )
    check_env(env, skip_render_check=True)
    env.reset(seed=0)
    assert isinstance(env.scenario, TrafficScenario) and env._cooperative is not None


def test_choose_heading_resumes_direct_when_clear_and_keeps_when_direct_is_not():
    sep, ahead_steps = WORLD.separation_px, WORLD.lookahead_steps
    assert (mvp.KEEP, mvp.LEFT, mvp.RIGHT, mvp.DIRECT) == tuple(
        Action[a] for a in ("KEEP", "LEFT", "RIGHT", "DIRECT")
    )
    far = np.array([1e4]), np.array([1e4]), np.array([0.0]), np.array([0.0])
    assert choose_heading(0.0, 0.0, 0.0, 2.5, 90.0, *far, sep, ahead_steps, TURN_DEG) == mvp.DIRECT
    # an intruder ahead on the bearing to the target (north), none ahead on the heading (east)
    north = np.array([0.0]), np.array([200.0]), np.array([0.0]), np.array([-2.5])
    assert choose_heading(0.0, 0.0, 0.0, 2.5, 90.0, *north, sep, ahead_steps, TURN_DEG) == mvp.KEEP
    # head-on on the heading: BlueSky's head-on rule turns counter-clockwise, LEFT (by hand:
    # the wanted velocity is about (2.5, 1.05), 23 degrees, nearer LEFT's 30 than RIGHT's -30)
    ahead = np.array([200.0]), np.array([0.0]), np.array([-2.5]), np.array([0.0])
    assert geometry.in_conflict(200.0, 0.0, -5.0, 0.0, sep, ahead_steps)
    chosen = choose_heading(
        0.0, 0.0, 0.0, 2.5, 90.0, *ahead, sep, ahead_steps, TURN_DEG, turn_in_conflict=True
    )
    assert chosen == mvp.LEFT
    assert mvp.choice_headings(0.0, 90.0, TURN_DEG)[chosen] == TURN_DEG


def test_cdr_generates_the_cooperative_sets_in_their_own_folder_and_flies_them(tmp_path):
    from tiny_profile import SPLITS, cdr, isolated_mlflow, ok, write_params

    params = write_params(
        tmp_path,
        traffic={"out_dir": str(tmp_path / "traffic"), "kinds": ["radar"], "intruders": [2],
                 "cooperative_out_dir": str(tmp_path / "cooperative")},
    )  # fmt: skip
    ok(cdr("generate", "--params", params))
    out = ok(cdr("generate", "--cooperative", "--params", params)).output
    path = tmp_path / "cooperative" / "cooperative" / "test_2.parquet"
    count, _ = SPLITS["test"]
    assert f"{path}: {count} scenarios, 2 intruder(s)" in out and "resolves with MVP" in out
    assert not (tmp_path / "traffic").exists()  # the other kinds' folder is not touched
    both = cdr("generate", "--traffic", "--cooperative", "--params", params)
    assert both.exit_code == 2 and "give one of them" in both.output
    one = cdr("generate", "--cooperative", "--intruders", "2", "--params", params)
    assert one.exit_code == 2 and "--cooperative writes the cooperative kind's sets" in one.output
    with isolated_mlflow(tmp_path):
        flown = ok(cdr("evaluate", "--policy", "mvp_turn", "--traffic", "cooperative",
                       "--all-tests", tmp_path / "m", "--params", params)).output  # fmt: skip
    assert f"mvp_turn on {path}" in flown
    summary = json.loads((tmp_path / "m" / "test_2.json").read_text())
    assert (summary["traffic"], summary["n_episodes"]) == ("cooperative", count)
    unknown = cdr("evaluate", "--policy", "mvp", "--traffic", "storm",
                  "--all-tests", tmp_path / "m", "--params", params)  # fmt: skip
    assert unknown.exit_code == 2
    assert re.search(r"unknown traffic kind 'storm'.*cooperative", unknown.output, re.S)
