"""``reports/readings/README.md``: each reading's verdict on each of the paper's claims."""

from __future__ import annotations

from pathlib import Path


def write_report(plan_path: str | Path, out: str | Path) -> list[Path]:
    """Write the readings report; return the paths written."""
    raise NotImplementedError("the readings report is not written yet")
