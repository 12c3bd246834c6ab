"""What the reports of the planned studies share (the vertical study, the ceiling ablation)."""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path

from cdr.study.plan import Rule


def rule_text(rule: Rule) -> str:
    """Return a rule as the report states it, labelled when it was added after the data."""
    label = " (**a rule added after the data**)" if rule.added_after_data else ""
    return f"Rule{label}: {rule.text}"


def training_seconds(summaries: Iterable[Path]) -> tuple[int, float]:
    """Return (finished runs, their training time summed, seconds) from the runs' summary
    files; a run whose summary is not there has not finished."""
    done, seconds = 0, 0.0
    for path in summaries:
        if path.is_file():
            done += 1
            seconds += float(json.loads(path.read_text()).get("train_seconds") or 0.0)
    return done, seconds
