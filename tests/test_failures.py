"""Tests of cdr.study.failures: each scenario's encounter class at its first conflict's
detection, and a policy's failures counted per class (issue 25, part 3)."""

from __future__ import annotations

import dataclasses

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
from cdr.study.failures import (
    CLASSES,
    NO_CONFLICT,
    class_counts,
    failure_counts,
    first_detections,
    nominal_los_steps,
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
