"""Tests of ConflictEnv in the traffic kinds of cdr.sim.traffic: manoeuvring intruders flown
exactly, and noise on what the ownship sees but not on what happens (issue 25, part 1)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st

from cdr.common.config import ManoeuvreConfig, TrafficConfig, TrafficSetsConfig, WorldConfig
from cdr.sim.env.conflict_env import ConflictEnv
from cdr.sim.traffic import TrafficScenario, generate_traffic, traffic_tracks

WORLD = WorldConfig()
ALL_MANOEUVRE = TrafficConfig(kind="manoeuvring", manoeuvres=ManoeuvreConfig(share=1.0))


def _fly(env, scenario, actions):
    """Return each decision's (obs, reward), the metrics and the traffic pictures."""
    obs, _ = env.reset(options={"scenario": scenario})
    out, pictures = [], [env.traffic()]
    for a in actions:
        obs, reward, term, trunc, info = env.step(a)
        out.append((obs.copy(), reward))
        pictures.append(env.traffic())
        if term or trunc:
            return out, info["episode_metrics"], pictures
    return out, None, pictures


def test_a_straight_kind_flies_exactly_the_2d_scenario():
    ts = generate_traffic(5, 3, 21, TrafficConfig(kind="straight"))
    env = ConflictEnv(n_intruders=3, observation="positions")
    for i in range(5):
        actions = [0, 1, 0, 2, 3] * 20
        a, ma, _ = _fly(env, ts[i], actions)
        b, mb, _ = _fly(env, ts.horizontal[i], actions)
        _assert_same_metrics(ma, mb)
        for (oa, ra), (ob, rb) in zip(a, b, strict=True):
            np.testing.assert_array_equal(oa, ob)
            assert ra == rb


def test_a_manoeuvring_intruder_is_where_its_track_says_at_every_decision():
    ts = generate_traffic(10, 2, 4, ALL_MANOEUVRE)
    env = ConflictEnv(n_intruders=2, observation="positions")
    moved = 0
    for i in range(10):
        scenario = ts[i]
        tracks = traffic_tracks(scenario.horizontal, scenario.fields, scenario.config, WORLD)
        env.reset(options={"scenario": scenario})
        for _ in range(60):
            picture = env.traffic()
            x, y, _ = tracks.positions(env._t)
            np.testing.assert_array_equal(picture.intruder_x, x)
            np.testing.assert_array_equal(picture.intruder_y, y)
            vx, vy = tracks.velocities(env._t)
            np.testing.assert_array_equal(picture.intruder_vx, vx)
            straight = ts.horizontal[i].intruder_heading_deg
            moved += int(
                not np.allclose(np.degrees(np.arctan2(vy, vx)) % 360, straight % 360, atol=1e-6)
            )
            if env.step(0)[2] or env._decisions >= env._max_decisions:
                break
    assert moved > 0  # some decisions saw an intruder off its first heading


def _assert_same_metrics(a, b):
    """Assert two episodes' metrics are equal (NaN, a path of an episode that did not arrive,
    equal to NaN)."""
    assert a.keys() == b.keys()
    for k in a:
        both_nan = isinstance(a[k], float) and math.isnan(a[k]) and math.isnan(b[k])
        assert both_nan or a[k] == b[k], k


def _brute_min_separation(env, tracks, n=20):
    """Return the smallest separation over the flown episode, sampled n times per decision."""
    own = np.array(env.trajectory)
    best = math.inf
    for (t0, x0, y0), (t1, x1, y1) in itertools.pairwise(own):
        for u in np.linspace(0.0, 1.0, n + 1):
            t = t0 + u * (t1 - t0)
            ix, iy, active = tracks.positions(t)
            ox, oy = x0 + u * (x1 - x0), y0 + u * (y1 - y0)
            for xi, yi, on in zip(ix, iy, active, strict=True):
                if on:
                    best = min(best, math.hypot(xi - ox, yi - oy))
    return best


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31), policy=st.integers(0, 2**31))
def test_separation_over_manoeuvres_is_exact_against_a_sampler(seed, policy):
    ts = generate_traffic(1, 3, seed, ALL_MANOEUVRE)
    scenario = ts[0]
    tracks = traffic_tracks(scenario.horizontal, scenario.fields, scenario.config, WORLD)
    env = ConflictEnv(n_intruders=3, observation="positions")
    rng = np.random.default_rng(policy)
    _, metrics, _ = _fly(env, scenario, rng.integers(0, 4, 200).tolist())
    sampled = _brute_min_separation(env, tracks)
    exact = metrics["min_separation"]
    if math.isfinite(sampled):
        # exact is the true minimum: never above a sample, and close to the fine sampling
        # (relative speed at most 7 px/step over a 0.4-step sampling interval)
        assert exact <= sampled + 1e-9
        assert exact >= sampled - 7.0 * 0.4
    if metrics["collision"]:  # the episode ends at the entry into the collision radius
        assert exact == pytest.approx(WORLD.collision_radius_px, abs=1e-9)


def test_noise_changes_what_is_seen_and_not_what_happens():
    straight = generate_traffic(8, 2, 8, TrafficConfig(kind="straight"))
    radar = generate_traffic(8, 2, 8, TrafficSetsConfig().of_kind("radar"))
    env = ConflictEnv(n_intruders=2, observation="ego_positions")
    errors = []
    for i in range(8):
        actions = [0, 1, 2, 3] * 25
        a, ma, pa = _fly(env, straight[i], actions)
        b, mb, pb = _fly(env, radar[i], actions)
        _assert_same_metrics(ma, mb)  # the same events: the geometry is exact on true states
        assert any(not np.array_equal(oa, ob) for (oa, _), (ob, _) in zip(a, b, strict=True))
        for p, q in zip(pa, pb, strict=True):
            errors.extend((q.intruder_x - p.intruder_x)[p.intruder_active].tolist())
        again, _, _pc = _fly(env, radar[i], actions)  # frozen: a replay sees the same noise
        for (oa, _), (oc, _) in zip(b, again, strict=True):
            np.testing.assert_array_equal(oa, oc)
    sigma = TrafficSetsConfig().of_kind("radar").noise.position_sigma_px
    assert np.std(errors) == pytest.approx(sigma, rel=0.25)


def test_a_3d_world_refuses_a_traffic_kind():
    env = ConflictEnv(n_intruders=1, observation="positions")
    scenario = generate_traffic(1, 1, 1, ALL_MANOEUVRE)[0]
    assert isinstance(scenario, TrafficScenario)
    env.reset(options={"scenario": scenario})
    env3 = ConflictEnv(n_intruders=1, observation="ego_positions", config={"vertical": {}})
    with pytest.raises(TypeError, match=r"must be a cdr\.sim\.scenarios_3d\.Scenario3D"):
        env3.reset(options={"scenario": scenario})


@pytest.mark.parametrize("kind", ["manoeuvring", "radar"])
@pytest.mark.parametrize("observation", ["image", "ssd", "ego_positions"])
def test_the_gymnasium_checker_passes_in_every_kind(kind, observation):
    config = ALL_MANOEUVRE if kind == "manoeuvring" else TrafficSetsConfig().of_kind(kind)
    env = ConflictEnv(
        n_intruders=4, observation=observation, scenarios=generate_traffic(6, 4, 2, config)
    )
    check_env(env, skip_render_check=True)
    env.reset(seed=0)
    assert isinstance(env.scenario, TrafficScenario)
