"""Tests for the report: the comparison rules, the claims file and its verdicts, the README."""

from __future__ import annotations

import json
import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from cdr.common.config import Params
from cdr.learn.evaluation import STATISTICS
from cdr.outputs.results import load_test_metrics, load_training_curves
from cdr.study.report import (
    Claim,
    build_report,
    compare_intervals,
    convergence_episode,
    decide,
    fmt_ci,
    footer_section,
    load_claims,
    own_test_results,
    pipeline_of,
    provenance,
    results_table,
    seed_mean_curve,
    tuning_table,
)

SRC_CLAIMS = Path(__file__).resolve().parents[1] / "src" / "cdr" / "claims.yaml"

CLAIMS = load_claims()
CONVERGED = CLAIMS.converged

WINDOW = 10
EPISODES = 60


def _params() -> Params:
    return Params.model_validate(
        {
            "train": {
                "models": ["cnn", "mlp"],
                "intruders": [1, 2],
                "seeds": [0, 1],
                "preset": "paper",
                "timesteps": 1000,
                "rolling_window": WINDOW,
            }
        }
    )


def _steps(first_good: int) -> list[int]:
    """Return 0 for episodes 1..first_good-1, then 1 up to EPISODES."""
    return [int(e >= first_good) for e in range(1, EPISODES + 1)]


def _write_run(
    runs: Path, model: str, k: int, seed: int, success: list[int], resolved: list[int], secs: float
) -> None:
    run = runs / f"{model}_{k}_s{seed}"
    run.mkdir(parents=True)
    n = len(success)
    pd.DataFrame(
        {
            "episode": np.arange(1, n + 1),
            "success": success,
            "nominal_conflicts": [1] * n,
            "resolved_conflicts": resolved,
        }
    ).to_csv(run / "episodes.csv", index=False)
    summary = {
        "model": model,
        "observation": "image" if model == "cnn" else "positions",
        "n_intruders": k,
        "seed": seed,
        "preset": "paper",
        "episodes_trained": n,
        "timesteps_trained": 20 * n,
        "train_seconds": secs,
        "final_val": {"success_rate": 0.9, "crr": 0.95},
        "best_val_score": [0.9, 0.95],
    }
    (run / "summary.json").write_text(json.dumps(summary))


def _test_json(
    metrics: Path, label: str, k: int, success: tuple, crr: tuple, turns: tuple = (3.0, 2.5, 3.5)
) -> None:
    data: dict = {}
    for stat in STATISTICS:
        data.update({stat: 0.0, f"{stat}_ci_low": 0.0, f"{stat}_ci_high": 0.0})
    for stat, (v, lo, hi) in (
        ("success_rate", success),
        ("crr", crr),
        ("heading_changes_per_episode", turns),
    ):
        data.update({stat: v, f"{stat}_ci_low": lo, f"{stat}_ci_high": hi})
    data["extra_path_pct"] = data["extra_path_pct_ci_low"] = data["extra_path_pct_ci_high"] = None
    match = re.match(r"^(cnn|mlp)_(\d+)_s(\d+)$", label)
    data.update({"n_episodes": 1000, "n_nominal_conflicts": 1200, "n_intruders": k})
    data["policy"] = match[1] if match else label
    if match:
        data.update({"train_intruders": int(match[2]), "train_seed": int(match[3])})
    (metrics / label).mkdir(parents=True, exist_ok=True)
    (metrics / label / f"test_{k}.json").write_text(json.dumps(data))


@pytest.fixture
def study(tmp_path: Path) -> dict[str, Path]:
    """Write a small synthetic study; return its input paths and the report path.

    cnn, 1 intruder: success turns on at episode 16 (seed 0) / 26 (seed 1), resolved conflicts
    at 21 / 31, so with a 10-episode window the seed-mean rolling success first reaches 0.95 at
    episode 34 ((10 + 9) / 20) and the CRR at episode 39. cnn, 2 intruders never succeeds.
    """
    runs, metrics = tmp_path / "runs", tmp_path / "metrics"
    reports = tmp_path / "reports"
    _write_run(runs, "cnn", 1, 0, _steps(16), _steps(21), 100.0)
    _write_run(runs, "cnn", 1, 1, _steps(26), _steps(31), 200.0)
    _write_run(runs, "cnn", 2, 0, [0] * EPISODES, _steps(11), 300.0)
    _write_run(runs, "cnn", 2, 1, [0] * EPISODES, _steps(11), 400.0)
    _write_run(runs, "mlp", 1, 0, _steps(5), _steps(5), 500.0)
    (runs / "mlp_2_s0").mkdir()  # unfinished: no summary.json

    _test_json(metrics, "cnn_1_s0", 1, (0.950, 0.935, 0.965), (0.990, 0.980, 0.996))
    _test_json(metrics, "cnn_1_s1", 1, (0.960, 0.945, 0.975), (0.994, 0.986, 0.999))
    _test_json(metrics, "cnn_1_s0", 2, (0.800, 0.770, 0.830), (0.900, 0.880, 0.920))
    _test_json(metrics, "cnn_2_s0", 2, (0.700, 0.670, 0.730), (0.850, 0.830, 0.870))
    _test_json(metrics, "mlp_1_s0", 1, (0.953, 0.940, 0.965), (0.970, 0.960, 0.980))
    _test_json(metrics, "direct", 1, (0.500, 0.470, 0.530), (0.400, 0.370, 0.430))
    _test_json(metrics, "mvp", 1, (0.900, 0.880, 0.920), (0.985, 0.975, 0.992))
    _test_json(metrics, "mvp_turn", 1, (0.990, 0.980, 0.997), (0.999, 0.997, 1.000))

    tuned = reports / "tuned.yaml"
    tuned.parent.mkdir(parents=True)
    tuned.write_text(
        yaml.safe_dump(
            {"cnn": {"learning_rate": 0.001, "n_steps": 3}, "mlp": {"learning_rate": 0.0005}}
        )
    )
    tune = reports / "metrics" / "tune"
    tune.mkdir(parents=True)
    (tune / "cnn.json").write_text(
        json.dumps(
            {
                "best_value": 0.951,
                "best_params": {"learning_rate": 0.001, "n_steps": 3},
                "n_trials": 4,
                "n_enqueued": 2,
                "n_sampled": 2,
                "n_tpe": 1,
                "n_complete": 3,
                "n_pruned": 1,
                "best_trial": 1,
                "best_origin": "enqueued #1",
                "paper_preset_value": 0.29,
                "paper_preset_adjusted": {"batch_size": [32, 64]},
                "seconds": 120.4,
            }
        )
    )
    figures = reports / "figures"
    figures.mkdir()
    (figures / "figure3_success_rate.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    (figures / "notes.txt").write_text("not a figure")
    return {
        "runs_dir": runs,
        "metrics_dir": metrics,
        "figures_dir": figures,
        "tuned_path": tuned,
        "tune_dir": tune,
        "out": reports / "README.md",
    }


@pytest.fixture
def report(study: dict[str, Path]) -> str:
    return build_report(_params(), **study).read_text()


# --- pieces -----------------------------------------------------------------------------------


def test_fmt_ci_fixed_format():
    assert fmt_ci(0.9531, 0.94, 0.965) == "0.953 [0.940, 0.965]"
    assert fmt_ci(0.955, 0.935, 0.975, spread=0.00707) == "0.955 ± 0.007 [0.935, 0.975]"
    assert fmt_ci(0.9, 0.8, 1.0, spread=0.1, iqm=0.95) == "0.900 ± 0.100 [0.800, 1.000] (IQM 0.950)"
    assert fmt_ci(math.nan, math.nan, math.nan) == "n/a"
    assert fmt_ci(math.nan, math.nan, math.nan, iqm=math.nan) == "n/a"


def test_compare_intervals_rules():
    assert compare_intervals((0.94, 0.97), (0.88, 0.92)) == "better"
    assert compare_intervals((0.88, 0.92), (0.94, 0.97)) == "worse"
    assert compare_intervals((0.90, 0.95), (0.94, 0.97)) == "not distinguishable"
    assert compare_intervals((math.nan, math.nan), (0.1, 0.2)) == "not distinguishable"
    # Fewer heading changes are better.
    assert compare_intervals((1.0, 2.0), (3.0, 4.0), higher_is_better=False) == "better"


def test_convergence_episode_needs_the_rate_to_stay():
    episodes = [1, 2, 3, 4, 5]
    assert convergence_episode(episodes, [math.nan, 0.96, 0.5, 0.96, 0.97], 0.95) == 4
    assert convergence_episode(episodes, [0.96, 0.96, 0.96, 0.96, 0.90], 0.95) is None
    assert convergence_episode(episodes, [0.95] * 5, 0.95) == 1
    # Within the rounding allowance below the threshold counts as reaching it.
    assert convergence_episode(episodes, [0.95 - 1e-12] * 5, 0.95) is None
    assert convergence_episode(episodes, [0.95 - 1e-12] * 5, 0.95, rounding=1e-9) == 1
    assert convergence_episode([], [], 0.95) is None


def test_seed_mean_curve_reaches_threshold_at_hand_computed_episodes(study):
    curves = load_training_curves(study["runs_dir"], WINDOW)
    mean = seed_mean_curve(curves, "cnn", 1)
    assert mean["n_seeds"].eq(2).all()
    assert convergence_episode(mean["episode"], mean["success_rate"], CONVERGED) == 34
    assert convergence_episode(mean["episode"], mean["crr"], CONVERGED) == 39


def test_load_test_metrics_one_row_per_label_and_k(study):
    tests = load_test_metrics(study["metrics_dir"])
    assert len(tests) == 8
    assert tests["policy"].tolist()[:4] == ["cnn"] * 4
    row = tests[(tests["label"] == "cnn_1_s0") & (tests["n_intruders"] == 2)].iloc[0]
    assert (row["train_intruders"], row["train_seed"], row["success_rate"]) == (1, 0, 0.8)
    assert math.isnan(row["extra_path_pct"])  # null in the file
    assert math.isnan(tests.loc[tests["label"] == "mvp", "train_seed"].iloc[0])


def test_own_test_results_mean_iqm_spread_and_seed_bootstrap(study):
    own = own_test_results(load_test_metrics(study["metrics_dir"]))
    cnn = own[(own["policy"] == "cnn") & (own["k"] == 1)].iloc[0]
    assert cnn["n_seeds"] == 2
    assert cnn["success_rate"] == pytest.approx(0.955)
    # The IQM of two seeds trims nothing (floor(2 / 4) = 0): the mean.
    assert cnn["success_rate_iqm"] == pytest.approx(0.955)
    assert cnn["success_rate_std"] == pytest.approx(math.sqrt(2) * 0.005)
    # Resampling the seeds 0.95 and 0.96: means 0.95, 0.955, 0.96 with 1/4, 1/2, 1/4, so the
    # 95% interval is [0.95, 0.96] (no longer the seeds' envelope [0.935, 0.975]).
    interval = (cnn["success_rate_ci_low"], cnn["success_rate_ci_high"])
    assert interval == pytest.approx((0.95, 0.96))
    # One seed: its own episode-bootstrap interval; a baseline: its own, IQM = value.
    mlp = own[(own["policy"] == "mlp") & (own["k"] == 1)].iloc[0]
    assert (mlp["n_seeds"], mlp["success_rate_ci_low"], mlp["success_rate_ci_high"]) == (
        1,
        0.94,
        0.965,
    )
    mvp = own[(own["policy"] == "mvp") & (own["k"] == 1)].iloc[0]
    assert (mvp["success_rate_ci_low"], mvp["success_rate_ci_high"]) == (0.88, 0.92)
    assert mvp["success_rate_iqm"] == mvp["success_rate"] == 0.9
    # cnn_1_s0 on the 2-intruder test set is generalization, not cnn's own k = 2 result.
    cnn2 = own[(own["policy"] == "cnn") & (own["k"] == 2)].iloc[0]
    assert (cnn2["n_seeds"], cnn2["success_rate"]) == (1, 0.7)


def test_results_table_rows(study):
    table = results_table(load_test_metrics(study["metrics_dir"]))
    lines = table.splitlines()
    assert lines[2].startswith(
        "| `cnn` | 1 | 2 | 1000 | 0.955 ± 0.007 [0.950, 0.960] (IQM 0.955) | "
    )
    mlp = next(line for line in lines if line.startswith("| `mlp` | 1 |"))
    assert "| 0.953 [0.940, 0.965] | 0.970 [0.960, 0.980] |" in mlp
    assert "| `mvp` | 1 | – | 1000 | 0.900 [0.880, 0.920] | 0.985 [0.975, 0.992] |" in table
    order = [line.split("|")[1].strip() for line in lines[2:]]
    assert order == ["`cnn`", "`cnn`", "`mlp`", "`direct`", "`mvp`", "`mvp_turn`"]
    assert results_table(load_test_metrics(study["metrics_dir"] / "nowhere")).startswith("_Not run")


def test_tuning_table_says_how_many_trials_tpe_sampled_and_which_won():
    new = {"n_trials": 12, "n_enqueued": 2, "n_sampled": 10, "n_tpe": 6, "n_complete": 11}
    new |= {"n_pruned": 1, "best_trial": 9, "best_origin": "TPE", "best_value": 0.5}
    # A summary written before the sampler's counts were recorded: those cells are n/a.
    old = {"n_trials": 3, "n_complete": 3, "n_pruned": 0, "best_trial": 1, "best_value": 0.9}
    lines = tuning_table({"mlp": old, "cnn": new}).splitlines()
    assert lines[0].startswith("| Model | Trials | Enqueued | Sampled | By TPE | Complete |")
    assert lines[2].startswith("| `cnn` | 12 | 2 | 10 | 6 | 11 | 1 | 9 (TPE) | 0.5000 |")
    assert lines[3].startswith("| `mlp` | 3 | n/a | n/a | n/a | 3 | 0 | 1 | 0.9000 |")


# --- claims -----------------------------------------------------------------------------------


def test_crr_claim_episode_and_verdict(study):
    curves = load_training_curves(study["runs_dir"], WINDOW)
    tests = load_test_metrics(study["metrics_dir"])
    claim = decide("crr_converges", curves, tests, WINDOW)
    assert isinstance(claim, Claim)
    assert "converges at episode 39 (seeds: episode 30, episode 40)" in claim.measured
    assert "0.992" in claim.measured  # the test CRR, mean over seeds
    assert claim.verdict == "reproduced"
    assert "0.95" in claim.rule


def test_success_claims(study):
    curves = load_training_curves(study["runs_dir"], WINDOW)
    tests = load_test_metrics(study["metrics_dir"])
    speed = decide("success_speed", curves, tests, WINDOW)
    assert "converges at episode 34" in speed.measured
    assert speed.verdict == "reproduced"
    # cnn with 2 intruders never succeeds in training: not 100% everywhere ...
    converges = decide("success_converges", curves, tests, WINDOW)
    assert converges.verdict == "not reproduced"
    assert "before the ~2,000 episodes" in converges.measured
    # ... but with 1 intruder both the training tail (1.0) and the test rate (0.955) pass.
    one = decide(
        "success_converges",
        curves[curves["n_intruders"] == 1],
        tests[tests["n_intruders"] == 1],
        WINDOW,
    )
    assert one.verdict == "reproduced"
    # 1 intruder converges at 34, 2 intruders never: slower with more intruders.
    slower = decide("slower_with_more_intruders", curves, tests, WINDOW)
    assert slower.verdict == "reproduced"
    assert "2 intruders: never" in slower.measured


def _plateau(start: int, wins_per_ten: int, episodes: int) -> list[int]:
    """Return 0 up to episode ``start``, then ``wins_per_ten`` successes in every ten."""
    return [int(e > start and (e - start - 1) % 10 < wins_per_ten) for e in range(1, episodes + 1)]


@pytest.mark.parametrize(
    ("one", "two", "verdict"),
    [((500, 8), (1000, 7), "reproduced"), ((1000, 8), (500, 7), "not reproduced")],
)
def test_slower_claim_compares_at_a_common_level_when_none_converges(tmp_path, one, two, verdict):
    # Neither count reaches 0.95 within runs as long as the paper's curves. The rolling success
    # plateaus at 0.8 with 1 intruder and at 0.7 with 2, so the common level is 0.9 x 0.7 = 0.63
    # (the fraction is the claims file's), reached on the plateau's seventh episode.
    fraction = CLAIMS.spec("slower_with_more_intruders")["common_level"]
    episodes = CLAIMS.training_episodes + 10
    runs = tmp_path / "runs"
    for k, (start, wins) in ((1, one), (2, two)):
        success = _plateau(start, wins, episodes)
        _write_run(runs, "cnn", k, 0, success, success, 1.0)
    curves = load_training_curves(runs, WINDOW)
    claim = decide("slower_with_more_intruders", curves, pd.DataFrame(), WINDOW)
    assert "1 intruder: never; 2 intruders: never" in claim.measured
    lowest = min(one[1], two[1]) / 10  # the lower plateau's rolling success
    expected = f"common level {fraction * lowest:.3f} ({fraction:g} x the final {lowest:.3f}"
    assert expected in claim.measured
    # The window holds 7 successes (0.7 >= 0.63) first at the plateau's seventh episode, and
    # never fewer after it.
    first_k1, first_k2 = one[0] + 7, two[0] + 7
    assert f"1 intruder: episode {first_k1:,}; 2 intruders: episode {first_k2:,}." in (
        claim.measured
    )
    assert claim.verdict == verdict
    assert "fallback was added after" in claim.rule
    # The other fractions of the claims file are shown, and here (both plateaus ramp up alike)
    # every one of them orders the counts as the chosen one does.
    fractions = CLAIMS.spec("slower_with_more_intruders")["sensitivity"]
    assert "Other fractions, for sensitivity (episodes with 1, 2 intruders)" in claim.measured
    for other in fractions:
        assert f"{other:g} x: {verdict} (" in claim.measured, other


def test_slower_claim_without_convergence_is_not_tested_in_short_runs_or_without_a_level(
    tmp_path,
):
    runs = tmp_path / "runs"
    for k, start in ((1, 5), (2, 20)):
        success = _plateau(start, 8, EPISODES)
        _write_run(runs, "cnn", k, 0, success, success, 1.0)
    short = load_training_curves(runs, WINDOW)
    claim = decide("slower_with_more_intruders", short, pd.DataFrame(), WINDOW)
    assert claim.verdict == "not tested"
    assert "common level" not in claim.measured
    # Long enough, but a claims file without the fallback keeps the strict rule.
    long = short.assign(episode=short["episode"] * 40)
    data = yaml.safe_load((Path(__file__).parents[1] / "src/cdr/claims.yaml").read_text())
    spec = next(c for c in data["claims"] if c["id"] == "slower_with_more_intruders")
    del spec["common_level"]
    path = tmp_path / "claims.yaml"
    path.write_text(yaml.safe_dump(data))
    strict = decide("slower_with_more_intruders", long, pd.DataFrame(), WINDOW, load_claims(path))
    assert strict.verdict == "not tested" and "common level" not in strict.rule
    assert decide("slower_with_more_intruders", long, pd.DataFrame(), WINDOW).verdict == (
        "reproduced"
    )


def test_cnn_vs_mlp_claim_needs_the_papers_ordering(study):
    tests = load_test_metrics(study["metrics_dir"])
    claim = decide("cnn_vs_mlp", pd.DataFrame(), tests, WINDOW)
    # Overlapping with 1 intruder where the paper has cnn ahead.
    assert "not distinguishable (paper: better)" in claim.measured
    assert claim.verdict == "not reproduced"
    raised = tests.copy()
    mlp = raised["policy"] == "mlp"
    raised.loc[mlp, ["success_rate", "success_rate_ci_low", "success_rate_ci_high"]] = [
        0.8,
        0.78,
        0.82,
    ]
    assert decide("cnn_vs_mlp", pd.DataFrame(), raised, WINDOW).verdict == "reproduced"


def test_timing_claim_is_not_tested_when_runs_end_too_early(study):
    curves = load_training_curves(study["runs_dir"], WINDOW)
    failing = curves.assign(success_rate=0.5, crr=0.5)
    # Never converged, but the runs (60 episodes) end long before 1.5 x 1000 episodes.
    claim = decide("success_speed", failing, pd.DataFrame(), WINDOW)
    assert claim.verdict == "not tested"
    assert "converges at never" not in claim.measured and "never" in claim.measured
    # Runs of 2000 episodes that never converge do refute the claim.
    long = failing.assign(episode=failing["episode"] * 40)
    assert decide("success_speed", long, pd.DataFrame(), WINDOW).verdict == "not reproduced"


def test_fewer_turns_claim(tmp_path):
    metrics = tmp_path / "metrics"
    ok = (0.9, 0.88, 0.92)
    _test_json(metrics, "cnn_2_s0", 2, ok, ok, turns=(2.0, 1.8, 2.2))
    _test_json(metrics, "mlp_2_s0", 2, ok, ok, turns=(3.0, 2.8, 3.2))
    _test_json(metrics, "cnn_3_s0", 3, ok, ok, turns=(3.0, 2.8, 3.2))
    _test_json(metrics, "mlp_3_s0", 3, ok, ok, turns=(3.1, 2.9, 3.3))
    claim = decide("fewer_turns", pd.DataFrame(), load_test_metrics(metrics), WINDOW)
    assert "2 intruders: cnn 2.00 [1.80, 2.20] vs mlp 3.00 [2.80, 3.20]: fewer turns" in (
        claim.measured
    )
    assert claim.verdict == "reproduced"


def test_claims_file_holds_the_papers_numbers():
    # The paper's numbers, as the paper states them (section 5, figures 3-5).
    assert (CLAIMS.converged, CLAIMS.episode_tolerance, CLAIMS.training_episodes) == (
        0.95,
        1.5,
        2000,
    )
    assert CLAIMS.spec("success_speed")["episodes"] == 1000
    assert CLAIMS.spec("crr_converges")["episodes"] == 1500
    assert CLAIMS.spec("cnn_vs_mlp")["expected"] == {
        1: "better",
        2: "better",
        3: "not distinguishable",
        4: "worse",
    }
    with pytest.raises(KeyError, match="no claim 'nope'"):
        CLAIMS.spec("nope")


def test_no_number_of_the_paper_is_typed_in_the_report_code():
    source = "\n".join(
        p.read_text() for p in (Path(__file__).parents[1] / "src/cdr/study/report").glob("*.py")
    )
    for number in ("0.95", "1.5", "1000", "1,000", "1500", "1,500", "2000", "2,000"):
        # As a number of its own, not inside another one (0.953 in a docstring's example).
        assert not re.search(rf"(?<![\d.,]){re.escape(number)}(?!\d|[.,]\d)", source), number


def test_verdicts_follow_the_claims_file(study, tmp_path):
    curves = load_training_curves(study["runs_dir"], WINDOW)
    tests = load_test_metrics(study["metrics_dir"])
    data = yaml.safe_load((Path(__file__).parents[1] / "src/cdr/claims.yaml").read_text())
    # cnn with 1 intruder converges at episode 34 (see `study`): within 1.5 x 30 but not 1.5 x 20.
    spec = next(c for c in data["claims"] if c["id"] == "success_speed")
    spec["episodes"] = 20
    data["thresholds"]["converged"] = 0.9
    path = tmp_path / "claims.yaml"
    path.write_text(yaml.safe_dump(data))
    claims = load_claims(path)
    claim = decide("success_speed", curves, tests, WINDOW, claims)
    assert claim.statement.startswith("With one intruder the model converges")
    assert "at about 20 episodes" in claim.statement and "~20 episodes" in claim.title
    assert "stays >= 0.90" in claim.rule and "by episode 30 (1.5 x the paper's 20)" in claim.rule
    assert claim.verdict == "not reproduced"
    spec["rule"] = "guess"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ValueError, match=r"claims\.2: Input tag 'guess' found using 'rule'"):
        load_claims(path)


def test_a_misspelt_or_missing_claims_key_is_refused_by_name(tmp_path):
    data = yaml.safe_load((SRC_CLAIMS).read_text())
    timing = next(c for c in data["claims"] if c["rule"] == "timing")
    timing["epsiodes"] = timing.pop("episodes")  # a typo: refused when the file is read
    path = tmp_path / "claims.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ValueError, match=r"claims\.1\.timing\.epsiodes") as typo:
        load_claims(path)
    assert "claims.1.timing.episodes" in str(typo.value)  # ... and the key it lacks, by name
    data["thresholds"]["converged"] = 1.5
    del data["claims"][1]
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ValueError, match=r"thresholds\.converged"):
        load_claims(path)


def test_claims_without_inputs_are_not_tested(tmp_path):
    curves = load_training_curves(tmp_path / "no_runs", WINDOW)
    tests = load_test_metrics(tmp_path / "no_metrics")
    for spec in CLAIMS.claims:
        assert decide(spec["id"], curves, tests, WINDOW).verdict == "not tested", spec["id"]


# --- the written report -----------------------------------------------------------------------


def test_the_budget_is_written_in_the_unit_it_was_set_in():
    from cdr.common.config import TrainConfig
    from cdr.study.report.render import _budget_text

    assert _budget_text(TrainConfig(timesteps=1000)) == (
        "1,000 environment steps (decisions) per run"
    )
    assert _budget_text(TrainConfig(episodes=2300)) == "2,300 episodes per run"
    per_model = TrainConfig(episodes={"cnn": 500, "mlp": 1800})
    assert _budget_text(per_model) == "500 (cnn), 1,800 (mlp) episodes per run"


def test_report_header_and_sections(report):
    assert report.startswith("# Reproduction report")
    assert "| Profile | `default` |" in report
    assert "| Seeds | 0, 1 |" in report
    assert "| Training budget | 1,000 environment steps (decisions) per run |" in report
    assert "| Training runs finished | 5 of 8 in the matrix |" in report
    assert "| Total training time | 0 h 25 min (1,500 s) |" in report
    assert "`mlp_2_s0`" in report  # in the list of runs not run
    assert "numpy " in report  # package versions
    for heading in (
        "## What was run",
        "## Results on the test sets",
        "## Learned agents against the MVP baselines",
        "## Generalization across intruder counts",
        "## Hyperparameters",
        "## The paper's claims",
        "## Figures",
        "## How to regenerate",
    ):
        assert heading in report
    assert "Every number in this file comes from the pipeline" in report


def test_footer_names_the_pipeline_that_made_the_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "dvc.yaml").write_text("stages: {}\n")
    (tmp_path / "studies" / "paper").mkdir(parents=True)
    (tmp_path / "studies" / "paper" / "dvc.yaml").write_text("stages: {}\n")
    assert pipeline_of("runs") == Path("dvc.yaml")
    study = pipeline_of("studies/paper/runs/table1")
    assert study == Path("studies/paper/dvc.yaml")
    assert pipeline_of(tmp_path / "studies" / "paper" / "runs" / "tuned") == (
        tmp_path / "studies" / "paper" / "dvc.yaml"
    )

    inputs = {"Training runs": "runs"}
    default = footer_section(inputs, "default", Path("dvc.yaml"))
    assert "`make repro` (sets up the environment, then runs `dvc repro`)" in default
    assert footer_section(inputs, "default", None) == default
    paper = footer_section(inputs, "paper", study)
    assert "`make setup`, then `dvc repro studies/paper/dvc.yaml`" in paper
    assert "`make repro` runs the default pipeline, not this one" in paper
    absolute = footer_section(inputs, "paper", tmp_path / "studies" / "paper" / "dvc.yaml")
    assert absolute == paper
    assert "profile `paper`" in paper
    assert "- Training runs: `runs`" in paper


def test_report_verdicts_against_mvp(report):
    sentence = next(s for s in report.splitlines() if s.startswith("- With 1 intruder, `cnn`"))
    assert (
        "is **better than** `mvp` on success rate (0.955 [0.950, 0.960] vs 0.900 [0.880, 0.920])"
        in sentence
    )
    assert "and **not distinguishable from** `mvp` on CRR" in sentence
    worse = next(s for s in report.splitlines() if "`mvp_turn` on success rate" in s)
    assert "`cnn` is **worse than** `mvp_turn` on success rate" in worse


def test_report_generalization_and_hyperparameters(report):
    assert "| trained on 1 | **0.955 ± 0.007** | 0.800 |" in report
    assert "| trained on 2 | – | **0.700** |" in report
    assert "| `learning_rate` (α, learning rate) | 0.025 | 0.025 | 0.001 | 0.0005 |" in report
    assert "| `n_steps` | – | 1 | 3 | – |" in report
    assert "| `cnn` | 4 | 2 | 2 | 1 | 3 | 1 | 1 (enqueued #1) | 0.9510 | 0.2900 | 120 |" in report
    assert "`cnn`'s Table 1 trial ran with `batch_size` 32 -> 64" in report
    assert "| Reward | proximity " in report
    assert "| MLP-DQN observation | x-y positions of the ownship, target and intruders" in report


def test_report_figure_links_point_to_existing_files(report, study):
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", report)
    assert links == ["figures/figure3_success_rate.png"]
    base = study["out"].parent
    assert all((base / link).is_file() for link in links)
    assert "(paper Fig. 3)" in report
    assert "figure4_crr.png" not in report and "notes.txt" not in report


def test_report_is_deterministic(study):
    first = build_report(_params(), **study).read_bytes()
    second = build_report(_params(), **study).read_bytes()
    assert first == second


def test_report_with_no_inputs_says_not_run(tmp_path):
    missing = tmp_path / "nothing"
    out = build_report(
        _params(),
        runs_dir=missing / "runs",
        metrics_dir=missing / "metrics",
        figures_dir=missing / "figures",
        tuned_path=missing / "tuned.yaml",
        tune_dir=missing / "tune",
        out=tmp_path / "reports" / "README.md",
        profile="smoke",
    )
    text = out.read_text()
    assert "| Profile | `smoke` |" in text
    assert "Not run (no summary.json found)" in text
    assert "_Not run: no test metrics._" in text
    assert "_Not run: no tuned parameters._" in text
    assert "_Not run: no tuning summaries._" in text
    assert "_Not run: no figures" in text
    assert "**not tested**" in text
    assert "reproduced**" not in text.replace("not reproduced", "")
    # Table 1 is always there: it comes from AgentConfig's defaults.
    assert "| `gamma` (γ, discount factor) | 0.95 | 0.95 |" in text


def test_provenance_names_the_code_commit_not_the_results_commit(tmp_path: Path):
    # Committing the results of a run must not change the commit its report names: the report
    # rebuilt from a clone of the results commit is then byte for byte the committed one.
    def git(*args: str) -> str:
        done = subprocess.run(
            ["git", "-c", "user.name=t", "-c", "user.email=t@example.org", *args],
            cwd=tmp_path,
            check=True,
            capture_output=True,
            text=True,
        )
        return done.stdout.strip()

    git("init", "-q")
    (tmp_path / "src").mkdir()
    (tmp_path / "src" / "code.py").write_text("x = 1\n")
    git("add", "-A")
    git("commit", "-qm", "code")
    code = git("rev-parse", "HEAD")
    (tmp_path / "reports").mkdir()
    (tmp_path / "reports" / "README.md").write_text("results\n")
    git("add", "-A")
    git("commit", "-qm", "results")
    assert git("rev-parse", "HEAD") != code
    assert provenance(tmp_path / "reports")["git.commit"] == code
    (tmp_path / "params.yaml").write_text("profile: x\n")
    git("add", "-A")
    git("commit", "-qm", "params")
    assert provenance(tmp_path)["git.commit"] == git("rev-parse", "HEAD")


# --- verdict stability (issue 23) ---------------------------------------------------------------


def test_a_verdict_that_one_seed_decides_is_marked_fragile(tmp_path):
    runs, metrics = tmp_path / "runs", tmp_path / "metrics"
    for seed in (0, 1, 2):
        _write_run(runs, "cnn", 1, seed, _steps(5), _steps(5), 10.0)
    # Seed 1 is far below the others: with it, cnn and mvp overlap; without it, cnn is above.
    _test_json(metrics, "cnn_1_s0", 1, (0.950, 0.940, 0.960), (0.99, 0.98, 1.0))
    _test_json(metrics, "cnn_1_s1", 1, (0.700, 0.680, 0.720), (0.99, 0.98, 1.0))
    _test_json(metrics, "cnn_1_s2", 1, (0.955, 0.945, 0.965), (0.99, 0.98, 1.0))
    _test_json(metrics, "mvp", 1, (0.900, 0.890, 0.910), (0.99, 0.98, 1.0))
    params = _params().model_copy(deep=True)
    params.train.seeds = [0, 1, 2]
    out = build_report(
        params,
        runs,
        metrics,
        tmp_path / "f",
        tmp_path / "t.yaml",
        tmp_path / "t",
        tmp_path / "R.md",
    ).read_text()
    sentence = next(s for s in out.splitlines() if s.startswith("- With 1 intruder, `cnn`"))
    assert "**not distinguishable from** `mvp` on success rate" in sentence
    assert "(**fragile**: without seed 1: better)" in sentence
    # CRR is the same for every seed: leaving any out keeps the verdict, so no mark.
    assert sentence.count("fragile") == 1
    assert "Without any one seed" in out
    assert "with each of the seeds (0, 1, 2) left out in turn" in out


def test_stability_flips_and_texts():
    from cdr.study.report import stability

    verdicts = {"a": "reproduced", "b": "not reproduced"}
    same = stability.flips(verdicts, lambda seed: dict(verdicts), [0, 1, 2])
    assert same == {}
    changed = stability.flips(
        verdicts, lambda seed: {"a": "reproduced" if seed else "not reproduced"}, [0, 1]
    )
    # Without seed 0, a changes; b has no counterpart without either seed: changed to None.
    assert changed == {"a": {0: "not reproduced"}, "b": {0: None, 1: None}}
    assert stability.stability_text("a", changed, [0, 1]) == (
        "**fragile** (without seed 0: not reproduced)"
    )
    assert stability.stability_text("c", changed, [0, 1]) == stability.STABLE
    assert stability.stability_text("a", changed, [0]) == stability.NOT_ASSESSED
    assert stability.changes_text({2: True, 1: False}) == "without seed 1: no; without seed 2: yes"
