"""``reports/readings/README.md``: each reading's verdict on each of the paper's claims.

Everything is read from the plan (``studies/readings/plan.yaml``: the points, the readings, the
rules, the runs; :mod:`cdr.study.readings`), the readings' runs (``studies/readings/runs/
<reading>/``) and test metrics (``<report folder>/metrics/<reading>/``), and the reference
row's runs (the study's tuned agent, ``studies/paper``). Each reading is judged by the same
rules and code as ``reports/paper/`` (:func:`cdr.study.report.claims.paper_claims`), then:

* a claim whose rule needs intruder counts or a model that the reading did not run is
  ``not tested`` (:func:`tested`): the timing claims their count, the ordering two counts or
  more, the comparisons their counts with both models; claim 1's rule ("every count trained")
  runs on what there is, and a verdict on fewer counts than the paper's is shown with them;
* every verdict is recomputed with each seed left out (:mod:`cdr.study.report.stability`);
* each reading is judged on its screen's runs (one row), and a reading whose confirm is
  planned once more on all its runs (a second row, marked confirm), so that planning the
  confirm leaves the screen's verdicts as they were;
* the plan's rules decide which readings move a claim, which go to the confirm, which comes
  closest to the paper's curves, and whether any reproduces them (:func:`assess`).

Like the other reports it is deterministic: the same files give the same bytes.
"""

from __future__ import annotations

import math
import subprocess
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from cdr.common.atomic import write_text
from cdr.common.names import MODELS, SUMMARY, run_label
from cdr.outputs import results
from cdr.outputs.aggregates import own_test_results
from cdr.outputs.results import RunId
from cdr.study.readings import Plan, Run, departure, load_plan, reading_params
from cdr.study.report import stability
from cdr.study.report.claims import (
    Claims,
    compare_intervals,
    convergence_episode,
    final_training_success,
    interval,
    load_claims,
    lookup,
    paper_claims,
    seed_mean_curve,
)
from cdr.study.report.text import fmt, fmt_ci, fmt_duration, markdown_table

#: The claims that say how the paper's curves look with one intruder: a reading reproduces the
#: curves when it reproduces both (the plan's rule ``reproduces_the_curves``).
CURVE_CLAIMS = ("success_converges", "success_speed")
#: The model whose curves the paper draws.
PAPER_MODEL = "cnn"
#: The models' names in the report's headings.
MODEL_NAMES = {"cnn": "CNN-DQN (images)", "mlp": "MLP-DQN (positions)"}
#: The plan's rule ``confirm``: a reading whose CNN reaches this 1-intruder test success (mean
#: over seeds) goes to the confirm even if it moves no claim.
CONFIRM_SUCCESS = 0.9


#: The key-number tables' columns after the first (:func:`_numbers_cells` and the seeds).
NUMBER_COLUMNS = (
    "seeds",
    "final training success",
    "test success",
    "test CRR",
    "success converges",
    "CRR converges",
)


@dataclass
class Row:
    """One row of the report: a reading (or the reference) and what its runs gave."""

    name: str
    title: str
    curves: pd.DataFrame
    tests: pd.DataFrame
    verdicts: dict[str, str] = field(default_factory=dict)
    """Claim id -> verdict, after :func:`tested`."""
    notes: dict[str, str] = field(default_factory=dict)
    """Claim id -> a note shown with the verdict (the counts a partial verdict rests on)."""
    flips: dict[str, dict[int, Any]] = field(default_factory=dict)
    one_intruder: dict[str, str] = field(default_factory=dict)
    """Claim id -> verdict on the 1-intruder runs alone (the rule ``reproduces_the_curves``)."""
    seeds: list[int] = field(default_factory=list)
    planned: int = 0
    finished: int = 0
    train_seconds: float = 0.0
    """The finished runs' training time, summed (each run's ``summary.json``)."""
    phase: str = "screen"
    """``screen`` (the screen's runs of the reading), ``confirm`` (all its planned runs) or
    ``reference``."""

    @property
    def heading(self) -> str:
        """Return the row's name as the tables show it."""
        if self.phase == "reference":
            return "reference"
        return f"`{self.name}`" + (", confirm" if self.phase == "confirm" else "")

    @property
    def ran(self) -> bool:
        """Whether any of its runs finished (trained and tested)."""
        return self.finished > 0

    @property
    def complete(self) -> bool:
        """Whether every planned run finished (the reference: always, when it ran)."""
        return self.ran and self.finished >= self.planned


def _counts(curves: pd.DataFrame, tests: pd.DataFrame, model: str) -> set[int]:
    """Return the intruder counts ``model`` has both curves and own-set test metrics for."""
    trained = set(curves.loc[curves["model"] == model, "n_intruders"].astype(int))
    own = tests[(tests["policy"] == model) & (tests["train_intruders"] == tests["n_intruders"])]
    return trained & set(own["n_intruders"].astype(int))


def tested(spec: Mapping[str, Any], curves: pd.DataFrame, tests: pd.DataFrame) -> bool:
    """Return whether the runs can judge the claim ``spec`` (see the module docstring)."""
    rule = spec["rule"]
    if rule == "comparison":
        a, b = spec["models"]
        both = _counts(curves, tests, a) & _counts(curves, tests, b)
        return set(spec["expected"]) <= both
    counts = _counts(curves, tests, spec["model"])
    if rule == "timing":
        return spec["intruders"] in counts
    if rule == "ordering":
        return len(counts) >= 2
    return bool(counts)  # final_rate: every count trained


def judge(
    curves: pd.DataFrame, tests: pd.DataFrame, window: int, claims: Claims
) -> tuple[dict[str, str], dict[str, str]]:
    """Return (verdicts, notes) by claim id: :func:`paper_claims`, then :func:`tested`."""
    decided = paper_claims(curves, tests, window, claims)
    verdicts, notes = {}, {}
    for spec, claim in zip(claims.claims, decided, strict=True):
        ok = tested(spec, curves, tests)
        verdicts[spec["id"]] = claim.verdict if ok else "not tested"
        if ok and spec["rule"] == "final_rate":
            model = spec["model"]
            trained = curves.loc[curves["model"] == model, "n_intruders"].astype(int)
            own = tests[
                (tests["policy"] == model) & (tests["train_intruders"] == tests["n_intruders"])
            ]
            counts = sorted({*trained, *own["n_intruders"].astype(int)})
            if set(counts) != set(claims.intruders):
                noun = "intruder" if counts == [1] else "intruders"
                notes[spec["id"]] = f"{', '.join(map(str, counts))} {noun} only"
    return verdicts, notes


def finished_labels(runs_dir: Path, metrics_dir: Path) -> set[str]:
    """Return the runs (``<model>_<n>_s<seed>``) that finished: trained (``summary.json``)
    and tested on their own count's set. A run still training, or trained and not yet
    tested, is left out of every verdict."""
    done = set()
    for summary in sorted(runs_dir.glob(f"*/{SUMMARY}")) if runs_dir.is_dir() else []:
        run = RunId.try_parse(summary.parent.name)
        own = metrics_dir / summary.parent.name / f"test_{run.n_intruders}.json" if run else None
        if own is not None and own.is_file():
            done.add(summary.parent.name)
    return done


def load_row(
    name: str,
    title: str,
    runs_dir: Path,
    metrics_dir: Path,
    window: int,
    claims: Claims,
    labels: set[str] | None = None,
) -> Row:
    """Return the row of one reading: its finished runs' curves and tests (:func:`
    finished_labels`; only those among ``labels``, the runs of one phase, where given),
    verdicts and their stability."""
    done = finished_labels(runs_dir, metrics_dir)
    if labels is not None:
        done &= labels
    curves = results.load_training_curves(runs_dir, window)
    tests = results.load_test_metrics(metrics_dir)
    if not curves.empty:
        of_curves = [
            run_label(m, int(k), int(s))
            for m, k, s in zip(curves["model"], curves["n_intruders"], curves["seed"], strict=True)
        ]
        curves = curves[[label in done for label in of_curves]]
    learned = tests["policy"].isin(MODELS) if not tests.empty else None
    if learned is not None:
        tests = tests[~learned | tests["label"].isin(done)]
    row = Row(name, title, curves, tests)
    row.finished = len(done)
    summaries = results.load_run_summaries(runs_dir) if runs_dir.is_dir() else pd.DataFrame()
    if not summaries.empty:
        row.train_seconds = float(summaries.loc[summaries["run"].isin(done), "train_seconds"].sum())
    if not row.ran:
        return row
    row.verdicts, row.notes = judge(curves, tests, window, claims)
    one = curves[curves["n_intruders"] == 1], tests[tests["n_intruders"] == 1]
    row.one_intruder = judge(*one, window, claims)[0]
    row.seeds = stability.seeds_of(curves, tests)

    def without(seed: int) -> dict[str, str]:
        c, t = stability.without_seed(curves, tests, seed)
        return judge(c, t, window, claims)[0]

    if stability.assessed(row.seeds):
        row.flips = stability.flips(row.verdicts, without, row.seeds)
    return row


# --------------------------------------------------------------------------------------------
# Numbers and the plan's rules
# --------------------------------------------------------------------------------------------


def key_numbers(row: Row, model: str, k: int, window: int, claims: Claims) -> dict[str, Any]:
    """Return ``model``'s numbers with ``k`` intruders in ``row``: final training success
    (seed mean), test success and CRR (seed mean and interval), and the episodes at which the
    seed-mean rolling success and CRR first stay at or above the converged threshold."""
    out: dict[str, Any] = {"n_seeds": 0}
    final = final_training_success(row.curves, window)
    final = final[(final["model"] == model) & (final["n_intruders"] == k)]
    if not final.empty:
        out["final_success"] = float(final["final_success"].mean())
        out["episodes"] = int(final["episodes"].min())
        out["n_seeds"] = len(final)
    own = own_test_results(row.tests)
    hit = lookup(own, model, k)
    if hit is not None:
        for stat in ("success_rate", "crr"):
            out[stat] = float(hit[stat])
            out[f"{stat}_ci"] = interval(hit, stat)
    mean = seed_mean_curve(row.curves, model, k) if not final.empty else pd.DataFrame()
    for stat in ("success_rate", "crr"):
        out[f"{stat}_converged"] = (
            None
            if mean.empty
            else convergence_episode(mean["episode"], mean[stat], claims.converged, claims.rounding)
        )
    return out


@dataclass(frozen=True)
class Assessment:
    """What the plan's rules say about the screen's readings."""

    moves: dict[str, list[str]]
    """Reading -> why it moves a claim (empty: it does not)."""
    confirm: list[str]
    """The readings the confirm runs."""
    reproduces: list[str]
    """The readings that reproduce the paper's curves."""
    closest: str | None
    """The reading whose CNN has the highest final 1-intruder training success."""
    combinations: dict[str, list[str]] = field(default_factory=dict)
    """A way of moving a claim -> the readings that each move it that way, where two or more
    do: the combinations the rule ``confirm`` calls for."""


def assess(rows: Sequence[Row], base: str, numbers: Mapping[str, Mapping[str, Any]]) -> Assessment:
    """Apply the plan's rules (``moves_a_claim``, ``confirm``, ``closest``,
    ``reproduces_the_curves``) to the readings whose planned runs all finished; ``numbers`` are
    each reading's CNN :func:`key_numbers` with one intruder. A reading is compared with the
    base only once the base is complete too (``moves`` then has an entry for it)."""
    by_name = {r.name: r for r in rows if r.complete}
    ref = by_name.get(base)
    moves: dict[str, list[str]] = {}
    for name, row in by_name.items():
        if name == base or ref is None:
            continue
        why = [
            f"claim {i} {ref.verdicts[c]} -> {v}"
            for i, (c, v) in enumerate(row.verdicts.items(), 1)
            if v != ref.verdicts.get(c) and "not tested" not in (v, ref.verdicts.get(c))
        ]
        ours, theirs = numbers[name], numbers[base]
        if "success_rate_ci" in ours and "success_rate_ci" in theirs:
            if compare_intervals(ours["success_rate_ci"], theirs["success_rate_ci"]) == "better":
                why.append("CNN test success above the base's")
        moves[name] = why
    confirm = [
        n
        for n in by_name
        if n != base and (moves.get(n) or numbers[n].get("success_rate", 0.0) >= CONFIRM_SUCCESS)
    ]
    reproduces = [
        n
        for n, r in by_name.items()
        if all(r.one_intruder.get(c) == "reproduced" for c in CURVE_CLAIMS)
    ]
    finals = {
        n: numbers[n]["final_success"]
        for n in by_name
        if not math.isnan(numbers[n].get("final_success", math.nan))
    }
    closest = max(sorted(finals), key=lambda n: finals[n]) if finals else None
    ways: dict[str, list[str]] = {}
    for name, why in moves.items():
        for way in why:
            ways.setdefault(way, []).append(name)
    combinations = {way: names for way, names in ways.items() if len(names) >= 2}
    return Assessment(moves, confirm, reproduces, closest, combinations)


# --------------------------------------------------------------------------------------------
# Rendering
# --------------------------------------------------------------------------------------------


def _cell(row: Row, claim_id: str) -> str:
    if not row.ran:
        return "not run"
    verdict = row.verdicts[claim_id]
    text = f"**{verdict}**" if verdict != "not tested" else verdict
    if not row.complete:
        text += f" (partial: {row.finished} of {row.planned} runs)"
    if claim_id in row.notes:
        text += f" ({row.notes[claim_id]})"
    # A partial row's verdicts move as its runs finish; "fragile" would only say which have.
    stable_so_far = row.complete and stability.assessed(row.seeds)
    if verdict != "not tested" and stable_so_far and row.flips.get(claim_id):
        text += f", fragile ({stability.changes_text(row.flips[claim_id])})"
    return text


def _episode(value: int | None) -> str:
    return "never" if value is None else f"{value:,}"


def _numbers_cells(n: Mapping[str, Any]) -> list[str]:
    if not n.get("n_seeds") and "success_rate" not in n:
        return ["not run"] * 5
    test = fmt_ci(n["success_rate"], *n["success_rate_ci"]) if "success_rate" in n else "not run"
    crr = fmt_ci(n["crr"], *n["crr_ci"]) if "crr" in n else "not run"
    return [
        fmt(n.get("final_success")),
        test,
        crr,
        _episode(n.get("success_rate_converged")),
        _episode(n.get("crr_converged")),
    ]


def _first_commit(path: Path) -> str:
    """Return ``<short sha> (<date>)`` of the commit that added ``path``, or ``unknown``."""
    try:
        out = subprocess.run(
            ["git", "log", "--diff-filter=A", "--format=%h %cs", "--", str(path)],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.split("\n")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    lines = [line for line in out if line.strip()]
    if not lines:
        return "unknown"
    sha, date = lines[-1].split()
    return f"`{sha}` ({date})"


def _answer(
    plan: Plan,
    a: Assessment,
    numbers: Mapping[str, Mapping[str, Any]],
    claims: Claims,
    every_run_finished: bool,
) -> str:
    """The answer sentence; "so far" only while some planned run has not finished."""
    if a.closest is None:
        return "No reading has finished all its runs yet, so the question has no answer yet."
    if a.reproduces:
        first = ", ".join(f"`{n}`" for n in a.reproduces)
        verb = "reproduces" if len(a.reproduces) == 1 else "reproduce"
        lead = f"Yes: {first} {verb} the paper's 1-intruder curves (claims 1 and 3)."
    else:
        lead = (
            f"No reading{'' if every_run_finished else ' run so far'} reproduces the paper's "
            "curves: none has its CNN converge "
            f"to 100% (>= {claims.converged:.2f}) with 1 intruder by about "
            f"{claims.spec('success_speed')['episodes']:,} episodes."
        )
    n = numbers[a.closest]
    gap = claims.converged - n["final_success"]
    reach = n.get("success_rate_converged")
    point = plan.points[plan.readings[a.closest].point].title.lower()
    close = (
        f" The closest is `{a.closest}` ({point}): "
        f"final training success {fmt(n['final_success'])}, "
        + (
            f"{fmt(gap)} below the {claims.converged:.2f} that counts as converged"
            if gap > 0
            else f"at or above {claims.converged:.2f}"
        )
        + ", and its seed-mean rolling success "
        + ("never stays at or above it" if reach is None else f"stays there from episode {reach:,}")
        + f"; the base's final training success is {fmt(numbers[plan.base].get('final_success'))}."
    )
    return lead + close


def _numbers_table(
    rows: Sequence[Row], numbers: Mapping[str, Mapping[str, Any]], reference: Mapping[str, Any]
) -> str:
    header = ["Reading", *NUMBER_COLUMNS]
    body = [
        [f"`{r.name}`", str(numbers[r.name].get("n_seeds", 0)), *_numbers_cells(numbers[r.name])]
        for r in rows
        if r.name in numbers
    ]
    body.append(["reference", str(reference.get("n_seeds", 0)), *_numbers_cells(reference)])
    return markdown_table(header, body)


def _confirm_section(plan: Plan, confirms: Sequence[Row], window: int, claims: Claims) -> list[str]:
    """Return the confirm's key numbers: each confirmed reading, model by intruder count."""
    if not confirms:
        return []
    header = ["Intruders", *NUMBER_COLUMNS]
    lines = [
        "## The confirm",
        "",
        "The readings that the rules send to the confirm, with every planned run of theirs "
        "(the screen's too): their verdicts are the rows marked confirm in the first table. "
        "The numbers as in the key numbers above, for each intruder count.",
        "",
    ]
    for row in confirms:
        for model in plan.readings[row.name].models:
            body = []
            for k in plan.confirm.counts():
                n = key_numbers(row, model, k, window, claims)
                body.append([str(k), str(n.get("n_seeds", 0)), *_numbers_cells(n)])
            lines += [
                f"### {row.heading}: {MODEL_NAMES.get(model, model)}",
                "",
                markdown_table(header, body),
                "",
            ]
    return lines


def render(
    plan: Plan,
    plan_path: Path,
    rows: Sequence[Row],
    confirms: Sequence[Row],
    reference: Row,
    tables: Mapping[str, tuple[Mapping[str, Mapping[str, Any]], Mapping[str, Any]]],
    claims: Claims,
    window: int,
) -> str:
    """Return the report's markdown. ``rows``: each reading's screen; ``confirms``: the
    confirm of each reading that has one planned (:meth:`Plan.confirmed`). ``tables``: per
    model, each reading's and the reference's 1-intruder :func:`key_numbers` at the screen;
    the paper's model (:data:`PAPER_MODEL`) first, which the rules use."""
    numbers = tables[PAPER_MODEL][0]
    a = assess(rows, plan.base, numbers)
    ids = [spec["id"] for spec in claims.claims]
    header = ["Reading", "Point", *(f"Claim {i}" for i in range(1, len(ids) + 1))]
    table = [
        [r.heading, plan.points[plan.readings[r.name].point].title, *(_cell(r, c) for c in ids)]
        for r in [*rows, *confirms]
    ]
    table.append(
        [
            reference.heading,
            plan.reference.title,
            *(_cell(reference, c) for c in ids),
        ]
    )
    confirm_of = {r.name: r for r in confirms}
    everything = [*rows, *confirms]
    not_run = [r.heading for r in everything if r.finished < r.planned]
    claim_list = [f"{i}. {spec['title'].format(**spec)}" for i, spec in enumerate(claims.claims, 1)]
    base_params = reading_params(plan_path, plan.base)
    lines = [
        "# Is it the paper or our reading?",
        "",
        "Generated by `cdr readings report` (stage `report` of `studies/readings/dvc.yaml`); "
        "do not edit. The paper's claims under every plausible reading of what the paper "
        "leaves open (issue 23). **The base** is the paper's own agent, Table 1's "
        "hyperparameters (the `paper` preset), on the study's environment; each reading "
        "departs from it in one way. The study's tuned agent, whose runs the committed "
        "verdicts use (reports/paper), is the reference row.",
        "",
        f"The readings, their sentences and the rules below were committed in "
        f"`{plan_path.as_posix()}` at {_first_commit(plan_path)}, before any of this study's "
        f"runs (the first run recorded: {_first_commit(plan_path.parent / 'runs')}).",
        "",
        f"Every run: {base_params.train.episodes:,} episodes"
        if base_params.train.episodes
        else "Every run: the base's step budget",
    ]
    lines[-1] += (
        f" of the training set with {plan.screen.counts()[0]} intruder(s) at the screen "
        f"(seeds {', '.join(map(str, plan.screen.seeds))}), tested greedily on all "
        "scenarios of its own count's test set."
    )
    lines += [
        "",
        "## The verdicts, reading by claim",
        "",
        "The claims:",
        "",
        *claim_list,
        "",
        "Each cell is the verdict under the same rules and code as `reports/paper/`, "
        '"not tested" where the reading\'s runs cannot judge the claim (claims 4-6 need '
        'several intruder counts, or both models), and "not run" where its runs have not '
        "finished. "
        + stability.rule_text(sorted({s for r in rows for s in r.seeds}))
        + "".join(
            f" The {c.heading} row's over its own seeds ({', '.join(map(str, c.seeds))})."
            for c in confirms
            if c.seeds
        )
        + " A row whose planned runs have not all finished is marked partial and not judged "
        "for stability: its verdicts still move as runs finish."
        + (
            f" The reference row's over its own seeds ({', '.join(map(str, reference.seeds))})."
            if reference.seeds
            else ""
        ),
        "",
        markdown_table(header, table),
        "",
        "## The answer",
        "",
        _answer(plan, a, numbers, claims, every_run_finished=not not_run),
        "",
        "## Key numbers (1 intruder)",
        "",
        f"Final training success: successful episodes among each run's last {window}, mean "
        "over seeds. Test success and CRR: mean over seeds with its 95% stratified bootstrap "
        f"interval. Converges: the first episode from which the seed-mean rolling rate stays "
        f">= {claims.converged:.2f}. The paper: 100% success by about "
        f"{claims.spec('success_speed')['episodes']:,} episodes and CRR by about "
        f"{claims.spec('crr_converges')['episodes']:,}.",
        "",
    ]
    for model, (by_reading, ref_numbers) in tables.items():
        lines += [
            f"### {MODEL_NAMES.get(model, model)}",
            "",
            _numbers_table(rows, by_reading, ref_numbers),
            "",
        ]
    lines += [
        "## What the plan's rules say",
        "",
    ]
    base_row = next((r for r in rows if r.name == plan.base), None)
    for r in rows:
        if not r.ran or r.name == plan.base:
            continue
        if not r.complete:
            lines.append(
                f"- `{r.name}`: {r.finished} of {r.planned} runs finished; judged by the rules "
                "once all have."
            )
            continue
        if base_row is None or not base_row.complete:
            lines.append(f"- `{r.name}`: cannot be compared yet: the base has not finished.")
            continue
        why = a.moves.get(r.name) or []
        going = ""
        if r.name in a.confirm:
            c = confirm_of.get(r.name)
            going = "; goes to the confirm" + (
                f" ({c.finished} of {c.planned} runs finished)." if c else " (not planned yet)."
            )
        lines.append(
            f"- `{r.name}`: "
            + ("moves a claim (" + "; ".join(why) + ")" if why else "moves no claim")
            + (going or ".")
        )
    lines += [
        "",
        "The confirm runs the readings that go to it with seeds "
        + ", ".join(map(str, plan.confirm.seeds))
        + " and "
        + ", ".join(map(str, plan.confirm.counts()))
        + " intruders. The plan's run list says which runs exist."
        if a.confirm
        else f"No reading{'' if not not_run else ' run so far'} goes to the confirm.",
        "",
        (
            "The combinations the rule calls for, readings that each move a claim the same way: "
            + "; ".join(
                " + ".join(f"`{n}`" for n in names) + f" ({way})"
                for way, names in a.combinations.items()
            )
            + ". Each is run as a reading of its own that makes both departures, once it is in "
            "the plan."
        )
        if a.combinations
        else (
            "No two readings move a claim the same way, so the rule calls for no combination."
            if not not_run
            else "No two readings judged so far move a claim the same way, so the rule calls "
            "for no combination yet."
        ),
        "",
        *_confirm_section(plan, confirms, window, claims),
        "## The points and their readings",
        "",
    ]
    for point in plan.points.values():
        lines += [
            f"### {point.title}",
            "",
            f"- The paper: {point.paper}",
            f"- The study: {point.study}",
        ]
        for name, what in point.readings.items():
            changed = departure(plan_path, name, plan.base)
            sets = (
                "; ".join(f"`{k}`: {old!r} -> {new!r}" for k, (old, new) in changed.items())
                or "nothing (the base)"
            )
            # A heading of its own, so that the README's deviations link to it (#<name>).
            lines += ["", f"#### `{name}`", "", f"{what[0].upper()}{what[1:]}. Sets {sets}."]
        lines.append("")
    lines += [
        "## The rules (fixed before the runs)",
        "",
        *(
            f"- **{name}**{' (added after the data)' if name in plan.added_after_data else ''}: "
            f"{text}"
            for name, text in plan.rules.items()
        ),
        "",
        "## What was run",
        "",
        markdown_table(
            ["Reading", "runs planned", "runs finished (trained and tested)", "training time"],
            [
                [
                    r.heading,
                    str(r.planned),
                    str(r.finished),
                    fmt_duration(r.train_seconds) if r.finished else "-",
                ]
                for r in everything
            ],
        ),
        "",
        "Training time: the finished runs' own, summed (a confirm row's includes its screen "
        "runs'); on the machine that ran them, two runs side by side on its two cores, so the "
        "wall time is about half of it. The tests of the runs are not in it.",
        "",
        (
            "Not finished yet: " + ", ".join(not_run) + ". `cdr repro "
            "studies/readings/dvc.yaml` (or `python tools/run_in_parts.py`) runs what is left."
        )
        if not_run
        else "Every planned run finished.",
    ]
    return "\n".join(lines)


def write_report(plan_path: str | Path, out: str | Path) -> list[Path]:
    """Write the readings report to ``out`` from the plan at ``plan_path``; return ``[out]``.

    The readings' runs are read from ``<plan folder>/runs/<reading>``, their test metrics
    from ``<out folder>/metrics/<reading>``.
    """
    plan_path, out = Path(plan_path), Path(out)
    plan = load_plan(plan_path)
    claims = load_claims()
    window = reading_params(plan_path, plan.base).train.rolling_window
    runs_dir, metrics_dir = plan_path.parent / "runs", out.parent / "metrics"

    def phase(name: str, runs: Sequence[Run], phase: str) -> Row:
        title = plan.points[plan.readings[name].point].title
        labels = {run.label() for run in runs}
        row = load_row(name, title, runs_dir / name, metrics_dir / name, window, claims, labels)
        row.planned, row.phase = len(runs), phase
        return row

    rows = [phase(name, plan.screen_runs_of(name), "screen") for name in plan.readings]
    confirms = [phase(name, plan.runs_of(name), "confirm") for name in plan.confirmed()]
    ref = plan.reference
    reference = load_row(
        "reference", ref.title, Path(ref.runs_dir), Path(ref.metrics_dir), window, claims
    )
    reference.planned = reference.finished  # made elsewhere: complete when it ran
    reference.phase = "reference"
    k = plan.screen.counts()[0]
    models = [PAPER_MODEL, *(m for m in MODELS if m != PAPER_MODEL)]
    tables = {
        m: (
            {
                r.name: key_numbers(r, m, k, window, claims)
                for r in rows
                if m in plan.readings[r.name].models
            },
            key_numbers(reference, m, k, window, claims),
        )
        for m in models
    }
    text = render(plan, plan_path, rows, confirms, reference, tables, claims, window)
    return [write_text(out, text + "\n")]
