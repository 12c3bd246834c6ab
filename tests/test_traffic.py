"""Tests of cdr.sim.traffic: manoeuvring tracks, their exact segments, observation noise and the
traffic kinds' Parquet sets (issue 25, part 1)."""

from __future__ import annotations

import itertools
import math
import re

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_scenarios import assert_sets_equal

from cdr.common.config import (
    ManoeuvreConfig,
    TrafficConfig,
    TrafficSetsConfig,
    WorldConfig,
)
from cdr.sim import geometry
from cdr.sim.env.conflict_env import intruder_tracks
from cdr.sim.scenarios import (
    ScenarioFileError,
    generate_scenarios,
    intruder_exit_step,
    nominal_encounters,
    write_scenarios,
)
from cdr.sim.traffic import (
    TrafficFields,
    draw_traffic,
    generate_traffic,
    load_traffic_set,
    manoeuvre_legs,
    nominal_first_los,
    observe,
    traffic_tracks,
    write_traffic_set,
)

WORLD = WorldConfig()
MC = ManoeuvreConfig()
SETS = TrafficSetsConfig()


def test_the_rates_at_the_documented_scale():
    # 3 deg/s at 2.5 s per step; 1 kt/s = 8/3600 px/s per s, times 2.5 s twice.
    assert MC.turn_deg_per_step == pytest.approx(7.5)
    assert MC.acceleration_px_per_step2 == pytest.approx(8.0 / 3600.0 * 6.25)


def test_a_90_degree_turn_takes_12_steps_and_ends_on_the_new_heading():
    legs = manoeuvre_legs(100.0, 100.0, 0.0, 2.0, 0.0, 10.0, 90.0, 1.0, MC)
    # one leg before, 12 legs of one step each (90 / 7.5), then the new heading for good
    assert [leg.start for leg in legs] == [-math.inf, *[10.0 + k for k in range(13)]]
    last = legs[-1]
    assert (last.vx, last.vy) == pytest.approx((0.0, 2.0), abs=1e-12)
    # every leg flies at the intruder's speed; the first turning leg is 3.75 deg in
    assert all(math.hypot(leg.vx, leg.vy) == pytest.approx(2.0) for leg in legs)
    assert math.degrees(math.atan2(legs[1].vy, legs[1].vx)) == pytest.approx(3.75)


def test_a_speed_change_ends_at_the_new_speed_after_the_acceleration_allows():
    # +20% of 2.5 px/step is 0.5 px/step, at 8 / 3600 * 6.25 = 0.013889 px/step per step: 36
    legs = manoeuvre_legs(100.0, 100.0, 45.0, 2.5, 5.0, 20.0, 0.0, 1.2, MC)
    assert len(legs) == 1 + 36 + 1
    assert math.hypot(legs[-1].vx, legs[-1].vy) == pytest.approx(3.0)
    assert math.degrees(math.atan2(legs[-1].vy, legs[-1].vx)) == pytest.approx(45.0)


def test_no_manoeuvre_is_one_straight_leg_and_one_before_the_spawn_is_refused():
    assert len(manoeuvre_legs(0.0, 0.0, 10.0, 2.0, 3.0, 0.0, 0.0, 1.0, MC)) == 1
    with pytest.raises(
        ValueError, match=re.escape("manoeuvre step 2.0 precedes the spawn step 3.0")
    ):
        manoeuvre_legs(0.0, 0.0, 10.0, 2.0, 3.0, 2.0, 30.0, 1.0, MC)


@settings(max_examples=60, deadline=None)
@given(
    heading=st.floats(0, 360),
    speed=st.floats(1.0, 4.0),
    turn=st.floats(-90, 90).filter(lambda v: abs(v) > 1),
    start=st.integers(0, 40),
)
def test_a_track_is_continuous_at_every_bend(heading, speed, turn, start):
    legs = manoeuvre_legs(400.0, 300.0, heading, speed, 0.0, float(start), turn, 1.0, MC)
    for a, b in itertools.pairwise(legs):
        t = b.start
        assert a.x0 + a.vx * t == pytest.approx(b.x0 + b.vx * t, abs=1e-9)
        assert a.y0 + a.vy * t == pytest.approx(b.y0 + b.vy * t, abs=1e-9)


def test_straight_tracks_are_the_environments_bit_for_bit():
    s = generate_scenarios(20, 3, seed=7)
    times = np.linspace(0.0, 200.0, 41)
    for i in range(len(s)):
        tracks = traffic_tracks(s[i], None, TrafficConfig(), WORLD)
        np.testing.assert_array_equal(tracks.exit, intruder_exit_step(s[i], WORLD))
        ix, iy, active = intruder_tracks(s[i], WORLD, times)
        for k, t in enumerate(times):
            x, y, on = tracks.positions(float(t))
            np.testing.assert_array_equal(x, ix[k])
            np.testing.assert_array_equal(y, iy[k])
            np.testing.assert_array_equal(on, active[k])


def test_straight_nominal_conflicts_are_the_2d_ones():
    s = generate_scenarios(30, 2, seed=11)
    nominal = nominal_encounters(s, WORLD)
    for i in range(len(s)):
        t = nominal_first_los(s[i], traffic_tracks(s[i], None, TrafficConfig(), WORLD), WORLD)
        np.testing.assert_allclose(t, nominal.t_los[i], rtol=1e-12)


def _sampled(tracks, i, t0, x, y, vx, vy, horizon, n=4001):
    """Return the separation of intruder i sampled over the decision (inf while it is away)."""
    taus = np.linspace(0.0, horizon, n)
    out = []
    for tau in taus:
        ix, iy, active = tracks.positions(t0 + tau)
        d = math.hypot(ix[i] - (x + vx * tau), iy[i] - (y + vy * tau))
        out.append(d if active[i] else math.inf)
    return taus, np.array(out)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31),
    t0=st.integers(0, 120),
    heading=st.floats(0, 360),
)
def test_segments_give_the_exact_minimum_of_a_sampled_decision(seed, t0, heading):
    traffic = TrafficConfig(kind="manoeuvring", manoeuvres=ManoeuvreConfig(share=1.0))
    scenario = generate_traffic(1, 2, seed, traffic)[0]
    tracks = traffic_tracks(scenario.horizontal, scenario.fields, traffic, WORLD)
    vx, vy = (float(v) * 2.5 for v in geometry.heading_vector(heading))
    x, y, horizon = 400.0, 300.0, 8.0
    for i in range(2):
        segments = tracks.segments(i, float(t0), x, y, vx, vy, horizon)
        _, sampled = _sampled(tracks, i, float(t0), x, y, vx, vy, horizon)
        if not segments:
            assert np.isinf(sampled[1:-1]).all()
            continue
        # the pieces tile the window in which the intruder flies, in order
        for a, b in itertools.pairwise(segments):
            assert a[5] == pytest.approx(b[4])
        exact = min(float(geometry.min_distance_on_interval(*seg)[1]) for seg in segments)
        assert exact <= sampled.min() + 1e-9
        assert exact == pytest.approx(sampled.min(), abs=2.5 * 8.0 * 2 / 4000 + 1e-9)


def test_a_manoeuvre_moves_the_nominal_conflict():
    # an intruder head-on on the ownship's route, turning 90 degrees away before the meeting
    traffic = TrafficConfig(kind="manoeuvring")
    s = generate_scenarios(1, 1, seed=3)[0]
    straight = nominal_first_los(s, traffic_tracks(s, None, traffic, WORLD), WORLD)
    assert np.isfinite(straight[0])  # the generator aimed it
    turned = TrafficFields(np.array([float(s.intruder_spawn[0])]), np.array([90.0]), np.ones(1), 0)
    t = nominal_first_los(s, traffic_tracks(s, turned, traffic, WORLD), WORLD)
    assert t[0] != straight[0]


def test_noise_is_frozen_per_scenario_and_decision_and_has_its_sigma():
    x = np.full(20000, 100.0)
    y = np.full(20000, 50.0)
    vx, vy = np.full(20000, 2.5), np.zeros(20000)
    radar = SETS.noise.radar
    a = observe(radar, 42, 3, x, y, vx, vy)
    b = observe(radar, 42, 3, x, y, vx, vy)
    c = observe(radar, 42, 4, x, y, vx, vy)
    for u, v in zip(a, b, strict=True):
        np.testing.assert_array_equal(u, v)
    assert not np.array_equal(a[0], c[0])
    assert np.std(a[0] - x) == pytest.approx(radar.position_sigma_px, rel=0.05)
    track_error = np.degrees(np.arctan2(a[3], a[2]))
    assert np.std(track_error) == pytest.approx(radar.track_sigma_deg, rel=0.05)
    assert np.std(np.hypot(a[2], a[3]) / 2.5 - 1.0) == pytest.approx(
        radar.speed_sigma_frac, rel=0.05
    )
    exact = observe(None, 42, 3, x, y, vx, vy)
    np.testing.assert_array_equal(exact[0], x)


def test_the_noise_levels_are_ordered_and_adsb_is_under_a_pixel():
    adsb, radar = SETS.noise.adsb, SETS.noise.radar
    assert adsb.position_sigma_px < 1.0 < radar.position_sigma_px
    assert SETS.of_kind("adsb").noise == adsb
    assert SETS.of_kind("manoeuvring").noise is None
    with pytest.raises(ValueError, match="'manoeuvring' is seen exactly"):
        TrafficConfig(kind="manoeuvring", noise=radar)
    with pytest.raises(ValueError, match="'radar' is seen with noise: give its noise"):
        TrafficConfig(kind="radar")


def test_the_generator_keeps_the_2d_draw_and_draws_manoeuvres_in_their_window():
    traffic = TrafficConfig(kind="manoeuvring")
    ts = generate_traffic(2000, 2, 99, traffic)
    assert_sets_equal(ts.horizontal, generate_scenarios(2000, 2, seed=99))
    moves = (ts.intruder_turn_deg != 0) | (ts.intruder_speed_factor != 1)
    assert moves.mean() == pytest.approx(0.3, abs=0.03)
    turns = ts.intruder_turn_deg[ts.intruder_turn_deg != 0]
    assert ((np.abs(turns) >= 20) & (np.abs(turns) <= 90)).all()
    assert (turns > 0).mean() == pytest.approx(0.5, abs=0.05)
    factor = ts.intruder_speed_factor[ts.intruder_speed_factor != 1]
    assert ((np.abs(factor - 1) >= 0.1 - 1e-9) & (np.abs(factor - 1) <= 0.3 + 1e-9)).all()
    assert (ts.intruder_manoeuvre_step[moves] >= ts.horizontal.intruder_spawn[moves]).all()
    again = generate_traffic(2000, 2, 99, traffic)
    np.testing.assert_array_equal(again.intruder_turn_deg, ts.intruder_turn_deg)
    noisy = generate_traffic(50, 2, 99, SETS.of_kind("radar"))
    assert (noisy.intruder_turn_deg == 0).all() and (noisy.intruder_speed_factor == 1).all()
    assert len(set(noisy.noise_seed.tolist())) == 50


def test_fields_drawn_on_a_stored_set_are_the_generators():
    # A training split gets the fields that generate_traffic gives for its seed, its first
    # scenarios the first rows: what a run in a traffic kind trains on (train.traffic).
    traffic = TrafficConfig(kind="manoeuvring")
    drawn = draw_traffic(generate_scenarios(300, 3, seed=7), 7, traffic, WORLD)
    generated = generate_traffic(300, 3, 7, traffic)
    for name in ("intruder_manoeuvre_step", "intruder_turn_deg", "intruder_speed_factor"):
        np.testing.assert_array_equal(getattr(drawn, name), getattr(generated, name))
    np.testing.assert_array_equal(drawn.noise_seed, generated.noise_seed)
    assert drawn.head(10)[9].fields.turn_deg.tolist() == generated[9].fields.turn_deg.tolist()


def test_a_traffic_set_round_trips_with_its_kind(tmp_path):
    traffic = TrafficConfig(kind="manoeuvring", manoeuvres=ManoeuvreConfig(share=0.5))
    ts = generate_traffic(40, 3, 5, traffic)
    path = write_traffic_set(ts, tmp_path / "manoeuvring" / "test_3.parquet", info={"seed": 5})
    back = load_traffic_set(path)
    assert back.config == traffic
    assert_sets_equal(back.horizontal, ts.horizontal)
    for name in (
        "intruder_manoeuvre_step",
        "intruder_turn_deg",
        "intruder_speed_factor",
        "noise_seed",
    ):
        np.testing.assert_array_equal(getattr(back, name), getattr(ts, name))


def test_bad_traffic_files_are_refused_by_name(tmp_path):
    plain = write_scenarios(generate_scenarios(5, 1, seed=1), tmp_path / "test_1.parquet")
    with pytest.raises(ScenarioFileError, match="without a traffic kind"):
        load_traffic_set(plain)
    ts = generate_traffic(
        5, 1, 1, TrafficConfig(kind="manoeuvring", manoeuvres=ManoeuvreConfig(share=1.0))
    )
    path = write_traffic_set(ts, tmp_path / "m.parquet")
    table = pq.read_table(path)
    meta = dict(table.schema.metadata)
    for column, message in (
        ("noise_seed", "missing column 'noise_seed'"),
        ("intruder_turn_deg", "missing column 'intruder_turn_deg'"),
    ):
        broken = table.drop_columns([column]).replace_schema_metadata(meta)
        pq.write_table(broken, tmp_path / "broken.parquet")
        with pytest.raises(ScenarioFileError, match=re.escape(message)):
            load_traffic_set(tmp_path / "broken.parquet")
    where = table.column_names.index("intruder_manoeuvre_step")
    for values, message in (
        (pa.array([-1.0] * 5), "has type double, expected list<item: double>"),
        (pa.array([[-1.0]] * 5, pa.list_(pa.float64())), "manoeuvres at step -1, before its spawn"),
    ):
        bad = table.set_column(where, "intruder_manoeuvre_step", values)
        pq.write_table(bad.replace_schema_metadata(meta), tmp_path / "bad.parquet")
        with pytest.raises(ScenarioFileError, match=re.escape(message)):
            load_traffic_set(tmp_path / "bad.parquet")


# --------------------------------------------------------------------------------------------
# The pipeline's commands: cdr generate --traffic, cdr evaluate --traffic
# --------------------------------------------------------------------------------------------


def test_the_baseline_names_are_one_list():
    from typing import get_args

    from cdr.common import names

    assert get_args(names.Baseline2D) == names.BASELINES + names.BASELINES_ERRATUM
    assert set(SETS.baselines) == set(get_args(names.Baseline2D))


def test_cdr_generates_every_kind_on_the_test_traffic_and_flies_a_baseline_on_it(tmp_path):
    from tiny_profile import SPLITS, cdr, isolated_mlflow, ok, write_params

    from cdr.common.config import load_params
    from cdr.sim.scenarios import dataset_path, load_scenarios, split_seed
    from cdr.sim.scenarios_3d import load_scenario_set

    params = write_params(
        tmp_path,
        traffic={"out_dir": str(tmp_path / "traffic"), "kinds": ["manoeuvring", "radar"],
                 "intruders": [2]},
    )  # fmt: skip
    ok(cdr("generate", "--params", params))
    out = ok(cdr("generate", "--traffic", "--params", params)).output
    count, seed = SPLITS["test"]
    for kind in ("manoeuvring", "radar"):
        path = tmp_path / "traffic" / kind / "test_2.parquet"
        assert f"{path}: {count} scenarios, 2 intruder(s), seed {split_seed(seed, 2)}" in out
        s = load_scenario_set(path, load_params(params).env)
        assert s.config.kind == kind
        # the kind flies the straight test set's traffic, byte for byte
        assert_sets_equal(s.horizontal, load_scenarios(dataset_path(tmp_path / "data", "test", 2)))
    bad = cdr("generate", "--traffic", "--out", tmp_path / "x.parquet", "--params", params)
    assert bad.exit_code == 2 and "--traffic writes every traffic kind's sets" in bad.output

    with isolated_mlflow(tmp_path):
        flown = ok(cdr("evaluate", "--policy", "mvp_erratum", "--traffic", "radar",
                       "--all-tests", tmp_path / "m", "--params", params)).output  # fmt: skip
        unknown = cdr("evaluate", "--policy", "mvp", "--traffic", "storm",
                      "--all-tests", tmp_path / "m", "--params", params)  # fmt: skip
        alone = cdr("evaluate", "--policy", "mvp", "--traffic", "radar",
                    "--scenarios", tmp_path / "traffic" / "radar" / "test_2.parquet",
                    "--out", tmp_path / "one.json", "--params", params)  # fmt: skip
    assert f"mvp_erratum on {tmp_path / 'traffic' / 'radar' / 'test_2.parquet'}" in flown
    import json

    summary = json.loads((tmp_path / "m" / "test_2.json").read_text())
    assert (summary["traffic"], summary["policy"], summary["n_episodes"]) == (
        "radar",
        "mvp_erratum",
        count,
    )
    assert unknown.exit_code == 2 and "unknown traffic kind 'storm'" in unknown.output
    assert alone.exit_code == 2 and "--traffic KIND goes with --all-tests DIR" in alone.output
