"""Tests of cdr.study.failures: each scenario's encounter class at its first conflict's
detection, and a policy's failures counted per class (issue 25, part 3)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cdr.common.config import (
    EnvConfig,
    ManoeuvreConfig,
    NoiseConfig,
    ScenarioConfig,
    TrafficConfig,
    VerticalConfig,
    WorldConfig,
)
from cdr.sim import geometry
from cdr.sim.encounters import ENCOUNTER_CLASSES, classify_encounters
from cdr.sim.env import ConflictEnv
from cdr.sim.scenarios import generate_scenarios, intruder_exit_step
from cdr.sim.traffic import generate_traffic
from cdr.study.encounter_classes import first_detections, nominal_los_steps
from cdr.study.failures import (
    CLASS_COLUMNS,
    CLASSES,
    NO_CONFLICT,
    class_counts,
    classes_path,
    counts_path,
    failure_counts,
    load_failures,
    plan_sets,
    write_counts,
    write_failures,
)

WORLD = WorldConfig()
ENV = EnvConfig()
SET = generate_scenarios(80, 2, 11, ScenarioConfig(), WORLD)


def _expected_detection(s, i: int, j: int) -> tuple[int, str] | None:
    """Return the first decision at which intruder j of scenario i is in conflict with the
    ownship flying its stored heading, and the class then: the rule recomputed on the nominal
    route from the scenario's arrays, without the environment."""
    T = WORLD.steps_per_action
    hx, hy = geometry.heading_vector(s.own_heading_deg[i])
    ovx, ovy = float(hx) * s.own_speed[i], float(hy) * s.own_speed[i]
    ix, iy = geometry.heading_vector(s.intruder_heading_deg[i, j])
    ivx, ivy = float(ix) * s.intruder_speed[i, j], float(iy) * s.intruder_speed[i, j]
    spawn, exit_ = s.intruder_spawn[i, j], intruder_exit_step(s, WORLD)[i, j]
    for k in range(200):
        t = k * T
        if not spawn <= t < exit_:
            continue
        dx = s.intruder_x[i, j] + ivx * (t - spawn) - (s.own_x[i] + ovx * t)
        dy = s.intruder_y[i, j] + ivy * (t - spawn) - (s.own_y[i] + ovy * t)
        if geometry.in_conflict(dx, dy, ivx - ovx, ivy - ovy, WORLD.separation_px,
                                WORLD.lookahead_steps):  # fmt: skip
            track = np.degrees(np.arctan2(ivy, ivx))
            return k, str(classify_encounters(dx, dy, s.own_heading_deg[i], track))
    return None


def test_the_class_is_the_first_conflicts_geometry_at_its_first_detection():
    classes = first_detections(SET, ENV)
    t_los = nominal_los_steps(SET, WORLD)
    assert list(classes["scenario_id"]) == list(range(len(SET)))
    assert set(classes["encounter"]) <= set(ENCOUNTER_CLASSES)  # every scenario has a conflict
    for i, row in classes.iterrows():
        j = int(np.argmin(t_los[i]))
        assert row["intruder"] == j
        expected = _expected_detection(SET, i, j)
        assert expected is not None
        assert (row["decision"], row["encounter"]) == expected, i


def test_a_mirrored_world_swaps_left_and_right_and_nothing_else():
    # The canvas mirrored about its horizontal mid-line: every y and every heading reflected.
    h = WORLD.height
    mirrored = dataclasses.replace(
        SET,
        own_y=h - SET.own_y,
        target_y=h - SET.target_y,
        intruder_y=h - SET.intruder_y,
        own_heading_deg=np.mod(-SET.own_heading_deg, 360.0),
        intruder_heading_deg=np.mod(-SET.intruder_heading_deg, 360.0),
    )
    a, b = first_detections(SET, ENV), first_detections(mirrored, ENV)
    swap = {"crossing-left": "crossing-right", "crossing-right": "crossing-left"}
    assert list(b["encounter"]) == [swap.get(c, c) for c in a["encounter"]]
    assert list(b["decision"]) == list(a["decision"])
    np.testing.assert_allclose(b["beta_deg"], -a["beta_deg"], atol=1e-6)
    assert {"crossing-left", "crossing-right"} <= set(a["encounter"])


def test_a_manoeuvring_sets_first_conflict_is_the_one_the_environment_counts():
    kind = TrafficConfig(kind="manoeuvring", manoeuvres=ManoeuvreConfig(share=1.0))
    traffic = generate_traffic(30, 3, 5, kind)
    t_los = nominal_los_steps(traffic, WORLD)
    env = ConflictEnv(n_intruders=3, observation="positions")
    for i in range(len(traffic)):
        _, info = env.reset(options={"scenario": traffic[i]})
        assert info["nominal_conflicts"] == int(np.isfinite(t_los[i]).sum())
        # The very steps the environment resolves its nominal conflicts against.
        np.testing.assert_array_equal(env._nominal_t_los, t_los[i])
    classes = first_detections(traffic, ENV)
    none = ~np.isfinite(t_los).any(axis=1)
    assert none.any() and (~none).any()  # the manoeuvres remove some first conflicts
    assert (classes["encounter"][none] == NO_CONFLICT).all()
    assert (classes["intruder"][none] == -1).all()
    assert (classes["intruder"][~none] == np.argmin(t_los[~none], axis=1)).all()


def test_a_scenario_without_a_nominal_conflict_is_its_own_class():
    one = SET.head(1)
    # The intruders fly the ownship's track, 300 px to its side, at its speed: never closer.
    side = geometry.heading_vector(one.own_heading_deg[0] + 90.0)
    far = dataclasses.replace(
        one,
        intruder_x=one.own_x[:, None] + 300.0 * float(side[0]) * np.array([[1.0, -1.0]]),
        intruder_y=one.own_y[:, None] + 300.0 * float(side[1]) * np.array([[1.0, -1.0]]),
        intruder_heading_deg=np.repeat(one.own_heading_deg[:, None], 2, axis=1),
        intruder_speed=np.repeat(one.own_speed[:, None], 2, axis=1),
        intruder_spawn=np.zeros((1, 2), dtype=np.int64),
    )
    row = first_detections(far, ENV).iloc[0]
    assert row["encounter"] == NO_CONFLICT and row["intruder"] == -1
    assert class_counts(first_detections(far, ENV))[NO_CONFLICT] == 1


def test_the_classes_are_2d_only():
    with pytest.raises(ValueError, match="2-D"):
        first_detections(SET, ENV.model_copy(update={"vertical": VerticalConfig()}))


def _classes() -> pd.DataFrame:
    return pd.DataFrame(
        {"scenario_id": range(5),
         "encounter": ["head-on", "head-on", "crossing-left", "crossing-right", NO_CONFLICT]}
    )  # fmt: skip


def _episodes(**overrides) -> pd.DataFrame:
    table = pd.DataFrame(
        {
            "scenario_id": [4, 3, 2, 1, 0],  # any order
            "success": [True, False, True, False, True],
            "collision": [False, True, False, False, False],
            "out_of_bounds": [False, False, False, True, False],
            "timeout": [False, False, False, False, False],
        }
    )
    return table.assign(**overrides)


def test_failures_are_counted_per_class_and_kind():
    counts = failure_counts(_classes(), _episodes(), "t.csv")
    assert set(counts) == set(CLASSES)
    assert counts["head-on"] == {"episodes": 2, "failures": 1, "collision": 0,
                                 "out_of_bounds": 1, "timeout": 0}  # fmt: skip
    assert counts["crossing-right"]["failures"] == 1 and counts["crossing-right"]["collision"] == 1
    assert counts["crossing-left"] == {"episodes": 1, "failures": 0, "collision": 0,
                                       "out_of_bounds": 0, "timeout": 0}  # fmt: skip
    assert counts["overtaking"]["episodes"] == 0
    assert sum(c["episodes"] for c in counts.values()) == 5


def test_an_episode_table_of_another_set_or_cut_short_is_refused_by_name():
    with pytest.raises(ValueError, match=r"t\.csv: its scenario ids are not its test set's"):
        failure_counts(_classes(), _episodes().head(4), "t.csv")
    with pytest.raises(ValueError, match=r"t\.csv: its scenario ids"):
        failure_counts(_classes(), _episodes(scenario_id=[0, 1, 2, 3, 3]), "t.csv")
    with pytest.raises(ValueError, match=r"t\.csv: an episode table without .*timeout"):
        failure_counts(_classes(), _episodes().drop(columns="timeout"), "t.csv")
    blank = _episodes(success=[True, None, True, False, True])  # a blank read as a success
    with pytest.raises(ValueError, match=r"t\.csv: its column 'success' is not true/false"):
        failure_counts(_classes(), blank, "t.csv")


def test_a_noisy_kinds_class_is_taken_from_what_the_ownship_sees():
    noise = NoiseConfig(position_sigma_px=2.0, track_sigma_deg=5.0, speed_sigma_frac=0.05)
    radar = generate_traffic(40, 2, 9, TrafficConfig(kind="radar", noise=noise))
    seen, true = first_detections(radar, ENV), first_detections(radar.horizontal, ENV)
    assert (seen["intruder"] == true["intruder"]).all()  # the same first conflict
    # Noise moves the angles at detection (and now and then the decision or the class).
    assert not np.allclose(seen["beta_deg"], true["beta_deg"])
    assert set(seen["encounter"]) <= set(CLASSES)


# Counting each test to git, and gathering the counts -----------------------------------------

PLAN = Path(__file__).resolve().parents[1] / "studies" / "ceiling" / "plan.yaml"


def _classed(folder: Path, n: int) -> Path:
    """Write the five-scenario classes of :func:`_classes` as set ``folder``'s test_<n>."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"test_{n}.csv"
    classes = _classes().assign(intruder=0, decision=3, dpsi_deg=np.nan, beta_deg=12.5)
    classes[list(CLASS_COLUMNS)].to_csv(path, index=False)
    return path


def test_a_tests_counts_are_its_tables_counted_on_its_sets_classes(tmp_path: Path):
    encounters = tmp_path / "encounters" / "straight"
    _classed(encounters, 1), _classed(encounters, 4)
    runs = tmp_path / "episodes"
    runs.mkdir()
    _episodes().to_csv(runs / "test_1.csv", index=False)
    _episodes(success=[True] * 5).to_csv(runs / "test_4.csv", index=False)
    written = write_counts([runs / "test_1.csv"], encounters, tmp_path / "counts" / "one")
    assert written == [tmp_path / "counts" / "one" / "test_1.json"]
    counts = json.loads(written[0].read_text())
    assert counts == failure_counts(_classes(), _episodes(), "t")
    # A folder (a baseline's) is every test table in it, each on its own count's classes.
    both = write_counts([runs], encounters, tmp_path / "counts" / "all")
    assert [p.name for p in both] == ["test_1.json", "test_4.json"]
    assert json.loads(both[1].read_text())["head-on"]["failures"] == 0


def test_counts_of_a_bad_table_are_refused_by_name_and_nothing_is_written(tmp_path: Path):
    encounters = tmp_path / "encounters"
    _classed(encounters, 1)
    runs = tmp_path / "episodes"
    runs.mkdir()
    _episodes().to_csv(runs / "test_1.csv", index=False)
    _episodes().head(3).to_csv(runs / "test_2.csv", index=False)  # no classes of 2 intruders
    out = tmp_path / "counts"
    with pytest.raises(ValueError, match=r"test_2\.csv: no classes for .*test_2\.csv"):
        write_counts([runs / "test_1.csv", runs / "test_2.csv"], encounters, out)
    assert not out.exists()  # test_1's counts were not written half-way
    with pytest.raises(ValueError, match=r"test_9\.csv: no such episode table"):
        write_counts([runs / "test_9.csv"], encounters, out)
    (runs / "table.csv").write_text("x\n")
    with pytest.raises(ValueError, match=r"table\.csv: not a test table's name"):
        write_counts([runs / "table.csv"], encounters, out)
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match=r"empty: a folder without a test table"):
        write_counts([tmp_path / "empty"], encounters, out)


def _gathered_study(tmp_path: Path) -> Path:
    """Return the failures file of the real plan with every set classed (five scenarios each)
    and two tests counted: ``base/cnn_1_s0`` and ``baselines/planner`` on the straight 1."""
    from cdr.study.ceiling import load_plan

    out = tmp_path / "reports" / "failures.json"
    for test_set, n in plan_sets(load_plan(PLAN)):
        _classed(classes_path(out, test_set, n).parent, n)
    for name in ("base/cnn_1_s0", "baselines/planner"):
        path = counts_path(out, "straight", name, 1)
        path.parent.mkdir(parents=True)
        path.write_text(json.dumps(failure_counts(_classes(), _episodes(), name), indent=1))
    return out


def test_the_failures_file_gathers_every_counted_test_and_leaves_out_the_rest(tmp_path: Path):
    out = _gathered_study(tmp_path)
    assert write_failures(PLAN, out) == [out]
    sets_ = load_failures(out)
    from cdr.study.ceiling import load_plan

    assert [(s, int(n)) for s in sets_ for n in sets_[s]] == plan_sets(load_plan(PLAN))
    one = sets_["straight"]["1"]
    assert one["classes"] == class_counts(_classes())
    assert list(one["policies"]) == ["base/cnn_1_s0", "baselines/planner"]  # the plan's order
    assert one["policies"]["base/cnn_1_s0"] == failure_counts(_classes(), _episodes(), "t")
    assert all(not sets_[s][n]["policies"] for s in sets_ for n in sets_[s] if (s, n) != (
        "straight", "1"))  # fmt: skip


def test_counts_made_on_other_classes_or_damaged_are_refused_by_name(tmp_path: Path):
    out = _gathered_study(tmp_path)
    planner = counts_path(out, "straight", "baselines/planner", 1)
    other = _classes().assign(encounter=["head-on"] * 5)  # counted on other classes
    planner.write_text(json.dumps(failure_counts(other, _episodes(), "p")))
    with pytest.raises(ValueError, match=r"planner/test_1\.json: its episodes per class"):
        write_failures(PLAN, out)
    planner.write_text("{")
    with pytest.raises(ValueError, match=r"planner/test_1\.json: not a counts file"):
        write_failures(PLAN, out)
    assert not out.exists()
    planner.unlink()
    classes_path(out, "radar", 8).unlink()
    with pytest.raises(ValueError, match=r"radar/test_8\.csv: absent"):
        write_failures(PLAN, out)
