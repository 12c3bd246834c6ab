"""Tests for the results layer (cdr.outputs.results) and the one definition of the rolling rates."""

from __future__ import annotations

import json
import math
from collections import deque
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cdr.agents.callbacks import EPISODE_COLUMNS, EpisodeRecorder
from cdr.common import rates
from cdr.outputs import results
from cdr.outputs.results import RunId

# --------------------------------------------------------------------------------------------
# RunId
# --------------------------------------------------------------------------------------------

models = st.from_regex(r"[a-z]{1,8}", fullmatch=True)
counts = st.integers(min_value=0, max_value=10_000)


@given(models, counts, counts)
def test_run_id_label_round_trip(model, k, seed):
    run = RunId(model, k, seed)
    assert run.label == f"{model}_{k}_s{seed}"
    assert RunId.parse(run.label) == run
    assert RunId.try_parse(run.label) == run


def test_run_id_by_hand():
    assert RunId.parse("cnn_2_s0") == RunId("cnn", 2, 0)
    assert RunId.parse("mlp_4_s12").seed == 12


@pytest.mark.parametrize(
    "label", ["mvp", "mvp_turn", "cnn_2", "cnn_2_0", "CNN_2_s0", "cnn_02_s0", "cnn_2_s", "c1_2_s0"]
)
def test_run_id_rejects_other_names(label):
    assert RunId.try_parse(label) is None
    with pytest.raises(ValueError, match=label):
        RunId.parse(label)


@pytest.mark.parametrize(
    "fields", [("cnn_x", 1, 0), ("", 1, 0), ("cnn", -1, 0), ("cnn", 1, True), ("cnn", 1.0, 0)]
)
def test_run_id_rejects_bad_fields(fields):
    with pytest.raises(ValueError, match="RunId"):
        RunId(*fields)


def test_find_runs_selects_and_orders(tmp_path):
    for label in ("mlp_1_s0", "cnn_2_s1", "cnn_1_s1", "cnn_1_s0", "mvp", "cnn_1_s0.bak"):
        (tmp_path / label).mkdir()
    (tmp_path / "cnn_3_s0").write_text("a file, not a run folder")
    found = [r.id.label for r in results.find_runs(tmp_path)]
    assert found == ["cnn_1_s0", "cnn_1_s1", "cnn_2_s1", "mlp_1_s0"]
    chosen = results.find_runs(tmp_path, models=("mlp", "cnn"), intruders=(1,), seeds=(0,))
    assert [r.id.label for r in chosen] == ["mlp_1_s0", "cnn_1_s0"]
    assert results.find_runs(tmp_path / "missing") == []
    run = results.run_dir(tmp_path, RunId("cnn", 1, 0))
    assert run.episodes == tmp_path / "cnn_1_s0" / "episodes.csv"


# --------------------------------------------------------------------------------------------
# The rolling rates
# --------------------------------------------------------------------------------------------


def test_rolling_success_rate_waits_for_a_full_window():
    np.testing.assert_allclose(
        rates.rolling_success_rate([1, 0, 1, 1], 3), [math.nan, math.nan, 2 / 3, 2 / 3]
    )
    np.testing.assert_allclose(rates.rolling_success_rate([0, 1], 1), [0.0, 1.0])
    assert np.isnan(rates.rolling_success_rate([1, 1], 3)).all()
    assert rates.rolling_success_rate([], 3).size == 0


def test_rolling_crr_pools_the_window_sum_over_sum():
    resolved, nominal = [1, 1, 0, 2], [1, 2, 0, 2]
    # Episodes 1-2: 2 of 3; 2-3: 1 of 2; 3-4: 2 of 2. Not the mean of the episodes' ratios.
    np.testing.assert_allclose(rates.rolling_crr(resolved, nominal, 2), [math.nan, 2 / 3, 0.5, 1.0])
    # A full window with no nominal conflict has no CRR.
    crr = rates.rolling_crr([0, 0, 1], [0, 0, 1], 2)
    assert math.isnan(crr[0]) and math.isnan(crr[1]) and crr[2] == 1.0
    with pytest.raises(ValueError, match="differ in length"):
        rates.rolling_crr([1], [1, 1], 1)


@pytest.mark.parametrize("window", [0, -3, 1.5, True, None])
def test_rolling_rejects_a_bad_window(window):
    with pytest.raises(ValueError, match="window"):
        rates.rolling_success_rate([1], window)


@given(st.lists(st.integers(0, 3), min_size=1, max_size=40), st.integers(1, 10), st.data())
def test_rolling_rates_match_brute_force(nominal, window, data):
    resolved = [data.draw(st.integers(0, n)) for n in nominal]
    success = [int(r == n) for r, n in zip(resolved, nominal, strict=True)]
    rate = rates.rolling_success_rate(success, window)
    crr = rates.rolling_crr(resolved, nominal, window)
    for i in range(len(nominal)):
        if i + 1 < window:
            assert math.isnan(rate[i]) and math.isnan(crr[i])
            continue
        lo = i + 1 - window
        assert rate[i] == pytest.approx(sum(success[lo : i + 1]) / window)
        den = sum(nominal[lo : i + 1])
        expected = sum(resolved[lo : i + 1]) / den if den else math.nan
        assert crr[i] == pytest.approx(expected, nan_ok=True)
    assert rates.last_success_rate(deque(success[-window:]), window) == pytest.approx(
        rate[-1], nan_ok=True
    )


def _metrics(success: int, resolved: int, nominal: int) -> dict:
    return {
        "success": success,
        "resolved_conflicts": resolved,
        "nominal_conflicts": nominal,
        "episode_return": 1.0,
        "decisions": 10,
    }


def _fly(recorder: EpisodeRecorder, episodes: list[tuple[int, int, int]]) -> None:
    recorder.model = SimpleNamespace(exploration_rate=0.5)
    recorder.num_timesteps = 0
    for e in episodes:
        recorder.locals = {"infos": [{}, {"episode_metrics": _metrics(*e)}]}
        recorder._on_step()
    recorder._on_training_end()


def test_episode_csv_rolling_columns_follow_the_one_definition(tmp_path):
    """The training CSV's columns equal cdr.common.rates over the episodes, across a resume too."""
    csv = tmp_path / "episodes.csv"
    flown = [(1, 1, 1), (0, 0, 2), (1, 1, 1), (1, 2, 2), (0, 0, 0), (1, 1, 1), (0, 1, 2)]
    _fly(EpisodeRecorder(csv, window=3), flown[:4])
    resumed = EpisodeRecorder(csv, window=3, start_episode=4)
    _fly(resumed, flown[4:])
    df = pd.read_csv(csv)
    assert list(df.columns) == list(EPISODE_COLUMNS)
    assert df["episode"].tolist() == list(range(1, 8))
    # Window 3 over success 1, 0, 1, 1, 0, 1, 0: empty for episodes 1-2, then 2/3 ... 1/3.
    expected = [math.nan, math.nan, 2 / 3, 2 / 3, 2 / 3, 2 / 3, 1 / 3]
    np.testing.assert_allclose(df["success_rate"], expected, atol=1e-6)
    # CRR pools the window: resolved / nominal over episodes 1-3 = 2/4, 2-4 = 3/5, 3-5 = 3/3,
    # 4-6 = 3/3, 5-7 = 2/3 (worked out by hand from `flown`, not by cdr.common.rates).
    np.testing.assert_allclose(
        df["crr"], [math.nan, math.nan, 2 / 4, 3 / 5, 1.0, 1.0, 2 / 3], atol=1e-6
    )
    # Episodes 5-7: 2 resolved of 3 nominal conflicts.
    assert resumed.crr == pytest.approx(2 / 3)


# --------------------------------------------------------------------------------------------
# Reading a run back
# --------------------------------------------------------------------------------------------


def _run(root: Path, label: str, success: list[int], summary: dict | None = None) -> None:
    run = root / label
    run.mkdir(parents=True)
    n = len(success)
    pd.DataFrame(
        {
            "episode": range(1, n + 1),
            "success": success,
            "nominal_conflicts": [1] * n,
            "resolved_conflicts": success,
            "success_rate": [0.123] * n,  # what a run stored; the curves recompute it
        }
    ).to_csv(run / "episodes.csv", index=False)
    if summary is not None:
        (run / "summary.json").write_text(json.dumps(summary))


def test_training_curves_recompute_the_rates_per_run(tmp_path):
    _run(tmp_path, "cnn_1_s0", [0, 1, 1, 1])
    _run(tmp_path, "cnn_1_s1", [1, 1])
    (tmp_path / "mlp_1_s0").mkdir()  # no episodes.csv yet
    curves = results.load_training_curves(tmp_path, 2)
    assert list(curves.columns) == list(results.CURVE_COLUMNS)
    s0 = curves[curves["seed"] == 0]
    np.testing.assert_allclose(s0["success_rate"], [math.nan, 0.5, 1.0, 1.0])
    np.testing.assert_allclose(s0["crr"], [math.nan, 0.5, 1.0, 1.0])
    assert curves.loc[curves["seed"] == 1, "success_rate"].tolist()[1] == 1.0
    assert results.load_training_curves(tmp_path, 2, seeds=[1])["seed"].eq(1).all()
    assert results.load_training_curves(tmp_path / "none", 2).empty


def test_read_episodes_names_the_file_without_the_columns(tmp_path):
    path = tmp_path / "episodes.csv"
    path.write_text("episode,return\n1,0.5\n")
    with pytest.raises(ValueError, match=r"episodes\.csv: missing columns"):
        results.read_episodes(path)
    path.write_text("")
    assert results.read_episodes(path).empty


def test_run_summaries_take_identity_from_the_folder(tmp_path):
    final = {"success_rate": 0.9, "crr": None}
    _run(tmp_path, "mlp_2_s1", [1], {"preset": "tuned", "episodes_trained": 1, "final_val": final})
    _run(tmp_path, "cnn_1_s0", [1])  # unfinished: no summary.json
    frame = results.load_run_summaries(tmp_path)
    assert frame["run"].tolist() == ["mlp_2_s1"]
    row = frame.iloc[0]
    assert (row["model"], row["n_intruders"], row["seed"], row["preset"]) == ("mlp", 2, 1, "tuned")
    assert row["val_success_rate"] == 0.9 and math.isnan(row["val_crr"])


def test_test_metrics_fill_training_identity_from_the_label(tmp_path):
    (tmp_path / "cnn_2_s1").mkdir()
    (tmp_path / "cnn_2_s1" / "test_3.json").write_text(json.dumps({"success_rate": 0.5}))
    (tmp_path / "mvp").mkdir()
    (tmp_path / "mvp" / "test_3.json").write_text(json.dumps({"crr": 0.9, "n_intruders": 3}))
    (tmp_path / "mvp" / "notes.json").write_text("{}")
    tests = results.load_test_metrics(tmp_path)
    assert tests["label"].tolist() == ["cnn_2_s1", "mvp"]
    cnn = tests.iloc[0]
    assert (cnn["policy"], cnn["n_intruders"], cnn["train_intruders"], cnn["train_seed"]) == (
        "cnn",
        3,
        2,
        1,
    )
    assert tests.iloc[1]["policy"] == "mvp" and math.isnan(tests.iloc[1]["train_seed"])
    (tmp_path / "mvp" / "test_1.json").write_text("{not json")
    with pytest.raises(ValueError, match=r"test_1\.json: not valid JSON"):
        results.load_test_metrics(tmp_path)


def test_load_tuned_file_or_folder(tmp_path):
    (tmp_path / "tuned").mkdir()
    (tmp_path / "tuned" / "cnn.yaml").write_text("learning_rate: 0.001\n")
    assert results.load_tuned(tmp_path / "tuned") == {"cnn": {"learning_rate": 0.001}}
    (tmp_path / "flat.yaml").write_text("gamma: 0.99\n")
    shared = {"cnn": {"gamma": 0.99}, "mlp": {"gamma": 0.99}}
    assert results.load_tuned(tmp_path / "flat.yaml") == shared
    assert results.load_tuned(tmp_path / "missing.yaml") == {}


def test_tuning_summaries_and_figures(tmp_path):
    (tmp_path / "cnn.json").write_text(json.dumps({"n_trials": 3, "n_sampled": 2}))
    (tmp_path / "mlp.json").write_text("[1, 2]")
    with pytest.warns(UserWarning, match=r"mlp\.json: expected a JSON object"):
        summaries = results.load_tuning_summaries(tmp_path)
    assert summaries == {"cnn": {"n_trials": 3, "n_sampled": 2}}
    for name in ("b.png", "a.gif", "notes.txt"):
        (tmp_path / name).write_bytes(b"")
    assert results.list_figures(tmp_path) == ["a.gif", "b.png"]
    assert results.list_figures(tmp_path / "none") == []
