"""The rolling success rate and conflict resolution rate (CRR) of training: the one definition.

The training callback (:class:`cdr.agents.callbacks.EpisodeRecorder`), the results layer
(:mod:`cdr.outputs.results`), the figures and the report all compute the rates here. Pure numpy, so
that
every step of the pipeline can import it.

Definition, at episode ``i`` (1-based) with a window of ``w`` episodes:

* **success rate**: the fraction of successful episodes among episodes ``i - w + 1 .. i``;
* **CRR**: the sum of resolved nominal conflicts over the same episodes divided by the sum of
  their nominal conflicts (a ratio of sums, as the test CRR of :mod:`cdr.learn.evaluation`); NaN
  when
  the window holds no nominal conflict.

Both are NaN before the window is full (``i < w``). A partial window would average the first
few episodes, so that one lucky first episode reads as a rate of 100%; the report's convergence
claims ("the rate stays >= 0.95") must not be decided on so few episodes. The figures used
partial windows until this module existed; the report always waited for a full one.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def check_window(window: int) -> int:
    """Return ``window`` if it is a positive whole number of episodes, else raise ValueError."""
    if isinstance(window, bool) or not isinstance(window, int | np.integer) or window < 1:
        raise ValueError(f"window must be a positive number of episodes, got {window!r}")
    return int(window)


def _window_sums(values: Sequence[float] | np.ndarray, window: int) -> np.ndarray:
    """Return the sum of each full window of ``values`` ending at each index; NaN before."""
    x = np.asarray(values, dtype=np.float64)
    out = np.full(x.shape, np.nan)
    if x.size >= window:
        # Cumulative sums of whole counts are exact in float64, so no rounding error creeps in.
        total = np.concatenate(([0.0], np.cumsum(x)))
        out[window - 1 :] = total[window:] - total[:-window]
    return out


def rolling_success_rate(success: Sequence[float] | np.ndarray, window: int) -> np.ndarray:
    """Return the success rate over the last ``window`` episodes at every episode (NaN before).

    ``success`` holds each episode's outcome (1 success, 0 otherwise), in episode order.
    """
    window = check_window(window)
    return _window_sums(success, window) / window


def rolling_crr(
    resolved: Sequence[float] | np.ndarray, nominal: Sequence[float] | np.ndarray, window: int
) -> np.ndarray:
    """Return the CRR over the last ``window`` episodes at every episode (a ratio of sums).

    NaN before the window is full and where the window holds no nominal conflict.
    """
    window = check_window(window)
    if len(resolved) != len(nominal):
        raise ValueError(
            f"resolved ({len(resolved)} episodes) and nominal ({len(nominal)}) differ in length"
        )
    num, den = _window_sums(resolved, window), _window_sums(nominal, window)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)


def last_success_rate(success: Sequence[float] | np.ndarray, window: int) -> float:
    """Return the rolling success rate at the latest episode of ``success`` (NaN if too few)."""
    rates = rolling_success_rate(success, window)
    return float(rates[-1]) if rates.size else float("nan")


def last_crr(
    resolved: Sequence[float] | np.ndarray, nominal: Sequence[float] | np.ndarray, window: int
) -> float:
    """Return the rolling CRR at the latest episode (NaN if too few episodes or no conflict)."""
    rates = rolling_crr(resolved, nominal, window)
    return float(rates[-1]) if rates.size else float("nan")


def episodes_to_threshold(
    rate: Sequence[float] | np.ndarray, threshold: float, episodes: Sequence[int] | None = None
) -> int | None:
    """Return the first episode from which ``rate`` stays at or above ``threshold`` to the end.

    ``rate`` is a rolling rate per episode (NaN before its window is full, which counts as
    below); ``episodes`` numbers them (default 1, 2, ...). None if the last rate is below.
    """
    r = np.asarray(rate, dtype=np.float64)
    if r.size == 0:
        return None
    below = ~(r >= threshold)  # NaN is below
    if below[-1]:
        return None
    last_below = np.flatnonzero(below)
    first = int(last_below[-1]) + 1 if last_below.size else 0
    numbers = np.arange(1, r.size + 1) if episodes is None else np.asarray(episodes)
    return int(numbers[first])
