"""Verdict stability: does each verdict hold when any one seed is left out?

A verdict that one seed decides is weaker than one that every subset of the seeds gives. For
each seed of a report's runs in turn, the same rules are applied to the runs without that seed
(:func:`without_seed`), and a verdict that any one left-out seed changes is *fragile*
(:func:`flips`). Every report marks its fragile verdicts (``reports/``, ``reports/paper*/``,
``reports/ablation/``, ``reports/readings/``). With a single seed there is nothing to leave
out, and the stability is not assessed.

Issue 23 asked for this after a fresh ``dvc repro`` of the default pipeline on another CPU kept
all six claim verdicts but flipped 4 of its 32 agent-against-baseline verdicts, each between
"not distinguishable" and a difference.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable, Mapping
from typing import Any, TypeVar

import pandas as pd

K = TypeVar("K", bound=Hashable)

#: Shown for a verdict that every left-out seed keeps.
STABLE = "holds"
#: Shown where a single seed leaves nothing to leave out.
NOT_ASSESSED = "one seed: not assessed"


def seeds_of(curves: pd.DataFrame, tests: pd.DataFrame) -> list[int]:
    """Return the training seeds among ``curves`` (column ``seed``) and ``tests``
    (``train_seed``; baselines have none), sorted."""
    seeds: set[int] = set()
    if not curves.empty and "seed" in curves:
        seeds |= {int(s) for s in curves["seed"].dropna()}
    if not tests.empty and "train_seed" in tests:
        seeds |= {int(s) for s in tests["train_seed"].dropna()}
    return sorted(seeds)


def without_seed(
    curves: pd.DataFrame, tests: pd.DataFrame, seed: int
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Return ``curves`` and ``tests`` without the runs of ``seed`` (baselines are kept)."""
    kept_curves = curves if curves.empty else curves[curves["seed"] != seed]
    kept_tests = tests if tests.empty else tests[tests["train_seed"] != seed]
    return kept_curves, kept_tests


def flips(
    verdicts: Mapping[K, Any], recompute: Callable[[int], Mapping[K, Any]], seeds: Iterable[int]
) -> dict[K, dict[int, Any]]:
    """Return, for each verdict that some left-out seed changes, ``{seed: verdict without it}``.

    ``verdicts`` are the verdicts on every seed; ``recompute(seed)`` gives them without
    ``seed``. A verdict that has no counterpart without the seed (its only run was that seed's)
    counts as changed, to ``None``.
    """
    out: dict[K, dict[int, Any]] = {}
    for seed in seeds:
        other = recompute(seed)
        for key, verdict in verdicts.items():
            if other.get(key) != verdict:
                out.setdefault(key, {})[seed] = other.get(key)
    return out


def assessed(seeds: Iterable[int]) -> bool:
    """Return whether there are seeds enough (two or more) to leave one out."""
    return len(set(seeds)) >= 2


def stability_text(key: Any, found: Mapping[Any, Mapping[int, Any]], seeds: Iterable[int]) -> str:
    """Return how the verdict ``key`` stands to leaving out one seed, for a table cell:
    ``holds``, ``**fragile** (without seed 2: not reproduced)`` or the one-seed note."""
    if not assessed(seeds):
        return NOT_ASSESSED
    changed = found.get(key)
    if not changed:
        return STABLE
    return f"**fragile** ({changes_text(changed)})"


def changes_text(changed: Mapping[int, Any]) -> str:
    """Return ``without seed 2: not reproduced; ...`` for one verdict's changes (a yes/no
    verdict reads yes or no; one with no counterpart, no verdict)."""
    return "; ".join(
        f"without seed {seed}: {_word(verdict)}" for seed, verdict in sorted(changed.items())
    )


def _word(verdict: Any) -> str:
    if verdict is None:
        return "no verdict"
    if isinstance(verdict, bool):
        return "yes" if verdict else "no"
    return str(verdict)


def rule_text(seeds: Iterable[int]) -> str:
    """Return the sentence that says how stability is judged, for a report."""
    seeds = sorted(set(seeds))
    if not assessed(seeds):
        return (
            "Stability: with one seed there is no seed to leave out, so no verdict is marked "
            "stable or fragile."
        )
    return (
        f"Stability: every verdict is recomputed by the same rule with each of the seeds "
        f"({', '.join(map(str, seeds))}) left out in turn; **fragile** marks a verdict that "
        "leaving out any one seed changes, with the verdict without it."
    )
