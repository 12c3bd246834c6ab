"""Which stages a change to the ``best`` preset's merge can move (sessions 33 and 34).

Session 31 changed :func:`cdr.agents.presets.best_params`: a params file's departure at a key
that the preset sets now wins over the preset (the old merge let the preset win, so the
ceiling's ``attention`` arm, ``train.observations.cnn: ssd_set``, flew the preset's ``ssd``).
Only :func:`cdr.learn.training.train` calls it, so a stage can move only if it trains with
``--preset best``, and only if the old merge and the new one give its params differently. The
golden protocol's builds run no such stage with a departure (``REAL_STAGES``), so this script
checks every one: for each stage of every pipeline whose command trains with ``--preset
best``, it computes both merges of its params and names the stages where they differ, each
with whether ``dvc status`` calls it stale (for more than what this checkout's cache lacks).
Those must have been run on code with the new merge, never recorded on a proof against code
with the old one (the golden protocol's ``made_on`` refuses that).

``--against REV`` compares with ``REV``'s own :func:`best_params` in place of the merge where
the preset wins: the check for stages made on ``REV``'s code that a golden record against
``REV`` would renew (session 34: ``58c3665``, where ``attention``'s runs were made). ``REV``'s
``presets.py`` is loaded beside this checkout's other modules, so the check refuses unless
every other module that ``presets.py`` imports is the same at ``REV`` as here.

Usage: ``python tools/check_best_merge.py [--against REV]`` (it only reads).
"""

from __future__ import annotations

import argparse
import importlib.util
import itertools
import shlex
import sys
from collections.abc import Callable

from golden import ROOT, _needs_record, git  # tools/golden.py, beside this script

from cdr.agents.presets import best_params, read_best
from cdr.common.config import Params, load_params, merge, validate

PRESETS = "src/cdr/agents/presets.py"


def merge_at(rev: str) -> Callable[..., Params]:
    """Return ``rev``'s :func:`best_params`, its module loaded from git beside this checkout's
    other modules; refuse if one of those that it imports differs at ``rev``."""
    sys.path.insert(0, str(ROOT / "tests"))
    from test_dvc_stages import closure

    imported = {f.relative_to(ROOT).as_posix() for f in closure({"cdr.agents.presets"})}
    changed = set(git("diff", "--name-only", rev, "HEAD", "--", "src").split())
    differ = sorted((imported & changed) - {PRESETS})
    if differ:
        raise SystemExit(f"check_best_merge: {differ} differ at {rev}: load {rev}'s tree instead")
    spec = importlib.util.spec_from_loader(f"cdr.agents.presets_at_{rev[:12]}", loader=None)
    assert spec is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # pydantic resolves the module's annotations through it
    exec(compile(git("show", f"{rev}:{PRESETS}"), f"{rev}:{PRESETS}", "exec"), module.__dict__)
    return module.best_params


def main() -> None:
    from dvc.repo import Repo

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--against", metavar="REV", help="compare with REV's best_params")
    against = parser.parse_args().against
    old_merge = merge_at(against) if against else None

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
            if old_merge is None:
                old = validate(
                    Params, merge(params.model_dump(mode="json"), read_best(best_file).params)
                )
            else:
                old = old_merge(params, best_file, option["--model"])
            new = best_params(params, best_file, option["--model"])
            n += 1
            if old.model_dump(mode="json") != new.model_dump(mode="json"):
                differ.append(stage.addressing)
        status = repo.status(targets=differ) if differ else {}
    # Stale as the golden record sees it: more than what this checkout's cache lacks.
    stale = {name for name, changes in status.items() if _needs_record(changes)}
    what = f"{against}'s merge and this checkout's" if against else "the two merges"
    print(f"{n} stages train with --preset best; {what} differ for {len(differ)}:")
    for name in differ:
        print(f"  {name} ({'stale' if name in stale else 'up to date'})")


if __name__ == "__main__":
    main()
