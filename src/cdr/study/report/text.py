"""Number and markdown formatting shared by the report's claims and sections."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

NOT_RUN = "Not run"


def is_missing(value: Any) -> bool:
    """Return whether ``value`` is None or NaN."""
    return value is None or (isinstance(value, float | np.floating) and math.isnan(value))


def fmt(value: Any, digits: int = 3) -> str:
    """Return ``value`` with ``digits`` decimals, or ``n/a`` when it is missing or NaN."""
    return "n/a" if is_missing(value) else f"{float(value):.{digits}f}"


def fmt_ci(
    value: Any, low: Any, high: Any, digits: int = 3, spread: Any = None, iqm: Any = None
) -> str:
    """Return ``0.953 [0.940, 0.965]``; with a spread and an IQM ``0.953 ± 0.012 [0.930, 0.970]
    (IQM 0.950)``."""
    text = fmt(value, digits)
    if not is_missing(spread):
        text += f" ± {fmt(spread, digits)}"
    if not (is_missing(low) and is_missing(high)):
        text += f" [{fmt(low, digits)}, {fmt(high, digits)}]"
    if not is_missing(iqm):
        text += f" (IQM {fmt(iqm, digits)})"
    return text


def fmt_param(value: Any) -> str:
    """Return a hyperparameter's value: ``–`` for none, floats in 6 significant digits."""
    if value is None:
        return "–"
    if isinstance(value, bool) or not isinstance(value, float):
        return str(value)
    return f"{value:.6g}"


def fmt_duration(seconds: float) -> str:
    """Return ``1 h 05 min (3,900 s)``."""
    hours, minutes = divmod(round(seconds / 60), 60)
    return f"{hours} h {minutes:02d} min ({seconds:,.0f} s)"


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """Return a markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def ints(values: Sequence[Any]) -> str:
    """Return the distinct integers of ``values``, sorted, comma-separated."""
    return ", ".join(str(v) for v in sorted({int(v) for v in values}))


def not_run(what: str) -> str:
    """Return the italic "Not run: ..." note of a part of the report that has no input."""
    return f"_{NOT_RUN}: {what}._"


def intruders(k: int) -> str:
    """Return ``1 intruder`` / ``k intruders``."""
    return f"{k} intruder" if k == 1 else f"{k} intruders"


def row_text(row: Any, stat: str, digits: int = 3) -> str:
    """Return ``stat`` of an aggregated row with its interval (``stat_ci_low``/``_ci_high``)."""
    return fmt_ci(row[stat], row[f"{stat}_ci_low"], row[f"{stat}_ci_high"], digits)
