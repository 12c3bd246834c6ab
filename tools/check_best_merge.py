"""Once (session 33): which stages session 31's change to the ``best`` preset's merge can move.

Session 31 changed :func:`cdr.agents.presets.best_params`: a params file's departure at a key
that the preset sets now wins over the preset (the old merge let the preset win, so the
ceiling's ``attention`` arm, ``train.observations.cnn: ssd_set``, flew the preset's ``ssd``).
Only :func:`cdr.learn.training.train` calls it, so a stage can move only if it trains with
``--preset best``, and only if the old merge and the new one give its params differently. The
golden protocol's builds run no such stage with a departure (``REAL_STAGES``), so this script
checks every one: for each stage of every pipeline whose command trains with ``--preset
best``, it computes both merges of its params and names the stages where they differ, each
with whether ``dvc status`` calls it stale. Those must have been run on code with the new
merge, never recorded on a proof against code with the old one (the golden protocol's
``made_on`` refuses that).

Usage: ``python tools/check_best_merge.py`` (it only reads).
"""

from __future__ import annotations

import itertools
import shlex

from cdr.agents.presets import best_params, read_best
from cdr.common.config import Params, load_params, merge, validate


def main() -> None:
    from dvc.repo import Repo

    differ: list[str] = []
    n = 0
    with Repo(".") as repo:
        for stage in repo.index.stages:
            cmd = stage.cmd if isinstance(stage.cmd, str) else " ".join(stage.cmd)
            if "cdr train" not in cmd or "--preset best" not in cmd:
                continue
            args = shlex.split(cmd.split("cdr train", 1)[1])
            option = dict(itertools.pairwise(args))
            params = load_params(option.get("--params", "params.yaml"))
            best_file = params.train.best_preset
            old = validate(
                Params, merge(params.model_dump(mode="json"), read_best(best_file).params)
            )
            new = best_params(params, best_file, option["--model"])
            n += 1
            if old.model_dump(mode="json") != new.model_dump(mode="json"):
                differ.append(stage.addressing)
        stale = set(repo.status(targets=differ)) if differ else set()
    print(f"{n} stages train with --preset best; the two merges differ for {len(differ)}:")
    for name in differ:
        print(f"  {name} ({'stale' if name in stale else 'up to date'})")


if __name__ == "__main__":
    main()
