"""Seed aggregates: mean and IQM over seeds with rliable's stratified bootstrap intervals."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cdr.outputs import aggregates
from cdr.outputs.aggregates import seed_aggregate


def test_three_seeds_by_hand():
    agg = seed_aggregate([0.8, 0.9, 1.0])
    assert agg.n_seeds == 3
    assert agg.mean == pytest.approx(0.9)
    # IQM = scipy's trim_mean(0.25) drops floor(3 / 4) = 0 values at each end: the mean.
    assert agg.iqm == pytest.approx(0.9)
    # A resample of three copies of 0.8 has probability 1/27 ~ 3.7% > 2.5%, so the 2.5th
    # percentile of the resampled means is 0.8; likewise 1.0 for the 97.5th.
    assert (agg.mean_low, agg.mean_high) == pytest.approx((0.8, 1.0))
    assert (agg.iqm_low, agg.iqm_high) == pytest.approx((0.8, 1.0))


def test_two_seeds_interval_is_the_two_values():
    # Resampled means of (0.95, 0.96): 0.95 (1/4), 0.955 (1/2), 0.96 (1/4).
    agg = seed_aggregate([0.95, 0.96])
    assert agg.mean == pytest.approx(0.955)
    assert (agg.mean_low, agg.mean_high) == pytest.approx((0.95, 0.96))


def test_iqm_of_four_seeds_is_the_mean_of_the_middle_two():
    agg = seed_aggregate([0.0, 0.5, 0.7, 1.0])
    assert agg.mean == pytest.approx(0.55)
    assert agg.iqm == pytest.approx(0.6)
    assert 0.0 <= agg.mean_low < 0.55 < agg.mean_high <= 1.0


def test_deterministic_for_a_seed_and_leaves_global_state_alone():
    values = [0.1, 0.4, 0.45, 0.8, 0.9]
    # rliable draws from NumPy's global state: the call seeds it, then restores it.
    before = np.random.get_state()[1].copy()  # noqa: NPY002
    a = seed_aggregate(values, reps=500, seed=7)
    assert (np.random.get_state()[1] == before).all()  # noqa: NPY002
    aggregates._bootstrap.cache_clear()  # recompute, not recall
    assert seed_aggregate(values, reps=500, seed=7) == a
    b = seed_aggregate(values, reps=500, seed=8)
    assert (b.mean_low, b.mean_high) != (a.mean_low, a.mean_high)


def test_one_seed_gives_the_runs_own_interval():
    agg = seed_aggregate([0.7], own_interval=(0.65, 0.74))
    assert (agg.mean, agg.mean_low, agg.mean_high) == (0.7, 0.65, 0.74)
    assert (agg.iqm, agg.iqm_low, agg.iqm_high) == (0.7, 0.65, 0.74)
    assert math.isnan(seed_aggregate([0.7]).mean_low)


def test_equal_values_give_a_zero_width_interval():
    agg = seed_aggregate([0.5, 0.5, 0.5])
    assert (agg.mean_low, agg.mean, agg.mean_high) == pytest.approx((0.5, 0.5, 0.5))


def test_nan_seeds_are_left_out():
    agg = seed_aggregate([math.nan, 0.4, 0.6])
    assert (agg.n_seeds, agg.mean) == (2, pytest.approx(0.5))
    assert math.isnan(seed_aggregate([math.nan]).mean)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=2, max_size=6))
def test_intervals_lie_within_the_values_and_hold_the_estimates(values):
    agg = seed_aggregate(values, reps=200)
    lo, hi = min(values) - 1e-12, max(values) + 1e-12
    assert lo <= agg.mean_low <= agg.mean + 1e-12 and agg.mean - 1e-12 <= agg.mean_high <= hi
    assert lo <= agg.iqm_low <= agg.iqm + 1e-12 and agg.iqm - 1e-12 <= agg.iqm_high <= hi
