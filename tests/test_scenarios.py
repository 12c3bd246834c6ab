"""Tests of cdr.sim.scenarios: the nominal encounter geometry, the generator and Parquet storage."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pydantic
import pytest

from cdr.common.config import ConfigError, ScenarioConfig, WorldConfig, validate
from cdr.sim import geometry
from cdr.sim.scenarios import (
    Scenario,
    ScenarioFileError,
    ScenarioSet,
    generate_scenarios,
    intruder_exit_step,
    load_scenarios,
    nominal_encounters,
    nominal_flight,
    read_info,
    write_scenarios,
)

FIELDS = [f.name for f in dataclasses.fields(ScenarioSet)]


def assert_sets_equal(a: ScenarioSet, b: ScenarioSet) -> None:
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype, name
        np.testing.assert_array_equal(x, y, err_msg=name)


def one_scenario_set(**intruder) -> ScenarioSet:
    """Return a one-scenario set: the ownship at (100, 300) flying east at 2.5 px/step to a
    target 400 px away at (500, 300), and one intruder (default: head-on from (700, 300))."""
    i = {"x": 700.0, "y": 300.0, "heading": 180.0, "speed": 2.5, "spawn": 0} | intruder
    return ScenarioSet(
        own_x=np.array([100.0]),
        own_y=np.array([300.0]),
        own_heading_deg=np.array([0.0]),
        own_speed=np.array([2.5]),
        target_x=np.array([500.0]),
        target_y=np.array([300.0]),
        intruder_x=np.array([[i["x"]]]),
        intruder_y=np.array([[i["y"]]]),
        intruder_heading_deg=np.array([[i["heading"]]]),
        intruder_speed=np.array([[i["speed"]]]),
        intruder_spawn=np.array([[i["spawn"]]], dtype=np.int64),
        intruder_aimed=np.array([[True]]),
    )


# --------------------------------------------------------------------------------------------
# Nominal encounter geometry on a hand-made scenario
# --------------------------------------------------------------------------------------------


def test_nominal_flight_stops_at_the_target_radius():
    # 400 px to the target, minus its 15 px radius, at 2.5 px/step.
    length, time = nominal_flight(100.0, 300.0, 500.0, 300.0, 2.5, 15.0)
    assert length == pytest.approx(385.0)
    assert time == pytest.approx(154.0)


def test_nominal_encounters_head_on(world):
    # The gap closes from 600 px at 5 px/step: below R = 40 px at t = 112, zero at t = 120,
    # both before the ownship reaches its target at t = 154.
    enc = nominal_encounters(one_scenario_set(), world)
    assert enc.conflict.tolist() == [[True]]
    assert enc.t_los[0, 0] == pytest.approx(112.0)
    assert enc.min_separation[0, 0] == pytest.approx(0.0, abs=1e-9)
    assert enc.flight_time[0] == pytest.approx(154.0)


def test_nominal_encounters_refer_a_late_intruder_to_its_spawn(world):
    # Spawned at step 20 at (700, 300): the gap is 650 - 5 t, below 40 px at t = 122.
    enc = nominal_encounters(one_scenario_set(spawn=20), world)
    assert enc.t_los[0, 0] == pytest.approx(122.0)


def test_nominal_encounters_of_an_intruder_that_misses(world):
    # Passes 60 px north of the route: never closer than 60 px, no conflict.
    enc = nominal_encounters(one_scenario_set(y=360.0), world)
    assert enc.conflict.tolist() == [[False]]
    assert enc.t_los[0, 0] == math.inf
    assert enc.min_separation[0, 0] == pytest.approx(60.0)


def test_nominal_encounters_ignore_an_intruder_that_appears_after_the_flight(world):
    # Spawned at step 200, after the ownship reached its target at t = 154.
    enc = nominal_encounters(one_scenario_set(x=300.0, spawn=200), world)
    assert not enc.conflict[0, 0]
    assert enc.min_separation[0, 0] == math.inf


def test_intruder_exit_step(world):
    # From x = 700 flying west at 2.5 px/step: 280 steps to the edge, after spawning at 20.
    assert intruder_exit_step(one_scenario_set(spawn=20), world)[0, 0] == pytest.approx(300.0)


def test_scenario_set_indexing(small_set):
    s = small_set[2]
    assert isinstance(s, Scenario)
    assert s.n_intruders == 3
    assert isinstance(s.own_x, float)
    assert s.own_x == small_set.own_x[2]
    np.testing.assert_array_equal(s.intruder_spawn, small_set.intruder_spawn[2])
    assert s.intruder_spawn.dtype == np.int64
    assert small_set[-1].own_x == small_set.own_x[-1]
    with pytest.raises(IndexError, match="scenario index 40 out of range for a set of 40"):
        small_set[40]


def test_scenario_rows_are_copies(small_set):
    s = small_set[0]
    s.intruder_x[0] = -1.0
    assert small_set.intruder_x[0, 0] != -1.0


# --------------------------------------------------------------------------------------------
# Generator
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def generated() -> ScenarioSet:
    return generate_scenarios(500, 4, seed=11)


def test_same_seed_gives_identical_scenarios():
    assert_sets_equal(generate_scenarios(50, 3, seed=42), generate_scenarios(50, 3, seed=42))


def test_different_seeds_give_different_scenarios():
    a, b = generate_scenarios(50, 3, seed=42), generate_scenarios(50, 3, seed=43)
    assert not np.array_equal(a.own_x, b.own_x)
    assert not np.array_equal(a.intruder_x, b.intruder_x)


def test_shapes_and_dtypes(generated):
    assert len(generated) == 500
    assert generated.n_intruders == 4
    for name in ("own_x", "own_y", "own_heading_deg", "own_speed", "target_x", "target_y"):
        assert getattr(generated, name).shape == (500,), name
        assert getattr(generated, name).dtype == np.float64, name
    for name in ("intruder_x", "intruder_y", "intruder_heading_deg", "intruder_speed"):
        assert getattr(generated, name).shape == (500, 4), name
        assert getattr(generated, name).dtype == np.float64, name
    assert generated.intruder_spawn.shape == (500, 4)
    assert generated.intruder_spawn.dtype == np.int64
    assert generated.intruder_aimed.dtype == np.bool_


def test_values_are_rounded_to_micro_units(generated):
    for name in ("own_x", "own_heading_deg", "target_y", "intruder_x", "intruder_speed"):
        v = getattr(generated, name)
        np.testing.assert_array_equal(v, np.round(v, 6), err_msg=name)


def test_ownship_and_target_stay_inside_the_margin(generated, world):
    m = ScenarioConfig().own_margin_px  # 60 px
    for xs, ys in ((generated.own_x, generated.own_y), (generated.target_x, generated.target_y)):
        assert (xs >= m).all()
        assert (xs <= world.width - m).all()
        assert (ys >= m).all()
        assert (ys <= world.height - m).all()


def test_target_lies_ahead_at_the_configured_distance(generated):
    # 250 to 450 px straight ahead of the ownship's initial heading.
    ex, ey = generated.target_x - generated.own_x, generated.target_y - generated.own_y
    dist = np.hypot(ex, ey)
    assert (dist >= 250.0 - 1e-5).all()
    assert (dist <= 450.0 + 1e-5).all()
    hx, hy = geometry.heading_vector(generated.own_heading_deg)
    np.testing.assert_allclose(ex * hx + ey * hy, dist, atol=1e-4)


def test_intruders_start_in_the_outer_band(generated, world):
    x, y, band = generated.intruder_x, generated.intruder_y, 120.0
    assert ((x >= 0) & (x <= world.width) & (y >= 0) & (y <= world.height)).all()
    in_band = (x < band) | (x > world.width - band) | (y < band) | (y > world.height - band)
    assert in_band.all()


def test_speeds_headings_and_spawns_are_in_range(generated):
    np.testing.assert_array_equal(generated.own_speed, 2.5)
    assert (generated.intruder_speed >= 2.0).all()
    assert (generated.intruder_speed <= 3.5).all()
    assert (generated.own_heading_deg >= 0).all()
    assert (generated.own_heading_deg <= 360).all()
    assert (generated.intruder_heading_deg >= 0).all()
    assert (generated.intruder_heading_deg <= 360).all()
    assert generated.intruder_spawn.min() >= 0
    assert generated.intruder_spawn.max() <= 90
    # 500 x 4 draws from 0..90 reach both ends of the range.
    assert generated.intruder_spawn.min() <= 2
    assert generated.intruder_spawn.max() >= 88


def test_intruders_appear_clear_of_the_ownship(generated):
    # At least 120 px from the ownship's nominal position at the intruder's spawn step.
    _, t_nom = nominal_flight(
        generated.own_x, generated.own_y, generated.target_x, generated.target_y,
        generated.own_speed, WorldConfig().target_radius_px,
    )  # fmt: skip
    t = np.minimum(generated.intruder_spawn, t_nom[:, None])
    hx, hy = geometry.heading_vector(generated.own_heading_deg)
    ox = generated.own_x[:, None] + (generated.own_speed * hx)[:, None] * t
    oy = generated.own_y[:, None] + (generated.own_speed * hy)[:, None] * t
    d = np.hypot(generated.intruder_x - ox, generated.intruder_y - oy)
    assert (d >= 120.0 - 1e-4).all()


def test_aimed_intruders_really_conflict(generated, world):
    enc = nominal_encounters(generated, world)
    aimed = generated.intruder_aimed
    assert aimed.any()
    assert enc.conflict[aimed].all()
    # They pass within miss_distance_max_frac * R = 0.5 * 40 = 20 px of the ownship ...
    assert (enc.min_separation[aimed] <= 20.0 + 1e-3).all()
    # ... at 30-70 % of the nominal flight, so separation is lost before 70 % of it.
    t_nom = np.broadcast_to(enc.flight_time[:, None], aimed.shape)
    assert (enc.t_los[aimed] <= 0.7 * t_nom[aimed] + 1e-6).all()


def test_aimed_intruders_appear_well_before_their_conflict(generated, world):
    # An aimed intruder spawns at least min_warning_steps (default 48 steps, 8 decisions)
    # before it reaches its conflict point, where it is within 0.5 R = 20 px of the ownship.
    warning = ScenarioConfig().min_warning_steps
    enc = nominal_encounters(generated, world)
    hx, hy = geometry.heading_vector(generated.own_heading_deg)
    ovx, ovy = (generated.own_speed * hx)[:, None], (generated.own_speed * hy)[:, None]
    ivx, ivy = geometry.heading_vector(generated.intruder_heading_deg)
    ivx, ivy = ivx * generated.intruder_speed, ivy * generated.intruder_speed
    spawn = generated.intruder_spawn
    dx = generated.intruder_x - ivx * spawn - generated.own_x[:, None]
    dy = generated.intruder_y - ivy * spawn - generated.own_y[:, None]
    _, d_late = geometry.min_distance_on_interval(
        dx, dy, ivx - ovx, ivy - ovy, spawn + warning, enc.flight_time[:, None]
    )
    aimed = generated.intruder_aimed
    assert (d_late[aimed] <= 20.0 + 1e-3).all()


def test_every_scenario_has_a_nominal_conflict(generated, world):
    # min_conflicts = 1 by default.
    enc = nominal_encounters(generated, world)
    assert (generated.intruder_aimed.sum(axis=1) >= 1).all()
    assert (enc.conflict.sum(axis=1) >= 1).all()


def test_p_conflict_one_aims_every_intruder(world):
    s = generate_scenarios(100, 3, seed=0, config=ScenarioConfig(p_conflict=1.0))
    assert s.intruder_aimed.all()
    assert nominal_encounters(s, world).conflict.all()


def test_p_conflict_zero_keeps_only_the_minimum(world):
    cfg = ScenarioConfig(p_conflict=0.0, min_conflicts=1)
    s = generate_scenarios(100, 3, seed=0, config=cfg)
    np.testing.assert_array_equal(s.intruder_aimed.sum(axis=1), 1)
    assert (nominal_encounters(s, world).conflict.sum(axis=1) >= 1).all()


def test_p_conflict_zero_and_no_minimum_aims_nobody():
    cfg = ScenarioConfig(p_conflict=0.0, min_conflicts=0)
    s = generate_scenarios(100, 3, seed=0, config=cfg)
    assert not s.intruder_aimed.any()


def test_min_conflicts_equal_to_the_intruder_count_aims_all(world):
    cfg = ScenarioConfig(p_conflict=0.0, min_conflicts=2)
    s = generate_scenarios(50, 2, seed=3, config=cfg)
    assert s.intruder_aimed.all()
    assert nominal_encounters(s, world).conflict.all()


@pytest.mark.parametrize("n_intruders", [1, 8])
def test_generator_handles_one_to_eight_intruders(n_intruders, world):
    s = generate_scenarios(30, n_intruders, seed=5)
    assert s.intruder_x.shape == (30, n_intruders)
    assert (nominal_encounters(s, world).conflict.sum(axis=1) >= 1).all()


def test_ten_thousand_scenarios(world):
    s = generate_scenarios(10_000, 2, seed=1)
    assert len(s) == 10_000
    assert np.isfinite(s.intruder_x).all()
    assert (nominal_encounters(s, world).conflict.sum(axis=1) >= 1).all()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n_scenarios": 0}, "n_scenarios must be >= 1, got 0"),
        ({"n_intruders": 0}, "n_intruders must be >= 1, got 0"),
        ({"seed": -1}, "seed must be >= 0, got -1"),
        ({"n_intruders": 2, "config": ScenarioConfig(min_conflicts=3)}, "min_conflicts"),
        ({"config": ScenarioConfig(own_margin_px=300.0)}, "own_margin_px"),
        ({"config": ScenarioConfig(outer_band_px=300.0)}, "outer_band_px"),
        (
            {"config": ScenarioConfig(target_distance_min_px=900, target_distance_max_px=900)},
            "target_distance_min_px",
        ),
        ({"config": ScenarioConfig(min_start_separation_px=2000.0)}, "could not place"),
    ],
)
def test_invalid_generator_arguments(kwargs, message):
    args = {"n_scenarios": 5, "n_intruders": 3, "seed": 0} | kwargs
    with pytest.raises(ValueError, match=re.escape(message)):
        generate_scenarios(**args)


def test_p_conflict_out_of_range_is_refused_by_the_config():
    with pytest.raises(pydantic.ValidationError, match="p_conflict"):
        ScenarioConfig(p_conflict=1.5)
    with pytest.raises(ConfigError, match=r"p_conflict: Input should be less than or equal to 1"):
        validate(ScenarioConfig, {"p_conflict": 1.5}, "generator")


# --------------------------------------------------------------------------------------------
# Parquet storage
# --------------------------------------------------------------------------------------------


def test_parquet_round_trip(scenario_file, small_set):
    assert_sets_equal(load_scenarios(scenario_file), small_set)
    assert read_info(scenario_file) == {"n_intruders": 3, "seed": 7}


def test_writing_twice_gives_identical_bytes(tmp_path, small_set):
    a = write_scenarios(generate_scenarios(40, 3, seed=7), tmp_path / "a.parquet")
    b = write_scenarios(small_set, tmp_path / "b.parquet")
    assert a.read_bytes() == b.read_bytes()


def test_write_leaves_no_temporary_file_and_overwrites(tmp_path, small_set):
    path = tmp_path / "nested" / "s.parquet"
    write_scenarios(generate_scenarios(5, 1, seed=0), path)
    write_scenarios(small_set, path)
    assert [p.name for p in path.parent.iterdir()] == ["s.parquet"]
    assert len(load_scenarios(path)) == 40


def test_info_cannot_contradict_the_stored_intruder_count(tmp_path, small_set):
    path = write_scenarios(small_set, tmp_path / "s.parquet", info={"n_intruders": 5})
    assert read_info(path)["n_intruders"] == 3


def _rewrite(path: Path, table: pa.Table) -> Path:
    pq.write_table(table, path)
    return path


def _replace(table: pa.Table, name: str, values: pa.Array) -> pa.Table:
    i = table.schema.get_field_index(name)
    return table.set_column(i, pa.field(name, values.type, nullable=True), values)


def _list_column(table: pa.Table, name: str, row: int, value) -> pa.Array:
    rows = table.column(name).to_pylist()
    rows[row] = value
    return pa.array(rows, type=table.schema.field(name).type)


def _scalar_column(table: pa.Table, name: str, row: int, value) -> pa.Array:
    rows = table.column(name).to_pylist()
    rows[row] = value
    return pa.array(rows, type=pa.float64())


def _refused(path: Path, problem: str) -> None:
    with pytest.raises(ScenarioFileError) as err:
        load_scenarios(path)
    assert str(path) in str(err.value)
    assert re.search(problem, str(err.value)), str(err.value)


def test_load_refuses_a_missing_file(tmp_path):
    _refused(tmp_path / "nope.parquet", "scenario file not found")


def test_load_refuses_a_truncated_file(scenario_file):
    data = scenario_file.read_bytes()
    scenario_file.write_bytes(data[: len(data) // 2])
    _refused(scenario_file, "not a readable Parquet file")


def test_load_refuses_a_text_file(tmp_path):
    path = tmp_path / "scenarios.parquet"
    path.write_text("own_x,own_y\n1,2\n")
    _refused(path, "not a readable Parquet file")


def test_load_refuses_another_schema_version(scenario_file):
    table = pq.read_table(scenario_file)
    meta = dict(table.schema.metadata) | {b"cdr.schema_version": b"2"}
    _rewrite(scenario_file, table.replace_schema_metadata(meta))
    _refused(scenario_file, "schema version 2, this cdr reads version 1")


def test_load_refuses_a_parquet_file_without_cdr_metadata(scenario_file):
    table = pq.read_table(scenario_file)
    _rewrite(scenario_file, table.replace_schema_metadata(None))
    _refused(scenario_file, "no cdr.schema_version metadata")


def test_load_refuses_a_missing_column(scenario_file):
    table = pq.read_table(scenario_file)
    _rewrite(scenario_file, table.drop_columns(["intruder_spawn"]))
    _refused(scenario_file, "missing column 'intruder_spawn'")


def test_load_refuses_a_mistyped_column(scenario_file):
    table = pq.read_table(scenario_file)
    spawn = table.column("intruder_spawn").cast(pa.list_(pa.int32()))
    _rewrite(scenario_file, _replace(table, "intruder_spawn", spawn.combine_chunks()))
    _refused(scenario_file, r"column 'intruder_spawn' has type list<.*int32>, expected")


def test_load_refuses_missing_values(scenario_file):
    table = pq.read_table(scenario_file)
    _rewrite(scenario_file, _replace(table, "own_y", _scalar_column(table, "own_y", 3, None)))
    _refused(scenario_file, "column 'own_y' has missing values")


def test_load_refuses_nan(scenario_file):
    table = pq.read_table(scenario_file)
    values = _list_column(table, "intruder_heading_deg", 5, [10.0, float("nan"), 20.0])
    _rewrite(scenario_file, _replace(table, "intruder_heading_deg", values))
    _refused(scenario_file, "intruder_heading_deg is not finite in scenario 5")


def test_load_refuses_a_position_outside_the_canvas(scenario_file):
    table = pq.read_table(scenario_file)
    _rewrite(
        scenario_file, _replace(table, "target_x", _scalar_column(table, "target_x", 4, 801.0))
    )
    _refused(scenario_file, "target outside the 800 x 600 canvas in scenario 4")


def test_load_checks_positions_against_the_given_world(scenario_file, small_set):
    small = WorldConfig(width=100.0, height=100.0)
    with pytest.raises(ScenarioFileError, match="outside the 100 x 100 canvas"):
        load_scenarios(scenario_file, world=small)


def test_load_refuses_a_negative_speed(scenario_file):
    table = pq.read_table(scenario_file)
    values = _list_column(table, "intruder_speed", 2, [2.5, -1.0, 3.0])
    _rewrite(scenario_file, _replace(table, "intruder_speed", values))
    _refused(scenario_file, r"intruder_speed must be > 0 \(scenario 2\)")


def test_load_refuses_a_negative_spawn(scenario_file):
    table = pq.read_table(scenario_file)
    _rewrite(
        scenario_file,
        _replace(table, "intruder_spawn", _list_column(table, "intruder_spawn", 1, [0, -5, 3])),
    )
    _refused(scenario_file, r"intruder_spawn must be >= 0 \(scenario 1\)")


def test_load_refuses_a_missing_spawn_inside_a_list(scenario_file):
    table = pq.read_table(scenario_file)
    values = _list_column(table, "intruder_spawn", 1, [0, None, 3])
    _rewrite(scenario_file, _replace(table, "intruder_spawn", values))
    _refused(scenario_file, "intruder_spawn")


def test_load_refuses_a_missing_aimed_flag_inside_a_list(scenario_file):
    table = pq.read_table(scenario_file)
    values = _list_column(table, "intruder_aimed", 1, [True, None, False])
    _rewrite(scenario_file, _replace(table, "intruder_aimed", values))
    _refused(scenario_file, "intruder_aimed")


def test_load_refuses_ragged_intruder_lists(scenario_file):
    table = pq.read_table(scenario_file)
    values = _list_column(table, "intruder_y", 6, [100.0, 200.0])
    _rewrite(scenario_file, _replace(table, "intruder_y", values))
    _refused(scenario_file, "column 'intruder_y' must hold 3 intruders per row")


def test_load_refuses_an_empty_file(scenario_file):
    table = pq.read_table(scenario_file)
    _rewrite(scenario_file, table.slice(0, 0))
    _refused(scenario_file, "holds no scenarios")
