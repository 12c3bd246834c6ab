"""Tests of cdr.sim.scenarios_3d: the vertical fields, the 3-D nominal conflicts, the generator
and the Parquet sets of the 3-D world."""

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
from hypothesis import given, settings
from hypothesis import strategies as st
from test_scenarios import FIELDS, assert_sets_equal, one_scenario_set

from cdr.common.config import VerticalConfig, VerticalScenarioConfig, WorldConfig
from cdr.sim.scenarios import (
    ScenarioFileError,
    generate_scenarios,
    load_scenarios,
    nominal_encounters,
    write_scenarios,
)
from cdr.sim.scenarios_3d import (
    ScenarioSet3D,
    generate_scenarios_3d,
    load_scenarios_3d,
    nominal_conflicts_3d,
    vertical_track,
    write_scenarios_3d,
)

VWORLD = VerticalConfig()
CRUISE = 30000.0
#: 2,000 ft/min at 2.5 s per step.
FT_PER_STEP = 2000.0 * 2.5 / 60.0


def one_3d(altitude: float, vz_fpm: float = 0.0, level: float | None = None) -> ScenarioSet3D:
    """Return the head-on scenario of test_scenarios (the gap closes from 600 px at 5 px/step,
    below 40 px for 112 < t < 128) with the ownship level at 30,000 ft and the intruder at
    ``altitude`` at step 0, its vertical speed and its level-off level."""
    return ScenarioSet3D(
        horizontal=one_scenario_set(),
        own_altitude_ft=np.array([CRUISE]),
        intruder_altitude_ft=np.array([[altitude]]),
        intruder_vz_fpm=np.array([[vz_fpm]]),
        intruder_level_ft=np.array([[altitude if level is None else level]]),
    )


@pytest.mark.parametrize(
    ("scenario", "first_loss"),
    [
        (one_3d(CRUISE), 112.0),  # co-altitude: the 2-D loss
        (one_3d(CRUISE + 900.0), 112.0),  # inside the vertical band
        (one_3d(CRUISE + 1000.0), math.inf),  # exactly at the vertical minimum: separated
        (one_3d(CRUISE - 2000.0), math.inf),  # two levels below
        # Climbing from 3,000 ft below at 83.3 ft/step: in the band for 24 < t < 48, long
        # before the horizontal loss; it levels off 1,000 ft above at t = 48, at the minimum.
        (one_3d(CRUISE - 3000.0, 2000.0, CRUISE + 1000.0), math.inf),
        # From 10,000 ft below: in the band for 108 < t < 132, so the loss starts with the
        # horizontal one.
        (one_3d(CRUISE - 10000.0, 2000.0, CRUISE + 1000.0), 112.0),
        # From 11,000 ft below: the band is entered at t = 120, inside the horizontal window.
        (one_3d(CRUISE - 11000.0, 2000.0, CRUISE + 2000.0), 120.0),
        # Descending from 11,000 ft above the same way.
        (one_3d(CRUISE + 11000.0, -2000.0, CRUISE - 2000.0), 120.0),
    ],
)
def test_nominal_conflicts_in_3d_by_hand(world, scenario, first_loss):
    assert nominal_conflicts_3d(scenario, world, VWORLD)[0, 0] == pytest.approx(first_loss)


def test_the_vertical_track_refers_a_late_climber_to_its_spawn():
    # Spawned at step 12 at 1,000 ft below, climbing 83.3 ft/step: it was 2,000 ft below at 0.
    s = one_3d(CRUISE - 1000.0, 2000.0, CRUISE + 1000.0)
    s = dataclasses.replace(
        s, horizontal=dataclasses.replace(s.horizontal, intruder_spawn=np.array([[12]]))
    )
    track = vertical_track(s, VWORLD)
    assert track.dz(np.array([[0.0]]))[0, 0] == pytest.approx(-2000.0)
    assert track.dz(np.array([[24.0]]))[0, 0] == pytest.approx(0.0)
    assert track.dz(np.array([[200.0]]))[0, 0] == pytest.approx(1000.0)  # levelled off


def test_rates_convert_to_feet_per_step():
    assert VWORLD.per_step(2000.0) == pytest.approx(FT_PER_STEP)
    assert FT_PER_STEP == pytest.approx(83.333, abs=1e-3)


# --------------------------------------------------------------------------------------------
# The generator
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def generated() -> ScenarioSet3D:
    return generate_scenarios_3d(1000, 4, seed=11)


def test_the_horizontal_traffic_is_the_2d_set_of_the_same_seed(generated):
    assert_sets_equal(generated.horizontal, generate_scenarios(1000, 4, seed=11))


def test_same_seed_same_set_and_another_seed_another():
    a, b = generate_scenarios_3d(50, 3, seed=2), generate_scenarios_3d(50, 3, seed=2)
    c = generate_scenarios_3d(50, 3, seed=3)
    for name in ("own_altitude_ft", "intruder_altitude_ft", "intruder_vz_fpm"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(a.intruder_altitude_ft, c.intruder_altitude_ft)


@pytest.mark.parametrize("n_intruders", [1, 4, 8])
def test_every_aimed_intruder_is_a_3d_conflict_and_every_3d_conflict_a_2d_one(world, n_intruders):
    s = generate_scenarios_3d(500, n_intruders, seed=n_intruders)
    t3 = nominal_conflicts_3d(s, world, VWORLD)
    aimed = s.horizontal.intruder_aimed
    assert np.isfinite(t3[aimed]).all()
    conflict_2d = nominal_encounters(s.horizontal, world).conflict
    assert not (np.isfinite(t3) & ~conflict_2d).any()


def test_the_share_of_climbers_and_descenders(generated):
    # 4,000 intruders at p_vertical = 0.3: a binomial standard deviation of 0.007.
    moving = generated.intruder_vz_fpm != 0.0
    assert abs(moving.mean() - 0.3) < 0.03
    climbs = generated.intruder_vz_fpm[moving] > 0
    assert abs(climbs.mean() - 0.5) < 0.06
    rates = np.abs(generated.intruder_vz_fpm[moving])
    assert rates.min() >= 1500.0 and rates.max() <= 2500.0


def test_movers_cross_the_cruise_level_and_level_off_beyond_it(world, generated):
    s = generated
    moving = s.intruder_vz_fpm != 0.0
    cruise = s.own_altitude_ft[:, None]
    start, level = s.intruder_altitude_ft - cruise, s.intruder_level_ft - cruise
    # From one side of the cruise level (or at it) to a level on the other side, 1 or 2 up.
    assert (np.sign(level[moving]) == np.sign(s.intruder_vz_fpm[moving])).all()
    assert (np.sign(start[moving]) != np.sign(level[moving])).all()
    assert set(np.abs(level[moving]).tolist()) == {1000.0, 2000.0}
    # It is at the cruise level at a step while it is on the canvas.
    vz = VWORLD.per_step(s.intruder_vz_fpm)
    crossing = s.horizontal.intruder_spawn - start / np.where(moving, vz, 1.0)
    enc = nominal_encounters(s.horizontal, world)
    assert (crossing[moving] >= s.horizontal.intruder_spawn[moving]).all()
    aimed_movers = moving & s.horizontal.intruder_aimed
    # An aimed one crosses after its horizontal loss of separation begins.
    assert (crossing[aimed_movers] > enc.t_los[aimed_movers]).all()


def test_level_intruders_fly_at_flight_levels(generated):
    s = generated
    level = ~(s.intruder_vz_fpm != 0.0)
    offset = (s.intruder_altitude_ft - s.own_altitude_ft[:, None])[level]
    np.testing.assert_array_equal(s.intruder_level_ft[level], s.intruder_altitude_ft[level])
    assert set(offset.tolist()) == {-2000.0, -1000.0, 0.0, 1000.0, 2000.0}
    aimed_level = level & s.horizontal.intruder_aimed
    np.testing.assert_array_equal(
        s.intruder_altitude_ft[aimed_level],
        np.broadcast_to(s.own_altitude_ft[:, None], level.shape)[aimed_level],
    )
    cruise = s.own_altitude_ft
    assert cruise.min() >= 30000.0 and cruise.max() <= 38000.0
    assert (cruise % 1000.0 == 0.0).all()


def test_without_vertical_traffic_every_aimed_intruder_is_co_altitude(world):
    cfg = VerticalScenarioConfig(p_vertical=0.0, level_offsets=[0])
    s = generate_scenarios_3d(100, 3, seed=4, vertical_config=cfg)
    assert (s.intruder_vz_fpm == 0.0).all()
    np.testing.assert_array_equal(
        s.intruder_altitude_ft, np.repeat(s.own_altitude_ft[:, None], 3, axis=1)
    )
    # One level for all: the 3-D conflicts are the 2-D ones, at the same steps.
    t2 = nominal_encounters(s.horizontal, world).t_los
    np.testing.assert_allclose(nominal_conflicts_3d(s, world, VWORLD), t2)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n_intruders=st.integers(1, 8),
    p_vertical=st.floats(0.0, 1.0),
    rates=st.tuples(st.floats(500.0, 4000.0), st.floats(500.0, 4000.0)).map(sorted),
)
def test_aimed_intruders_conflict_in_3d_whatever_the_vertical_draw(
    seed, n_intruders, p_vertical, rates
):
    world = WorldConfig()
    cfg = VerticalScenarioConfig(
        p_vertical=p_vertical, rate_min_fpm=rates[0], rate_max_fpm=rates[1]
    )
    s = generate_scenarios_3d(20, n_intruders, seed=seed, vertical_config=cfg)
    t3 = nominal_conflicts_3d(s, world, VWORLD)
    assert np.isfinite(t3[s.horizontal.intruder_aimed]).all()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"p_vertical": 0.3, "level_offsets": [0, 1]}, "needs level_offsets above and below"),
        ({"cruise_level_min_ft": 39000.0}, "cruise_level_min_ft .* exceeds"),
        ({"rate_min_fpm": 3000.0}, "rate_min_fpm .* exceeds"),
    ],
)
def test_an_impossible_vertical_draw_is_refused(kwargs, message):
    with pytest.raises(pydantic.ValidationError, match=message):
        VerticalScenarioConfig(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"vertical_collision_ft": 1000.0}, "must be smaller than vertical_separation_ft"),
        ({"altitude_band_ft": 1500.0}, "whole number of level_spacing_ft"),
    ],
)
def test_an_inconsistent_vertical_world_is_refused(kwargs, message):
    with pytest.raises(pydantic.ValidationError, match=message):
        VerticalConfig(**kwargs)


def test_a_cruise_range_without_a_flight_level_is_refused():
    cfg = VerticalScenarioConfig(cruise_level_min_ft=30100.0, cruise_level_max_ft=30400.0)
    with pytest.raises(ValueError, match="no flight level"):
        generate_scenarios_3d(5, 1, seed=0, vertical_config=cfg)


# --------------------------------------------------------------------------------------------
# Parquet storage
# --------------------------------------------------------------------------------------------


@pytest.fixture
def file_3d(tmp_path: Path) -> tuple[Path, ScenarioSet3D]:
    s = generate_scenarios_3d(30, 3, seed=9)
    return write_scenarios_3d(s, tmp_path / "test_3.parquet", info={"seed": 9}), s


def _assert_3d_equal(a: ScenarioSet3D, b: ScenarioSet3D) -> None:
    assert_sets_equal(a.horizontal, b.horizontal)
    for name in ("own_altitude_ft", "intruder_altitude_ft", "intruder_vz_fpm", "intruder_level_ft"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        np.testing.assert_array_equal(x, y, err_msg=name)


def test_parquet_round_trip_in_3d(file_3d):
    path, s = file_3d
    _assert_3d_equal(load_scenarios_3d(path), s)
    assert s[2].horizontal.n_intruders == 3 and s[2].own_altitude_ft == s.own_altitude_ft[2]
    _assert_3d_equal(
        s.head(4),
        ScenarioSet3D(
            s.horizontal.head(4),
            *(
                getattr(s, k)[:4]
                for k in (
                    "own_altitude_ft",
                    "intruder_altitude_ft",
                    "intruder_vz_fpm",
                    "intruder_level_ft",
                )
            ),
        ),
    )


def test_a_3d_file_keeps_the_2d_columns_as_the_2d_writer_writes_them(file_3d, tmp_path):
    path, s = file_3d
    flat = write_scenarios(s.horizontal, tmp_path / "flat.parquet", info={"seed": 9})
    ours, theirs = pq.read_table(path), pq.read_table(flat)
    for name in ["scenario_id", *FIELDS]:
        assert ours.column(name).equals(theirs.column(name)), name
    assert_sets_equal(load_scenarios(path), s.horizontal)


def test_writing_twice_gives_identical_bytes_in_3d(file_3d, tmp_path):
    path, s = file_3d
    again = write_scenarios_3d(s, tmp_path / "again.parquet", info={"seed": 9})
    assert again.read_bytes() == path.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["again.parquet", "test_3.parquet"]


def test_a_failed_write_leaves_nothing(tmp_path):
    s = generate_scenarios_3d(5, 2, seed=1)
    broken = dataclasses.replace(s, intruder_vz_fpm=s.intruder_vz_fpm[:, :1])
    with pytest.raises(ValueError):
        write_scenarios_3d(broken, tmp_path / "broken.parquet")
    assert list(tmp_path.iterdir()) == []


def _refused_3d(path: Path, problem: str) -> None:
    with pytest.raises(ScenarioFileError) as err:
        load_scenarios_3d(path)
    assert str(path) in str(err.value)
    assert re.search(problem, str(err.value)), str(err.value)


def test_a_2d_file_asked_for_as_3d_is_refused_by_name(scenario_file):
    _refused_3d(scenario_file, "a 2-D scenario file")


def _rewritten(path: Path, name: str, values: pa.Array | None, meta: dict | None = None) -> Path:
    table = pq.read_table(path)
    if values is not None:
        i = table.schema.get_field_index(name)
        table = table.set_column(i, pa.field(name, values.type), values)
    if meta is not None:
        table = table.replace_schema_metadata(meta)
    pq.write_table(table, path)
    return path


def _list_with(path: Path, name: str, row: int, value) -> pa.Array:
    rows = pq.read_table(path).column(name).to_pylist()
    rows[row] = value
    return pa.array(rows, type=pa.list_(pa.float64()))


def test_load_refuses_another_vertical_schema_version(file_3d):
    path, _ = file_3d
    meta = dict(pq.read_schema(path).metadata)
    meta[b"cdr.vertical_schema_version"] = b"99"
    _refused_3d(_rewritten(path, "", None, meta), "vertical schema version 99")


def test_load_refuses_a_missing_vertical_column(file_3d):
    path, _ = file_3d
    table = pq.read_table(path)
    pq.write_table(table.drop_columns(["intruder_level_ft"]), path)
    _refused_3d(path, "missing column 'intruder_level_ft'")


def test_load_refuses_a_mistyped_vertical_column(file_3d):
    path, s = file_3d
    values = pa.array(s.own_altitude_ft.astype(np.int64))
    _refused_3d(_rewritten(path, "own_altitude_ft", values), "'own_altitude_ft' has type int64")


def test_load_refuses_a_ragged_vertical_column(file_3d):
    path, _ = file_3d
    values = _list_with(path, "intruder_vz_fpm", 4, [0.0, 0.0])
    _refused_3d(_rewritten(path, "intruder_vz_fpm", values), "must hold 3 intruders per row")


def test_load_refuses_a_non_finite_altitude(file_3d):
    path, _ = file_3d
    values = _list_with(path, "intruder_altitude_ft", 6, [float("nan"), 0.0, 0.0])
    _refused_3d(_rewritten(path, "intruder_altitude_ft", values), "not finite in scenario 6")


def test_load_refuses_a_climb_away_from_its_level(file_3d):
    path, s = file_3d
    row = int(np.argwhere((s.intruder_vz_fpm != 0).any(axis=1))[0][0])
    j = int(np.argwhere(s.intruder_vz_fpm[row] != 0)[0][0])
    flipped = s.intruder_vz_fpm[row].tolist()
    flipped[j] = -flipped[j]
    values = _list_with(path, "intruder_vz_fpm", row, flipped)
    _refused_3d(
        _rewritten(path, "intruder_vz_fpm", values),
        f"intruder {j} of scenario {row} .* does not fly toward its level",
    )


def test_load_refuses_a_level_intruder_off_its_level(file_3d):
    path, s = file_3d
    row = int(np.argwhere((s.intruder_vz_fpm == 0).any(axis=1))[0][0])
    j = int(np.argwhere(s.intruder_vz_fpm[row] == 0)[0][0])
    levels = s.intruder_level_ft[row].tolist()
    levels[j] += 500.0
    values = _list_with(path, "intruder_level_ft", row, levels)
    _refused_3d(_rewritten(path, "intruder_level_ft", values), "does not fly toward its level")
