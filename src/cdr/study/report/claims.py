"""Deciding: the paper's claims, read from ``cdr/claims.yaml``, checked against the results.

The claims file holds every claim's text, the paper's numbers and the thresholds; this module
holds only the rules that turn the study's results into verdicts, one function per kind of rule
(the ``rule`` field of a claim):

| ``rule``     | Function           | Reproduced when                                            |
|--------------|--------------------|------------------------------------------------------------|
| `final_rate` | :func:`final_rate` | final training success and test success >= `converged`,     |
|              |                    | for every intruder count trained                           |
| `timing`     | :func:`timing`     | the seed-mean rolling rate converges by `episode_tolerance` |
|              |                    | x the paper's episodes (and the test rate >= `converged`)  |
| `ordering`   | :func:`ordering`   | convergence does not come sooner with more intruders       |
|              |                    | (or, where none converges, reaching a common level)        |
| `comparison` | :func:`comparison` | cnn vs mlp intervals give the paper's ordering per count   |

How results are aggregated and compared (also used by the report's other sections):

* A learned agent's *own* test set has as many intruders as it was trained on. Over the seeds of
  one (model, intruder count): the mean and the interquartile mean, each with a 95% stratified
  bootstrap interval over seeds (rliable 1.2.0; Agarwal et al. 2021; :mod:`cdr.outputs.aggregates`),
  and the standard deviation. The rules compare the interval of the mean; a baseline (one
  evaluation) brings its own episode-bootstrap interval
  (:func:`own_test_results`).
* Two intervals: **better** if the first lies entirely above the second, **worse** if entirely
  below, otherwise **not distinguishable** (:func:`compare_intervals`).
* A training curve is the rolling rate of :mod:`cdr.common.rates`, averaged over seeds on the
episodes
  every seed reached (:func:`seed_mean_curve`).
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import pandas as pd
import yaml
from pydantic import Field, NonNegativeInt, PositiveInt, model_validator

from cdr.common.config import ConfigError, StrictModel, validate
from cdr.common.names import BASELINES, BASELINES_ERRATUM, STATISTICS, Model
from cdr.common.rates import episodes_to_threshold, last_success_rate
from cdr.outputs import aggregates
from cdr.outputs.aggregates import own_test_results
from cdr.study.report.text import fmt, intruders, ints, not_run, row_text

Verdict = Literal["reproduced", "not reproduced", "not tested"]
Comparison = Literal["better", "worse", "not distinguishable"]
#: The claims file shipped with the package.
CLAIMS_FILE = "claims.yaml"


@dataclass(frozen=True)
class Claims:
    """The contents of the claims file: the paper's numbers, thresholds and claims."""

    training_episodes: int
    """Length of the paper's training curves (episodes)."""
    intruders: tuple[int, ...]
    """Intruder counts of the paper's scenarios."""
    converged: float
    """A rate at or above this has converged to 100%."""
    episode_tolerance: float
    """A timing claim holds when met by this many times the paper's episodes."""
    rounding: float
    """A rate within this of a threshold counts as reaching it."""
    reference_baselines: tuple[str, ...]
    """Baselines the learned agents are compared with."""
    claims: tuple[Mapping[str, Any], ...]
    """One mapping per claim, in the report's order (``id``, ``rule``, ``title``, ...)."""

    def spec(self, claim_id: str) -> Mapping[str, Any]:
        """Return the claim ``claim_id``; KeyError naming the known ones if there is none."""
        for spec in self.claims:
            if spec["id"] == claim_id:
                return spec
        known = ", ".join(s["id"] for s in self.claims)
        raise KeyError(f"no claim {claim_id!r} in the claims file; known: {known}")


def load_claims(path: str | Path | None = None) -> Claims:
    """Return the claims file at ``path`` (default: ``claims.yaml`` shipped with ``cdr``).

    Raises ValueError naming the file and the key when a key is missing or a rule is unknown.
    """
    if path is None:
        return _packaged_claims()
    return _parse_claims(Path(path).read_text(), str(path))


@functools.cache
def _packaged_claims() -> Claims:
    text = resources.files("cdr").joinpath(CLAIMS_FILE).read_text()
    return _parse_claims(text, f"cdr/{CLAIMS_FILE}")


class _ClaimSpec(StrictModel):
    """The fields every claim has."""

    id: str = Field(description="The claim's name (unique).")
    title: str = Field(description="The report's heading; a format string of the claim's fields.")
    statement: str = Field(description="The claim, quoted or closely paraphrased, with where.")


class FinalRateSpec(_ClaimSpec):
    """A claim that the final training success rate converges (:func:`final_rate`)."""

    rule: Literal["final_rate"]
    model: Model


class TimingSpec(_ClaimSpec):
    """A claim that a rate converges by an episode count (:func:`timing`)."""

    rule: Literal["timing"]
    model: Model
    intruders: PositiveInt
    rate: Literal["success_rate", "crr"]
    rate_name: str
    episodes: PositiveInt = Field(description="The paper's episode count.")
    also_test: bool = Field(description="Whether the test set's rate is shown as well.")


class OrderingSpec(_ClaimSpec):
    """A claim that learning is slower with more intruders (:func:`ordering`)."""

    rule: Literal["ordering"]
    model: Model
    common_level: float | None = Field(None, gt=0, le=1, description="The fallback's fraction.")
    sensitivity: list[Annotated[float, Field(gt=0, le=1)]] = Field(default_factory=list)


class ComparisonSpec(_ClaimSpec):
    """A claim that one model does better than another per intruder count (:func:`comparison`)."""

    rule: Literal["comparison"]
    models: tuple[Model, Model]
    statistic: Literal[STATISTICS]  # type: ignore[valid-type]
    higher_is_better: bool
    digits: NonNegativeInt
    expected: dict[PositiveInt, Comparison] = Field(min_length=1)
    rule_text: str
    wording: dict[Comparison, str] = Field(default_factory=dict)


class _Paper(StrictModel):
    training_episodes: PositiveInt
    intruders: list[PositiveInt] = Field(min_length=1)


class _Thresholds(StrictModel):
    converged: float = Field(gt=0, le=1)
    episode_tolerance: float = Field(gt=0)
    rounding: float = Field(ge=0)


class ClaimsFile(StrictModel):
    """The schema of the claims file: validated as params.yaml is, so that a misspelt or
    missing key is refused by name when the file is read, not met in the middle of a report."""

    paper: _Paper
    thresholds: _Thresholds
    reference_baselines: list[Literal[BASELINES + BASELINES_ERRATUM]] = Field(  # type: ignore[valid-type]
        min_length=1
    )
    claims: list[
        Annotated[
            FinalRateSpec | TimingSpec | OrderingSpec | ComparisonSpec, Field(discriminator="rule")
        ]
    ]

    @model_validator(mode="after")
    def _unique_ids(self) -> ClaimsFile:
        ids = [c.id for c in self.claims]
        repeated = sorted({i for i in ids if ids.count(i) > 1})
        if repeated:
            raise ValueError(f"claim ids must be unique; repeated: {repeated}")
        return self


def _parse_claims(text: str, where: str) -> Claims:
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ValueError(f"{where}: not YAML ({err})") from None
    try:
        parsed = validate(ClaimsFile, data, source=where)
    except ConfigError as err:
        raise ValueError(str(err)) from None
    return Claims(
        training_episodes=parsed.paper.training_episodes,
        intruders=tuple(parsed.paper.intruders),
        converged=parsed.thresholds.converged,
        episode_tolerance=parsed.thresholds.episode_tolerance,
        rounding=parsed.thresholds.rounding,
        reference_baselines=tuple(parsed.reference_baselines),
        # The rules read each claim as the mapping the file wrote (exclude_unset: no key is
        # added that the file lacks), validated.
        claims=tuple(c.model_dump(exclude_unset=True) for c in parsed.claims),
    )


@dataclass(frozen=True)
class Claim:
    """One claim of the paper next to what this study measured."""

    statement: str
    """The claim, quoted or closely paraphrased, with where the paper makes it."""
    measured: str
    """What this study measured, with the numbers."""
    verdict: Verdict
    """``reproduced``, ``not reproduced`` or ``not tested``."""
    rule: str
    """How the verdict follows from the measurement."""
    title: str = ""
    """A few words naming the claim (the report's heading)."""


# --------------------------------------------------------------------------------------------
# Aggregation and comparison
# --------------------------------------------------------------------------------------------


def compare_intervals(
    a: tuple[float, float], b: tuple[float, float], higher_is_better: bool = True
) -> Comparison:
    """Return how interval ``a`` stands to interval ``b``.

    ``better`` if ``a`` lies entirely on the better side of ``b`` (above it, or below it when
    ``higher_is_better`` is False), ``worse`` if entirely on the other side, otherwise (also
    when a bound is NaN) ``not distinguishable``.
    """
    (a_low, a_high), (b_low, b_high) = a, b
    if not higher_is_better:
        (a_low, a_high), (b_low, b_high) = (-a_high, -a_low), (-b_high, -b_low)
    if a_low > b_high:
        return "better"
    if a_high < b_low:
        return "worse"
    return "not distinguishable"


def interval(row: Mapping[str, Any], stat: str) -> tuple[float, float]:
    """Return ``(stat_ci_low, stat_ci_high)`` of a row."""
    return float(row[f"{stat}_ci_low"]), float(row[f"{stat}_ci_high"])


def lookup(own: pd.DataFrame, policy: str, k: int) -> pd.Series | None:
    """Return the row of :func:`own_test_results` for ``policy`` on ``k`` intruders, or None."""
    hit = own[(own["policy"] == policy) & (own["k"] == k)]
    return None if hit.empty else hit.iloc[0]


def seed_mean_curve(curves: pd.DataFrame, model: str, n_intruders: int) -> pd.DataFrame:
    """Return ``episode, success_rate, crr, n_seeds``: the rolling curves of ``model`` with
    ``n_intruders`` averaged over seeds (:func:`cdr.outputs.aggregates.seed_mean_curve`).

    Only episodes that every seed reached are kept, so each point averages all ``n_seeds`` runs.
    """
    sub = curves[(curves["model"] == model) & (curves["n_intruders"] == n_intruders)]
    columns = {v: aggregates.seed_mean_curve(sub, v) for v in ("success_rate", "crr")}
    return pd.DataFrame(
        {
            "episode": columns["success_rate"]["episode"].to_numpy(),
            **{v: band["mean"].to_numpy() for v, band in columns.items()},
            "n_seeds": sub["seed"].nunique(),
        }
    )


def convergence_episode(
    episodes: Sequence[int], rates: Sequence[float], threshold: float, rounding: float = 0.0
) -> int | None:
    """Return the first episode from which ``rates`` stay >= ``threshold`` to the end, or None.

    :func:`cdr.common.rates.episodes_to_threshold` with ``rounding``: a rate within ``rounding``
    below
    the threshold counts as reaching it (sums of rates carry rounding error).
    """
    return episodes_to_threshold(rates, threshold - rounding, episodes)


def final_training_success(curves: pd.DataFrame, window: int) -> pd.DataFrame:
    """Return ``model, n_intruders, seed, episodes, final_success``: success of the last window.

    ``final_success`` is the rolling success rate (:mod:`cdr.common.rates`, the one definition) at
    each run's last episode: the fraction of successes among its last ``window`` episodes, NaN
    for a run shorter than the window.
    """
    columns = ["model", "n_intruders", "seed", "episodes", "final_success"]
    if curves.empty:
        return pd.DataFrame(columns=columns)
    rows = []
    for (model, k, seed), run in curves.groupby(["model", "n_intruders", "seed"]):
        run = run.sort_values("episode")
        rows.append(
            {
                "model": model,
                "n_intruders": int(k),
                "seed": int(seed),
                "episodes": int(run["episode"].max()),
                "final_success": last_success_rate(run["success"].to_numpy(float), window),
            }
        )
    return pd.DataFrame(rows, columns=columns)


# --------------------------------------------------------------------------------------------
# Rules
# --------------------------------------------------------------------------------------------


def _episode_text(episode: int | None) -> str:
    return "never" if episode is None else f"episode {episode:,}"


def _converges_text(episode: int | None) -> str:
    return "never converges" if episode is None else f"converges at episode {episode:,}"


def _budget_note(last_episode: int, claims: Claims) -> str:
    if last_episode >= claims.training_episodes:
        return ""
    return (
        f" This study's runs end at episode {last_episode:,}, before the ~"
        f"{claims.training_episodes:,} episodes of the paper's training curves."
    )


def _seed_mean(values: pd.Series) -> str:
    return f"{fmt(values.mean())} (seeds: {', '.join(fmt(v) for v in values)})"


def _texts(spec: Mapping[str, Any]) -> tuple[str, str]:
    """Return the claim's statement and title, their fields filled from the claim."""
    fields = dict(spec)
    return spec["statement"].format(**fields), spec["title"].format(**fields)


def final_rate(
    spec: Mapping[str, Any],
    curves: pd.DataFrame,
    tests: pd.DataFrame,
    window: int,
    claims: Claims,
) -> Claim:
    """Return a claim that the final success rate converges to 100% at every intruder count."""
    statement, title = _texts(spec)
    model, threshold = spec["model"], claims.converged
    rule = (
        f"Reproduced if, for every intruder count trained, both the final training success "
        f"(successful episodes among each run's last {window}, mean over seeds) and the test "
        f"success rate (mean over seeds) are >= {threshold:.2f}."
    )
    final = final_training_success(curves, window)
    final = final[final["model"] == model]
    own = own_test_results(tests)
    own = own[own["policy"] == model]
    ks = sorted({*final["n_intruders"], *own["k"]})
    if not ks:
        what = not_run(f"no training curves or test metrics of `{model}`")
        return Claim(statement, what, "not tested", rule, title)
    parts, passed = [], True
    for k in ks:
        train = final.loc[final["n_intruders"] == k, "final_success"]
        test = own.loc[own["k"] == k, "success_rate"]
        train_text = _seed_mean(train) if not train.empty else "not run"
        test_text = fmt(test.iloc[0]) if not test.empty else "not run"
        parts.append(f"{intruders(k)}: training {train_text}, test {test_text}")
        for values in (train, test):
            if not values.empty and not values.mean() >= threshold - claims.rounding:
                passed = False
    untested = sorted(set(claims.intruders) - set(ks))
    measured = f"`{model}`: " + "; ".join(parts) + "."
    if untested:
        measured += f" Not run with {ints(untested)} intruders."
    if not final.empty:
        measured += _budget_note(int(final["episodes"].min()), claims)
    return Claim(statement, measured, "reproduced" if passed else "not reproduced", rule, title)


def _timing(
    curves: pd.DataFrame, model: str, k: int, column: str, paper_episodes: int, claims: Claims
) -> tuple[int | None, list[int | None], int, Verdict] | None:
    """Return (mean-curve episode, per-seed episodes, last common episode, verdict), or None."""
    mean = seed_mean_curve(curves, model, k)
    if mean.empty:
        return None
    threshold, rounding = claims.converged, claims.rounding
    episode = convergence_episode(mean["episode"], mean[column], threshold, rounding)
    sub = curves[(curves["model"] == model) & (curves["n_intruders"] == k)]
    per_seed = [
        convergence_episode(run["episode"], run[column], threshold, rounding)
        for _, run in sub.groupby("seed")
    ]
    last = int(mean["episode"].max())
    deadline = claims.episode_tolerance * paper_episodes
    if episode is not None:
        verdict: Verdict = "reproduced" if episode <= deadline else "not reproduced"
    else:
        verdict = "not reproduced" if last >= deadline else "not tested"
    return episode, per_seed, last, verdict


def timing(
    spec: Mapping[str, Any],
    curves: pd.DataFrame,
    tests: pd.DataFrame,
    window: int,
    claims: Claims,
) -> Claim:
    """Return a claim that a rolling rate converges after about ``spec['episodes']`` episodes.

    With ``also_test``, the test rate (mean over seeds) must also reach the threshold.
    """
    statement, title = _texts(spec)
    model, k, column, name = spec["model"], int(spec["intruders"]), spec["rate"], spec["rate_name"]
    paper, threshold = int(spec["episodes"]), claims.converged
    deadline = claims.episode_tolerance * paper
    rule = (
        f"The rolling {name} (last {window} episodes, mean over seeds) converges at the first "
        f"episode from which it stays >= {threshold:.2f} to the end of training. Reproduced if "
        f"that happens by episode {deadline:,.0f} ({claims.episode_tolerance:g} x the paper's "
        f"{paper:,}); not reproduced if later or never; not tested if the runs end "
        f"before episode {deadline:,.0f} without converging."
    )
    found = _timing(curves, model, k, column, paper, claims)
    runs = f"`{model}`, {intruders(k)}"
    if not spec.get("also_test"):
        if found is None:
            what = not_run(f"no training curves of {runs}")
            return Claim(statement, what, "not tested", rule, title)
        episode, per_seed, last, verdict = found
        measured = (
            f"{runs}: the rolling {name} {_converges_text(episode)} "
            f"(seeds: {', '.join(_episode_text(e) for e in per_seed)})."
            + _budget_note(last, claims)
        )
        return Claim(statement, measured, verdict, rule, title)
    rule += f" Where it was run, the test {name} (mean over seeds) must also be >= {threshold:.2f}."
    test = lookup(own_test_results(tests), model, k)
    test_text = "not run" if test is None else row_text(test, column)
    if found is None:
        measured = f"Training curves of `{model}` with {intruders(k)}: not run. "
        measured += f"Test {name}: {test_text}."
        return Claim(statement, measured, "not tested", rule, title)
    episode, per_seed, last, verdict = found
    if verdict == "reproduced" and test is not None:
        if not test[column] >= threshold - claims.rounding:
            verdict = "not reproduced"
    measured = (
        f"{runs}: the rolling {name} {_converges_text(episode)} "
        f"(seeds: {', '.join(_episode_text(e) for e in per_seed)}); test {name} {test_text}."
        + _budget_note(last, claims)
    )
    return Claim(statement, measured, verdict, rule, title)


def ordering(
    spec: Mapping[str, Any],
    curves: pd.DataFrame,
    tests: pd.DataFrame,
    window: int,
    claims: Claims,
) -> Claim:
    """Return a claim that the success rate converges later with more intruders.

    Where no count converges and the claim has a ``common_level`` fraction, the counts are
    compared instead at that fraction of the lowest final rolling success, once the runs reach
    the paper's training episodes (:func:`_common_level`).
    """
    statement, title = _texts(spec)
    model, threshold = spec["model"], claims.converged
    fraction = spec.get("common_level")
    rule = (
        f"Per intruder count, the episode from which the rolling success rate (last {window} "
        f"episodes, mean over seeds) stays >= {threshold:.2f}. Reproduced if it does not "
        "decrease as the count grows (a count that never converges is the slowest) and at "
        "least one count converges; not tested with fewer than two counts"
    )
    if fraction is None:
        rule += " or none converging."
    else:
        rule += (
            f". If none converges and the runs reach the paper's {claims.training_episodes:,} "
            f"episodes, the same comparison at a common level that every count sustains: "
            f"{float(fraction):g} x the lowest final rolling success among the counts (the "
            "curves' value at their last common episode); not tested if none converges in "
            "shorter runs. This fallback was added after the paper-budget study's runs were "
            "seen to converge at no count."
        )
    sub = curves[curves["model"] == model]
    ks = sorted(int(k) for k in sub["n_intruders"].unique())
    means = {k: seed_mean_curve(curves, model, k) for k in ks}
    found = {
        k: convergence_episode(mean["episode"], mean["success_rate"], threshold, claims.rounding)
        for k, mean in means.items()
    }
    if len(ks) < 2:
        what = not_run(f"needs training curves of `{model}` for two counts")
        return Claim(statement, what, "not tested", rule, title)
    last = min(int(mean["episode"].max()) for mean in means.values())
    measured = (
        f"`{model}`: "
        + "; ".join(f"{intruders(k)}: {_episode_text(found[k])}" for k in ks)
        + "."
        + _budget_note(last, claims)
    )
    if all(e is None for e in found.values()):
        if fraction is None or last < claims.training_episodes:
            return Claim(statement, measured, "not tested", rule, title)
        found, text = _common_level(means, float(fraction), claims.rounding)
        if found is None:
            return Claim(statement, measured + " " + text, "not tested", rule, title)
        measured += " " + text + _sensitivity(means, spec.get("sensitivity") or (), claims)
    verdict: Verdict = "reproduced" if _slower(found) else "not reproduced"
    return Claim(statement, measured, verdict, rule, title)


def _slower(found: Mapping[int, int | None]) -> bool:
    """Return whether the episodes do not decrease with the count (None: never, the latest)."""
    order = [math.inf if found[k] is None else found[k] for k in sorted(found)]
    return all(a <= b for a, b in itertools.pairwise(order))


def _sensitivity(
    means: Mapping[int, pd.DataFrame], fractions: Sequence[float], claims: Claims
) -> str:
    """Return the common-level comparison's outcome at each of ``fractions``, as a sentence.

    The fraction is a choice (made after seeing the data), so the report shows how the
    verdict moves with it; it does not change the verdict.
    """
    parts = []
    for fraction in fractions:
        found, _ = _common_level(means, float(fraction), claims.rounding)
        if found is None:
            continue
        episodes = ", ".join("never" if e is None else f"{e:,}" for e in found.values())
        outcome = "reproduced" if _slower(found) else "not reproduced"
        parts.append(f"{float(fraction):g} x: {outcome} ({episodes})")
    if not parts:
        return ""
    counts = ints(list(means))
    return f" Other fractions, for sensitivity (episodes with {counts} intruders): " + (
        "; ".join(parts) + "."
    )


def _common_level(
    means: Mapping[int, pd.DataFrame], fraction: float, rounding: float
) -> tuple[dict[int, int | None] | None, str]:
    """Return each count's episode from which its seed-mean success stays >= the common level.

    The common level is ``fraction`` x the lowest final value of the curves ``means`` (one per
    intruder count, :func:`seed_mean_curve`). Returns (None, why) when that level is not
    positive, and the episodes with a sentence giving the level and them otherwise.
    """
    finals = {k: float(mean["success_rate"].iloc[-1]) for k, mean in means.items()}
    # An undefined final rate (NaN) is the lowest: no level is then common to every count.
    lowest = min(finals, key=lambda k: -math.inf if math.isnan(finals[k]) else finals[k])
    level = fraction * finals[lowest]
    if not level > 0:
        return None, (
            f"No common level: the final rolling success with {intruders(lowest)} is "
            f"{fmt(finals[lowest])}."
        )
    found = {
        k: convergence_episode(mean["episode"], mean["success_rate"], level, rounding)
        for k, mean in means.items()
    }
    text = (
        f"No count converges; at the common level {fmt(level)} ({fraction:g} x the final "
        f"{fmt(finals[lowest])} with {intruders(lowest)}): "
        + "; ".join(f"{intruders(k)}: {_episode_text(e)}" for k, e in found.items())
        + "."
    )
    return found, text


def comparison(
    spec: Mapping[str, Any],
    curves: pd.DataFrame,
    tests: pd.DataFrame,
    window: int,
    claims: Claims,
) -> Claim:
    """Return a claim that compares two models' test intervals on a statistic per intruder count.

    Reproduced if every count tested gives the paper's ``expected`` ordering of the first
    model against the second (:func:`compare_intervals` on the seed-bootstrap intervals of the
    means).
    """
    statement, title = _texts(spec)
    first, second = spec["models"]
    stat, digits = spec["statistic"], int(spec["digits"])
    expected = {int(k): v for k, v in spec["expected"].items()}
    wording = dict(spec.get("wording") or {})
    listed = "; ".join(f"{k}: {v}" for k, v in expected.items())
    rule = spec["rule_text"].format(expected=listed)
    own = own_test_results(tests)
    parts, matches = [], []
    for k, paper in expected.items():
        a, b = lookup(own, first, k), lookup(own, second, k)
        if a is None or b is None:
            continue
        verdict = compare_intervals(
            interval(a, stat), interval(b, stat), higher_is_better=bool(spec["higher_is_better"])
        )
        matches.append(verdict == paper)
        shown = wording.get(verdict, verdict)
        note = "" if wording else f" (paper: {paper})"
        parts.append(
            f"{intruders(k)}: {first} {row_text(a, stat, digits)} vs {second} "
            f"{row_text(b, stat, digits)}: {shown}{note}"
        )
    if not parts:
        what = not_run(f"needs test metrics of `{first}` and `{second}`")
        return Claim(statement, what, "not tested", rule, title)
    result: Verdict = "reproduced" if all(matches) else "not reproduced"
    return Claim(statement, "; ".join(parts) + ".", result, rule, title)


Rule = Callable[[Mapping[str, Any], pd.DataFrame, pd.DataFrame, int, Claims], Claim]
#: The verdict function of each ``rule`` of the claims file.
RULES: dict[str, Rule] = {
    "final_rate": final_rate,
    "timing": timing,
    "ordering": ordering,
    "comparison": comparison,
}


def decide(
    claim_id: str,
    curves: pd.DataFrame,
    tests: pd.DataFrame,
    window: int,
    claims: Claims | None = None,
) -> Claim:
    """Return the claim ``claim_id`` of the claims file, measured on this study and decided."""
    claims = load_claims() if claims is None else claims
    spec = claims.spec(claim_id)
    return RULES[spec["rule"]](spec, curves, tests, window, claims)


def paper_claims(
    curves: pd.DataFrame, tests: pd.DataFrame, window: int, claims: Claims | None = None
) -> list[Claim]:
    """Return every claim of the claims file, in its order, each with its verdict."""
    claims = load_claims() if claims is None else claims
    return [decide(spec["id"], curves, tests, window, claims) for spec in claims.claims]
