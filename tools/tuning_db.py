"""Rebuild a local Optuna storage from the committed tuning records, for optuna-dashboard.

The ``tune`` stage runs its studies in ``sqlite:///optuna.db``, which git does not keep: a fresh
clone reuses the committed tuning (``reports/metrics/tune/<model>.json``, the summary that
``cdr tune`` writes) and has no study for ``optuna-dashboard`` to open. This script writes one
study per summary into a new SQLite file, with Optuna's own API (``optuna.create_study``,
``optuna.trial.create_trial``, ``study.add_trial``), so the dashboard shows the committed
trials: their numbers, states, values and origins, in the study's name and direction.

What the committed records hold, and so what a rebuilt trial holds:

* every trial's number, state (COMPLETE or PRUNED), value and origin (``Table 1``,
  ``enqueued #k``, ``TPE``, ``random``); a pruned trial's value is its last validation value,
  as Optuna records it;
* the parameters of three kinds of trials only: Table 1's (the ``agent`` section, adjusted to
  the choices as ``cdr.learn.tuning.paper_point`` does), each enqueued point's (``tune.models.<m>.
  enqueue``) and the best trial's (the summary's ``best_params``). The other sampled trials'
  parameters and every trial's intermediate values (the pruner's curve) are not committed:
  those trials carry a value but no parameters (user attr ``params_recorded: false``).

The parameters and search space are the ones the committed study ran with: the ``tune@<model>``
record of ``dvc.lock`` laid over ``params.yaml`` and validated as :class:`cdr.common.config.Params`
(``params.yaml`` alone when the lock has no record). Each parameter's distribution is the one
``cdr.learn.tuning.suggest`` draws it from; a value Optuna ran outside a numeric range (Table 1's
``eps_decay``) widens that trial's range to hold it, since ``create_trial`` refuses it otherwise.
The checks that the records agree with each other (Table 1's adjustment, the best trial's
parameters) stop the script with the file and the key that disagree.

For a study with every trial's parameters and curves, run the tuning itself:
``dvc repro -f -s tune@mlp`` (about 2 minutes; the CNN's about 17) writes ``optuna.db``, and
rewrites the committed tuned values.

Usage::

    python tools/tuning_db.py --out optuna-committed.db
    optuna-dashboard sqlite:///optuna-committed.db        # what `make dashboard` does
"""

from __future__ import annotations

import argparse
import json
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import optuna
import yaml

from cdr.common.atomic import atomic_path
from cdr.common.config import (
    ConfigError,
    Params,
    SearchDimension,
    merge,
    read_params_data,
    validate,
)
from cdr.learn.tuning import paper_point, suggest

#: How to get a real study (every trial's parameters and intermediate values).
FULL_STUDY_HINT = "dvc repro -f -s tune@{model}"


@dataclass(frozen=True)
class RebuiltStudy:
    """What was written for one model: the study and which trials have parameters."""

    name: str
    source: Path
    n_trials: int
    with_params: dict[int, str]  # trial number -> where its parameters come from


def study_params(root: Path, params_file: str, lock_file: str, model: str) -> Params:
    """Return the params the committed study of ``model`` ran with (dvc.lock over params.yaml)."""
    data = read_params_data(root / params_file)
    lock = root / lock_file
    source = str(root / params_file)
    if lock.exists():
        stage = (yaml.safe_load(lock.read_text()) or {}).get("stages", {}).get(f"tune@{model}")
        recorded = (stage or {}).get("params", {}).get(params_file, {})
        for dotted, value in recorded.items():
            nested: Any = value
            for key in reversed(dotted.split(".")):
                nested = {key: nested}
            data = merge(data, nested)
        if recorded:
            source = f"{lock} (tune@{model}) over {root / params_file}"
    return validate(Params, data, source=source)


def distributions_of(
    point: dict[str, Any], space: dict[str, SearchDimension]
) -> dict[str, optuna.distributions.BaseDistribution]:
    """Return the distribution of each parameter of ``point``, as cdr.learn.tuning.suggest draws it.

    A numeric value outside its range (a fixed point Optuna ran as given) widens the range.
    """
    fixed = optuna.trial.FixedTrial(point)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "out of the range": widened below
        suggest(fixed, {name: space[name] for name in point})
    out = {}
    for name, dist in fixed.distributions.items():
        if isinstance(dist, optuna.distributions.CategoricalDistribution):
            out[name] = dist
            continue
        value = point[name]
        low, high = min(dist.low, value), max(dist.high, value)
        out[name] = type(dist)(low=low, high=high, log=dist.log)
    return out


def recorded_point(
    trial: dict[str, Any], summary: dict[str, Any], params: Params, model: str, source: Path
) -> dict[str, Any] | None:
    """Return the parameters the records give for ``trial``, or None where none are committed."""
    space = params.tune.space_of(model)
    origin, number = trial["origin"], trial["number"]
    point = None
    if origin == "Table 1":
        point, adjusted = paper_point(params.agent, space)
        if adjusted != summary.get("paper_preset_adjusted", {}):
            raise ConfigError(
                f"{source}: paper_preset_adjusted is {summary.get('paper_preset_adjusted')}, but "
                f"the agent section adjusts {adjusted}: the summary was written with other params "
                f"(rerun: {FULL_STUDY_HINT.format(model=model)})"
            )
    elif origin.startswith("enqueued #"):
        k = int(origin.removeprefix("enqueued #"))
        enqueue = params.tune.models[model].enqueue
        if not 1 <= k <= len(enqueue):
            raise ConfigError(
                f"{source}: trial {number} is {origin!r}, but tune.models.{model}.enqueue holds "
                f"{len(enqueue)} point(s)"
            )
        point = dict(enqueue[k - 1])
    if number == summary["best_trial"]:
        best = summary["best_params"]
        if point is not None and point != best:
            raise ConfigError(
                f"{source}: best_params {best} differ from trial {number}'s ({origin}) {point}"
            )
        point = dict(best)
    return point


def rebuild_study(
    storage: optuna.storages.BaseStorage, summary_path: Path, params: Params, model: str
) -> RebuiltStudy:
    """Write the study of one committed summary into ``storage``; return what it holds."""
    summary = json.loads(summary_path.read_text())
    study = optuna.create_study(study_name=summary["study"], storage=storage, direction="maximize")
    study.set_user_attr("model", model)
    study.set_user_attr("rebuilt_from", str(summary_path))
    study.set_user_attr("full_study", FULL_STUDY_HINT.format(model=model))
    space = params.tune.space_of(model)
    with_params = {}
    for trial in sorted(summary["trials"], key=lambda t: t["number"]):
        point = recorded_point(trial, summary, params, model, summary_path)
        if point is not None:
            best = trial["number"] == summary["best_trial"]
            with_params[trial["number"]] = trial["origin"] + (", best" if best else "")
        study.add_trial(
            optuna.trial.create_trial(
                state=optuna.trial.TrialState[trial["state"]],
                value=trial["value"],
                params=point or {},
                distributions=distributions_of(point, space) if point else {},
                user_attrs={"origin": trial["origin"], "params_recorded": point is not None},
            )
        )
    numbers = [t.number for t in study.trials]
    expected = sorted(t["number"] for t in summary["trials"])
    if numbers != expected:
        raise ConfigError(
            f"{summary_path}: trial numbers {expected} are not 0..{len(expected) - 1}: "
            "Optuna numbers added trials in order, so the dashboard would renumber them"
        )
    return RebuiltStudy(summary["study"], summary_path, len(numbers), with_params)


def build(
    out: Path, root: Path = Path("."), params_file: str = "params.yaml", lock: str = "dvc.lock"
) -> list[RebuiltStudy]:
    """Write a new SQLite Optuna storage at ``out`` with every committed study; return them."""
    base = validate(Params, read_params_data(root / params_file), source=str(root / params_file))
    summaries = {m: root / base.tune.summary_dir / f"{m}.json" for m in base.tune.models}
    found = {m: p for m, p in summaries.items() if p.exists()}
    if not found:
        raise ConfigError(
            f"no committed tuning summary ({', '.join(map(str, summaries.values()))}): nothing to "
            f"rebuild; run the tuning: {FULL_STUDY_HINT.format(model='<model>')}"
        )
    rebuilt = []
    with atomic_path(out) as part:
        storage = optuna.storages.RDBStorage(f"sqlite:///{part}")
        try:
            for model, path in found.items():
                params = study_params(root, params_file, lock, model)
                rebuilt.append(rebuild_study(storage, path, params, model))
        finally:
            storage.engine.dispose()
    return rebuilt


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("optuna-committed.db"))
    parser.add_argument("--root", type=Path, default=Path("."), help="the repository's root")
    parser.add_argument("--params", default="params.yaml", help="relative to --root")
    args = parser.parse_args()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        studies = build(args.out, args.root, args.params)
    except ConfigError as err:
        raise SystemExit(f"tuning_db: {err}") from None
    for s in studies:
        missing = s.n_trials - len(s.with_params)
        known = ", ".join(f"{n} ({origin})" for n, origin in s.with_params.items())
        print(
            f"{s.name}: {s.n_trials} trials from {s.source}, with their states and values; "
            f"parameters of trials {known}, not of the {missing} others (not committed); "
            "no intermediate values"
        )
    print(
        f"wrote {args.out}. Every trial's parameters and curves: "
        f"{FULL_STUDY_HINT.format(model='mlp')} (or cnn) writes a real study to optuna.db"
    )


if __name__ == "__main__":
    main()
